"""The 3-D law (pncag.core.guidance3d): planar reduction bit for bit, the geometry of its derivation, and
invariance under rotation and mirroring."""

from __future__ import annotations


import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pncag.core.geometry import avoidance_side
from pncag.core.guidance import pncag_command
from pncag.core.guidance3d import (
    CYLINDER_MARGIN,
    ProtectionVolume,
    avoidance_complete3,
    avoidance_direction3,
    avoidance_normal,
    cross3,
    dot3,
    from_sphere,
    norm3,
    pncag_command3,
    to_sphere,
)

Z = np.array([0.0, 0.0, 1.0])


def planar_states(rng, M=400):
    """Random planar encounters outside a circle of 1000 m, many of them closing, with a few exact ties."""
    R = rng.uniform(1100.0, 30000.0, M)
    phi = rng.uniform(-np.pi, np.pi, M)
    r = np.stack([R * np.cos(phi), R * np.sin(phi)], axis=1)
    w = rng.uniform(1.0, 400.0, M)
    psi = phi + rng.normal(0.0, 0.3, M)
    v = np.stack([w * np.cos(psi), w * np.sin(psi)], axis=1)
    v[:10] = r[:10] / R[:10, None] * w[:10, None]  # exactly along the LOS: ties
    return r, v


def lift(x):
    return np.concatenate([x, np.zeros(x.shape[:-1] + (1,))], axis=-1)


@pytest.mark.parametrize("dt, limit", [(0.0, None), (0.1, None), (0.1, 9.80665), (0.5, 3.0)])
def test_in_a_horizontal_plane_the_3d_command_is_the_planar_one_bit_for_bit(dt, limit):
    rng = np.random.default_rng(12)
    r, v = planar_states(rng)
    N = rng.uniform(1.2, 6.0, len(r))
    side = avoidance_side(r, v)
    flat = pncag_command(r, v, 1000.0, N, side, dt, limit)
    cmd = pncag_command3(lift(r), lift(v), 1000.0, N, normal=side[:, None] * Z, dt=dt, accel_limit=limit)
    np.testing.assert_array_equal(cmd.accel_vec[:, :2], flat.accel_vec)
    np.testing.assert_array_equal(cmd.accel_vec[:, 2], 0.0)
    np.testing.assert_array_equal(cmd.theta_dot, side * flat.theta_dot)  # about n = s z
    np.testing.assert_array_equal(cmd.omega[:, 2], flat.theta_dot)  # about z, as the planar theta_dot


def test_in_a_horizontal_plane_the_normal_is_the_planar_side_ties_to_the_right():
    r, v = planar_states(np.random.default_rng(3))
    n = avoidance_normal(lift(r), lift(v))
    np.testing.assert_array_equal(n[:, 2], avoidance_side(r, v))
    np.testing.assert_array_equal(n[:10], np.tile(-Z, (10, 1)))  # the ties: a right turn
    np.testing.assert_array_equal(n[:, :2], 0.0)


def random_3d(rng, M=300):
    R = rng.uniform(1500.0, 30000.0, M)
    r = rng.normal(size=(M, 3))
    r *= (R / norm3(r))[:, None]
    v = -r / R[:, None] * rng.uniform(50.0, 400.0, M)[:, None] + rng.normal(0.0, 40.0, (M, 3))
    return r, v


def test_the_direction_is_the_nearest_cone_generator_in_the_plane_of_r_and_v_rel():
    rng = np.random.default_rng(5)
    r, v = random_3d(rng)
    R_P = 1000.0
    n = avoidance_normal(r, v)
    u = avoidance_direction3(r, R_P, n)
    r_hat = r / norm3(r)[:, None]
    gamma = np.arcsin(R_P / norm3(r))
    np.testing.assert_allclose(norm3(u), 1.0, rtol=1e-14)
    np.testing.assert_allclose(np.arccos(np.clip(dot3(u, r_hat), -1, 1)), gamma, atol=1e-7)  # on the cone
    np.testing.assert_allclose(dot3(u, n), 0.0, atol=1e-12)  # in the plane of r and v_rel
    # nearer to v_rel than the other generator of that plane, u' = cos(gamma) r_hat - sin(gamma) n x r_hat
    other = np.cos(gamma)[:, None] * r_hat - np.sin(gamma)[:, None] * cross3(n, r_hat)
    assert np.all(dot3(u, v) >= dot3(other, v))


def test_omega_is_the_rate_of_the_direction_and_the_command_turns_v_rel_at_N_omega():
    rng = np.random.default_rng(8)
    r, v = random_3d(rng)
    R_P, N, h = 1000.0, 3.0, 1e-3
    cmd = pncag_command3(r, v, R_P, N)
    n = cmd.normal
    ahead = dot3(r, v) > 0
    # the direction moves, as the ownship does relative to the intruder (dr/dt = -v_rel), at omega x u
    u_plus = avoidance_direction3(r - v * h, R_P, avoidance_normal(r - v * h, v, n))
    u_minus = avoidance_direction3(r + v * h, R_P, avoidance_normal(r + v * h, v, n))
    u = avoidance_direction3(r, R_P, n)
    rate = (u_plus - u_minus) / (2 * h)
    np.testing.assert_allclose(rate[ahead], cross3(cmd.omega, u)[ahead], atol=1e-8)
    # a = N omega x v_rel, normal to v_rel; the direction of v_rel turns at N omega
    np.testing.assert_allclose(cmd.accel_vec[ahead], N * cross3(cmd.omega, v)[ahead], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(dot3(cmd.accel_vec, v), 0.0, atol=1e-9)
    w = norm3(v)
    turn = cross3(v / w[:, None], cmd.accel_vec) / w[:, None]
    np.testing.assert_allclose(turn[ahead], N * cmd.omega[ahead], rtol=1e-10, atol=1e-14)
    # frame-free: omega = (v_rel x u) / sqrt(R_T^2 - R_P^2)
    L = np.sqrt(norm3(r) ** 2 - R_P**2)
    np.testing.assert_allclose(cmd.omega[ahead], (cross3(v, u) / L[:, None])[ahead], rtol=1e-9, atol=1e-15)


def test_a_head_on_tie_turns_right_in_the_horizontal_plane_and_a_vertical_los_still_gives_a_plane():
    r = np.array([[10000.0, 0.0, 0.0]])
    v = np.array([[200.0, 0.0, 0.0]])
    cmd = pncag_command3(r, v, 1000.0, 3.0)
    np.testing.assert_array_equal(cmd.normal, [[0.0, 0.0, -1.0]])
    assert cmd.accel_vec[0, 1] < 0.0 and cmd.accel_vec[0, 2] == 0.0  # heading east, the turn is to the south
    up = pncag_command3(np.array([[0.0, 0.0, 5000.0]]), np.array([[0.0, 0.0, 50.0]]), 1000.0, 3.0)
    assert np.all(np.isfinite(up.accel_vec)) and norm3(up.accel_vec)[0] > 0.0
    np.testing.assert_allclose(norm3(up.normal), 1.0)


def rotation(q):
    q = np.asarray(q, dtype=float)
    q = q / np.linalg.norm(q)
    w, x, y, z = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


quaternions = st.lists(st.floats(-1.0, 1.0), min_size=4, max_size=4).filter(lambda q: sum(c * c for c in q) > 0.1)


@settings(max_examples=60, deadline=None)
@given(q=quaternions, seed=st.integers(0, 2**16), mirror=st.booleans())
def test_the_command_rotates_and_mirrors_with_the_scene(q, seed, mirror):
    rng = np.random.default_rng(seed)
    r, v = random_3d(rng, 50)
    Q = rotation(q) @ (np.diag([1.0, 1.0, -1.0]) if mirror else np.eye(3))
    base = pncag_command3(r, v, 1000.0, 3.0, dt=0.1, accel_limit=20.0)
    # a mirror reverses cross products: the latched normal of the mirrored scene is -Q n
    det = np.linalg.det(Q)
    moved = pncag_command3(r @ Q.T, v @ Q.T, 1000.0, 3.0, normal=det * base.normal @ Q.T, dt=0.1, accel_limit=20.0)
    np.testing.assert_allclose(moved.accel_vec, base.accel_vec @ Q.T, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(moved.theta_dot, base.theta_dot, rtol=1e-9, atol=1e-12)


def test_the_ellipsoid_with_the_margin_contains_the_cylinder_and_the_margin_one_is_inscribed():
    rng = np.random.default_rng(2)
    R_P, H_P = 1219.2, 137.16  # 4,000 ft and 450 ft: DO-365 well clear
    az = rng.uniform(-np.pi, np.pi, 2000)
    rho = R_P * np.sqrt(rng.uniform(0, 1, 2000))
    z = rng.uniform(-H_P, H_P, 2000)
    inside_cylinder = np.stack([rho * np.cos(az), rho * np.sin(az), z], axis=1)
    outer = ProtectionVolume(R_P, H_P)
    assert outer.margin == CYLINDER_MARGIN
    assert np.all(norm3(to_sphere(inside_cylinder, outer)) <= outer.sphere_radius * (1 + 1e-12))
    corner = np.array([R_P, 0.0, H_P])
    np.testing.assert_allclose(norm3(to_sphere(corner, outer)), outer.sphere_radius)
    inner = ProtectionVolume(R_P, H_P, 1.0)
    assert norm3(to_sphere(corner, inner)) > inner.sphere_radius  # the inscribed one cuts the corner
    np.testing.assert_array_equal(from_sphere(to_sphere(inside_cylinder, outer), outer)[:, :2], inside_cylinder[:, :2])
    np.testing.assert_allclose(from_sphere(to_sphere(inside_cylinder, outer), outer), inside_cylinder, rtol=1e-15)


def in_conflict3(r, v_rel, volume, **gate):
    """Whether the supervisor starts avoidance from navigation in this 3-D state."""
    from pncag.core.supervisor import transition

    return transition(np.zeros(len(r), dtype=np.int8), r, v_rel, volume.radius, volume=volume, **gate)[1]


def test_avoidance_starts_only_within_the_sensor_range_and_the_look_ahead():
    # the head-on: 100 m/s each, 86 km apart
    r = np.array([[86000.0, 0.0, 0.0]])
    v_rel = np.array([[200.0, 0.0, 0.0]])
    sphere = ProtectionVolume.sphere(1000.0)
    assert in_conflict3(r, v_rel, sphere)[0]  # the paper: in the cone at any range
    assert not in_conflict3(r, v_rel, sphere, look_ahead=60.0)[0]  # 430 s ahead
    assert not in_conflict3(r, v_rel, sphere, detection_range=20000.0)[0]
    near = r / 86.0 * 10.0  # 10 km: 50 s ahead
    assert in_conflict3(near, v_rel, sphere, detection_range=20000.0, look_ahead=60.0)[0]
    # a vertical miss of 200 m is a conflict for the DO-365 cylinder (450 ft), not for a 100 ft NMAC one
    high = near + np.array([0.0, 0.0, 120.0])
    assert in_conflict3(high, v_rel, ProtectionVolume(1219.2, 137.16))[0]
    assert not in_conflict3(high, v_rel, ProtectionVolume(152.4, 30.48))[0]


def test_avoidance_is_complete_only_outside_behind_and_out_of_the_cone():
    r = np.array([[-3000.0, 500.0, 100.0], [3000.0, 500.0, 100.0], [-500.0, 0.0, 0.0]])
    v = np.array([[100.0, 0.0, 0.0], [100.0, 0.0, 0.0], [100.0, 0.0, 0.0]])
    np.testing.assert_array_equal(avoidance_complete3(r, v, 1000.0), [True, False, False])


# ---- the vertical-only law ----

from pncag.core.guidance3d import horizontal_window, vertical_command, vertical_deficit, vertical_sense  # noqa: E402


def _vertical_case(r_z=0.0, w_z=0.0):
    """A head-on 20 km apart closing at 200 m/s horizontally: the circle of 1 km is entered at 95 s, left at
    105 s."""
    return np.array([[20_000.0, 0.0, r_z]]), np.array([[200.0, 0.0, w_z]])


def test_horizontal_window_is_the_circle_crossing():
    r, w = _vertical_case()
    t_in, t_out = horizontal_window(r, w, 1000.0)
    assert t_in[0] == pytest.approx(95.0) and t_out[0] == pytest.approx(105.0)
    t_in, t_out = horizontal_window(np.array([[20_000.0, 1500.0, 0.0]]), w, 1000.0)  # a miss of 1.5 km
    assert t_in[0] > t_out[0]


def test_vertical_deficit_is_the_change_of_vertical_speed_needed():
    r, w = _vertical_case(r_z=0.0)
    # passing 100 m above at the entry (95 s) and the exit (105 s): v_rel,z must grow by 100/95 m/s
    d, t_go = vertical_deficit(r, w, 1000.0, 100.0, 1.0)
    assert d[0] == pytest.approx(100.0 / 95.0) and t_go[0] == pytest.approx(95.0)
    # with that vertical speed the window is clear: no deficit
    r2, w2 = _vertical_case(r_z=0.0, w_z=100.0 / 95.0 + 1e-9)
    assert vertical_deficit(r2, w2, 1000.0, 100.0, 1.0)[0][0] == 0.0
    # an intruder 300 m below already passes under: nothing to do for a climb
    r3, w3 = _vertical_case(r_z=-300.0)
    assert vertical_deficit(r3, w3, 1000.0, 100.0, 1.0)[0][0] == 0.0


def test_vertical_sense_takes_the_smaller_change_and_ties_to_the_climb():
    r, w = _vertical_case(r_z=0.0)
    assert vertical_sense(r, w, 1000.0, 100.0)[0] == 1.0  # a tie: climb
    r_above, _ = _vertical_case(r_z=40.0)  # the intruder 40 m above: descend
    assert vertical_sense(r_above, w, 1000.0, 100.0)[0] == -1.0
    r_below, _ = _vertical_case(r_z=-40.0)
    assert vertical_sense(r_below, w, 1000.0, 100.0)[0] == 1.0


def test_vertical_command_is_pn_on_the_deficit_and_saturates():
    r, w = _vertical_case()
    cmd = vertical_command(r, w, 1000.0, 100.0, 3.0, 1.0, dt=0.1)
    assert cmd.accel_z[0] == pytest.approx(3.0 * (100.0 / 95.0) / 95.0)
    assert vertical_command(r, w, 1000.0, 100.0, 3.0, 1.0, dt=0.1, accel_limit=0.01).accel_z[0] == 0.01
    down = vertical_command(r, w, 1000.0, 100.0, 3.0, -1.0, dt=0.1)
    assert down.accel_z[0] == pytest.approx(-cmd.accel_z[0])


@given(angle=st.floats(-math.pi, math.pi), mirror=st.booleans())
def test_vertical_law_is_invariant_under_horizontal_rotation_and_mirror(angle, mirror):
    r, w = np.array([[14_000.0, 3000.0, 25.0]]), np.array([[180.0, 38.0, 1.5]])  # a miss of 43 m
    c, s = math.cos(angle), math.sin(angle)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    if mirror:
        rot = rot @ np.diag([1.0, -1.0, 1.0])
    base = vertical_command(r, w, 1000.0, 150.0, 3.0, vertical_sense(r, w, 1000.0, 150.0), dt=0.1)
    # r and v_rel are differences: a translation of the scene leaves them as they are
    r2, w2 = r @ rot.T, w @ rot.T
    turned = vertical_command(r2, w2, 1000.0, 150.0, 3.0, vertical_sense(r2, w2, 1000.0, 150.0), dt=0.1)
    assert turned.accel_z[0] == pytest.approx(base.accel_z[0], rel=1e-9, abs=1e-15)
    assert base.accel_z[0] != 0.0  # a conflict: the law acts
