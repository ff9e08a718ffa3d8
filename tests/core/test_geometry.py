"""Relative kinematics, obstacle cone, tangent choice and the in-step closest approach."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from pncag.core.geometry import (
    avoidance_angle,
    avoidance_direction,
    avoidance_side,
    closest_approach,
    cone_half_angle,
    cross2,
    in_obstacle_cone,
    norm2,
    relative_kinematics,
    segment_min_distance,
    wrap_angle,
)

rng = np.random.default_rng(20040101)
finite = st.floats(-2e4, 2e4)


def test_relative_kinematics_values():
    kin = relative_kinematics([0, 0], [0, 100], [0, 15000], [0, -100])
    assert kin.range == pytest.approx(15000)
    assert kin.los_angle == pytest.approx(math.pi / 2)
    np.testing.assert_allclose(kin.v_rel, [0, 200])
    assert kin.psi_rel == pytest.approx(math.pi / 2)
    assert kin.range_rate == pytest.approx(-200)
    assert bool(kin.closing)


def test_relative_kinematics_zero_range_is_finite():
    kin = relative_kinematics([5, 5], [1, 0], [5, 5], [0, 0])
    assert kin.range == 0 and kin.range_rate == 0 and not kin.closing


def test_cone_matches_angle_definition():
    R_P = 1000.0
    r = rng.uniform(-2e4, 2e4, (5000, 2))
    v = rng.uniform(-300, 300, (5000, 2))
    R_T = norm2(r)
    keep = R_T > 1.05 * R_P
    r, v, R_T = r[keep], v[keep], R_T[keep]
    ang = np.abs(wrap_angle(np.arctan2(v[:, 1], v[:, 0]) - np.arctan2(r[:, 1], r[:, 0])))
    expected = ang < cone_half_angle(R_T, R_P)
    np.testing.assert_array_equal(in_obstacle_cone(r, v, R_P), expected)
    assert expected.sum() > 10  # the sample has points inside the cone


def test_cone_half_angle_inside_circle_is_half_pi():
    np.testing.assert_allclose(cone_half_angle(np.array([500.0, 1000.0, 2000.0]), 1000.0), [math.pi / 2, math.pi / 2, math.asin(0.5)])


def test_zero_relative_velocity_is_never_in_cone():
    assert not in_obstacle_cone(np.array([1000.0, 0]), np.zeros(2), 500.0)


@given(finite, finite, st.floats(-300, 300), st.floats(-300, 300))
def test_closest_approach_matches_sampling(x, y, vx, vy):
    r = np.array([x, y])
    v = np.array([vx, vy])
    if np.hypot(vx, vy) < 1e-3:
        return
    t_cpa, d_cpa = closest_approach(r, v)
    d_at = norm2(r - v * t_cpa)
    assert d_at == pytest.approx(d_cpa, rel=1e-9, abs=1e-6)
    for dt in (-1.0, 1.0):
        assert norm2(r - v * (t_cpa + dt)) >= d_cpa - 1e-9


def test_side_is_nearer_tangent():
    R_P = 1000.0
    r = np.array([10000.0, 0.0])
    for psi, expected in [(0.05, 1.0), (-0.05, -1.0)]:
        v = 200 * np.array([math.cos(psi), math.sin(psi)])
        s = avoidance_side(r, v)
        assert s == expected
        theta = avoidance_angle(r, R_P, s)
        other = avoidance_angle(r, R_P, -s)
        assert abs(wrap_angle(theta - psi)) < abs(wrap_angle(other - psi))


@given(st.floats(-math.pi, math.pi), finite, finite, st.floats(1e3, 5e4))
def test_head_on_tie_breaks_right_in_any_frame(rot, tx, ty, dist):
    # v_rel exactly along the LOS, rotated and translated: always s = -1 (clockwise)
    c, s = math.cos(rot), math.sin(rot)
    p = np.array([tx, ty])
    r = dist * np.array([c, s])
    v_rel = 300.0 * np.array([c, s])
    kin = relative_kinematics(p, v_rel, p + r, np.zeros(2))
    assert avoidance_side(kin.r, kin.v_rel) == -1.0


def test_avoidance_direction_is_unit_tangent():
    R_P = 1000.0
    r = rng.uniform(-2e4, 2e4, (200, 2))
    r = r[norm2(r) > 1.1 * R_P]
    for side in (1.0, -1.0):
        u = avoidance_direction(r, R_P, side)
        np.testing.assert_allclose(norm2(u), 1.0, rtol=1e-12)
        # the line from the ownship along u passes at distance R_P from the obstacle
        np.testing.assert_allclose(np.abs(cross2(u, r)), R_P, rtol=1e-9)
        theta = avoidance_angle(r, R_P, side)
        np.testing.assert_allclose(np.cos(theta), u[:, 0], atol=1e-12)
        np.testing.assert_allclose(np.sin(theta), u[:, 1], atol=1e-12)


def test_avoidance_direction_inside_circle_is_normal_to_los():
    u = avoidance_direction(np.array([0.0, 500.0]), 1000.0, -1.0)
    np.testing.assert_allclose(u, [1.0, 0.0], atol=1e-15)


def test_batch_of_one_equals_single():
    r = np.array([3000.0, 4000.0])
    v = np.array([-100.0, -120.0])
    functions = [
        lambda a, b: in_obstacle_cone(a, b, 1000.0),
        closest_approach,
        avoidance_side,
        lambda a, b: avoidance_direction(a, 1000.0, -1.0),
        lambda a, b: avoidance_angle(a, 1000.0, 1.0),
        lambda a, b: relative_kinematics(np.zeros(2), b, a, np.zeros(2)),
    ]
    for fn in functions:
        single_out = fn(r, v)
        batch_out = fn(r[None], v[None])
        singles = list(single_out) if isinstance(single_out, tuple) else [single_out]
        batches = list(batch_out) if isinstance(batch_out, tuple) else [batch_out]
        for single, batch in zip(map(np.asarray, singles), map(np.asarray, batches)):
            assert batch.shape == (1, *single.shape)
            np.testing.assert_array_equal(batch[0], single)


def test_segment_min_distance_exact_for_quadratic_motion():
    # Hermite cubic reproduces constant-acceleration motion exactly
    x0 = np.array([-500.0, 300.0])
    v0 = np.array([200.0, -10.0])
    acc = np.array([0.0, 4.0])
    h = 5.0
    x1 = x0 + v0 * h + 0.5 * acc * h * h
    v1 = v0 + acc * h
    tau = np.linspace(0, h, 200001)
    path = x0 + v0 * tau[:, None] + 0.5 * acc * tau[:, None] ** 2
    d_ref = norm2(path).min()
    d, frac = segment_min_distance(x0, v0, x1, v1, h)
    assert d == pytest.approx(d_ref, rel=1e-9)
    assert frac * h == pytest.approx(tau[np.argmin(norm2(path))], abs=1e-4)


def test_segment_min_distance_endpoints_when_monotone():
    d, frac = segment_min_distance(np.array([100.0, 0]), np.array([10.0, 0]), np.array([110.0, 0]), np.array([10.0, 0]), 1.0)
    assert d == pytest.approx(100.0) and frac == 0.0


def test_wrap_angle_range():
    a = wrap_angle(np.array([-3 * math.pi, -math.pi, 0.0, math.pi, 3 * math.pi + 0.1]))
    assert np.all(a > -math.pi) and np.all(a <= math.pi)
    np.testing.assert_allclose(a, [math.pi, math.pi, 0.0, math.pi, -math.pi + 0.1], atol=1e-12)
