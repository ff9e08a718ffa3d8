"""An independent reading of MIT Lincoln Laboratory's model format, and exact distributions by enumeration.

Written for the tests from the reference MATLAB functions (``em_read.m``: ``array2cells`` and ``getdims``;
``asub2ind.m``; ``select_random.m``; ``extract_zero_bins``), not from :mod:`pncag.scenarios.encounter_model`:
the tests compare the package's reader and sampler with what is computed here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import stats


@dataclass
class Network:
    labels: list[str]
    parents: list[list[int]]  # in increasing index order, as MATLAB's G(:, i) selects them
    r: list[int]
    tables: list[np.ndarray | None]  # (r_i, q_i), or None for a variable without a table


def read_sections(path) -> dict[str, list[str]]:
    sections: dict[str, list[str]] = {}
    name = None
    for line in Path(path).read_text().splitlines():
        if line.startswith("#"):
            name = line[1:].strip()
            sections[name] = []
        elif line.strip() and name is not None:
            sections[name].append(line)
    return sections


def read_network(path, suffix: str = "initial", first: int = 0) -> Network:
    """One network of a model file. ``array2cells`` fills each ``r x q`` table column by column from the
    counts; ``getdims`` takes ``q`` as the product of the parents' bins."""
    sec = read_sections(path)
    labels = [x.strip().strip('"') for x in sec[f"labels_{suffix}"][0].split(",")]
    n = len(labels)
    G = [[int(float(v)) for v in row.split()] for row in sec[f"G_{suffix}"][:n]]
    r = [int(float(v)) for v in sec[f"r_{suffix}"][0].split()]
    flat = [float(v) for v in sec[f"N_{suffix}"][0].split()]
    parents = [[i for i in range(n) if G[i][j]] for j in range(n)]
    tables: list[np.ndarray | None] = []
    at = 0
    for j in range(n):
        if j < first:
            tables.append(None)
            continue
        q = math.prod(r[p] for p in parents[j])
        # column c holds counts at .. at + r - 1 of the column-major fill
        tables.append(np.array(flat[at:at + r[j] * q]).reshape((q, r[j])).T)
        at += r[j] * q
    assert at == len(flat)
    return Network(labels, parents, r, tables)


def configuration(bins: np.ndarray, parents: list[int], r: list[int]) -> np.ndarray:
    """``asub2ind(r(parents), x(parents))`` - 1 for each row of 0-based bins: the first parent fastest."""
    index = np.zeros(len(bins), dtype=np.int64)
    for k in reversed(range(len(parents))):
        index = index * r[parents[k]] + bins[:, parents[k]]
    return index


def alpha(net: Network, j: int, prior: str) -> float:
    """``bn_dirichlet_prior.m``: a constant, or 1 / (r q) for 'dbe' (BDeu)."""
    return {"zero": 0.0, "uniform": 1.0}.get(prior, 1.0 / (net.r[j] * net.tables[j].shape[1]) if prior == "bdeu"
                                             else float("nan"))


def conditional(net: Network, j: int, prior: str, empty: str = "first-bin") -> np.ndarray:
    """P(x_j | parents) as an (r_j, q_j) array; an empty column gives the first bin (``select_random.m``
    with every cumulative weight 0), or every bin alike for ``empty="uniform"``."""
    w = net.tables[j] + alpha(net, j, prior)
    total = w.sum(axis=0)
    p = np.zeros_like(w)
    full = total > 0
    p[:, full] = w[:, full] / total[full]
    if empty == "first-bin":
        p[0, ~full] = 1.0
    else:
        p[:, ~full] = 1.0 / net.r[j]
    return p


def exact(net: Network, targets: list[int], prior: str, empty: str = "first-bin") -> np.ndarray:
    """The exact joint distribution of ``targets`` (axes in that order), by summing the product of the
    conditionals of the targets and all their ancestors over every other variable."""
    closure, todo = set(), list(targets)
    while todo:
        v = todo.pop()
        if v not in closure:
            closure.add(v)
            todo.extend(net.parents[v])
    operands = []
    for v in sorted(closure):
        pa = net.parents[v]
        # the configuration index, first parent fastest, is a C-order index over the parents reversed
        cpt = conditional(net, v, prior, empty).reshape([net.r[v]] + [net.r[p] for p in reversed(pa)])
        operands += [cpt, [v] + list(reversed(pa))]
    return np.einsum(*operands, list(targets), optimize="greedy")


def zero_bin(edges) -> int | None:
    """``extract_zero_bins``: the bin whose edges straddle 0, for more than one bin (0-based)."""
    if edges is None or len(edges) <= 2:
        return None
    z = None
    for j in range(1, len(edges)):
        if edges[j - 1] < 0 < edges[j]:
            z = j - 1
    return z


def chi_square_p(observed: np.ndarray, expected: np.ndarray) -> float:
    """The p-value of a chi-square test of ``observed`` counts against ``expected`` ones, cells of
    expectation under 5 pooled into one; 1 where fewer than two cells remain. A count in a cell of
    expectation 0 gives 0: the distribution cannot produce it."""
    observed = np.asarray(observed, dtype=float)
    expected = np.asarray(expected, dtype=float)
    if observed[expected <= 0].sum() > 0:
        return 0.0
    big = expected >= 5.0
    obs = np.append(observed[big], observed[~big].sum())
    exp = np.append(expected[big], expected[~big].sum())
    keep = exp > 0
    if keep.sum() < 2:
        return 1.0
    return float(stats.chisquare(obs[keep], exp[keep] * obs[keep].sum() / exp[keep].sum()).pvalue)


def none_rejected(pvalues: dict, level: float) -> bool:
    """Holm's step-down procedure at family-wise ``level`` rejects nothing: the smallest p-value exceeds
    ``level / m``."""
    return min(pvalues.values()) > level / len(pvalues)


def per_table_p(net: Network, j: int, bins: np.ndarray, draws: np.ndarray, prior: str, min_draws: int = 50):
    """One chi-square test of variable ``j``'s draws against its conditional, over every parent
    configuration drawn at least ``min_draws`` times (cells of expectation under 5 pooled within each
    configuration, the statistics summed over the table); None where no configuration qualifies. Also
    whether every draw from an empty configuration is the first bin."""
    config = configuration(bins, net.parents[j], net.r)
    p = conditional(net, j, prior)
    statistic, dof = 0.0, 0
    empty_ok = True
    empty_cols = net.tables[j].sum(axis=0) + alpha(net, j, prior) * net.r[j] <= 0
    for c in np.unique(config):
        rows = config == c
        observed = np.bincount(draws[rows], minlength=net.r[j]).astype(float)
        if empty_cols[c]:
            empty_ok &= bool(observed[1:].sum() == 0)
            continue
        if rows.sum() < min_draws:
            continue
        expected = p[:, c] * rows.sum()
        if observed[expected <= 0].sum() > 0:
            return 0.0, empty_ok
        big = expected >= 5.0
        obs = np.append(observed[big], observed[~big].sum())
        exp = np.append(expected[big], expected[~big].sum())
        keep = exp > 0
        if keep.sum() < 2:
            continue
        statistic += float(((obs[keep] - exp[keep]) ** 2 / exp[keep]).sum())
        dof += int(keep.sum()) - 1
    if dof == 0:
        return None, empty_ok
    return float(stats.chi2.sf(statistic, dof)), empty_ok
