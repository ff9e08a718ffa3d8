"""Encounter simulator: degenerate encounters, invariants of the result, batch = loop."""

import dataclasses
import math

import numpy as np
import pytest

from pncag.reproduce import run_scenario
from pncag.core.guidance import Mode
from pncag.scenarios.cases import paper_case
from pncag.model import (
    Encounter,
    FixedGain,
    GuidanceConfig,
    NavigationConfig,
    SimulationConfig,
)
from pncag.core.navigation import NavigationLaw
from pncag.sim.encounter import simulate_encounter, simulate_encounters

from ..conftest import conflict_encounter


def _all_finite(res):
    arrays = [res.t, res.ownship_position, res.ownship_velocity, res.obstacle_position, res.obstacle_velocity,
              res.accel, res.theta, res.psi_rel, res.range]
    values = [v for v in dataclasses.asdict(res.summary).values() if isinstance(v, float)]
    return all(np.all(np.isfinite(a)) for a in arrays) and all(math.isfinite(v) for v in values)


NO_CONFLICT = {
    "zero relative velocity": Encounter((0, 0), (0, 100), (0, 20000), (0, 3000), (0, 100)),
    "stationary obstacle off the course": Encounter((0, 0), (0, 100), (0, 20000), (3000, 10000), (0, 0)),
    "diverging obstacle": Encounter((0, 0), (0, 100), (0, 20000), (-2000, 3000), (-150, 0)),
    "tail chase, obstacle ahead and faster": Encounter((0, 0), (0, 100), (0, 20000), (0, 3000), (0, 180)),
}


@pytest.mark.parametrize("name", list(NO_CONFLICT))
def test_no_conflict_means_no_avoidance_and_no_nan(name):
    res = simulate_encounter(NO_CONFLICT[name])
    s = res.summary
    assert s.avoidance_entries == 0 and s.avoidance_time == 0.0
    assert np.all(res.mode == Mode.NAVIGATION)
    assert s.nav_constant is None and s.xi_0 is None
    assert s.arrived
    assert s.max_cross_track < 1e-6
    assert _all_finite(res)


def test_stationary_obstacle_on_course_is_avoided():
    res = simulate_encounter(Encounter((0, 0), (0, 100), (0, 20000), (0, 10000), (0, 0)))
    s = res.summary
    assert s.avoidance_entries == s.avoidance_exits == 1
    assert 0.999 * 1000 <= s.min_separation <= 1.01 * 1000
    assert s.arrived and _all_finite(res)


def test_overtaking_a_slower_obstacle_is_a_conflict():
    res = simulate_encounter(Encounter((0, 0), (0, 150), (0, 20000), (0, 3000), (0, 50)))
    assert res.summary.avoidance_entries == 1
    assert res.summary.min_separation >= 0.999 * 1000


def test_theta_travel_matches_convergence_theory():
    # psi_rel - N theta = const (30): theta travels xi_0 / (N - 1) while xi goes to 0
    Ns = (2.5, 3.0, 5.0)
    results = simulate_encounters([paper_case("II").encounter] * 3, [GuidanceConfig(gain=FixedGain(N)) for N in Ns],
                                  simulation=SimulationConfig(dt=0.02), stop_after_avoidance=True)
    for N, res in zip(Ns, results):
        s = res.summary
        assert s.theta_travel == pytest.approx(abs(s.xi_0) / (N - 1), rel=5e-3)


def test_relative_speed_is_constant_in_avoidance():
    res = run_scenario(paper_case("II"))
    w = np.hypot(*(res.ownship_velocity - res.obstacle_velocity).T)
    avoid = res.mode == Mode.AVOIDANCE
    np.testing.assert_allclose(w[avoid], w[0], rtol=1e-9)
    # while the ownship's speed does change (37)
    speed = np.hypot(*res.ownship_velocity.T)
    assert np.ptp(speed[avoid]) > 1.0


def test_acceleration_limit_is_respected():
    g = GuidanceConfig(accel_limit=0.2)
    res = simulate_encounter(paper_case("III").encounter, g)
    assert res.summary.max_accel <= 0.2 + 1e-12


def test_a_path_that_dips_inside_the_circle_still_ends_avoidance():
    # A weak acceleration limit cannot turn in time: the path enters the circle.
    # The ownship must leave it in a straight relative line and end avoidance,
    # not orbit the obstacle (condition 1 would never hold again).
    enc = conflict_encounter(miss=0.0, t_cpa=30.0, own_speed=200.0, own_heading=0.3, obs_speed=100.0,
                             rel_heading=math.pi)
    res = simulate_encounter(enc, GuidanceConfig(accel_limit=0.5), simulation=SimulationConfig(dt=0.02, t_max=120))
    s = res.summary
    assert s.min_separation < 0.9 * 1000
    assert s.avoidance_entries == s.avoidance_exits == 1
    inside = res.range < 1000.0
    # it left the circle, and avoidance ended the first time it did
    exit_index = np.flatnonzero(np.diff(res.mode.astype(int)) < 0)[0] + 1
    assert not inside[exit_index] and inside[:exit_index].any()
    assert np.all(res.mode[exit_index:] == Mode.NAVIGATION)
    # (the 0.5 m/s^2 limit makes a turn radius of 80 km, so the goal itself is out of reach in t_max)
    assert _all_finite(res)


def test_start_inside_circle_leaves_it_without_nan():
    # validation of files forbids it; the library survives it
    enc = Encounter((0, 0), (0, 100), (0, 20000), (0, 500), (0, -100))
    res = simulate_encounter(enc, simulation=SimulationConfig(dt=0.05))
    assert res.summary.arrived and res.summary.avoidance_entries == res.summary.avoidance_exits
    assert _all_finite(res)


def test_batch_equals_loop():
    rng = np.random.default_rng(11)
    encs, guids = [], []
    for _ in range(5):
        encs.append(conflict_encounter(rng.uniform(0, 900), rng.uniform(40, 80), rng.uniform(80, 220),
                                       rng.uniform(-3, 3), rng.uniform(0, 150), rng.uniform(-3, 3)))
        guids.append(GuidanceConfig(safety_radius=rng.uniform(500, 1500), gain=FixedGain(rng.uniform(2.2, 5)),
                                    accel_limit=rng.uniform(3, 30)))
    batch = simulate_encounters(encs, guids)
    for e, g, b in zip(encs, guids, batch):
        single = simulate_encounter(e, g)
        for key, value in dataclasses.asdict(single.summary).items():
            other = getattr(b.summary, key)
            if isinstance(value, float):
                assert other == pytest.approx(value, rel=1e-12, abs=1e-12), key
            else:
                assert other == value, key
        np.testing.assert_allclose(b.ownship_position, single.ownship_position, rtol=1e-12, atol=1e-9)


def test_pn_navigation_law_reaches_goal():
    nav = NavigationConfig(law=NavigationLaw.PN)
    res = simulate_encounter(paper_case("II").encounter, navigation=nav)
    assert res.summary.arrived and res.summary.avoidance_exits == 1


def test_time_series_shapes():
    res = run_scenario(paper_case("I"))
    n = len(res.t)
    assert res.ownship_position.shape == res.obstacle_velocity.shape == (n, 2)
    assert res.mode.shape == res.accel.shape == res.theta.shape == res.psi_rel.shape == res.range.shape == (n,)
    assert np.all(np.diff(res.t) > 0)
    assert res.summary.end_time == pytest.approx(res.t[-1])


def test_min_separation_is_found_between_samples():
    # the in-step minimum is never above the sampled minimum, and close to it
    res = run_scenario(paper_case("III"))
    assert res.summary.min_separation <= res.range.min()
    assert res.range.min() - res.summary.min_separation < 1.0
