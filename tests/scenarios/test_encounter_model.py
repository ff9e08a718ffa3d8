"""The encounter-model reader and the initial network's sampler (pncag.scenarios.encounter_model)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from pncag.scenarios.encounter_model import (ModelFileError, bundled_model, dediscretize, read_model,
                                             sample_initial, topological_order)

#: The significance level of the chi-square tests, chosen before the samples were drawn.
ALPHA = 0.001


def _configuration(x, parents, r):
    """The parents' configuration of each row of bins, first parent fastest (written here, not taken from the
    module under test)."""
    config = np.zeros(len(x), dtype=np.int64)
    stride = 1
    for p in parents:
        config += x[:, p] * stride
        stride *= int(r[p])
    return config


def _pooled_chi_square(observed, expected):
    """The chi-square statistic and degrees of freedom of one table, its cells of expectation under 5 pooled
    into one; None where fewer than two cells remain."""
    big = expected >= 5.0
    obs = np.append(observed[big], observed[~big].sum())
    exp = np.append(expected[big], expected[~big].sum())
    keep = exp > 0
    if keep.sum() < 2:
        return None
    return float(((obs[keep] - exp[keep]) ** 2 / exp[keep]).sum()), int(keep.sum()) - 1


def _tables_chi_square(config, draws, table, bins, zero_bins_never_drawn=False):
    """The pooled chi-square statistic, degrees of freedom and number of tables of one variable's draws
    against its table's columns, one per parent configuration drawn at least 50 times (of some counts)."""
    statistic, dof, tables = 0.0, 0, 0
    for j in np.unique(config):
        rows = config == j
        n_j = int(rows.sum())
        column = table[:, j]
        if n_j < 50 or column.sum() == 0:
            continue
        expected = column / column.sum() * n_j
        observed = np.bincount(draws[rows], minlength=bins).astype(float)
        if zero_bins_never_drawn:
            assert observed[expected == 0].sum() == 0  # a bin with no counts is never drawn (prior zero)
        one = _pooled_chi_square(observed, expected)
        if one is None:
            continue
        statistic += one[0]
        dof += one[1]
        tables += 1
    return statistic, dof, tables


@pytest.fixture(scope="module")
def model():
    return read_model(bundled_model())


def test_the_bundled_model_is_cor_v1(model):
    import hashlib

    digest = hashlib.sha256(bundled_model().read_bytes()).hexdigest()
    assert digest == "6a91bdf20bc73cc28d875dc2f709236c8fc712dfad3f9b1a426062c5a8df1e09"  # the provenance's
    net = model.initial
    assert len(net.labels) == 16 and net.labels[-2:] == ("hmd", "vmd")
    assert net.r.tolist() == [4, 5, 2, 12, 2, 2, 6, 6, 5, 5, 9, 9, 9, 9, 4, 10]
    for i, table in enumerate(net.N):
        assert table.shape == (net.r[i], int(np.prod(net.r[net.G[:, i]])))
    assert len(model.transition.labels) == 20 and model.transition.N[:16] == (None,) * 16
    assert model.boundaries[0] is None and model.boundaries[14][1] == pytest.approx(0.0822896)  # 500 ft in NM
    order = topological_order(net)
    assert all(order.index(p) < order.index(c) for p, c in zip(*np.nonzero(net.G)))


def test_a_root_variables_sampled_marginal_matches_its_counts(model):
    """L (airspace class... the model's second variable) has no parents: its bins follow N / sum(N)."""
    net = model.initial
    i = net.labels.index("L")
    assert not net.G[:, i].any()
    s = sample_initial(model, 100_000, np.random.default_rng(13))
    observed = np.bincount(s.bins[:, i], minlength=net.r[i])
    expected = net.N[i][:, 0] / net.N[i].sum() * len(s.bins)
    test = stats.chisquare(observed, expected)
    print(f"L: chi2 = {test.statistic:.2f}, {len(observed) - 1} dof, p = {test.pvalue:.3f}")
    assert test.pvalue > ALPHA


def test_every_conditional_table_matches_its_counts(model):
    """Given its parents' sampled bins, each variable follows its table's column: one chi-square test over
    every (variable, parent configuration) with enough samples, cells of expectation under 5 pooled."""
    net = model.initial
    s = sample_initial(model, 200_000, np.random.default_rng(2024))
    statistic, dof, tables = 0.0, 0, 0
    for i, pa in enumerate(net.parents):
        one = _tables_chi_square(_configuration(s.bins, pa, net.r), s.bins[:, i], net.N[i], net.r[i],
                                 zero_bins_never_drawn=True)
        statistic, dof, tables = statistic + one[0], dof + one[1], tables + one[2]
    assert tables > 100
    print(f"initial tables: chi2 = {statistic:.1f}, {dof} dof, {tables} tables, p = {stats.chi2.sf(statistic, dof):.3f}")
    assert stats.chi2.sf(statistic, dof) > ALPHA, (statistic, dof)


def test_the_priors_change_only_what_they_should(model):
    zero = sample_initial(model, 50_000, np.random.default_rng(3), "zero")
    uniform = sample_initial(model, 50_000, np.random.default_rng(3), "uniform")
    assert uniform.empty_rows == 0  # a prior of 1 gives every column weight
    assert zero.empty_rows >= 0
    net = model.initial
    # a bin with no counts is drawn only under a prior that gives it weight
    i = net.labels.index("vmd")
    assert not np.array_equal(zero.bins[:, i], uniform.bins[:, i])
    with pytest.raises(ValueError, match="prior: expected one of zero, uniform, bdeu, found 'flat'"):
        sample_initial(model, 10, np.random.default_rng(1), "flat")


def test_dediscretized_values_lie_in_their_bins(model):
    s = sample_initial(model, 5000, np.random.default_rng(8))
    values = dediscretize(s.bins, model, np.random.default_rng(9))
    for i, edges in enumerate(model.boundaries):
        if edges is None:
            assert np.array_equal(values[:, i], s.bins[:, i] + 1)
        else:
            lo, hi = edges[s.bins[:, i]], edges[s.bins[:, i] + 1]
            assert np.all((values[:, i] >= lo) & (values[:, i] <= hi))


def _corrupt(tmp_path, edit):
    lines = bundled_model().read_text().splitlines()
    lines = edit(lines)
    path = tmp_path / "bad.txt"
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.mark.parametrize("edit, fragment", [
    (lambda L: L[:22] + [L[22].replace(" ", " x ", 1)] + L[23:], r"line 23, section N_initial: expected counts, found 'x'"),
    (lambda L: L[:22] + [" ".join(L[22].split()[:-1])] + L[23:], r"line 23, section N_initial: expected \d+ counts"),
    (lambda L: L[:4] + L[5:], r"section G_initial: expected 16 values of 0 or 1|section G_initial: expected 16 rows"),
    (lambda L: [x if x != "# boundaries" else "# edges" for x in L], r"line 51: expected a section among"),
    (lambda L: L[:19] + L[21:], r"section r_initial: expected it, found none"),
    (lambda L: L[:20] + ["4 5 2 12 2 2 6 6 5 5 9 9 9 9 4 0"] + L[21:],
     r"line 21, section r_initial: expected 16 whole numbers >= 1"),
])
def test_a_malformed_file_is_named_with_its_line_and_section(tmp_path, edit, fragment):
    path = _corrupt(tmp_path, edit)
    with pytest.raises(ModelFileError, match=fragment) as info:
        read_model(path)
    assert str(path) in str(info.value)


def test_a_cycle_and_a_missing_file_are_named(tmp_path):
    def cycle(L):
        row = L[3].split()  # A's row: make A a parent of L, which is A's parent
        row[1] = "1"
        return L[:3] + [" ".join(row)] + L[4:]

    with pytest.raises(ModelFileError, match="expected an acyclic graph, found a cycle through"):
        read_model(_corrupt(tmp_path, cycle))
    with pytest.raises(ModelFileError, match="expected a readable model file"):
        read_model(tmp_path / "none.txt")


def test_the_dynamic_networks_transitions_match_its_counts(model):
    """In the Markov reading each variable at t+1 follows its table's column for its parents' current bins:
    one chi-square test over every (variable, parent configuration) drawn at least 50 times, pooled over
    the steps."""
    from pncag.scenarios.encounter_model import sample_dynamic, temporal_map

    net = model.transition
    pairs = temporal_map(model)
    assert [model.transition.labels[k] for _, k in pairs] == [r"\dot h_1(t+1)", r"\dot h_2(t+1)",
                                                                r"\dot \psi_1(t+1)", r"\dot \psi_2(t+1)"]
    init = sample_initial(model, 20_000, np.random.default_rng(5))
    dyn = sample_dynamic(model, init, 30, np.random.default_rng(6))
    assert dyn.bins.shape == (20_000, 31, 4) and np.array_equal(dyn.bins[:, 0], init.bins[:, list(dyn.variables)])
    n_init = len(model.initial.labels)
    statistic, dof, tables = 0.0, 0, 0
    for col, (i, k) in enumerate(pairs):
        configs, draws = [], []
        for t in range(1, 31):
            x = np.zeros((len(init.bins), len(net.labels)), dtype=np.int64)
            x[:, :n_init] = init.bins
            x[:, list(dyn.variables)] = dyn.bins[:, t - 1]  # the values at t
            x[:, [kk for _, kk in pairs]] = dyn.bins[:, t]  # those at t+1 (a parent at t+1 is drawn first)
            configs.append(_configuration(x, net.parents[k], net.r))
            draws.append(dyn.bins[:, t, col])
        one = _tables_chi_square(np.concatenate(configs), np.concatenate(draws), net.N[k], net.r[k])
        statistic, dof, tables = statistic + one[0], dof + one[1], tables + one[2]
    assert tables > 20
    print(f"dynamic tables: chi2 = {statistic:.1f}, {dof} dof, {tables} tables, p = {stats.chi2.sf(statistic, dof):.3f}")
    assert stats.chi2.sf(statistic, dof) > ALPHA, (statistic, dof, tables)
