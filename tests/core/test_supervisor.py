"""The one supervisor: Table 1 transition and episode start, and its users agree with it."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pncag.core.gains import (
    DirectOptimalGain,
    FixedGain,
    NoOptimalGainError,
    PaperOptimalGain,
    closed_form_optimum,
    paper_optimal_nav_constant,
)
from pncag.core.geometry import avoidance_angle
from pncag.core.guidance import Mode, next_mode
from pncag.core.supervisor import episode_gain, start_episode, transition
from pncag.model import Encounter, GuidanceConfig
from pncag.policies import PNCAGPolicy
from pncag.sim.encounter import simulate_encounter
from pncag.sim.loop import simulate

#: K = 0, a tail chase with mu ~ 4 and v_rel a hair inside the cone (xi_0 ~ 1e-9): rhs(33) = 0 < N for
#: every N > 1, so (33)-(34) have no root. (ownship p, v, goal, intruder p, v)
NO_ROOT = ((0.0, 0.0), (250.0, 0.0), (60000.0, 0.0), (20000.0, 999.99999), (200.0, 0.0))

vec = st.tuples(st.floats(-5e4, 5e4), st.floats(-5e4, 5e4)).filter(lambda x: math.hypot(*x) > 10.0)
vel = st.tuples(st.floats(-300, 300), st.floats(-300, 300)).filter(lambda x: math.hypot(*x) > 1.0)


def test_no_root_geometry_really_has_no_root():
    p, v, _, p_T, v_T = (np.array(x) for x in NO_ROOT)
    r, v_rel = p_T - p, v - v_T
    theta_0 = float(avoidance_angle(r, 1000.0, -1.0 if r[0] * v_rel[1] - r[1] * v_rel[0] < 0 else 1.0))
    with pytest.raises(NoOptimalGainError):
        paper_optimal_nav_constant(0.0, theta_0, math.atan2(v_rel[1], v_rel[0]), float(np.hypot(*v_rel)),
                                   200.0, 0.0)


@settings(max_examples=40)
@given(st.lists(st.tuples(vec, vel, st.sampled_from([0, 1])), min_size=1, max_size=6), st.floats(200.0, 5000.0))
def test_transition_is_next_mode_with_its_edges(rows, R_P):
    r = np.array([x[0] for x in rows])
    v_rel = np.array([x[1] for x in rows])
    mode = np.array([x[2] for x in rows], dtype=np.int8)
    new, entering, leaving = transition(mode, r, v_rel, R_P)
    np.testing.assert_array_equal(new, next_mode(mode, r, v_rel, R_P))
    np.testing.assert_array_equal(entering, (new == Mode.AVOIDANCE) & (mode == Mode.NAVIGATION))
    np.testing.assert_array_equal(leaving, (new == Mode.NAVIGATION) & (mode == Mode.AVOIDANCE))
    frozen, e2, l2 = transition(mode, r, v_rel, R_P, active=np.zeros(len(rows), dtype=bool))
    np.testing.assert_array_equal(frozen, mode)
    assert not e2.any() and not l2.any()


@pytest.mark.slow
@settings(max_examples=30)
@given(st.lists(st.tuples(vec, vel, vel), min_size=1, max_size=5), st.floats(200.0, 5000.0), st.floats(0.05, 0.95))
def test_batched_episode_start_equals_a_loop(rows, R_P, K):
    r = np.array([x[0] for x in rows])
    v_rel = np.array([x[1] for x in rows])
    v_T = np.array([x[2] for x in rows])
    for gain in (FixedGain(2.5), PaperOptimalGain(K), DirectOptimalGain(K)):
        ep = start_episode(r, v_rel, v_T, R_P, gain)
        for i in range(len(rows)):
            one = start_episode(r[i], v_rel[i], v_T[i], R_P, gain)
            for name in ep._fields:
                if getattr(ep, name) is None:  # the plane's normal, in 3-D only
                    assert getattr(one, name) is None
                    continue
                assert getattr(one, name)[0] == getattr(ep, name)[i], name
        np.testing.assert_array_equal(ep.theta_0, avoidance_angle(r, R_P, ep.side))
        assert np.all(np.abs(ep.xi_0) <= math.pi)


def test_head_on_tie_turns_right_and_xi_0_is_gamma():
    # v_rel exactly along the LOS: both tangents equally near; the right one (side -1) is taken
    ep = start_episode([0.0, 10000.0], [0.0, 200.0], [0.0, -100.0], 1000.0, FixedGain(3.0))
    assert ep.side[0] == -1.0
    assert ep.xi_0[0] == pytest.approx(-math.asin(0.1), abs=1e-15)


@pytest.mark.parametrize(
    "gain, expected",
    [(FixedGain(2.2), 2.2), (DirectOptimalGain(0.75), 3.0), (DirectOptimalGain(0.0), 2.0)],
)
def test_fixed_and_direct_gains(gain, expected):
    N, fallback = episode_gain(gain, [0.0, 1e4], [0.0, 200.0], [0.0, -100.0], 1000.0, -1.0)
    assert N == pytest.approx(expected, rel=1e-15) and not fallback


def test_paper_gain_is_the_root_of_33_34_and_falls_back_where_there_is_none():
    r, v_rel, v_T = np.array([-4700.0, 14700.0]), np.array([70.71, 220.71]), np.array([70.71, -70.71])
    N, fallback = episode_gain(PaperOptimalGain(0.5), r, v_rel, v_T, 1000.0, 1.0)
    theta_0 = float(avoidance_angle(r, 1000.0, 1.0))
    expected = paper_optimal_nav_constant(0.5, theta_0, math.atan2(v_rel[1], v_rel[0]), float(np.hypot(*v_rel)),
                                          float(np.hypot(*v_T)), math.atan2(v_T[1], v_T[0])).N
    assert N == expected and not fallback
    p, v, _, p_T, v_T = (np.array(x) for x in NO_ROOT)
    N, fallback = episode_gain(PaperOptimalGain(0.0), p_T - p, v - v_T, v_T, 1000.0, -1.0)
    assert fallback and N == closed_form_optimum(0.0)


def test_unknown_gain_is_a_type_error():
    with pytest.raises(TypeError, match="gain: expected FixedGain"):
        episode_gain(3.0, [1e4, 0.0], [200.0, 0.0], [0.0, 0.0], 1000.0, 1.0)


@pytest.mark.slow
def test_reference_and_policy_fall_back_the_same_way():
    enc = Encounter(*NO_ROOT)
    ref = simulate_encounter(enc, GuidanceConfig(gain=PaperOptimalGain(0.0)))
    assert ref.gain_fallbacks[0] == 1
    assert ref.nav_constant[0] == closed_form_optimum(0.0)
    policy = PNCAGPolicy(PaperOptimalGain(0.0))
    res = simulate(policy, *(np.array([x]) for x in NO_ROOT[:3]), (np.array([NO_ROOT[3]]), np.array([NO_ROOT[4]])))
    assert policy.fallbacks == 1
    np.testing.assert_allclose(res.min_separation[0], ref.min_separation[0], rtol=1e-9)


def test_the_look_ahead_sees_a_slow_conflict_by_its_time_to_the_circle():
    """By hand: an intruder 12 km ahead and 5 km abeam, closing at 17 m/s along the line of sight's
    x-axis. ``t_cpa = 12000 / 17 = 706 s``, beyond a 300 s look-ahead; the straight path enters the circle
    of 9,260 m at ``(12000 - sqrt(9260^2 - 5000^2)) / 17 = 247 s``, within it. With the radius the gate
    opens, and the transition starts avoidance; without it, it does not. A conflict 30 km out at the same
    speed (its circle 1,310 s ahead) stays shut either way."""
    from pncag.core.supervisor import conflict_gate

    r, w = np.array([[12000.0, 5000.0], [30000.0, 5000.0]]), np.array([[17.0, 0.0], [17.0, 0.0]])
    t_in = (12000.0 - math.sqrt(9260.0 ** 2 - 5000.0 ** 2)) / 17.0
    assert 246.0 < t_in < 248.0
    assert conflict_gate(r, w, look_ahead=300.0).tolist() == [False, False]
    assert conflict_gate(r, w, look_ahead=300.0, radius=9260.0).tolist() == [True, False]
    assert conflict_gate(r, w, look_ahead=t_in - 0.5, radius=9260.0).tolist() == [False, False]
    _, entering, _ = transition(np.zeros(2, dtype=np.int8), r, w, 9260.0, look_ahead=300.0)
    assert entering.tolist() == [True, False]
    # inside the circle the gate is open at any look-ahead
    assert conflict_gate(np.array([[9000.0, 0.0]]), np.array([[1.0, 0.0]]), look_ahead=1.0, radius=9260.0)[0]
