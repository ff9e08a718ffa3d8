"""The encounter-model reader and sampler (pncag.scenarios.encounter_model) against expectations computed
independently: entries of cor_v1.txt read by hand, a parse of the format written here from the reference's
em_read.m (tests/scenarios/reference_network.py), exact marginals by enumerating the network, and small
model files whose distributions are worked out by hand."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy import stats

from pncag.scenarios.encounter_model import (PRIORS, ModelFileError, bundled_model, dediscretize, dynamic_values,
                                             read_model, sample_dynamic, sample_initial, temporal_map,
                                             topological_order)

from . import reference_network as ref

#: The family-wise significance level of each statistical test, fixed before the samples were drawn.
ALPHA = 0.001
#: The variables whose exact marginals are compared with the sampler's (the two miss distances and five more).
MARGINALS = ("hmd", "vmd", "L", "A", "C_2", "v_1", "v_2", r"\beta", r"\dot h_1", r"\dot v_2")


@pytest.fixture(scope="module")
def model():
    return read_model(bundled_model())


@pytest.fixture(scope="module")
def reference():
    return ref.read_network(bundled_model())


# --- the layout, read by hand --------------------------------------------------------------------------


def test_the_bundled_model_is_cor_v1(model):
    import hashlib

    digest = hashlib.sha256(bundled_model().read_bytes()).hexdigest()
    assert digest == "6a91bdf20bc73cc28d875dc2f709236c8fc712dfad3f9b1a426062c5a8df1e09"  # the provenance's
    assert len(model.transition.labels) == 20 and model.transition.N[:16] == (None,) * 16
    order = topological_order(model.initial)
    assert all(order.index(p) < order.index(c) for p, c in zip(*np.nonzero(model.initial.G)))


def test_the_layout_matches_entries_read_by_hand(model):
    """Entries of cor_v1.txt read by hand (tokens of a line counted from 0). Each table is r x q, filled
    column by column; a column is a configuration of the parents, the first parent fastest."""
    net = model.initial
    lab = net.labels.index
    # line 2, labels_initial; line 21, r_initial
    assert net.labels[:4] == ("A", "L", r"\chi", r"\beta") and net.labels[-2:] == ("hmd", "vmd")
    assert net.r.tolist() == [4, 5, 2, 12, 2, 2, 6, 6, 5, 5, 9, 9, 9, 9, 4, 10]
    # line 5, G_initial row of L: a parent of A, C_1, C_2, v_1, v_2, the accelerations, the rates, hmd, vmd
    assert [net.labels[j] for j in np.flatnonzero(net.G[lab("L")])] == [
        "A", "C_1", "C_2", "v_1", "v_2", r"\dot v_1", r"\dot v_2", r"\dot h_1", r"\dot h_2", "hmd", "vmd"]
    # line 23, N_initial, tokens 0-7: A (4 bins) given L = 1, then given L = 2
    assert net.N[lab("A")][:, 0].tolist() == [22501, 14711, 19591, 137976]
    assert net.N[lab("A")][:, 1].tolist() == [16460, 4801, 17, 143022]
    # tokens 12-15: A given L = 4 (three empty bins)
    assert net.N[lab("A")][:, 3].tolist() == [0, 0, 0, 2608]
    # tokens 20-24: L, a root
    assert net.N[lab("L")][:, 0].tolist() == [194779, 164300, 27406, 2608, 3984]
    # tokens 593-672: C_2 (2 bins) given A, L, C_1; token 600 = 593 + 2 * 3 + 1 is C_2 = 2 given A = 4, L = 1,
    # C_1 = 1 (configuration 3), token 608 = 593 + 2 * 7 + 1 the same given A = 4, L = 2 (configuration 7)
    assert net.N[lab("C_2")][1, 3] == 38331 and net.N[lab("C_2")][1, 7] == 28987
    assert net.N[lab("C_2")][0, 3] == 0
    # tokens 19143-19152: vmd (10 bins) given L = 1, hdot_1 = 5, hdot_2 = 5: configuration 0 + 5 * 4 + 45 * 4
    # = 200, and vmd is the last table (4050 counts from token 17143)
    assert net.N[lab("vmd")][:, 200].tolist() == [14596, 11663, 11658, 15512, 22981, 23578, 15530, 10950, 15, 32]
    # line 50, N_transition, tokens 0-17: hdot_1(t+1) given L and hdot_1(t): L = 1 then L = 2, hdot_1(t) = 1
    dyn = model.transition
    k = dyn.labels.index(r"\dot h_1(t+1)")
    assert dyn.N[k][:, 0].tolist() == [5713, 286, 0, 0, 0, 0, 0, 0, 0]
    assert dyn.N[k][:, 1].tolist() == [16664, 510, 0, 0, 0, 0, 0, 0, 0]
    # line 43, G_transition: hdot_1(t+1) is a parent of psidot_1(t+1)
    assert dyn.G[k, dyn.labels.index(r"\dot \psi_1(t+1)")]
    # lines 60, 62, 66, 69: boundaries of vdot_1, hdot_1 and hmd; the resample rates
    assert model.boundaries[lab(r"\dot v_1")].tolist() == [-5, -2, -0.25, 0.25, 2, 5]
    assert model.boundaries[lab(r"\dot h_1")].tolist() == [-5000, -3000, -2000, -1000, -400, 400, 1000, 2000, 3000,
                                                          5000]
    assert model.boundaries[lab("hmd")].tolist() == [0, 0.0822896, 0.5, 1, 3]
    assert model.boundaries[lab("A")] is None
    assert model.resample_rates[lab(r"\dot h_1")] == 0.0487462 and model.resample_rates[lab(r"\dot \psi_2")] == 0.0827686
    # the zero bins, by eye: -0.25..0.25 kt/s (bin 3), -400..400 ft/min (bin 5), -0.25..0.25 deg/s (bin 5)
    assert model.zero_bins == (None,) * 8 + (2, 2, 4, 4, 4, 4) + (None, None)


def test_the_reader_agrees_with_the_reference_parse(model, reference):
    net = model.initial
    assert list(net.labels) == reference.labels and net.r.tolist() == reference.r
    for j in range(len(net.labels)):
        assert net.parents[j].tolist() == reference.parents[j]
        np.testing.assert_array_equal(net.N[j], reference.tables[j])
    dyn, dref = model.transition, ref.read_network(bundled_model(), "transition", 16)
    for j in range(16, 20):
        np.testing.assert_array_equal(dyn.N[j], dref.tables[j])


# --- the sampler against the exact distributions ---------------------------------------------------------


def _marginal_pvalues(sample_bins, reference, prior, empty="first-bin"):
    """The p-value of each marginal in MARGINALS and of the NMAC-like cell (hmd and vmd in their first
    bins: under 500 ft and 100 ft), against the exact distributions; also the table printed for the docs."""
    n = len(sample_bins)
    pvalues, lines = {}, []
    for name in MARGINALS:
        i = reference.labels.index(name)
        expected = ref.exact(reference, [i], prior, empty)
        observed = np.bincount(sample_bins[:, i], minlength=reference.r[i])
        pvalues[name] = ref.chi_square_p(observed, expected * n)
        lines.append(f"{name:10s} exact {np.array2string(expected, precision=4, max_line_width=200)}\n"
                     f"{'':10s} drawn {np.array2string(observed / n, precision=4, max_line_width=200)} "
                     f"p = {pvalues[name]:.3f}")
    h, v = reference.labels.index("hmd"), reference.labels.index("vmd")
    p_nmac = float(ref.exact(reference, [h, v], prior, empty)[0, 0])
    k = int(np.sum((sample_bins[:, h] == 0) & (sample_bins[:, v] == 0)))
    pvalues["hmd, vmd < 500, 100 ft"] = float(stats.binomtest(k, n, p_nmac).pvalue)
    lines.append(f"NMAC-like: exact {p_nmac:.5f}, drawn {k / n:.5f}, p = {pvalues['hmd, vmd < 500, 100 ft']:.3f}")
    return pvalues, "\n".join(lines)


@pytest.mark.parametrize("prior", PRIORS)
def test_the_sampled_marginals_are_the_exact_ones(model, reference, prior):
    """hmd, vmd and eight more variables, and the NMAC-like cell, each drawn 200,000 times under each prior,
    against their exact marginals; Holm's correction over the family."""
    s = sample_initial(model, 200_000, np.random.default_rng(20261217), prior)
    pvalues, table = _marginal_pvalues(s.bins, reference, prior)
    print(f"prior {prior}:\n{table}")
    assert ref.none_rejected(pvalues, ALPHA), pvalues


def test_every_table_matches_its_counts(model, reference):
    """Given its parents' sampled bins, each variable follows its table's column (as parsed here): one
    chi-square test per table over its configurations drawn at least 50 times, Holm's correction over the
    16 tables. Every draw from an empty configuration is the first bin."""
    s = sample_initial(model, 200_000, np.random.default_rng(2024))
    pvalues = {}
    for j, name in enumerate(reference.labels):
        p, empty_ok = ref.per_table_p(reference, j, s.bins, s.bins[:, j], "zero")
        assert empty_ok, name
        if p is not None:
            pvalues[name] = p
    print({k: round(v, 3) for k, v in pvalues.items()})
    assert len(pvalues) == 16 and ref.none_rejected(pvalues, ALPHA), pvalues
    assert s.empty_rows > 0  # cor_v1 has empty configurations, and they are drawn


def test_the_dynamic_networks_transitions_match_its_counts(model):
    """In the Markov reading each variable at t+1 follows its table's column for its parents' current bins:
    one chi-square test per table (4), pooled over the steps, Holm's correction; an empty configuration
    gives the first bin."""
    dref = ref.read_network(bundled_model(), "transition", 16)
    pairs = temporal_map(model)
    assert [dref.labels[k] for _, k in pairs] == [r"\dot h_1(t+1)", r"\dot h_2(t+1)", r"\dot \psi_1(t+1)",
                                                  r"\dot \psi_2(t+1)"]
    init = sample_initial(model, 20_000, np.random.default_rng(5))
    dyn = sample_dynamic(model, init, 30, np.random.default_rng(6))
    assert dyn.bins.shape == (20_000, 31, 4) and np.array_equal(dyn.bins[:, 0], init.bins[:, list(dyn.variables)])
    pvalues = {}
    for col, (_, k) in enumerate(pairs):
        xs, draws = [], []
        for t in range(1, 31):
            x = np.zeros((len(init.bins), len(dref.labels)), dtype=np.int64)
            x[:, :16] = init.bins
            x[:, list(dyn.variables)] = dyn.bins[:, t - 1]  # the values at t
            x[:, [kk for _, kk in pairs]] = dyn.bins[:, t]  # those at t+1 (a parent at t+1 is drawn first)
            xs.append(x)
            draws.append(dyn.bins[:, t, col])
        p, empty_ok = ref.per_table_p(dref, k, np.concatenate(xs), np.concatenate(draws), "zero")
        assert empty_ok
        pvalues[dref.labels[k]] = p
    print(pvalues)
    assert ref.none_rejected(pvalues, ALPHA), pvalues


def _transposed(model):
    """A reader that fills each table row by row instead of column by column: the rows and columns of every
    table with more than one column swapped."""
    def swap(N):
        return None if N is None else N.reshape(-1, order="F").reshape(N.shape)

    net = model.initial
    return dataclasses.replace(model, initial=dataclasses.replace(net, N=tuple(swap(N) for N in net.N)))


def test_a_transposed_reader_fails_the_tests(model, reference):
    """The tests above can fail: a reader that swaps rows and columns (15 of the 16 tables; L has one
    column) is rejected by the marginals and by the per-table tests."""
    bad = _transposed(model)
    assert sum(not np.array_equal(a, b) for a, b in zip(bad.initial.N, model.initial.N)) == 15
    s = sample_initial(bad, 200_000, np.random.default_rng(20261217))
    pvalues, _ = _marginal_pvalues(s.bins, reference, "zero")
    assert not ref.none_rejected(pvalues, ALPHA)
    per_table = {}
    for j, name in enumerate(reference.labels):
        p, empty_ok = ref.per_table_p(reference, j, s.bins, s.bins[:, j], "zero")
        if p is not None:
            per_table[name] = p
    assert not ref.none_rejected(per_table, ALPHA)
    assert sum(p <= ALPHA / len(per_table) for p in per_table.values()) >= 10


# --- small model files with empty configurations and zero bins, worked out by hand -------------------------

#: X (2 categories) -> Y (3 bins) -> Z (3 bins, the middle one straddling 0); Y's second column (X = 2) and
#: Z's third (Y = 3) have no counts.
SMALL = """# labels_initial
"X", "Y", "Z"
# G_initial
0 1 0
0 0 1
0 0 0
# r_initial
2 3 3
# N_initial
30 10 5 3 2 0 0 0 1 1 1 2 6 2 0 0 0
# boundaries
*
0 1 2 3
-1 -0.25 0.25 1
"""
# By hand, under the zero prior: P(X) = (3/4, 1/4); P(Y) = 3/4 (1/2, 3/10, 1/5) + 1/4 (1, 0, 0)
# = (5/8, 9/40, 3/20); P(Z) = 5/8 (1/3, 1/3, 1/3) + 9/40 (1/5, 3/5, 1/5) + 3/20 (1, 0, 0).
SMALL_Y = np.array([5 / 8, 9 / 40, 3 / 20])
SMALL_Z = np.array([5 / 24 + 9 / 200 + 3 / 20, 5 / 24 + 27 / 200, 5 / 24 + 9 / 200])
# with an empty configuration drawn uniformly instead: P(Y) = 3/4 (1/2, 3/10, 1/5) + 1/4 (1/3, 1/3, 1/3)
SMALL_Y_UNIFORM = np.array([3 / 8 + 1 / 12, 9 / 40 + 1 / 12, 3 / 20 + 1 / 12])


@pytest.fixture
def small(tmp_path):
    path = tmp_path / "small.txt"
    path.write_text(SMALL)
    return read_model(path)


def test_an_empty_configuration_gives_the_first_bin(small, tmp_path):
    assert SMALL_Z.sum() == pytest.approx(1.0)
    reference = ref.read_network(tmp_path / "small.txt")
    np.testing.assert_allclose(ref.exact(reference, [1], "zero"), SMALL_Y)  # the enumeration agrees by hand
    np.testing.assert_allclose(ref.exact(reference, [2], "zero"), SMALL_Z)
    n = 100_000
    s = sample_initial(small, n, np.random.default_rng(41))
    assert np.all(s.bins[s.bins[:, 0] == 1, 1] == 0)  # X = 2: always Y's first bin
    assert s.empty_rows == int(np.sum(s.bins[:, 0] == 1) + np.sum(s.bins[:, 1] == 2))
    assert ref.chi_square_p(np.bincount(s.bins[:, 1], minlength=3), SMALL_Y * n) > ALPHA / 2
    assert ref.chi_square_p(np.bincount(s.bins[:, 2], minlength=3), SMALL_Z * n) > ALPHA / 2
    # the earlier rule, kept by name, draws a uniform bin there: another distribution, which the test tells apart
    u = sample_initial(small, n, np.random.default_rng(41), empty="uniform")
    assert ref.chi_square_p(np.bincount(u.bins[:, 1], minlength=3), SMALL_Y_UNIFORM * n) > ALPHA
    assert ref.chi_square_p(np.bincount(u.bins[:, 1], minlength=3), SMALL_Y * n) < 1e-12
    # the same random numbers under either rule: only the empty configurations' draws differ
    same = s.bins[:, 0] == 0
    np.testing.assert_array_equal(u.bins[same, 1], s.bins[same, 1])


class _Fixed:
    """A generator that returns the given uniform numbers in turn (and 0 for integers)."""

    def __init__(self, u):
        self.u = list(u)

    def random(self, n=None):
        out, self.u = np.array(self.u[:n]), self.u[n:]
        return out

    def integers(self, low, high, n=None):
        return np.zeros(n, dtype=np.int64)


def test_a_draw_is_select_random(tmp_path):
    """select_random.m with weights 0 3 0 1: s = 0 3 3 4, the first index with s >= 4 u. At u = 3/4 exactly
    the threshold is 3, which the second bin's s meets; a u just above gives the fourth."""
    path = tmp_path / "one.txt"
    path.write_text('# labels_initial\n"W"\n# G_initial\n0\n# r_initial\n4\n# N_initial\n0 3 0 1\n')
    s = sample_initial(read_model(path), 6, _Fixed([1e-12, 0.5, 0.75, 0.7500001, 0.999, 0.25]))
    assert s.bins[:, 0].tolist() == [1, 1, 1, 3, 3, 1]


def test_a_zero_bin_gives_exactly_zero(small):
    """dediscretize.m: a value in the bin whose edges straddle 0 is 0; elsewhere uniform in the bin."""
    assert small.zero_bins == (None, None, 1)
    n = 100_000
    s = sample_initial(small, n, np.random.default_rng(7))
    values = dediscretize(s.bins, small, np.random.default_rng(8))
    z = values[:, 2]
    in_zero_bin = s.bins[:, 2] == 1
    assert np.all(z[in_zero_bin] == 0.0) and np.all(z[~in_zero_bin] != 0.0)
    assert stats.binomtest(int(np.sum(z == 0.0)), n, SMALL_Z[1]).pvalue > ALPHA
    edges = np.array([-1, -0.25, 0.25, 1])
    assert np.all((z[~in_zero_bin] >= edges[s.bins[~in_zero_bin, 2]]) & (z[~in_zero_bin] <= edges[s.bins[~in_zero_bin, 2] + 1]))
    # Y's edges 0 1 2 3 have no bin straddling 0; a categorical variable keeps its category
    assert np.all(values[:, 1] != 0.0) and np.array_equal(values[:, 0], s.bins[:, 0] + 1)
    # the earlier rule, kept by name: uniform within the bin, never exactly 0; the other values are the same
    old = dediscretize(s.bins, small, np.random.default_rng(8), zero_bins="uniform")
    assert np.all(old[:, 2] != 0.0)
    np.testing.assert_array_equal(old[~in_zero_bin], values[~in_zero_bin])
    with pytest.raises(ValueError, match="zero_bins: expected one of zero, uniform, found 'none'"):
        dediscretize(s.bins, small, np.random.default_rng(8), zero_bins="none")


def test_the_dynamic_network_keeps_zero_bins_at_zero(model):
    """Level flight and no turn: a dynamic value in its zero bin is 0 at every second, after a change of bin
    and after a resampling event alike; under the earlier rule never."""
    init = sample_initial(model, 2000, np.random.default_rng(1))
    values = dediscretize(init.bins, model, np.random.default_rng(2))
    dyn = sample_dynamic(model, init, 60, np.random.default_rng(3))
    vals = dynamic_values(model, values, dyn, np.random.default_rng(4))
    old = dynamic_values(model, dediscretize(init.bins, model, np.random.default_rng(2), zero_bins="uniform"), dyn,
                         np.random.default_rng(4), zero_bins="uniform")
    for j, i in enumerate(dyn.variables):
        zb = ref.zero_bin(model.boundaries[i])
        inside = dyn.bins[:, :, j] == zb
        assert inside.mean() > 0.2  # level flight and no turn are common in cor_v1
        assert np.all(vals[:, :, j][inside] == 0.0) and np.all(vals[:, :, j][~inside] != 0.0)
        assert np.all(old[:, :, j] != 0.0)
        np.testing.assert_array_equal(old[:, :, j][~inside], vals[:, :, j][~inside])


# --- what the reader refuses ---------------------------------------------------------------------------


def _corrupt(tmp_path, edit):
    lines = bundled_model().read_text().splitlines()
    lines = edit(lines)
    path = tmp_path / "bad.txt"
    path.write_text("\n".join(lines) + "\n")
    return path


def _line(k, text):
    """Replace line ``k`` (1-based)."""
    return lambda L: L[:k - 1] + [text] + L[k:]


RATES = "0 0 0 0 0 0 0 0 0 0 0.0487462 0.0505306 0.0794427 0.0827686 0 0"


@pytest.mark.parametrize("edit, fragment", [
    (lambda L: L[:22] + [L[22].replace(" ", " x ", 1)] + L[23:], r"line 23, section N_initial: expected counts, found 'x'"),
    (lambda L: L[:22] + [" ".join(L[22].split()[:-1])] + L[23:], r"line 23, section N_initial: expected \d+ counts"),
    (lambda L: L[:4] + L[5:], r"section G_initial: expected 16 rows"),
    (lambda L: [x if x != "# boundaries" else "# edges" for x in L], r"line 51: expected a section among"),
    (lambda L: L[:19] + L[21:], r"section r_initial: expected it, found none"),
    (_line(21, "4 5 2 12 2 2 6 6 5 5 9 9 9 9 4 0"), r"line 21, section r_initial: expected 16 whole numbers >= 1"),
    # the resample rates: one per initial variable, probabilities per second
    (_line(69, " ".join(RATES.split()[:11])), r"line 69, section resample_rates: expected 16 rates \(one per initial "
                                              r"variable\), found 11"),
    (_line(69, " ".join(RATES.split()[:12])), r"line 69, section resample_rates: expected 16 rates"),
    (_line(69, RATES.replace("0.0487462", "-0.5")), r"line 69, section resample_rates: expected probabilities per "
                                                    r"second in \[0, 1\], found -0.5 for \\dot h_1"),
    (_line(69, RATES.replace("0.0487462", "nan")), r"line 69, section resample_rates: expected probabilities .* found nan"),
    (_line(69, RATES.replace("0.0487462", "7")), r"line 69, section resample_rates: expected .* found 7.0"),
    (lambda L: L + ["0 0 0"], r"section resample_rates: expected one line of values, found 2 lines"),
    # bin edges: finite, within 1e9
    (_line(58, "50 100 200 300 400 500 inf"), r"line 58, section boundaries: expected finite bin edges within \+-1e\+09 "
                                              r"for v_1, found inf"),
    (_line(58, "50 100 200 300 400 500 1e308"), r"line 58, section boundaries: expected finite .* found 1e\+308"),
    (_line(58, "nan 100 200 300 400 500 600"), r"line 58, section boundaries: expected finite .* found nan"),
    (_line(58, "50 100 200 300 400 500"), r"line 58, section boundaries: expected 7 increasing edges for v_1"),
    (lambda L: L[:66] + L[67:], r"section boundaries: expected 16 lines \(one per initial variable\), found 15"),
    # the dynamic network against the initial one
    (_line(48, "4 5 2 12 2 2 6 6 5 5 9 9 9 9 4 11 9 9 9 9"), r"line 48, section r_transition: expected the initial "
                                                              r"variables' bins"),
    (_line(2, '"A", "L", "\\chi", "\\beta", "C_1", "C_2", "v_1", "v_2", "\\dot v_1", "\\dot v_2", "\\dot h_1", '
              '"\\dot h_2", "\\dot \\psi_1", "\\dot \\psi_2", "hmd", "hmd"'),
     r"line 2, section labels_initial: expected each name once, found 'hmd' twice"),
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


def test_unknown_rules_are_refused(model):
    with pytest.raises(ValueError, match="prior: expected one of zero, uniform, bdeu, found 'flat'"):
        sample_initial(model, 10, np.random.default_rng(1), "flat")
    with pytest.raises(ValueError, match="empty: expected one of first-bin, uniform, found 'last'"):
        sample_initial(model, 10, np.random.default_rng(1), empty="last")
