"""Several methods flown on the same encounters with their shared prefix flown once
(pncag.sim.sampled.simulate_sampled_methods): every run the same numbers, bit for bit, as the run alone, and the
first action where the decision puts it."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pncag.core.errors import InputError
from pncag.model import GuidanceConfig, SampledTrajectories, SimulationConfig
from pncag.model.surveillance import Surveillance, track
from pncag.policies.potential_field import APF_INFLUENCE
from pncag.core.guidance3d import CYLINDER_MARGIN
from pncag.scenarios.encounter_model import bundled_model, read_model
from pncag.scenarios.model_encounters import build_encounters
from pncag.sim.sampled import simulate_sampled, simulate_sampled_methods

pytestmark = pytest.mark.engine

SIM = SimulationConfig(dt=0.1, t_max=90.0)
CYL = GuidanceConfig(safety_radius=1219.2, half_height=137.16, accel_limit=2.45)
#: the runs: every method the engine flies, PNCAG in each plane and with the robust terms and a look-ahead
RUNS = {
    "pncag": ("pncag", CYL, True),
    "pncag, margin": ("pncag", dataclasses.replace(CYL, margin=1.3), True),
    "pncag, robust, look-ahead": ("pncag", dataclasses.replace(CYL, margin=1.3, time_constant=2.0, one_sided=True,
                                                               look_ahead=40.0), True),
    "pncag, horizontal": ("pncag", dataclasses.replace(CYL, avoidance_plane="horizontal"), True),
    "pncag, vertical": ("pncag", dataclasses.replace(CYL, avoidance_plane="vertical"), True),
    "mvp": ("mvp", CYL, True),
    "vo": ("vo", CYL, True),
    "apf": ("apf", CYL, True),
    "unequipped": ("pncag", CYL, False),
}


@pytest.fixture(scope="module")
def encounters():
    e = build_encounters(read_model(bundled_model()), 300, 33)
    return e.subset(np.argsort(e.hmd)[:40])  # the closest: most are conflicts


def _trajectories(e):
    return SampledTrajectories(e.own_p, e.own_v), SampledTrajectories(e.intruder_p, e.intruder_v)


def _same(a, b, name):
    """Every field of two results equal (NaN where NaN), the wall time aside."""
    for f in dataclasses.fields(a):
        if f.name == "decision_time_s":
            continue
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, np.ndarray):
            assert x.dtype == y.dtype and np.array_equal(x, y, equal_nan=x.dtype.kind == "f"), (name, f.name)
        else:
            assert x == y, (name, f.name)


@pytest.mark.parametrize("surv", [None, "adsb", "radar"])
@pytest.mark.parametrize("full", [True, False])
def test_each_run_equals_the_run_alone(encounters, surv, full):
    own, intr = _trajectories(encounters)
    seen = None if surv is None else track(intr, Surveillance.named(surv), 90.0, 5, encounters.index, own)
    a_lim = np.linspace(2.45, 4.0, len(encounters))  # an acceleration limit per encounter, as a campaign's
    per = {"accel_limit": a_lim}
    shared = simulate_sampled_methods(own, intr, seen, list(RUNS.values()), per_encounter=per, simulation=SIM,
                                      unequipped=CYL if full else None)
    assert len(shared.results) == len(RUNS)
    acted = 0
    for (name, (method, g, avoid)), r, first in zip(RUNS.items(), shared.results, shared.first_step):
        alone = simulate_sampled(own, intr, seen, guidance=g, per_encounter=per, avoidance=avoid, simulation=SIM,
                                 method=method)
        _same(r, alone, name)
        # the probe's first action is the run's: none where the run alone never entered avoidance
        np.testing.assert_array_equal(first >= 0, alone.avoidance_entries > 0, err_msg=name)
        acted += int((first > 0).sum())
    assert acted > 0  # some runs resumed after a prefix: the sharing was exercised
    if full:
        _same(shared.unequipped, simulate_sampled(own, intr, seen, guidance=CYL, per_encounter=per,
                                                  avoidance=False, simulation=SIM), "unequipped")
    else:
        assert shared.unequipped is None


def test_a_run_with_another_volume_is_flown_whole(encounters):
    own, intr = _trajectories(encounters)
    wide = dataclasses.replace(CYL, safety_radius=1500.0)
    shared = simulate_sampled_methods(own, intr, None, [("pncag", CYL, True), ("mvp", wide, True)], simulation=SIM)
    assert shared.first_step[0] is not None and shared.first_step[1] is None
    _same(shared.results[1], simulate_sampled(own, intr, None, guidance=wide, simulation=SIM, method="mvp"), "wide")


@settings(max_examples=8, deadline=None)
@given(order=st.permutations(list(RUNS)), k=st.integers(1, len(RUNS)),
       rows=st.lists(st.integers(0, 39), min_size=1, max_size=12, unique=True))
def test_a_run_does_not_depend_on_the_runs_beside_it(encounters, order, k, rows):
    """Any subset of the runs, in any order, on any subset of the encounters: each run's result is its own."""
    e = encounters.subset(np.array(rows))
    own, intr = _trajectories(e)
    names = order[:k]
    shared = simulate_sampled_methods(own, intr, None, [RUNS[n] for n in names], simulation=SIM)
    for n, r in zip(names, shared.results):
        method, g, avoid = RUNS[n]
        _same(r, simulate_sampled(own, intr, None, guidance=g, avoidance=avoid, simulation=SIM, method=method), n)


def _line(p0, v, K=91):
    t = np.arange(K, dtype=float)[:, None]
    return np.asarray(p0, float) + t * np.asarray(v, float), np.tile(np.asarray(v, float), (K, 1))


def test_the_first_action_is_where_the_decision_puts_it():
    """Head on at 50 m/s each from 10 km, and a parallel pair 20 km apart. PNCAG with a look-ahead of 40.05 s acts
    once the straight path enters the law's sphere (radius ``k R_P = sqrt(2) 1219.2 = 1724 m``) within 40.05 s,
    before its closest approach is that near (``r . w <= 40.05 |w|^2``, a range of 4005 m): at a range of
    5729 m, t = 42.71 s, so at step 428 (t = 42.8). The potential field acts once the range is inside
    ``(k + influence) R_P``; MVP (300 s ahead) and VO (a cone, no horizon) at once. None acts against the
    parallel aircraft."""
    op, ov = _line([0.0, 0.0, 1000.0], [50.0, 0.0, 0.0])
    hp, hv = _line([10000.0, 0.0, 1000.0], [-50.0, 0.0, 0.0])
    pp, pv = _line([0.0, 20000.0, 1000.0], [50.0, 0.0, 0.0])
    own = SampledTrajectories(np.stack([op, op]), np.stack([ov, ov]))
    intr = SampledTrajectories(np.stack([hp, pp]), np.stack([hv, pv]))
    runs = [("pncag", dataclasses.replace(CYL, look_ahead=40.05), True), ("mvp", CYL, True), ("vo", CYL, True),
            ("apf", CYL, True)]
    shared = simulate_sampled_methods(own, intr, None, runs, simulation=SIM)
    reach = (CYLINDER_MARGIN + APF_INFLUENCE) * CYL.safety_radius  # the field's range of influence
    t = np.arange(901) * 0.1
    apf_step = int(np.argmax(10000.0 - 100.0 * t < reach))
    assert apf_step > 0
    pncag_step = int(np.argmax(10000.0 - 100.0 * t - CYLINDER_MARGIN * CYL.safety_radius <= 40.05 * 100.0))
    assert pncag_step == 428
    assert [int(f[0]) for f in shared.first_step] == [pncag_step, 0, 0, apf_step]
    assert [int(f[1]) for f in shared.first_step] == [-1, -1, -1, -1]


def test_bad_runs_are_refused(encounters):
    own, intr = _trajectories(encounters)
    with pytest.raises(InputError, match="method: expected one of"):
        simulate_sampled_methods(own, intr, None, [("orca", CYL, True)], simulation=SIM)
    with pytest.raises(InputError, match="runs: expected at least one"):
        simulate_sampled_methods(own, intr, None, [], simulation=SIM)
