"""The choice of cone and side against several intruders (pncag.core.multi)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from pncag.core.geometry import avoidance_direction, avoidance_side, in_obstacle_cone, norm2
from pncag.core.multi import choose_avoidance, penetration, time_to_circle

R = 1000.0


def test_one_intruder_is_the_planar_laws_choice():
    rng = np.random.default_rng(3)
    M = 500
    r = rng.uniform(-20000, 20000, (M, 1, 2))
    r = r[norm2(r[:, 0]) > 1.01 * R]  # starts outside the circle, where the cone is defined
    M = len(r)
    v = rng.uniform(-200, 200, (M, 2))
    vT = rng.uniform(-200, 200, (M, 1, 2))
    c = choose_avoidance(r, v, vT, R)
    w = v - vT[:, 0]
    inside = in_obstacle_cone(r[:, 0], w, R)
    assert inside.any() and (~inside).any()
    np.testing.assert_array_equal(c.index, np.where(inside, 0, -1))
    np.testing.assert_array_equal(c.side, avoidance_side(r[:, 0], w))
    assert not c.fallback.any()
    # (R5) changes nothing with one intruder: the graze yields only to another intruder, and the nearer
    # side, clear of the empty set of other cones, is never given up for the far one
    r5 = choose_avoidance(r, v, vT, R, graze=0.2, accel_limit=np.full(M, 0.5))
    for a, b in zip(r5, c):
        np.testing.assert_array_equal(a, b)


def _grazed_and_deep():
    """Intruder 0 head-on 4 km ahead with a miss of 0.995 R (grazed); intruder 1 crossing from the right,
    12 km away, on a collision course (miss 0): intruder 0 is reached first."""
    v = np.array([[0.0, 100.0]])
    r0, vT0 = np.array([0.995 * R, 4000.0]), np.array([0.0, -100.0])
    # intruder 1 meets the ownship at (0, 6000) in 60 s, flying west at 100 m/s
    r1, vT1 = np.array([6000.0, 6000.0]), np.array([-100.0, 0.0])
    return np.stack([r0, r1])[None], v, np.stack([vT0, vT1])[None]


def test_a_grazed_intruder_yields_to_a_deeper_conflict():
    r, v, vT = _grazed_and_deep()
    w = v[:, None] - vT
    deficit = penetration(r, w, R)[0]
    assert deficit[0] == pytest.approx(0.005 * R) and deficit[1] == pytest.approx(R)
    t = time_to_circle(r, w, R)[0]
    assert t[0] < t[1]  # by time, the grazed one is the most urgent
    assert choose_avoidance(r, v, vT, R).index[0] == 0
    assert choose_avoidance(r, v, vT, R, graze=0.004).index[0] == 0  # 0.005 R is more than 0.004 R
    assert choose_avoidance(r, v, vT, R, graze=0.01).index[0] == 1
    # grazed alone, it is still the target
    assert choose_avoidance(r[:, :1], v, vT[:, :1], R, graze=0.01).index[0] == 0


def _far_side_scene(distance):
    """Head-on with intruder 0 at ``distance`` (a tie: the nearer side is the right turn, s = -1), and a
    static intruder 1 16 km out along the right turn's target velocity: only the left (far) side is clear."""
    v = np.array([[0.0, 100.0]])
    r0, vT0 = np.array([0.0, distance]), np.array([0.0, -100.0])
    target = vT0 + 200.0 * avoidance_direction(r0[None], np.array([R]), np.array([-1.0]))[0]
    r1 = 16000.0 * target / np.linalg.norm(target)
    return np.stack([r0, r1])[None], v, np.stack([vT0, np.zeros(2)])[None]


def test_the_far_side_is_taken_only_where_the_turn_onto_it_ends_before_the_circle():
    r, v, vT = _far_side_scene(1500.0)
    assert choose_avoidance(r, v, vT, R).side[0] == 1.0  # the far side, clear of intruder 1
    # by hand: the far tangent is asin(R / 1500) from v_rel; at |v_rel| = 200 m/s and a m/s^2 the turn
    # takes asin(2/3) 200 / a s, and the straight path reaches the circle in (1500 - R) / 200 = 2.5 s
    a_star = math.asin(2.0 / 3.0) * 200.0 / 2.5
    assert a_star == pytest.approx(58.38, abs=0.01)
    fast = choose_avoidance(r, v, vT, R, accel_limit=1.01 * a_star)
    assert fast.side[0] == 1.0 and not fast.fallback[0]
    slow = choose_avoidance(r, v, vT, R, accel_limit=0.99 * a_star)
    assert slow.side[0] == -1.0 and slow.fallback[0] and slow.worst[0] > 0.0
    # 10 km out, the turn at 1 g ends long before the circle (2.0 s against 45 s): the far side again
    r, v, vT = _far_side_scene(10000.0)
    assert choose_avoidance(r, v, vT, R, accel_limit=9.80665).side[0] == 1.0


def test_the_side_clear_of_the_second_cone_is_taken():
    # head-on with intruder 0 (a tie: the nearer side is the right turn, s = -1); intruder 1 sits where
    # the right turn's target velocity would meet it, and is further away (less urgent)
    v = np.array([[0.0, 100.0]])
    r0, vT0 = np.array([0.0, 10000.0]), np.array([0.0, -100.0])
    alone = choose_avoidance(r0[None, None], v, vT0[None, None], R)
    assert alone.side[0] == -1.0
    target = vT0 + 200.0 * avoidance_direction(r0[None], np.array([R]), np.array([-1.0]))[0]
    # a slow intruder placed straight along the right turn's relative path, far out
    r1 = 16000.0 * (target - np.array([0.0, 0.0])) / np.linalg.norm(target)
    vT1 = np.array([0.0, 0.0])
    c = choose_avoidance(np.stack([r0, r1])[None], v, np.stack([vT0, vT1])[None], R)
    assert c.index[0] == 0 and c.side[0] == 1.0 and not c.fallback[0]
    left = vT0 + 200.0 * avoidance_direction(r0[None], np.array([R]), np.array([1.0]))[0]
    assert penetration(r1, left - vT1, R) == 0.0


def test_surrounded_the_fallback_is_counted():
    """16 intruders converging on the ownship from every side (a super conflict): no tangent of the most
    urgent cone clears the others; the side with the shallower worst penetration is taken and flagged."""
    a = np.linspace(0.0, 2.0 * np.pi, 16, endpoint=False) + 0.1
    rs = np.stack([np.sin(a), np.cos(a)], 1) * np.linspace(8000.0, 9000.0, 16)[:, None]
    vTs = -rs / np.linalg.norm(rs, axis=1)[:, None] * 150.0
    c = choose_avoidance(rs[None], np.array([[0.0, 100.0]]), vTs[None], R)
    assert c.index[0] >= 0 and c.fallback[0] and c.worst[0] > 0.0
    # with four of them a clear side exists
    c4 = choose_avoidance(rs[None, ::4], np.array([[0.0, 100.0]]), vTs[None, ::4], R)
    assert not c4.fallback[0] and c4.worst[0] == 0.0


def test_the_most_urgent_intruder_is_the_first_to_be_reached():
    v = np.array([[0.0, 100.0]])
    rs = np.array([[0.0, 20000.0], [0.0, 9000.0]])
    vTs = np.array([[0.0, -300.0], [0.0, 0.0]])  # the first closes at 400 m/s (47.5 s), the second at 100 (80 s)
    t = time_to_circle(rs, v - vTs, R)
    assert t[0] < t[1]
    assert choose_avoidance(rs[None], v, vTs[None], R).index[0] == 0
    active = np.array([[False, True]])  # not yet seen: only the second counts
    assert choose_avoidance(rs[None], v, vTs[None], R, active).index[0] == 1


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 10_000), angle=st.floats(-math.pi, math.pi), mirror=st.booleans(),
       r5=st.sampled_from([{}, {"graze": 0.05, "accel_limit": 9.80665}]))
def test_the_choice_turns_with_the_scene(seed, angle, mirror, r5):
    """Rotating the scene changes nothing; mirroring it swaps the side (away from ties)."""
    rng = np.random.default_rng(seed)
    r = rng.uniform(-15000, 15000, (1, 3, 2))
    v = rng.uniform(-150, 150, (1, 2))
    vT = rng.uniform(-150, 150, (1, 3, 2))
    # intruder 0 on a near-collision course: its relative velocity points at it, off by less than its cone
    d = r[0, 0] / np.linalg.norm(r[0, 0])
    off = rng.uniform(-0.5, 0.5) * R / np.linalg.norm(r[0, 0])
    w0 = 200.0 * (d * math.cos(off) + np.array([-d[1], d[0]]) * math.sin(off))
    vT[0, 0] = v[0] - w0
    base = choose_avoidance(r, v, vT, R, **r5)
    assume(base.index[0] >= 0)
    w = v[:, None] - vT
    cross = np.abs(r[..., 0] * w[..., 1] - r[..., 1] * w[..., 0]) / (norm2(r) * norm2(w))
    assume(cross.min() > 1e-6)  # no tie, which the right-turn rule breaks
    c, s = math.cos(angle), math.sin(angle)
    T = np.array([[c, -s], [s, c]]) @ (np.diag([-1.0, 1.0]) if mirror else np.eye(2))
    moved = choose_avoidance(r @ T.T, v @ T.T, vT @ T.T, R, **r5)
    assert moved.index[0] == base.index[0] and moved.fallback[0] == base.fallback[0]
    assert moved.side[0] == (-base.side[0] if mirror else base.side[0])
    assert math.isclose(moved.worst[0], base.worst[0], rel_tol=1e-6, abs_tol=1e-6)
