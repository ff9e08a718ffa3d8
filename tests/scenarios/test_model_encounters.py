"""Encounters built from the encounter model (pncag.scenarios.model_encounters)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from pncag.core.errors import InputError
from pncag.model import SampledTrajectories
from pncag.scenarios.encounter_model import (bundled_model, dediscretize, dynamic_values, read_model, sample_dynamic,
                                             sample_initial)
from pncag.scenarios.model_encounters import (KNOT, EncounterStreams, build_encounters, read_encounters,
                                              write_encounters)

#: The significance level of the statistical tests, chosen before the samples were drawn.
ALPHA = 0.001


@pytest.fixture(scope="module")
def model():
    return read_model(bundled_model())


@pytest.fixture(scope="module")
def enc(model):
    return build_encounters(model, 2000, 11)


@pytest.mark.slow
def test_the_sampled_miss_distances_hold_at_the_closest_approach(enc):
    k = int(enc.t_ca)
    d = enc.intruder_p[:, k] - enc.own_p[:, k]
    w = enc.intruder_v[:, k, :2] - enc.own_v[:, k, :2]
    h = np.hypot(d[:, 0], d[:, 1])
    np.testing.assert_allclose(h, enc.hmd, rtol=1e-9, atol=1e-6)
    np.testing.assert_allclose(np.abs(d[:, 2]), enc.vmd, rtol=1e-9, atol=1e-6)
    # the horizontal range is stationary there: no range rate
    rate = np.sum(d[:, :2] * w, axis=1) / np.maximum(h, 1.0)
    assert np.abs(rate).max() < 1e-8 * np.abs(w).max()
    # and it is the closest approach of the whole encounter, on a 0.01 s grid, where tca_is_global says so
    own, intr = SampledTrajectories(enc.own_p, enc.own_v), SampledTrajectories(enc.intruder_p, enc.intruder_v)
    least = np.full(len(enc), np.inf)
    for t in np.arange(0.0, enc.t[-1] + 1e-9, 0.01):
        p, _ = own.state(t)
        q, _ = intr.state(t)
        least = np.minimum(least, np.hypot(*(q - p)[:, :2].T))
    closer = least < enc.hmd - 1.0
    clear = np.abs(least - (enc.hmd - 1.0)) > 0.5  # away from the 1 m threshold, where the grids may differ
    np.testing.assert_array_equal(enc.tca_is_global[clear], ~closer[clear])
    assert enc.tca_is_global.mean() > 0.9


def test_the_least_range_is_the_least_of_the_sampled_ranges(enc):
    """build_encounters takes each encounter's least horizontal range one fraction of a second at a time;
    it is the least of horizontal_range's whole (n, 10 K) table, number for number."""
    from pncag.scenarios.model_encounters import horizontal_range, min_horizontal_range

    _, table = horizontal_range(enc.own_p, enc.own_v, enc.intruder_p, enc.intruder_v, enc.t)
    np.testing.assert_array_equal(min_horizontal_range(enc.own_p, enc.own_v, enc.intruder_p, enc.intruder_v, enc.t),
                                  table.min(axis=1))


def test_the_approach_angle_and_the_speeds_are_the_sampled_ones(enc):
    k = int(enc.t_ca)
    psi1 = np.arctan2(enc.own_v[:, k, 0], enc.own_v[:, k, 1])
    psi2 = np.arctan2(enc.intruder_v[:, k, 0], enc.intruder_v[:, k, 1])
    diff = np.angle(np.exp(1j * (psi2 - psi1 - enc.variables[r"\beta"])))
    moving = (np.hypot(*enc.own_v[:, k, :2].T) > 1.0) & (np.hypot(*enc.intruder_v[:, k, :2].T) > 1.0)
    assert np.abs(diff[moving]).max() < 1e-9
    v1 = enc.variables["v_1"]
    assert (v1 >= 50 * KNOT - 1e-9).all() and (v1 <= 600 * KNOT + 1e-9).all()
    climb_ok = v1 > np.abs(enc.own_v[:, 0, 2])
    np.testing.assert_allclose(np.linalg.norm(enc.own_v[climb_ok, 0], axis=1), v1[climb_ok], rtol=1e-12)


def test_an_encounter_is_the_same_whatever_else_is_sampled_with_it(model):
    whole = build_encounters(model, 40, 5)
    part = build_encounters(model, 15, 5, first_index=25)
    np.testing.assert_array_equal(part.own_p, whole.own_p[25:])
    np.testing.assert_array_equal(part.intruder_v, whole.intruder_v[25:])
    other = build_encounters(model, 15, 6, first_index=25)
    assert not np.array_equal(other.hmd, part.hmd)


def test_the_resample_rates_are_the_files(model):
    """Within an unchanged bin a dynamic variable's value is redrawn with the file's probability per second:
    a binomial test per variable. In the zero bin (the bin whose edges straddle 0: level flight, no turn) a
    redraw gives 0 again, as the reference's dediscretize.m, so those seconds are left out of the count."""
    n, steps = 4000, 60
    rng = EncounterStreams(3, np.arange(n))
    initial = sample_initial(model, n, rng)
    values = dediscretize(initial.bins, model, rng)
    dyn = sample_dynamic(model, initial, steps, rng)
    vals = dynamic_values(model, values, dyn, rng)
    for j, i in enumerate(dyn.variables):
        edges = model.boundaries[i]
        zero_bin = int(np.flatnonzero((edges[:-1] < 0) & (edges[1:] > 0))[0])
        assert np.all(vals[:, :, j][dyn.bins[:, :, j] == zero_bin] == 0.0)
        assert np.all(vals[:, :, j][dyn.bins[:, :, j] != zero_bin] != 0.0)
        same_bin = (dyn.bins[:, 1:, j] == dyn.bins[:, :-1, j]) & (dyn.bins[:, 1:, j] != zero_bin)
        changed = vals[:, 1:, j] != vals[:, :-1, j]
        k, trials = int(changed[same_bin].sum()), int(same_bin.sum())
        rate = float(model.resample_rates[i])
        p = stats.binomtest(k, trials, rate).pvalue
        print(f"{model.initial.labels[i]}: {k} redraws in {trials} seconds in one bin, {k / trials:.4f} against "
              f"{rate:.4f}, p = {p:.3f}")
        assert p > ALPHA, (model.initial.labels[i], k / trials, rate)
        # a change of bin always draws a new value inside the new bin
        b = dyn.bins[:, :, j]
        assert np.all((vals[:, :, j] >= edges[b]) & (vals[:, :, j] <= edges[b + 1]))


def test_a_model_without_the_geometry_is_refused_by_name(tmp_path):
    text = bundled_model().read_text().replace('"hmd"', '"miss"', 2)
    path = tmp_path / "no_hmd.txt"
    path.write_text(text)
    with pytest.raises(InputError, match=r"no_hmd.txt: section labels_initial: .*found none named hmd"):
        build_encounters(read_model(path), 5, 0)


@pytest.mark.parametrize("kw, fragment", [
    (dict(n=0, seed=0), "n: expected a whole number of encounters >= 1"),
    (dict(n=3, seed=-1), "seed: expected a whole number >= 0"),
    (dict(n=3, seed=0, duration=1), "duration: expected a whole number of seconds in [2, 3600]"),
    (dict(n=3, seed=0, t_ca=90), "t_ca: expected a whole number of seconds in [1, duration - 1 = 89]"),
    (dict(n=3, seed=0, duration=math.nan), "duration: expected"),
])
def test_bad_options_are_named(model, kw, fragment):
    with pytest.raises(InputError, match=fragment.replace("[", r"\[").replace("]", r"\]")):
        build_encounters(model, **kw)


def test_the_parquet_file_holds_the_encounters_written_in_chunks(model, tmp_path):
    path = tmp_path / "e.parquet"
    summary = write_encounters(model, 70, 8, path, chunk=32)
    back = read_encounters(path)
    direct = build_encounters(model, 70, 8)
    assert summary["encounters"] == 70
    np.testing.assert_array_equal(back.own_p, direct.own_p)
    np.testing.assert_array_equal(back.intruder_p, direct.intruder_p)
    np.testing.assert_array_equal(back.hmd, direct.hmd)
    assert summary["nmac_at_tca"] == int(np.sum((direct.hmd < 152.4) & (direct.vmd < 30.48)))


def _write_model(path, rng):
    """A small model of the same format but not cor_v1: other variables' order, other bins, one parent."""
    names = ["hmd", r"\beta", "vmd", "v_2", "v_1", r"\dot v_1", r"\dot v_2", r"\dot h_1", r"\dot h_2",
             r"\dot \psi_1", r"\dot \psi_2"]
    edges = {"hmd": [0, 0.1, 0.5, 1], r"\beta": [0, 90, 180, 270, 360], "vmd": [0, 200, 1000],
             "v_1": [80, 150, 250], "v_2": [80, 150, 250], r"\dot v_1": [-1, 0, 1], r"\dot v_2": [-1, 0, 1],
             r"\dot h_1": [-1000, -100, 100, 1000], r"\dot h_2": [-1000, -100, 100, 1000],
             r"\dot \psi_1": [-2, -0.2, 0.2, 2], r"\dot \psi_2": [-2, -0.2, 0.2, 2]}
    r = [len(edges[x]) - 1 for x in names]
    n = len(names)
    G = np.zeros((n, n), int)
    G[1, 0] = 1  # beta is hmd's parent
    tables = []
    for j in range(n):
        q = int(np.prod([r[i] for i in range(n) if G[i, j]])) if G[:, j].any() else 1
        tables.append(rng.integers(1, 50, r[j] * q))
    dyn = [7, 8, 9, 10]
    labels_t = [x + "(t)" if i in dyn else x for i, x in enumerate(names)] + [names[i] + "(t+1)" for i in dyn]
    m = len(labels_t)
    Gt = np.zeros((m, m), int)
    for k, i in enumerate(dyn):
        Gt[i, n + k] = 1
    rt = r + [r[i] for i in dyn]
    Nt = [rng.integers(1, 50, rt[n + k] * r[i]) for k, i in enumerate(dyn)]
    quote = ", ".join(f'"{x}"' for x in names)
    lines = ["# labels_initial", quote, "# G_initial", *(" ".join(map(str, row)) for row in G),
             "# r_initial", " ".join(map(str, r)), "# N_initial", " ".join(str(x) for t in tables for x in t),
             "# labels_transition", ", ".join(f'"{x}"' for x in labels_t), "# G_transition",
             *(" ".join(map(str, row)) for row in Gt), "# r_transition", " ".join(map(str, rt)),
             "# N_transition", " ".join(str(x) for t in Nt for x in t), "# boundaries",
             *(" ".join(map(str, edges[x])) for x in names), "# resample_rates",
             " ".join("0.1" if i in dyn else "0" for i in range(n))]
    path.write_text("\n".join(lines) + "\n")


def test_any_model_of_the_format_gives_encounters(tmp_path):
    path = tmp_path / "small.txt"
    _write_model(path, np.random.default_rng(7))
    m = read_model(path)
    enc = build_encounters(m, 300, 2)
    k = int(enc.t_ca)
    d = enc.intruder_p[:, k] - enc.own_p[:, k]
    np.testing.assert_allclose(np.hypot(d[:, 0], d[:, 1]), enc.hmd, rtol=1e-9, atol=1e-6)
    np.testing.assert_allclose(np.abs(d[:, 2]), enc.vmd, rtol=1e-9, atol=1e-6)
    assert enc.hmd.max() <= 1852.0 + 1e-9 and enc.vmd.max() <= 1000 * 0.3048 + 1e-9
    # without an altitude layer the ownship is at zero altitude at t_ca
    np.testing.assert_allclose(enc.own_p[:, k, 2], 0.0, atol=1e-9)
