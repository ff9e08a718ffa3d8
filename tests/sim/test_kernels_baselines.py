"""The compiled baselines (pncag.sim.kernels_baselines, and MVP's decision and command in
pncag.sim.kernels_sampled) against the NumPy functions and policy they mirror, unit by unit."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pncag.core.guidance3d import CYLINDER_MARGIN, cylinder_conflict
from pncag.policies.base import AircraftLimits, PolicyContext, clip_norm, clip_speed, vertical_limits
from pncag.policies.mvp import ModifiedVoltagePotential, mvp_velocity_change_3d
from pncag.policies.potential_field import PotentialField
from pncag.policies.velocity_obstacle import velocity_obstacle_choice_3d
from pncag.sim import kernels_baselines as kb
from pncag.sim import kernels_sampled as KS
from pncag.sim.kernels3d import cylinder_conflict_within

pytestmark = pytest.mark.engine

finite = st.floats(-5e4, 5e4, allow_nan=False)
speed = st.floats(-300, 300, allow_nan=False)
vector = st.tuples(st.floats(-2e4, 2e4), st.floats(-2e4, 2e4), st.floats(-800, 800))
velocity = st.tuples(st.floats(-250, 250), st.floats(-250, 250), st.floats(-30, 30))


@settings(max_examples=60, deadline=None)
@given(finite, finite, st.floats(-600, 600), speed, speed, st.floats(-20, 20))
def test_mvp_and_the_cylinder_are_the_numpy_functions(dx, dy, dz, ux, uy, uz):
    d, u = np.array([[dx, dy, dz]]), np.array([[ux, uy, uz]])
    R, H, T = 1000.0, 300.0, 300.0
    got = kb.mvp_change(dx, dy, dz, ux, uy, uz, R, H, T)
    want = mvp_velocity_change_3d(d, u, np.array([R]), np.array([H]), T)[0]
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9)
    assert cylinder_conflict_within(dx, dy, dz, -ux, -uy, -uz, R, H, T) == bool(cylinder_conflict(d, -u, R, H, T)[0])
    c = kb.clip_speed3(ux, uy, uz, 50.0, 130.0, 1.0, 0.0, 0.0)
    np.testing.assert_allclose(c, clip_speed(u, np.array([50.0]), np.array([130.0]), np.array([[1.0, 0.0, 0.0]]))[0],
                               rtol=1e-12)


def _mvp_policy(R, H):
    policy = ModifiedVoltagePotential()
    limits = AircraftLimits.none(3.0)
    policy.reset(PolicyContext(goal=np.zeros((1, 3)), safety_radius=np.array([R]), nominal_speed=np.array([100.0]),
                               limits=limits, navigation=None, dt=0.1, half_height=np.array([H])))
    return policy


@settings(max_examples=80, deadline=None)
@given(steps=st.lists(st.tuples(vector, velocity, velocity), min_size=1, max_size=4),
       R=st.sampled_from([1219.2, 1852.0]), H=st.sampled_from([137.16, 1219.2]))
def test_the_mvp_decision_is_the_policys_step_by_step(steps, R, H):
    """Over a few decisions (the pair and the held command carried from one to the next) the kernel's
    ``decide_mvp`` resolves, and commands, what the policy does."""
    policy = _mvp_policy(R, H)
    pair, cmd = False, (0.0, 0.0, 0.0)
    for r, v, v_T in steps:
        p = np.zeros((1, 3))
        v, v_T, r = np.array([v]), np.array([v_T]), np.array([r])
        d = policy.decide(0.0, p, v, r, v_T, np.array([True]))
        w = v[0] - v_T[0]
        pair, *cmd = KS.decide_mvp(*r[0], *w, *v[0], R, H, 300.0, pair, *cmd)
        assert pair == bool(d.resolving[0])
        if pair:
            np.testing.assert_allclose(cmd, d.velocity[0], rtol=1e-12, atol=1e-9)


@settings(max_examples=60, deadline=None)
@given(v=velocity, c=velocity, a_lim=st.floats(0.5, 20.0), vz_lim=st.sampled_from([math.inf, 5.0]),
       tau=st.floats(0.5, 5.0))
def test_a_velocity_command_is_flown_as_the_loop_flies_it(v, c, a_lim, vz_lim, tau):
    v, c = np.array([v]), np.array([c])
    limits = AircraftLimits(accel_limit=a_lim, min_speed_ratio=0.0, max_speed_ratio=math.inf,
                            vertical_speed_limit=vz_lim, vertical_accel_limit=2.0 if vz_lim < math.inf else math.inf,
                            tracking_time_constant=tau)
    want = vertical_limits(v, clip_norm((c - v) / tau, a_lim), limits)[0]
    got = KS.velocity_accel(*v[0], *c[0], tau, a_lim, limits.vertical_speed_limit, limits.vertical_accel_limit)
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)


near = st.tuples(st.floats(-6e3, 6e3), st.floats(-6e3, 6e3), st.floats(-400, 400))


@settings(max_examples=300, deadline=None)
@given(r=st.one_of(vector, near), v_T=velocity, v_pref=velocity, H=st.sampled_from([137.16, None]),
       band=st.sampled_from([(0.0, math.inf), (60.0, 160.0)]))
def test_the_velocity_obstacle_is_the_numpy_choice(r, v_T, v_pref, H, band):
    """Every branch of the choice: the preferred velocity, an edge point, a band crossing, the fallback to
    the nearer projection, and inside the volume straight away (``near`` draws many inside it)."""
    R = 1219.2
    v_min, v_max = band
    want, cone = velocity_obstacle_choice_3d(np.zeros((1, 3)), np.array([r]), np.array([v_T]), np.array([v_pref]),
                                             np.array([R]), np.array([v_min]), np.array([v_max]),
                                             None if H is None else np.array([H]))
    k = 1.0 if H is None else CYLINDER_MARGIN
    in_cone, *got = kb.vo_choice3(*r, *v_T, *v_pref, R, R if H is None else H, k, v_min, v_max)
    assert in_cone == bool(cone[0])
    np.testing.assert_allclose(got, want[0], rtol=1e-9, atol=1e-9)
    # the test alone, without the choice (the engine's first action, pncag.sim.sampled.simulate_sampled_methods)
    assert kb.vo_in_cone3(*r, *v_T, *v_pref, R, R if H is None else H, k) == bool(cone[0])


@settings(max_examples=200, deadline=None)
@given(r=st.one_of(vector, near), H=st.sampled_from([137.16, None]), a_lim=st.floats(0.5, 20.0))
def test_the_repulsion_is_the_potential_fields(r, H, a_lim):
    R = 1219.2
    policy = PotentialField()
    policy.reset(PolicyContext(goal=np.zeros((1, 3)), safety_radius=np.array([R]), nominal_speed=np.array([100.0]),
                               limits=AircraftLimits.none(np.array([a_lim])), navigation=None, dt=0.1,
                               half_height=None if H is None else np.array([H])))
    want = policy.repulsion(np.zeros((1, 3)), np.array([r]))[0]
    rho_0, eta = KS.apf_gain(R, a_lim, 5.0)
    np.testing.assert_allclose([rho_0, eta], [policy.rho_0[0], policy.eta[0]], rtol=1e-12)
    k = 1.0 if H is None else CYLINDER_MARGIN
    got = kb.apf_repulsion(*r, R, R if H is None else H, k, rho_0, eta, a_lim)
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-12)
