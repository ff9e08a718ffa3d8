"""Statistical encounter models in MIT Lincoln Laboratory's Bayesian-network format, read and sampled.

A model file (``cor_v1.txt`` of the correlated encounter model, bundled in ``pncag/data``, and any file
of the same format) has sections that start with a line ``# name``:

* ``labels_initial``: the names of the initial network's variables, quoted and comma-separated;
* ``G_initial``: the adjacency matrix, one row per line (row ``i``, column ``j`` = 1: ``i`` is a parent
  of ``j``);
* ``r_initial``: the number of bins of each variable;
* ``N_initial``: the sufficient statistics, every variable's table in one row: variable by variable, each
  table an ``r_i`` by ``q_i`` array in column-major order (``q_i`` the number of configurations of its
  parents, the first parent varying fastest);
* ``labels_transition``, ``G_transition``, ``r_transition``, ``N_transition``: the same for the dynamic
  network (its tables only for the variables at t+1, which come after the initial ones);
* ``boundaries``: the bin edges of each initial variable, a line each; ``*`` for a categorical variable;
* ``resample_rates``: how often each dynamic variable is resampled.

This module reads a file into :class:`EncounterModel` (every malformed section named with its line), and
samples the initial network (:func:`sample_initial`) in topological order: each variable from its table's
column for its parents' sampled bins, with the Dirichlet posterior's predictive distribution, weights
``N + alpha``. The prior ``alpha`` is a choice (:data:`PRIORS`): ``"zero"`` (the default, as the
reference's running code paths use), ``"uniform"`` (1 in every cell) or ``"bdeu"`` (``1 / (r_i q_i)``, the
BDeu prior of equivalent sample size 1). :func:`sample_dynamic` then runs the dynamic network second by
second, in its Markov reading: at every step each variable at t+1 is drawn from its table's column for its
parents' current bins, and becomes the variable at t. :func:`dediscretize` and :func:`dynamic_values` turn
bins into values. The units stay the file's (feet, knots, ft/min, deg/s, nautical miles); the encounter
construction converts them to SI.

The rules follow the reference MATLAB functions line by line, with two named options where the earlier
behaviour of this package is kept:

* **A draw** (``select_random.m``: ``s = cumsum(weights); index = find(s >= s(end) * rand, 1, 'first')``):
  the first bin whose cumulative weight reaches ``u`` times the column's total.
* **An empty parent configuration** (a column with no counts, under a prior that adds none): that line of
  ``select_random.m`` gives the first bin, since every ``s`` is 0 and ``0 >= 0``. ``empty="first-bin"``
  (the default, :data:`EMPTY_RULES`) does the same; ``empty="uniform"`` draws a bin uniformly, as this
  package did before. :attr:`InitialSample.empty_rows` counts these draws.
* **A zero bin** (``em_read.m``, ``extract_zero_bins``: a bin of a variable of more than one bin whose
  edges straddle 0, ``b(j-1) < 0 && b(j) > 0``) gives exactly 0 (``dediscretize.m``:
  ``if any(zero_bins == d(ii)), x(ii) = 0``): level flight, a constant heading, a constant speed.
  ``zero_bins="zero"`` (the default, :data:`ZERO_BIN_RULES`) applies it wherever a value is drawn within a
  bin, in the initial and the dynamic network alike (:func:`dediscretize`, :func:`dynamic_values`);
  ``zero_bins="uniform"`` draws uniformly within the bin, as this package did before.
* **A value within a bin** (``dediscretize.m``): uniform between the bin's edges.

Under either option the same random numbers are drawn, so two samples that differ only in a rule differ
only where that rule applies. Where the package departs from the reference it says so:
:func:`sample_dynamic` (the Markov reading of the dynamic network) and :func:`dediscretize` (no ``wrap``:
no variable of the format's files asks for it).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.errors import InputError

__all__ = ["BayesianNetwork", "DynamicSample", "EMPTY_RULES", "EncounterModel", "InitialSample", "ModelFileError",
           "PRIORS", "ZERO_BIN_RULES", "bundled_model", "dediscretize", "dynamic_values", "read_model", "sample_dynamic", "sample_initial", "temporal_map",
           "topological_order"]

#: The Dirichlet priors :func:`sample_initial` offers.
PRIORS = ("zero", "uniform", "bdeu")
#: What a draw from an empty parent configuration gives: the first bin (``select_random.m``) or a uniform bin.
EMPTY_RULES = ("first-bin", "uniform")
#: What a value in a zero bin is: exactly 0 (``dediscretize.m``) or uniform within the bin.
ZERO_BIN_RULES = ("zero", "uniform")
#: The largest magnitude of a bin edge the reader accepts (the file's units).
MAX_EDGE = 1e9

_SECTIONS = ("labels_initial", "G_initial", "r_initial", "N_initial", "labels_transition", "G_transition",
             "r_transition", "N_transition", "boundaries", "resample_rates")
_REQUIRED = ("labels_initial", "G_initial", "r_initial", "N_initial")


class ModelFileError(InputError):
    """A malformed model file: the message names the file, the line, the section, what was expected and
    what was found."""


@dataclass(frozen=True)
class BayesianNetwork:
    """A discrete Bayesian network: ``labels`` (n), adjacency ``G`` (n, n) of bool (``G[i, j]``: ``i`` is a
    parent of ``j``), bins ``r`` (n), and ``N[i]`` the counts of variable ``i``, shape (``r_i``, ``q_i``),
    column ``j`` the parents' configuration ``j`` (first parent fastest); None for a variable the network
    does not model (the dynamic network's variables at t)."""

    labels: tuple[str, ...]
    G: np.ndarray
    r: np.ndarray
    N: tuple[np.ndarray | None, ...]

    @property
    def parents(self) -> list[np.ndarray]:
        """The parents of each variable, in increasing index order (the order of the configuration index)."""
        return [np.flatnonzero(self.G[:, i]) for i in range(len(self.labels))]


@dataclass(frozen=True)
class EncounterModel:
    """A model file's contents (see the module docs); ``boundaries[i]`` is None for a categorical variable."""

    path: str
    initial: BayesianNetwork
    transition: BayesianNetwork | None
    boundaries: tuple[np.ndarray | None, ...]
    resample_rates: np.ndarray | None

    @property
    def zero_bins(self) -> tuple[int | None, ...]:
        """Each initial variable's zero bin (0-based), or None: the bin whose edges straddle 0, for a
        variable of more than one bin (``em_read.m``, ``extract_zero_bins``: ``b(j-1) < 0 && b(j) > 0``)."""
        out: list[int | None] = []
        for edges in self.boundaries:
            z = None
            if edges is not None and len(edges) > 2:
                for k in range(len(edges) - 1):
                    if edges[k] < 0.0 < edges[k + 1]:
                        z = k
            out.append(z)
        return tuple(out)


@dataclass(frozen=True)
class InitialSample:
    """Samples of the initial network: ``bins`` (n, variables), 0-based, and how many draws came from a
    column with no weight (the first bin, or a uniform one under ``empty="uniform"``)."""

    bins: np.ndarray
    empty_rows: int


def bundled_model() -> Path:
    """The path of the bundled correlated encounter model ``cor_v1.txt`` (MIT LL, BSD-2-Clause)."""
    return Path(__file__).resolve().parents[1] / "data" / "encounter-models" / "cor_v1.txt"


def _numbers(path, lineno: int, section: str, text: str, what: str) -> np.ndarray:
    try:
        return np.array([float(x) for x in text.split()], dtype=float)
    except ValueError:
        bad = next(x for x in text.split() if not re.fullmatch(r"[-+0-9.eE]+|inf|nan", x))
        raise ModelFileError(f"{path}: line {lineno}, section {section}: expected {what}, found {bad!r}") from None


def _labels(path, lineno, section, text) -> tuple[str, ...]:
    labels = tuple(x.strip().strip('"') for x in text.split(","))
    if not labels or any(not x for x in labels):
        raise ModelFileError(f"{path}: line {lineno}, section {section}: expected comma-separated quoted names, "
                             f"found {text.strip()[:60]!r}")
    return labels


def read_model(path) -> EncounterModel:
    """Read a model file of the Lincoln Laboratory format; a :class:`ModelFileError` names its line and
    section where it is malformed."""
    path = Path(path)
    try:
        lines = path.read_text(encoding="utf-8-sig").splitlines()
    except OSError as exc:
        raise ModelFileError(f"{path}: expected a readable model file, found {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise ModelFileError(f"{path}: expected a text model file, found bytes that are not UTF-8") from None
    heads = [(k, ln.strip()[1:].strip()) for k, ln in enumerate(lines) if ln.strip().startswith("#")]
    if not heads:
        raise ModelFileError(f"{path}: line 1: expected a section line '# labels_initial', found "
                             f"{(lines[0][:40] if lines else 'an empty file')!r}")
    body: dict[str, tuple[int, list[str]]] = {}
    for n, (k, name) in enumerate(heads):
        if name not in _SECTIONS:
            raise ModelFileError(f"{path}: line {k + 1}: expected a section among {', '.join(_SECTIONS)}, "
                                 f"found '# {name}'")
        if name in body:
            raise ModelFileError(f"{path}: line {k + 1}, section {name}: expected it once, found it again")
        end = heads[n + 1][0] if n + 1 < len(heads) else len(lines)
        body[name] = (k + 2, [ln for ln in lines[k + 1:end] if ln.strip()])
    for name in _REQUIRED:
        if name not in body:
            raise ModelFileError(f"{path}: section {name}: expected it, found none")

    def one_line(name):
        start, rows = body[name]
        if not rows:
            raise ModelFileError(f"{path}: line {start}, section {name}: expected a line of values, found none")
        if len(rows) > 1:
            raise ModelFileError(f"{path}: section {name}: expected one line of values, found {len(rows)} lines "
                                 f"(the second: {rows[1].strip()[:40]!r})")
        return start, rows[0]

    def network(suffix, first_modelled):
        ln, text = one_line(f"labels_{suffix}")
        labels = _labels(path, ln, f"labels_{suffix}", text)
        n = len(labels)
        if len(set(labels)) != n:
            twice = next(x for x in labels if labels.count(x) > 1)
            raise ModelFileError(f"{path}: line {ln}, section labels_{suffix}: expected each name once, found "
                                 f"{twice!r} twice")
        start, rows = body[f"G_{suffix}"]
        if len(rows) != n:
            raise ModelFileError(f"{path}: line {start + len(rows)}, section G_{suffix}: expected {n} rows (one per "
                                 f"variable), found {len(rows)}")
        G = np.zeros((n, n), dtype=bool)
        for i in range(n):
            row = _numbers(path, start + i, f"G_{suffix}", rows[i], "0 or 1")
            if row.size != n or not np.all(np.isin(row, (0.0, 1.0))):
                raise ModelFileError(f"{path}: line {start + i}, section G_{suffix}: expected {n} values of 0 or 1, "
                                     f"found {rows[i].strip()[:60]!r}")
            G[i] = row == 1.0
        if np.any(np.diag(G)):
            i = int(np.flatnonzero(np.diag(G))[0])
            raise ModelFileError(f"{path}: line {start + i}, section G_{suffix}: expected no variable its own parent, "
                                 f"found {labels[i]}")
        topological_order(BayesianNetwork(labels=labels, G=G, r=np.ones(n, dtype=np.int64), N=()),
                          f"{path}: line {start}, section G_{suffix}")
        ln, text = one_line(f"r_{suffix}")
        r = _numbers(path, ln, f"r_{suffix}", text, "bin counts")
        if r.size != n or np.any(r < 1) or np.any(r != np.round(r)):
            raise ModelFileError(f"{path}: line {ln}, section r_{suffix}: expected {n} whole numbers >= 1, found "
                                 f"{text.strip()[:60]!r}")
        r = r.astype(np.int64)
        ln, text = one_line(f"N_{suffix}")
        counts = _numbers(path, ln, f"N_{suffix}", text, "counts")
        sizes = [int(r[i] * np.prod(r[G[:, i]])) if i >= first_modelled else 0 for i in range(n)]
        if counts.size != sum(sizes):
            raise ModelFileError(f"{path}: line {ln}, section N_{suffix}: expected {sum(sizes)} counts (the tables of "
                                 f"r and G), found {counts.size}")
        if np.any(~np.isfinite(counts)) or np.any(counts < 0):
            raise ModelFileError(f"{path}: line {ln}, section N_{suffix}: expected counts >= 0, found "
                                 f"{counts[~(np.isfinite(counts) & (counts >= 0))][0]!r}")
        tables, at = [], 0
        for i in range(n):
            if i < first_modelled:
                tables.append(None)
                continue
            q = int(np.prod(r[G[:, i]]))
            tables.append(counts[at:at + sizes[i]].reshape((int(r[i]), q), order="F"))
            at += sizes[i]
        return BayesianNetwork(labels=labels, G=G, r=r, N=tuple(tables))

    initial = network("initial", 0)
    transition = None
    if "labels_transition" in body:
        for name in ("G_transition", "r_transition", "N_transition"):
            if name not in body:
                raise ModelFileError(f"{path}: section {name}: expected it with labels_transition, found none")
        transition = network("transition", len(initial.labels))
        _check_transition(path, body, initial, transition)
    boundaries: list[np.ndarray | None] = []
    if "boundaries" in body:
        start, rows = body["boundaries"]
        n = len(initial.labels)
        if len(rows) != n:
            raise ModelFileError(f"{path}: line {start + min(len(rows), n)}, section boundaries: expected {n} lines "
                                 f"(one per initial variable), found {len(rows)}")
        for i in range(n):
            if rows[i].strip() == "*":
                boundaries.append(None)
                continue
            edges = _numbers(path, start + i, "boundaries", rows[i], "bin edges or *")
            if not np.all(np.isfinite(edges) & (np.abs(edges) <= MAX_EDGE)):
                bad = edges[~(np.isfinite(edges) & (np.abs(edges) <= MAX_EDGE))][0]
                raise ModelFileError(f"{path}: line {start + i}, section boundaries: expected finite bin edges within "
                                     f"+-{MAX_EDGE:g} for {initial.labels[i]}, found {float(bad)!r}")
            if edges.size != initial.r[i] + 1 or np.any(np.diff(edges) <= 0):
                raise ModelFileError(f"{path}: line {start + i}, section boundaries: expected {initial.r[i] + 1} "
                                     f"increasing edges for {initial.labels[i]} ({initial.r[i]} bins), found "
                                     f"{rows[i].strip()[:60]!r}")
            boundaries.append(edges)
    rates = None
    if "resample_rates" in body:
        ln, text = one_line("resample_rates")
        rates = _numbers(path, ln, "resample_rates", text, "rates")
        n = len(initial.labels)
        if rates.size != n:
            raise ModelFileError(f"{path}: line {ln}, section resample_rates: expected {n} rates (one per initial "
                                 f"variable), found {rates.size}")
        bad = ~(np.isfinite(rates) & (rates >= 0.0) & (rates <= 1.0))
        if np.any(bad):
            k = int(np.flatnonzero(bad)[0])
            raise ModelFileError(f"{path}: line {ln}, section resample_rates: expected probabilities per second in "
                                 f"[0, 1], found {float(rates[k])!r} for {initial.labels[k]}")
    return EncounterModel(path=str(path), initial=initial, transition=transition, boundaries=tuple(boundaries),
                          resample_rates=rates)


def _check_transition(path, body, initial: BayesianNetwork, transition: BayesianNetwork) -> None:
    """The dynamic network against the initial one: its first variables are the initial ones with the same
    bins, and each variable at t+1 has the bins of its variable at t."""
    n = len(initial.labels)
    ln = body["labels_transition"][0]
    for i, name in enumerate(initial.labels):
        found = transition.labels[i] if i < len(transition.labels) else None
        if found not in (name, name + "(t)"):
            raise ModelFileError(f"{path}: line {ln}, section labels_transition: expected {name!r} (or "
                                 f"{name + '(t)'!r}) as variable {i + 1}, as in labels_initial, found {found!r}")
    r_line = body["r_transition"][0]
    if len(transition.r) < n or np.any(transition.r[:n] != initial.r):
        raise ModelFileError(f"{path}: line {r_line}, section r_transition: expected the initial variables' bins "
                             f"{' '.join(map(str, initial.r))} first, found "
                             f"{' '.join(map(str, transition.r[:n]))}")
    labels = transition.labels
    for k, name in enumerate(labels):
        if name.endswith("(t+1)"):
            now = name[: -len("(t+1)")] + "(t)"
            if now not in labels:
                raise ModelFileError(f"{path}: line {ln}, section labels_transition: expected {now!r} for "
                                     f"{name!r}, found none")
            if transition.r[labels.index(now)] != transition.r[k]:
                raise ModelFileError(f"{path}: line {r_line}, section r_transition: expected {name} to have the "
                                     f"bins of {now} ({transition.r[labels.index(now)]}), found {transition.r[k]}")


def topological_order(net: BayesianNetwork, where: str = "G") -> list[int]:
    """The variables of ``net`` in an order where every parent comes before its children (Kahn's
    algorithm, the lowest index first among the ready ones); a :class:`ModelFileError` for a cycle."""
    n = len(net.labels)
    indegree = net.G.sum(axis=0).astype(int)
    ready = [i for i in range(n) if indegree[i] == 0]
    order = []
    while ready:
        i = min(ready)
        ready.remove(i)
        order.append(i)
        for j in np.flatnonzero(net.G[i]):
            indegree[j] -= 1
            if indegree[j] == 0:
                ready.append(int(j))
    if len(order) != n:
        stuck = [net.labels[i] for i in range(n) if i not in order]
        raise ModelFileError(f"{where}: expected an acyclic graph, found a cycle through {', '.join(stuck)}")
    return order


def _alpha(net: BayesianNetwork, i: int, prior: str) -> float:
    if prior == "zero":
        return 0.0
    if prior == "uniform":
        return 1.0
    return 1.0 / (float(net.r[i]) * float(net.N[i].shape[1]))


def _check_prior(prior: str) -> None:
    if prior not in PRIORS:
        raise InputError(f"prior: expected one of {', '.join(PRIORS)}, found {prior!r}")


def _check_rule(name: str, value: str, rules: tuple[str, ...]) -> None:
    if value not in rules:
        raise InputError(f"{name}: expected one of {', '.join(rules)}, found {value!r}")


def _predictive(net: BayesianNetwork, i: int, prior: str) -> tuple[np.ndarray, np.ndarray]:
    """The cumulative predictive weights of variable ``i``, column by parent configuration, normalised
    (shape (``r_i``, ``q_i``)), and which columns have no weight."""
    weights = net.N[i] + _alpha(net, i, prior)
    totals = weights.sum(axis=0)
    return np.cumsum(weights, axis=0) / np.where(totals > 0.0, totals, 1.0), totals <= 0.0


def _configuration(x: np.ndarray, parents: np.ndarray, r: np.ndarray) -> np.ndarray:
    """The parents' configuration of each row of bins ``x``: first parent fastest (column-major, as the
    file's tables)."""
    config = np.zeros(len(x), dtype=np.int64)
    stride = 1
    for p in parents:
        config += x[:, p] * stride
        stride *= int(r[p])
    return config


def _draw(cdf: np.ndarray, blank: np.ndarray, config: np.ndarray, bins: int, rng: np.random.Generator,
          empty_rule: str):
    """One bin per row from the column ``config`` of ``cdf``: the first bin whose cumulative weight exceeds
    ``u`` (``select_random.m``, up to rounding). Where that column has no weight, the first bin
    (``empty_rule="first-bin"``, what ``select_random.m`` gives) or a uniform one (``"uniform"``); the
    uniform draw is made under both rules, so the streams stay the same. Returns the bins and how many came
    from an empty column."""
    n = len(config)
    u = rng.random(n)
    drawn = np.minimum((u[None, :] > cdf[:, config]).sum(axis=0), bins - 1)
    empty = blank[config]
    fill = rng.integers(0, bins, n)
    if empty_rule == "first-bin":
        fill = np.zeros(n, dtype=np.int64)
    return np.where(empty, fill, drawn), int(empty.sum())


def sample_initial(model: EncounterModel, n: int, rng: np.random.Generator, prior: str = "zero",
                   empty: str = "first-bin") -> InitialSample:
    """``n`` samples of the initial network, bins 0-based (``bn_sample.m``; see the module docs for the prior
    and the rule of an empty parent configuration, :data:`EMPTY_RULES`)."""
    _check_prior(prior)
    _check_rule("empty", empty, EMPTY_RULES)
    if isinstance(n, bool) or int(n) != n or n < 1:
        raise InputError(f"n: expected a whole number of samples >= 1, found {n!r}")
    net = model.initial
    n = int(n)
    bins = np.zeros((n, len(net.labels)), dtype=np.int64)
    empty_rows = 0
    parents = net.parents
    for i in topological_order(net):
        cdf, blank = _predictive(net, i, prior)
        bins[:, i], k = _draw(cdf, blank, _configuration(bins, parents[i], net.r), int(net.r[i]), rng, empty)
        empty_rows += k
    return InitialSample(bins=bins, empty_rows=empty_rows)


def dediscretize(bins: np.ndarray, model: EncounterModel, rng: np.random.Generator,
                 zero_bins: str = "zero") -> np.ndarray:
    """Values within each sampled bin (``dediscretize.m``): uniform between its edges (``boundaries``), and
    exactly 0 in a variable's zero bin under ``zero_bins="zero"`` (:data:`ZERO_BIN_RULES`,
    :attr:`EncounterModel.zero_bins`); a categorical variable keeps its bin (1-based, as the model's
    categories are numbered). Units are the file's.

    The reference's ``wrap`` argument (a first bin that stands for the last one too, for an angle) is not
    implemented: its callers never set it for the format's files."""
    _check_rule("zero_bins", zero_bins, ZERO_BIN_RULES)
    bins = np.asarray(bins)
    out = np.empty(bins.shape, dtype=float)
    if len(model.boundaries) != bins.shape[1]:
        raise InputError(f"{model.path}: section boundaries: expected edges for the {bins.shape[1]} initial "
                         f"variables to de-discretise, found {len(model.boundaries)}")
    zeros = model.zero_bins
    for i, edges in enumerate(model.boundaries):
        if edges is None:
            out[:, i] = bins[:, i] + 1
        else:
            a, b = edges[bins[:, i]], edges[bins[:, i] + 1]
            out[:, i] = a + (b - a) * rng.random(len(bins))
            if zero_bins == "zero" and zeros[i] is not None:
                out[bins[:, i] == zeros[i], i] = 0.0
    return out


@dataclass(frozen=True)
class DynamicSample:
    """The dynamic variables over time: ``bins`` (n, steps + 1, k), 0-based, column ``j`` the initial
    network's variable ``variables[j]`` (``labels[j]``); time 0 is the initial sample."""

    bins: np.ndarray
    variables: tuple[int, ...]
    labels: tuple[str, ...]
    empty_rows: int


def temporal_map(model: EncounterModel) -> list[tuple[int, int]]:
    """Pairs ``(i, k)``: the dynamic network's variable ``k`` (a label ending ``(t+1)``) is the next value of
    variable ``i`` (the same name ending ``(t)``), an initial variable."""
    if model.transition is None:
        raise InputError(f"{model.path}: expected a dynamic network (section labels_transition), found none")
    labels = model.transition.labels
    for i, name in enumerate(model.initial.labels):
        if i >= len(labels) or labels[i] not in (name, name + "(t)"):
            raise ModelFileError(f"{model.path}: section labels_transition: expected {name!r} (or {name + '(t)'!r}) "
                                 f"as variable {i + 1}, as in labels_initial, found "
                                 f"{labels[i] if i < len(labels) else 'none'!r}")
    pairs = []
    for k, name in enumerate(labels):
        if name.endswith("(t+1)"):
            now = name[: -len("(t+1)")] + "(t)"
            if now not in labels:
                raise ModelFileError(f"{model.path}: section labels_transition: expected {now!r} for {name!r}, "
                                     "found none")
            pairs.append((labels.index(now), k))
    if not pairs:
        raise ModelFileError(f"{model.path}: section labels_transition: expected variables at t+1, found none")
    return pairs


def sample_dynamic(model: EncounterModel, initial: InitialSample, steps: int, rng: np.random.Generator,
                   prior: str = "zero", empty: str = "first-bin") -> DynamicSample:
    """``steps`` one-second transitions of the dynamic network from ``initial``, in the Markov reading.

    The dynamic network's first variables are the initial network's (its tables absent), those ending
    ``(t)`` the dynamic variables' current bins, those ending ``(t+1)`` their next ones
    (:func:`temporal_map`). At every step each variable at t+1 is drawn, in topological order, from its
    table's column for its parents' current bins (weights ``N + alpha``, the prior as
    :func:`sample_initial`'s), then the values at t+1 become those at t. This recomputes the parents'
    configuration at every step. (The reference ``dbn_sample.m``, where no variable at t+1 has another as
    a parent, computes it once from the initial state and draws every step from that row; that is not a
    Markov chain, and is not done here.) An empty parent configuration follows ``empty``, as in
    :func:`sample_initial`. The values within the bins, with the file's resample rates, are
    :func:`dynamic_values`'s.
    """
    _check_prior(prior)
    _check_rule("empty", empty, EMPTY_RULES)
    if isinstance(steps, bool) or int(steps) != steps or steps < 0:
        raise InputError(f"steps: expected a whole number of seconds >= 0, found {steps!r}")
    net = model.transition
    pairs = temporal_map(model)
    n_init = len(model.initial.labels)
    if initial.bins.shape[1] != n_init:
        raise InputError(f"initial: expected samples of the {n_init} initial variables, found "
                         f"{initial.bins.shape[1]}")
    n = len(initial.bins)
    x = np.zeros((n, len(net.labels)), dtype=np.int64)
    x[:, :n_init] = initial.bins
    order = [k for k in topological_order(net) if k >= n_init]
    parents = net.parents
    tables = {k: _predictive(net, k, prior) for k in order}
    now = [i for i, _ in pairs]
    out = np.zeros((n, int(steps) + 1, len(pairs)), dtype=np.int64)
    out[:, 0] = x[:, now]
    empty_rows = 0
    for t in range(1, int(steps) + 1):
        for k in order:
            cdf, blank = tables[k]
            x[:, k], from_empty = _draw(cdf, blank, _configuration(x, parents[k], net.r), int(net.r[k]), rng,
                                        empty)
            empty_rows += from_empty
        for i, k in pairs:
            x[:, i] = x[:, k]
        out[:, t] = x[:, now]
    return DynamicSample(bins=out, variables=tuple(now),
                         labels=tuple(model.initial.labels[i] for i, _ in pairs), empty_rows=empty_rows)


def dynamic_values(model: EncounterModel, initial_values: np.ndarray, dynamic: DynamicSample,
                   rng: np.random.Generator, zero_bins: str = "zero") -> np.ndarray:
    """The dynamic variables' values over time (n, steps + 1, k), in the file's units, from their bins.

    At time 0 a variable has its initial value (``initial_values``, :func:`dediscretize`'s). At every later
    second it keeps its value unless its bin changes, or a resampling event occurs: with probability
    ``resample_rates[i]`` per second (the file's rate for variable ``i``), a new value is drawn uniformly
    within its current bin. A change of bin always draws a new value within the new bin. This is the
    reference's ``resample_events.m``: it holds a value within a bin instead of drawing a new one every
    second, which would make the rates jitter. A rate of 0 (or no ``resample_rates`` section) holds the
    value until the bin changes. A new value in a zero bin is exactly 0 under ``zero_bins="zero"``, as
    :func:`dediscretize`'s.
    """
    _check_rule("zero_bins", zero_bins, ZERO_BIN_RULES)
    initial_values = np.asarray(initial_values, dtype=float)
    n, steps1, k = dynamic.bins.shape
    if initial_values.shape != (n, len(model.initial.labels)):
        raise InputError(f"initial_values: expected shape {(n, len(model.initial.labels))}, found "
                         f"{initial_values.shape}")
    rates = np.zeros(len(model.initial.labels)) if model.resample_rates is None else model.resample_rates
    zeros = model.zero_bins
    out = np.empty((n, steps1, k))
    for j, i in enumerate(dynamic.variables):
        edges = model.boundaries[i]
        if edges is None:
            raise InputError(f"{model.path}: section boundaries: expected bin edges for the dynamic variable "
                             f"{model.initial.labels[i]!r}, found '*' (categorical)")
        value = initial_values[:, i].copy()
        out[:, 0, j] = value
        rate = float(rates[i])
        z = zeros[i] if zero_bins == "zero" else None
        for t in range(1, steps1):
            b = dynamic.bins[:, t, j]
            event = rng.random(n) < rate
            u = rng.random(n)
            new = (b != dynamic.bins[:, t - 1, j]) | event
            lo, hi = edges[b], edges[b + 1]
            drawn = lo + (hi - lo) * u
            if z is not None:
                drawn = np.where(b == z, 0.0, drawn)
            value = np.where(new, drawn, value)
            out[:, t, j] = value
    return out
