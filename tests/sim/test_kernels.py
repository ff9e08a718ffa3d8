"""The compiled kernels, unit by unit, against their sources in pncag.core.

The engine (:mod:`pncag.sim.kernels`) is a hand-shaped copy of the core for speed. Each kernel that
has a counterpart is compared with it here on a table of ordinary and degenerate states, and every
constant it copies is checked against the core's.
"""

import math

import numpy as np
import pytest

from pncag import metrics
from pncag.core import gains, geometry, guidance
from pncag.core.gains import FixedGain, PaperOptimalGain, paper_optimal_nav_constant
from pncag.core.guidance import pncag_command
from pncag.core.navigation import NavigationLaw, navigation_command
from pncag.core.supervisor import start_episode
from pncag.sim import kernels as K_
from pncag.sim.batch import simulate_batch
from pncag.scenarios.generator import generate_encounters

from ..conftest import engine_options

#: compiles or runs the numba engine, the comparisons or BlueSky: left out of `make test-fast`
pytestmark = pytest.mark.engine

OMEGA = math.radians(3.0)

#: name -> (p, v, p_T, v_T, goal, side, N, R_P, a_lim, dt)
STATES = {
    "ordinary conflict": ((0, 0), (0, 150), (-4700, 14700), (70.7, -70.7), (0, 20000), 1.0, 3.0, 1000.0, math.inf, 0.1),
    "grazing the circle": ((0, 0), (200, 0), (1.0, 1000.001), (0, 0), (9e4, 0), 1.0, 3.0, 1000.0, math.inf, 0.1),
    "just outside, tangent length under the floor": ((0, 0), (200, 0), (1000.5, 1), (0, 0), (9e4, 0), -1.0, 3.0,
                                                     1000.0, math.inf, 0.1),
    "inside the circle": ((0, 0), (200, 0), (500, 300), (-10, 0), (9e4, 0), 1.0, 3.0, 1000.0, math.inf, 0.1),
    "exact head-on tie": ((0, 0), (0, 200), (0, 15000), (0, -100), (0, 20000), -1.0, 3.0, 1000.0, math.inf, 0.1),
    "saturated": ((0, 0), (0, 150), (-4700, 6000), (70.7, -70.7), (0, 20000), 1.0, 6.0, 1000.0, 0.5, 0.1),
    "N below 2": ((0, 0), (0, 150), (-4700, 14700), (70.7, -70.7), (0, 20000), 1.0, 1.5, 1000.0, math.inf, 0.1),
    "N 1.5, dt 0.5: the length floor": ((0, 0), (200, 0), (80, 1005), (0, 0), (9e4, 0), 1.0, 1.5, 1000.0,
                                        math.inf, 0.5),
    "obstacle behind": ((0, 0), (200, 0), (-3000, 500), (0, 0), (9e4, 0), 1.0, 3.0, 1000.0, math.inf, 0.1),
    "goal behind": ((0, 0), (200, 0), (8000, 4000), (-50, 0), (-9e4, 100), 1.0, 3.0, 1000.0, math.inf, 0.1),
    "at the goal": ((100, 100), (200, 0), (8000, 4000), (-50, 0), (100, 100), 1.0, 3.0, 1000.0, math.inf, 0.1),
}


def _core(state, mode, law):
    p, v, p_T, v_T, goal, side, N, R_P, a_lim, dt = (np.asarray(x, dtype=float) for x in state)
    if mode == 1:
        cmd = pncag_command(p_T - p, v - v_T, R_P, N, side, float(dt), a_lim)
        return float(cmd.accel_vec[0]), float(cmd.accel_vec[1]), float(cmd.accel), abs(float(cmd.theta_dot))
    gain = 3.0 if law is NavigationLaw.PN else 0.2
    a, vec = navigation_command(p, v, goal, law, gain, OMEGA, a_lim)
    return float(vec[0]), float(vec[1]), float(a), 0.0


def _kernel_args(state, mode, law):
    p, v, p_T, v_T, goal, side, N, R_P, a_lim, dt = state
    gain = 3.0 if law is NavigationLaw.PN else 0.2
    return (*map(float, (*p, *v, *p_T, *v_T)), mode, float(side), float(N), float(R_P), float(a_lim),
            float(goal[0]), float(goal[1]), law is NavigationLaw.PN, gain, OMEGA, float(dt))


def _close(a, b):
    np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12 * max(1.0, np.max(np.abs(b))))


@pytest.mark.parametrize("name", STATES)
@pytest.mark.parametrize("mode", [0, 1])
@pytest.mark.parametrize("law", list(NavigationLaw))
def test_command_kernel_equals_the_core(name, mode, law):
    expected = _core(STATES[name], mode, law)
    _close(K_._command(*_kernel_args(STATES[name], mode, law)), expected)
    ax, ay, a, q, exact = K_._command_exact(*_kernel_args(STATES[name], mode, law))
    assert exact == 0
    _close((ax, ay, a, q), expected)


@pytest.mark.parametrize("name", STATES)
@pytest.mark.parametrize("mode", [0, 1])
@pytest.mark.parametrize("law", list(NavigationLaw))
def test_fast_command_equals_the_core_or_asks_for_the_exact_one(name, mode, law):
    expected = _core(STATES[name], mode, law)
    one_law = K_.AVOIDANCE_ONLY if mode == 1 else K_.NAVIGATION_ONLY
    outs = [K_._fast_command(laws)(*_kernel_args(STATES[name], mode, law)) for laws in (K_.BOTH_LAWS, one_law)]
    np.testing.assert_array_equal(outs[0], outs[1])  # one law compiled alone gives the same bits
    ax, ay, a, q, exact = outs[0]
    if exact:
        # the fast form does not hold here (its values may be NaN); the engine redoes the step with _command
        return
    _close((ax, ay, a, q), expected)


def test_the_fast_command_hands_over_where_it_must():
    def exact(name, mode=1):
        return K_._command_fast(*_kernel_args(STATES[name], mode, NavigationLaw.PURSUIT))[4]

    assert exact("ordinary conflict") == 0
    for name in ("grazing the circle", "just outside, tangent length under the floor", "inside the circle",
                 "saturated", "N 1.5, dt 0.5: the length floor"):
        assert exact(name) == 1, name
    assert exact("at the goal", mode=0) == 1


def test_length_floor_changes_the_command_at_n_1_5_dt_0_5():
    # N |v_rel| dt = 150 m exceeds the tangent length here: the floor, and only it, sets theta_dot
    p, v, p_T, v_T, goal, side, N, R_P, a_lim, dt = STATES["N 1.5, dt 0.5: the length floor"]
    r, w = np.subtract(p_T, p), np.subtract(v, v_T)
    L = math.sqrt(float(r @ r) - R_P**2)
    assert L < N * math.hypot(*w) * dt
    floored = pncag_command(r, w, R_P, N, side, dt)
    printed = pncag_command(r, w, R_P, N, side, 0.0)
    assert abs(floored.accel) < 0.9 * abs(printed.accel)
    assert floored.theta_dot == pytest.approx(float(geometry.cross2(w, geometry.avoidance_direction(r, R_P, side))) /
                                             (N * math.hypot(*w) * dt), rel=1e-12)


def test_copied_constants_equal_the_core():
    assert K_.TIE_TOLERANCE == geometry.TIE_TOLERANCE
    assert K_.LENGTH_GUARD == guidance.LENGTH_GUARD
    assert K_.ROOT_GRID_POINTS == gains.ROOT_GRID_POINTS
    assert (K_.DMOD, K_.HMD_STAR, K_.TAU_MOD_STAR) == (metrics.DMOD, metrics.HMD_STAR, metrics.TAU_MOD_STAR)


@pytest.mark.parametrize("x", [0.0, 1.0, -1.0, math.pi, -math.pi, 3 * math.pi, -7.5, 1e3])
def test_wrap_equals_the_core(x):
    assert K_._wrap(x) == float(geometry.wrap_angle(x))


@pytest.mark.parametrize("K", [0.0, 0.3, 0.75, 0.95])
@pytest.mark.parametrize("geometry_", [
    (0.3, 0.0, 250.0, 100.0, 2.0),  # ordinary
    (1e-9, 0.0, 50.0, 200.0, 0.0),  # xi_0 ~ 0, fast intruder: no root for small K
    (-0.8, 2.0, 120.0, 0.0, 0.0),  # static obstacle: mu = 0
    (2.9, -3.0, 300.0, 250.0, -1.0),  # large xi_0 across the wrap
])
def test_paper_gain_kernel_equals_the_core(K, geometry_):
    theta_0, psi_rel_0, w, vT, psiT = geometry_
    got = K_.paper_gain(K, theta_0, psi_rel_0, w, vT, psiT)
    try:
        expected = paper_optimal_nav_constant(K, theta_0, psi_rel_0, w, vT, psiT).N
    except gains.NoOptimalGainError:
        assert math.isnan(got)
        return
    assert got == pytest.approx(expected, rel=1e-13)


def _episode_arrays(state, K):
    p, v, p_T, v_T = (np.array([x], dtype=float) for x in state[:4])
    cols = dict(px=p[:, 0], py=p[:, 1], vx=v[:, 0], vy=v[:, 1], tx=p_T[:, 0], ty=p_T[:, 1], tvx=v_T[:, 0],
                tvy=v_T[:, 1])
    f = {k: np.full(1, np.nan) for k in ("side", "n", "first_n", "xi0")}
    args = (0, *cols.values(), f["side"], f["n"], f["first_n"], f["xi0"], np.array([float(state[7])]),
            np.array([3.0 if K is None else np.nan]), np.array([np.nan if K is None else K]), np.zeros(1, np.int64),
            np.zeros(1, np.int64))
    K_._start_episode(*args)
    return f, args[-2], args[-1]


NO_ROOT_STATE = ((0, 0), (250, 0), (20000, 999.99999), (200, 0), (60000, 0), -1.0, 2.0, 1000.0, math.inf, 0.1)


@pytest.mark.parametrize("name", [*STATES, "no root of (33)-(34)"])
@pytest.mark.parametrize("K", [None, 0.0, 0.5, 0.9])
def test_start_episode_kernel_equals_the_supervisor(name, K):
    state = STATES.get(name, NO_ROOT_STATE)
    p, v, p_T, v_T = (np.asarray(x, dtype=float) for x in state[:4])
    gain = FixedGain(3.0) if K is None else PaperOptimalGain(K)
    ep = start_episode(p_T - p, v - v_T, v_T, state[7], gain)
    f, entries, fallbacks = _episode_arrays(state, K)
    assert f["side"][0] == ep.side[0]
    assert fallbacks[0] == int(ep.fallback[0])
    assert f["n"][0] == pytest.approx(ep.nav_constant[0], rel=1e-13)
    assert f["first_n"][0] == f["n"][0]
    assert f["xi0"][0] == pytest.approx(ep.xi_0[0], abs=1e-15)
    assert entries[0] == 1


def test_streamed_well_clear_equals_the_numpy_metric_on_trajectories():
    gen = generate_encounters(200, np.random.default_rng(11))
    rec = np.arange(200)
    # R_P below DMOD always violates well clear; 1600 m mostly keeps it: both outcomes, so the check can fail
    res = simulate_batch(*gen.states(), **engine_options(safety_radius=np.where(rec % 2 == 0, 1000.0, 1600.0)), record=rec)
    flags = []
    for i in rec:
        tr = res.trajectories.series(int(i))
        flags.append(metrics.horizontal_well_clear_violation(tr["p_T"] - tr["p"], tr["v"] - tr["v_T"]).any())
    flags = np.array(flags)
    assert 0 < flags.sum() < 200  # the sample has both outcomes, so the comparison can fail
    np.testing.assert_array_equal(res.well_clear_violation, flags)


def test_streamed_separation_metrics_agree_with_the_numpy_metrics_on_trajectories():
    # LoS and NMAC from the engine's in-step minimum against the same metrics from the sampled trajectories.
    # Unmitigated, the relative motion is straight: the in-step minimum is never above the sampled one, and
    # the sampled one is at most sqrt(d^2 + (w dt / 2)^2), half a step away along the line
    gen = generate_encounters(300, np.random.default_rng(12), "mixed")
    res = simulate_batch(*gen.states(), record=True, avoidance=False)  # many NMACs and losses of separation
    sampled = np.array([metrics.sampled_min_separation(s["p_T"] - s["p"])
                        for s in (res.trajectories.series(i) for i in range(len(res)))])
    w = np.hypot(*(gen.ownship_velocity - gen.intruder_velocity).T)
    d = res.min_separation
    assert np.all(d <= sampled + 1e-9)
    assert np.all(sampled <= np.sqrt(d**2 + (w * 0.1 / 2) ** 2) + 1e-6)
    for flags, metric, threshold in ((res.los, metrics.loss_of_separation(sampled, 1000.0), 1000.0 * (1 - metrics.LOS_TOLERANCE)),
                                     (res.nmac, metrics.near_mid_air_collision(sampled), metrics.NMAC_DISTANCE)):
        assert 0 < flags.sum() < len(res)  # both outcomes, so the comparison can fail
        clear = ~((d < threshold) & (sampled >= threshold))  # where the two minima straddle the threshold
        np.testing.assert_array_equal(flags[clear], metric[clear])
        assert clear.sum() >= len(res) - 3
