"""Velocity Obstacle: the chosen velocity is outside the cone, in the band, and the nearest such to v_pref."""

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from pncag.core.geometry import cross2, dot2, norm2
from pncag.policies.velocity_obstacle import strictly_inside_cone, velocity_obstacle_choice
import pytest

R_P = 1000.0


def _scene(rng, n):
    rng_angle = rng.uniform(-np.pi, np.pi, n)
    rng_range = rng.uniform(1.2, 20.0, n) * R_P
    p = np.zeros((n, 2))
    p_T = np.stack([np.cos(rng_angle), np.sin(rng_angle)], axis=1) * rng_range[:, None]
    speed_T = rng.uniform(0.0, 250.0, n)
    h_T = rng.uniform(-np.pi, np.pi, n)
    v_T = np.stack([np.cos(h_T), np.sin(h_T)], axis=1) * speed_T[:, None]
    speed = rng.uniform(60.0, 250.0, n)
    # preferred velocity aimed roughly at the intruder, so most are inside the cone
    aim = rng_angle + rng.normal(0.0, 0.05, n)
    v_pref = np.stack([np.cos(aim), np.sin(aim)], axis=1) * speed[:, None]
    return p, p_T, v_T, v_pref, speed


def test_choice_is_outside_the_cone_and_in_the_band():
    rng = np.random.default_rng(11)
    p, p_T, v_T, v_pref, speed = _scene(rng, 4000)
    vmin, vmax = 0.7 * speed, 1.3 * speed
    v_cmd, in_cone = velocity_obstacle_choice(p, p_T, v_T, v_pref, np.full(len(p), R_P), vmin, vmax)
    assert in_cone.sum() > 500  # the test exercises the resolving branch
    s = norm2(v_cmd)
    inside = strictly_inside_cone(p_T - p, v_cmd - v_T, R_P)
    in_band = (s >= vmin * (1 - 1e-9)) & (s <= vmax * (1 + 1e-9))
    ok = ~inside & in_band
    # the only exception is the documented one: no velocity of the band is outside the cone
    ang = np.linspace(-np.pi, np.pi, 721)
    for i in np.flatnonzero(~ok):
        grid = (np.linspace(vmin[i], vmax[i], 31)[:, None, None] * np.stack([np.cos(ang), np.sin(ang)], axis=1)[None]).reshape(-1, 2)
        r = np.broadcast_to(p_T[i] - p[i], grid.shape)
        assert strictly_inside_cone(r, grid - v_T[i], R_P).all(), i
    # where v_pref was already outside the cone it is kept
    keep = ~in_cone
    np.testing.assert_allclose(v_cmd[keep], v_pref[keep])


def test_choice_is_the_nearest_feasible_velocity():
    rng = np.random.default_rng(5)
    p, p_T, v_T, v_pref, speed = _scene(rng, 300)
    vmin, vmax = 0.7 * speed, 1.3 * speed
    v_cmd, in_cone = velocity_obstacle_choice(p, p_T, v_T, v_pref, np.full(len(p), R_P), vmin, vmax)
    # dense polar grid of the speed band: no feasible grid velocity is nearer to v_pref
    ang = np.linspace(-np.pi, np.pi, 1441)
    frac = np.linspace(0.0, 1.0, 61)
    checked = 0
    for i in np.flatnonzero(in_cone):
        speeds = vmin[i] + frac * (vmax[i] - vmin[i])
        grid = (speeds[:, None, None] * np.stack([np.cos(ang), np.sin(ang)], axis=1)[None]).reshape(-1, 2)
        r = np.broadcast_to(p_T[i] - p[i], grid.shape)
        feasible = ~strictly_inside_cone(r, grid - v_T[i], R_P)
        if not feasible.any():
            continue
        best_grid = norm2(grid[feasible] - v_pref[i]).min()
        chosen = float(norm2(v_cmd[i] - v_pref[i]))
        # grid spacing: about vmax * 2 pi / 1440 around, and the radial step
        spacing = vmax[i] * 2 * np.pi / 1440 + (vmax[i] - vmin[i]) / 60
        assert chosen <= best_grid + 1e-9
        assert chosen >= best_grid - spacing
        checked += 1
    assert checked > 50


@given(st.floats(-np.pi, np.pi), st.floats(0.0, 1.0))
def test_choice_rotates_with_the_scene(angle, frac):
    rng = np.random.default_rng(2)
    p, p_T, v_T, v_pref, speed = _scene(rng, 50)
    c, s = np.cos(angle), np.sin(angle)
    R = np.array([[c, -s], [s, c]])
    vmin, vmax = 0.7 * speed, (1.0 + frac) * speed
    args = (np.full(50, R_P), vmin, vmax)
    v1, c1 = velocity_obstacle_choice(p, p_T, v_T, v_pref, *args)
    v2, c2 = velocity_obstacle_choice(p @ R.T, p_T @ R.T, v_T @ R.T, v_pref @ R.T, *args)
    np.testing.assert_array_equal(c1, c2)
    np.testing.assert_allclose(v2, v1 @ R.T, atol=1e-6 * 250)


def test_head_on_edge_choice_is_on_the_cone_boundary():
    p = np.zeros((1, 2))
    p_T = np.array([[10_000.0, 0.0]])
    v_T = np.array([[-100.0, 0.0]])
    v_pref = np.array([[100.0, 0.0]])
    v_cmd, in_cone = velocity_obstacle_choice(p, p_T, v_T, v_pref, np.array([R_P]), np.array([70.0]), np.array([130.0]))
    assert in_cone[0]
    w = v_cmd - v_T
    miss = abs(cross2(p_T - p, w)[0]) / norm2(w)[0]
    assert miss == np.float64(miss) and abs(miss - R_P) < 1e-6 * R_P
    assert dot2(v_cmd, v_pref)[0] > 0  # still flying forwards


def test_in_a_horizontal_plane_the_3d_choice_is_the_planar_one():
    from pncag.policies.velocity_obstacle import velocity_obstacle_choice, velocity_obstacle_choice_3d
    from pncag.scenarios.generator import generate_encounters

    g = generate_encounters(500, np.random.default_rng(3), "mixed", 1000.0)
    P, V, G, PT, VT = g.states()
    v_min = 0.7 * np.linalg.norm(V, axis=1)
    v_max = 1.3 * np.linalg.norm(V, axis=1)
    R = np.full(500, 1000.0)

    def lift(a):
        return np.concatenate([a, np.full((len(a), 1), 2000.0 * (a is P or a is PT))], axis=1)

    flat, in_flat = velocity_obstacle_choice(P, PT, VT, V, R, v_min, v_max)
    three, in_three = velocity_obstacle_choice_3d(lift(P), lift(PT), lift(VT) * [1, 1, 0], lift(V) * [1, 1, 0], R,
                                                  v_min, v_max)
    np.testing.assert_array_equal(in_three, in_flat)
    np.testing.assert_allclose(three[:, :2], flat, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(three[:, 2], 0.0)


@pytest.mark.slow
def test_vo_resolves_generated_3d_conflicts_around_the_cylinder():
    from pncag.policies import AircraftLimits
    from pncag.policies.velocity_obstacle import VelocityObstacle
    from pncag.scenarios.generator import generate_encounters_3d
    from pncag.model import GuidanceConfig
    from pncag.sim.loop import simulate

    g = generate_encounters_3d(120, np.random.default_rng(21), "conflicts", 1000.0, 150.0)
    P, V, G, PT, VT = g.states()
    r = simulate(VelocityObstacle(), P, V, G, (PT, VT), guidance=GuidanceConfig(half_height=150.0), limits=AircraftLimits())
    assert not r.los.any() and r.arrived.all()
