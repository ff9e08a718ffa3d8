"""Encounter simulator: degenerate encounters, invariants of the result, batch = loop."""

import math

import numpy as np
import pytest

from pncag.experiments.reproduce import run_scenario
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

from ..conftest import conflict_encounter, row


def _series(res, i=0):
    """The recorded samples of encounter ``i``, with the range."""
    tr = res.trajectories.series(i)
    tr["range"] = np.hypot(*(tr["p_T"] - tr["p"]).T)
    return tr


def _all_finite(res):
    tr = _series(res)
    arrays = [tr[k] for k in ("t", "p", "v", "p_T", "v_T", "accel", "range")]
    arrays.append(res.trajectories.theta(0, float(res.safety_radius[0])))
    # N and xi_0 exist only with avoidance, the arrival time only with an arrival
    optional = ("nav_constant", "xi_0", "arrival_time")
    values = [v for k, v in vars(row(res)).items() if isinstance(v, float) and k not in optional]
    if res.avoidance_entries[0]:
        values += [res.nav_constant[0], res.xi_0[0]]
    if res.arrived[0]:
        values.append(res.arrival_time[0])
    return all(np.all(np.isfinite(a)) for a in arrays) and all(math.isfinite(v) for v in values)


NO_CONFLICT = {
    "zero relative velocity": Encounter((0, 0), (0, 100), (0, 20000), (0, 3000), (0, 100)),
    "stationary obstacle off the course": Encounter((0, 0), (0, 100), (0, 20000), (3000, 10000), (0, 0)),
    "diverging obstacle": Encounter((0, 0), (0, 100), (0, 20000), (-2000, 3000), (-150, 0)),
    "tail chase, obstacle ahead and faster": Encounter((0, 0), (0, 100), (0, 20000), (0, 3000), (0, 180)),
}


@pytest.mark.slow
@pytest.mark.parametrize("name", list(NO_CONFLICT))
def test_no_conflict_means_no_avoidance_and_no_nan(name):
    res = simulate_encounter(NO_CONFLICT[name])
    s = row(res)
    assert s.avoidance_entries == 0 and s.avoidance_time == 0.0
    assert np.all(_series(res)["mode"] == Mode.NAVIGATION)
    assert math.isnan(s.nav_constant) and math.isnan(s.xi_0)
    assert s.arrived
    assert s.max_cross_track < 1e-6
    assert _all_finite(res)


@pytest.mark.slow
def test_stationary_obstacle_on_course_is_avoided():
    res = simulate_encounter(Encounter((0, 0), (0, 100), (0, 20000), (0, 10000), (0, 0)))
    s = row(res)
    assert s.avoidance_entries == s.avoidance_exits == 1
    assert 0.999 * 1000 <= s.min_separation <= 1.01 * 1000
    assert s.arrived and _all_finite(res)


def test_overtaking_a_slower_obstacle_is_a_conflict():
    res = simulate_encounter(Encounter((0, 0), (0, 150), (0, 20000), (0, 3000), (0, 50)))
    assert res.avoidance_entries[0] == 1
    assert res.min_separation[0] >= 0.999 * 1000


@pytest.mark.slow
def test_theta_travel_matches_convergence_theory():
    # psi_rel - N theta = const (30): theta travels xi_0 / (N - 1) while xi goes to 0
    Ns = (2.5, 3.0, 5.0)
    results = simulate_encounters([paper_case("II").encounter] * 3, [GuidanceConfig(gain=FixedGain(N)) for N in Ns],
                                  simulation=SimulationConfig(dt=0.02, stop_after_avoidance=True))
    for i, N in enumerate(Ns):
        assert results.theta_travel[i] == pytest.approx(abs(results.xi_0[i]) / (N - 1), rel=5e-3)


@pytest.mark.slow
def test_relative_speed_is_constant_in_avoidance():
    tr = _series(run_scenario(paper_case("II")))
    w = np.hypot(*(tr["v"] - tr["v_T"]).T)
    avoid = tr["mode"] == Mode.AVOIDANCE
    np.testing.assert_allclose(w[avoid], w[0], rtol=1e-9)
    # while the ownship's speed does change (37)
    speed = np.hypot(*tr["v"].T)
    assert np.ptp(speed[avoid]) > 1.0


@pytest.mark.slow
def test_acceleration_limit_is_respected():
    g = GuidanceConfig(accel_limit=0.2)
    res = simulate_encounter(paper_case("III").encounter, g)
    assert res.max_accel[0] <= 0.2 + 1e-12


@pytest.mark.slow
def test_a_path_that_dips_inside_the_circle_still_ends_avoidance():
    # A weak acceleration limit cannot turn in time: the path enters the circle.
    # The ownship must leave it in a straight relative line and end avoidance,
    # not orbit the obstacle (condition 1 would never hold again).
    enc = conflict_encounter(miss=0.0, t_cpa=30.0, own_speed=200.0, own_heading=0.3, obs_speed=100.0,
                             rel_heading=math.pi)
    res = simulate_encounter(enc, GuidanceConfig(accel_limit=0.5), simulation=SimulationConfig(dt=0.02, t_max=120))
    s = row(res)
    tr = _series(res)
    assert s.min_separation < 0.9 * 1000
    assert s.avoidance_entries == s.avoidance_exits == 1
    inside = tr["range"] < 1000.0
    # it left the circle, and avoidance ended the first time it did
    exit_index = np.flatnonzero(np.diff(tr["mode"].astype(int)) < 0)[0] + 1
    assert not inside[exit_index] and inside[:exit_index].any()
    assert np.all(tr["mode"][exit_index:] == Mode.NAVIGATION)
    # (the 0.5 m/s^2 limit makes a turn radius of 80 km, so the goal itself is out of reach in t_max)
    assert _all_finite(res)


def test_start_inside_circle_leaves_it_without_nan():
    # validation of files forbids it; the library survives it
    enc = Encounter((0, 0), (0, 100), (0, 20000), (0, 500), (0, -100))
    res = simulate_encounter(enc, simulation=SimulationConfig(dt=0.05))
    assert res.arrived[0] and res.avoidance_entries[0] == res.avoidance_exits[0]
    assert _all_finite(res)


@pytest.mark.slow
def test_batch_equals_loop():
    rng = np.random.default_rng(11)
    encs, guids = [], []
    for _ in range(5):
        encs.append(conflict_encounter(rng.uniform(0, 900), rng.uniform(40, 80), rng.uniform(80, 220),
                                       rng.uniform(-3, 3), rng.uniform(0, 150), rng.uniform(-3, 3)))
        guids.append(GuidanceConfig(safety_radius=rng.uniform(500, 1500), gain=FixedGain(rng.uniform(2.2, 5)),
                                    accel_limit=rng.uniform(3, 30)))
    batch = simulate_encounters(encs, guids)
    for i, (e, g) in enumerate(zip(encs, guids)):
        single = simulate_encounter(e, g)
        for key, value in vars(row(single)).items():
            other = getattr(row(batch, i), key)
            if isinstance(value, float):
                assert other == pytest.approx(value, rel=1e-12, abs=1e-12, nan_ok=True), key
            else:
                assert other == value, key
        np.testing.assert_allclose(_series(batch, i)["p"], _series(single)["p"], rtol=1e-12, atol=1e-9)


def test_pn_navigation_law_reaches_goal():
    nav = NavigationConfig(law=NavigationLaw.PN)
    res = simulate_encounter(paper_case("II").encounter, navigation=nav)
    assert res.arrived[0] and res.avoidance_exits[0] == 1


@pytest.mark.slow
def test_time_series_shapes():
    res = run_scenario(paper_case("I"))
    tr = _series(res)
    n = len(tr["t"])
    assert tr["p"].shape == tr["v_T"].shape == (n, 2)
    assert tr["mode"].shape == tr["accel"].shape == res.trajectories.theta(0, 1000.0).shape == (n,)
    assert res.trajectories.state.shape == (1, len(res.trajectories.t), 8)
    assert np.all(np.diff(tr["t"]) > 0)
    assert res.end_time[0] == pytest.approx(tr["t"][-1])


def test_min_separation_is_found_between_samples():
    # the in-step minimum is never above the sampled minimum, and close to it
    res = run_scenario(paper_case("III"))
    rng_ = _series(res)["range"]
    assert res.min_separation[0] <= rng_.min()
    assert rng_.min() - res.min_separation[0] < 1.0
