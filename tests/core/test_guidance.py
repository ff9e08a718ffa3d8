"""The PN command (1), theta_dot in frame-free form (docs/paper-notes.md, note 1-2) and the mode logic."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from pncag.core.geometry import avoidance_angle, avoidance_side, dot2, norm2, wrap_angle
from pncag.core.guidance import (
    Mode,
    avoidance_complete,
    next_mode,
    pncag_command,
    theta_dot,
    theta_dot_paper,
    xi_dot,
)

R_P = 1000.0
rng = np.random.default_rng(7)


def _random_geometry(n, min_range=1.2 * R_P):
    r = rng.uniform(-2e4, 2e4, (n, 2))
    r = r[norm2(r) > min_range]
    v = rng.uniform(-300, 300, (len(r), 2))
    return r, v


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_theta_dot_equals_printed_eq2_where_defined(side):
    r, v = _random_geometry(4000)
    paper = theta_dot_paper(r, v, R_P, side)
    ok = np.isfinite(paper) & (np.abs(np.cos(np.arctan2(r[:, 1], r[:, 0]))) > 1e-3)
    assert ok.sum() > 3000
    np.testing.assert_allclose(theta_dot(r, v, R_P, side)[ok], paper[ok], rtol=1e-8, atol=1e-13)


def test_printed_eq2_is_singular_on_the_y_axis_but_frame_free_form_is_not():
    r = np.array([0.0, 10000.0])
    v = np.array([10.0, 200.0])
    assert np.isnan(theta_dot_paper(r, v, R_P, 1.0))
    assert np.isfinite(theta_dot(r, v, R_P, 1.0))


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_theta_dot_equals_finite_difference(side):
    r, v = _random_geometry(300, min_range=3 * R_P)
    h = 1e-3
    # r(t) = r0 - v_rel t for straight relative motion
    th_p = avoidance_angle(r - v * h, R_P, side)
    th_m = avoidance_angle(r + v * h, R_P, side)
    fd = wrap_angle(th_p - th_m) / (2 * h)
    np.testing.assert_allclose(theta_dot(r, v, R_P, side), fd, rtol=1e-5, atol=1e-10)


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_theta_dot_equals_phi_dot_plus_gamma_dot(side):
    # docs/paper-notes.md, note 1: phi_dot = (r x r_dot)/R_T^2 with r_dot = -v_rel; gamma_dot = -R_P R_T_dot / (R_T L)
    r, v = _random_geometry(1000)
    R_T = norm2(r)
    r_dot = -v
    phi_dot = (r[:, 0] * r_dot[:, 1] - r[:, 1] * r_dot[:, 0]) / R_T**2
    R_T_dot = dot2(r, r_dot) / R_T
    gamma_dot = -R_P * R_T_dot / (R_T * np.sqrt(R_T**2 - R_P**2))
    np.testing.assert_allclose(theta_dot(r, v, R_P, side), phi_dot + side * gamma_dot, rtol=1e-9, atol=1e-14)


def test_xi_dot_drives_error_to_zero_only_for_N_above_one():
    r, v = _random_geometry(500)
    side = avoidance_side(r, v)
    xi = wrap_angle(avoidance_angle(r, R_P, side) - np.arctan2(v[:, 1], v[:, 0]))
    small = np.abs(xi) < 1.0
    for N, sign in ((3.0, -1.0), (0.5, 1.0)):
        rate = xi_dot(r, v, R_P, side, N)
        assert np.all(sign * rate[small] * xi[small] >= 0)


def test_command_is_normal_to_v_rel_and_obeys_eq15():
    r, v = _random_geometry(200)
    side = avoidance_side(r, v)
    N = 3.0
    cmd = pncag_command(r, v, R_P, N, side)
    np.testing.assert_allclose(dot2(cmd.accel_vec, v), 0.0, atol=1e-9)
    ahead = dot2(r, v) > 0
    # (15): psi_rel_dot = a / |v_rel| = N theta_dot
    np.testing.assert_allclose((cmd.accel / norm2(v))[ahead], N * theta_dot(r, v, R_P, side)[ahead], rtol=1e-12)
    assert np.all(cmd.accel[~ahead] == 0)


def test_command_saturates():
    r = np.array([1500.0, 0.0])
    v = np.array([300.0, 0.0])
    cmd = pncag_command(r, v, R_P, 4.0, -1.0, accel_limit=5.0)
    assert abs(cmd.accel) == pytest.approx(5.0)
    assert norm2(cmd.accel_vec) == pytest.approx(5.0)


@pytest.mark.parametrize(
    "r, v",
    [
        ([1000.0, 0.0], [0.0, 200.0]),  # on the circle, v_rel tangent: grazing 0/0
        ([1000.0, 0.0], [200.0, 0.0]),  # on the circle, closing head on
        ([600.0, 0.0], [150.0, 20.0]),  # inside the circle, closing
        ([600.0, 0.0], [-150.0, 20.0]),  # inside, opening
        ([5000.0, 0.0], [0.0, 0.0]),  # zero relative velocity
        ([0.0, 0.0], [100.0, 0.0]),  # zero range
    ],
)
@pytest.mark.parametrize("dt", [0.0, 0.1])
def test_command_has_no_nan_in_degenerate_geometry(r, v, dt):
    cmd = pncag_command(np.array(r), np.array(v), R_P, 3.0, -1.0, dt=dt)
    assert all(np.all(np.isfinite(x)) for x in cmd)


def test_tangent_floor_limits_rotation_per_step():
    # with the floor N |v_rel| dt, one step rotates v_rel by at most sin(xi)
    r = np.array([1000.5, 0.0])
    v = 200.0 * np.array([math.cos(1.6), math.sin(1.6)])  # slightly into the circle
    dt, N = 0.1, 3.0
    side = avoidance_side(r, v)
    cmd = pncag_command(r, v, R_P, N, side, dt=dt)
    xi = wrap_angle(avoidance_angle(r, R_P, side) - 1.6)
    assert abs(cmd.accel) * dt / 200.0 <= abs(math.sin(xi)) + 1e-12


def test_mode_logic_hysteresis():
    nav, avoid = int(Mode.NAVIGATION), int(Mode.AVOIDANCE)
    r = np.array([10000.0, 0.0])
    into = np.array([200.0, 0.0])
    edge = 200.0 * np.array([math.cos(0.11), math.sin(0.11)])  # just outside the cone, still closing
    behind = np.array([-200.0, 10.0])
    assert next_mode(nav, r, into, R_P) == avoid
    assert next_mode(nav, r, edge, R_P) == nav
    assert next_mode(avoid, r, edge, R_P) == avoid  # stays until conditions 1-3 hold
    assert next_mode(avoid, r, behind, R_P) == nav
    # condition 1 fails inside the circle even with the obstacle behind
    assert not avoidance_complete(np.array([900.0, 0.0]), behind, R_P)
    assert next_mode(avoid, np.array([900.0, 0.0]), behind, R_P) == avoid


@given(st.floats(-math.pi, math.pi), st.floats(1.5e3, 3e4), st.floats(-math.pi, math.pi), st.floats(10, 400))
def test_mode_logic_is_rotation_invariant(rot, dist, psi, speed):
    r = dist * np.array([1.0, 0.0])
    v = speed * np.array([math.cos(psi), math.sin(psi)])
    c, s = math.cos(rot), math.sin(rot)
    R = np.array([[c, -s], [s, c]])
    for mode in (0, 1):
        assert next_mode(mode, r, v, R_P) == next_mode(mode, R @ r, R @ v, R_P)
