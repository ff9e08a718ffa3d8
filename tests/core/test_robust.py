"""The robust PNCAG's terms (pncag.core.robust, docs/theory-robust.md): by hand, their invariants, their
compiled mirrors, and what each keeps of the paper's law with exact states and an intruder at constant
velocity."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from pncag.core.errors import InputError
from pncag.core.geometry import in_obstacle_cone
from pncag.core.guidance import pncag_command
from pncag.core.geometry import cross2
from pncag.core.guidance3d import (cross3, dot3, in_obstacle_cone3, norm3, pncag_command3, vertical_deficit,
                                   vertical_sense)
from pncag.core.robust import (effective_nav_constant, reachable_sense, released_normal, released_side,
                               robust_command, robust_command3, yielded_side)
from pncag.metrics import LOS_TOLERANCE
from dataclasses import replace as replace_options

from pncag.model import FixedGain, GuidanceConfig, SimulationConfig
from pncag.sim import kernels3d as K3
from pncag.sim.encounter import simulate_encounters

from ..conftest import conflicts

SIM = SimulationConfig(dt=0.1, t_max=300.0)
vec2 = st.tuples(st.floats(-2e4, 2e4), st.floats(-2e4, 2e4))
vel2 = st.tuples(st.floats(-400, 400), st.floats(-400, 400))
vec3 = st.tuples(st.floats(-2e4, 2e4), st.floats(-2e4, 2e4), st.floats(-3e3, 3e3))
vel3 = st.tuples(st.floats(-400, 400), st.floats(-400, 400), st.floats(-50, 50))


def test_the_effective_constant_by_hand():
    # L = 6,000 m at 200 m/s with tau = 3 s: 1 + 6000 / 600 = 11; at L = 300 m the bound 1.5 is below N = 3
    got = effective_nav_constant(3.0, [6000.0, 300.0, 6000.0, 6000.0], [200.0, 200.0, 200.0, 0.0],
                                 [3.0, 3.0, math.inf, 3.0])
    np.testing.assert_array_equal(got, [11.0, 3.0, 3.0, 3.0])


@given(st.floats(1.05, 8.0), st.floats(0.0, 5e4), st.floats(0.5, 600.0), st.floats(0.2, 60.0))
def test_the_time_constant_is_at_most_tau_and_n_at_least_the_papers(N, L, w, tau):
    Ne = float(effective_nav_constant(N, L, w, tau))
    assert Ne >= N
    # the heading error's time constant under (1) is L / ((N - 1) |v_rel|) (pncag.core.guidance.xi_dot)
    assert L / ((Ne - 1.0) * w) <= tau * (1.0 + 1e-12)
    assert float(effective_nav_constant(N, L, w, math.inf)) == N


@settings(max_examples=300, deadline=None)
@given(vec2, vel2, st.floats(200.0, 3000.0), st.sampled_from([1.0, -1.0]), st.floats(0.5, 20.0))
def test_the_one_sided_command_is_the_laws_inside_the_cone_and_zero_outside(r, w, R, side, tau):
    r, w = np.array([r]), np.array([w])
    got = robust_command(r, w, R, 3.0, side, 0.1, 5.0, tau, True)
    two_sided = robust_command(r, w, R, 3.0, side, 0.1, 5.0, tau, False)
    inside = bool(in_obstacle_cone(r, w, R)[0])
    if inside:
        np.testing.assert_array_equal(got.accel_vec, two_sided.accel_vec)
    else:
        assert np.all(got.accel_vec == 0.0) and got.theta_dot[0] == 0.0
    # (R1) is (1) at N_e: the same command as the paper's function at that N
    L = math.sqrt(max(float(np.sum(r * r)) - R * R, 0.0))
    Ne = float(effective_nav_constant(3.0, L, float(np.hypot(*w[0])), tau))
    np.testing.assert_allclose(two_sided.accel_vec, pncag_command(r, w, R, Ne, side, 0.1, 5.0).accel_vec, rtol=1e-12,
                               atol=1e-15)


@pytest.mark.engine
@settings(max_examples=300, deadline=None)
@given(vec2, vel2, st.floats(200.0, 3000.0), st.sampled_from([1.0, -1.0]), st.floats(0.5, 20.0), st.booleans())
def test_the_planar_kernel_mirrors_the_robust_command(r, w, R, side, tau, one_sided):
    assume(math.hypot(*r) > 1.0 and math.hypot(*w) > 0.1)
    ref = robust_command(np.array([r]), np.array([w]), R, 3.0, side, 0.1, 4.0, tau, one_sided)
    ax, ay, td = K3.pncag2(*r, *w, R, 3.0, side, 0.1, 4.0, tau, one_sided)
    np.testing.assert_allclose([ax, ay], ref.accel_vec[0], rtol=1e-12, atol=1e-12)
    assert td == pytest.approx(float(ref.theta_dot[0]), rel=1e-12, abs=1e-15)
    assert K3.robust_gain(3.0, 5000.0, 250.0, tau) == float(effective_nav_constant(3.0, 5000.0, 250.0, tau))


@pytest.mark.engine
@settings(max_examples=300, deadline=None)
@given(vec3, vel3, st.sampled_from([(0.0, 0.0, -1.0), (0.0, 0.0, 1.0), (0.6, 0.0, 0.8)]), st.floats(0.5, 20.0),
       st.booleans())
def test_the_3d_kernel_mirrors_the_robust_command(r, w, latched, tau, one_sided):
    assume(math.dist(r, (0, 0, 0)) > 1.0 and math.dist(w, (0, 0, 0)) > 0.1)
    ref = robust_command3(np.array([r]), np.array([w]), 1000.0, 3.0, np.array([latched]), 0.1, 4.0, tau, one_sided)
    ax, ay, az, td = K3.pncag3(*r, *w, 1000.0, 3.0, *latched, 0.1, 4.0, tau, one_sided)
    np.testing.assert_allclose([ax, ay, az], ref.accel_vec[0], rtol=1e-12, atol=1e-12)
    assert td == pytest.approx(float(ref.theta_dot[0]), rel=1e-12, abs=1e-15)
    if one_sided and not in_obstacle_cone3(np.array([r]), np.array([w]), 1000.0)[0]:
        assert (ax, ay, az) == (0.0, 0.0, 0.0)
    else:
        paper = pncag_command3(np.array([r]), np.array([w]), 1000.0, 3.0, np.array([latched]), 0.1, 4.0)
        if not math.isfinite(tau):
            np.testing.assert_array_equal(ref.accel_vec, paper.accel_vec)


@pytest.mark.slow
@settings(max_examples=8, deadline=None)
@given(conflicts(), st.floats(2.2, 5.0))
def test_with_exact_states_the_one_sided_command_never_acts(enc, N):
    """(R2) reduces to the paper's law: with exact states and a constant-velocity intruder, (1) never takes the
    relative velocity out of the cone, so the one-sided run is the paper's, step for step."""
    paper = simulate_encounters([enc], GuidanceConfig(gain=FixedGain(N)), simulation=SIM)
    one_sided = simulate_encounters([enc], GuidanceConfig(gain=FixedGain(N), one_sided=True), simulation=SIM)
    assert paper.avoidance_entries[0] >= 1
    for name in ("min_separation", "accel_integral", "avoidance_time", "arrival_time", "theta_travel"):
        np.testing.assert_array_equal(getattr(one_sided, name), getattr(paper, name), err_msg=name)


@pytest.mark.slow
@settings(max_examples=8, deadline=None)
@given(conflicts(), st.floats(2.2, 5.0), st.floats(0.5, 10.0), st.booleans())
def test_a_bounded_time_constant_keeps_the_guarantee(enc, N, tau, one_sided):
    """(R1) keeps (10) and the tangent-length floor, so the volume is never entered; it turns earlier, so it
    changes the run (against the paper's law) wherever the conflict starts far out."""
    paper = simulate_encounters([enc], GuidanceConfig(gain=FixedGain(N)), simulation=SIM)
    robust = simulate_encounters([enc], GuidanceConfig(gain=FixedGain(N), time_constant=tau, one_sided=one_sided),
                                 simulation=SIM)
    assert robust.avoidance_entries[0] >= 1
    assert robust.min_separation[0] >= 1000.0 * (1.0 - LOS_TOLERANCE)
    assert paper.min_separation[0] >= 1000.0 * (1.0 - LOS_TOLERANCE)


def test_a_bounded_time_constant_turns_earlier_and_spends_less():
    """On a head-on conflict a minute out, (R1) puts the relative velocity on the tangent within seconds: the
    same miss for less effort (an early turn is cheaper than a late one)."""
    from pncag.model import Encounter

    enc = Encounter(ownship_position=(0.0, 0.0), ownship_velocity=(150.0, 0.0), goal=(30000.0, 0.0),
                    obstacle_position=(18000.0, 300.0), obstacle_velocity=(-150.0, 0.0))
    paper = simulate_encounters([enc], GuidanceConfig(), simulation=SIM)
    robust = simulate_encounters([enc], GuidanceConfig(time_constant=3.0), simulation=SIM)
    assert robust.accel_integral[0] < 0.9 * paper.accel_integral[0]
    assert robust.min_separation[0] == pytest.approx(1000.0, rel=1e-3)


def test_the_side_is_released_by_hand():
    # r = (1000, 0), v_rel = (100, 10): cross2 = 10,000, so v_rel is on the side +1, with a miss of
    # 10,000 / |v_rel| = 99.50 m
    r, w = np.array([[1000.0, 0.0]] * 4), np.array([[100.0, 10.0]] * 4)
    got = released_side(r, w, np.array([-1.0, -1.0, 1.0, -1.0]), np.array([50.0, 100.0, 50.0, math.inf]))
    np.testing.assert_array_equal(got, [1.0, -1.0, 1.0, -1.0])
    # in 3-D: the same geometry in the plane z = 0 (r x v_rel = 10,000 z); a latched normal -z is released
    # to +z, one on its side is kept
    r3, w3 = np.array([[1000.0, 0.0, 0.0]] * 3), np.array([[100.0, 10.0, 0.0]] * 3)
    latched = np.array([[0.0, 0.0, -1.0], [0.0, 0.0, -1.0], [0.0, 0.6, 0.8]])
    got3 = released_normal(r3, w3, latched, np.array([50.0, 100.0, 0.0]))
    np.testing.assert_array_equal(got3, [[0.0, 0.0, 1.0], [0.0, 0.0, -1.0], [0.0, 0.6, 0.8]])


def _rotate(x, angle):
    c, s = math.cos(angle), math.sin(angle)
    rest = [x[..., 2]] if x.shape[-1] == 3 else []
    return np.stack([c * x[..., 0] - s * x[..., 1], s * x[..., 0] + c * x[..., 1], *rest], axis=-1)


@settings(max_examples=300, deadline=None)
@given(vec3, vel3, st.sampled_from([(0.0, 0.0, -1.0), (0.0, 0.0, 1.0), (0.6, 0.0, 0.8)]), st.floats(0.0, 2e3),
       st.floats(-math.pi, math.pi))
def test_the_release_turns_with_the_scene_and_a_mirror_swaps_the_side(r, w, latched, release, angle):
    """(R3) is frame-free: rotating the scene about the vertical rotates the normal it returns, and a mirror
    (y -> -y) mirrors it (a normal is a pseudovector: its x and z flip); in the plane the mirror swaps the
    side."""
    r, w, latched = np.array([r]), np.array([w]), np.array([latched])
    assume(float(norm3(cross3(r, w))[0]) > 1e-3 * float(norm3(r)[0] * norm3(w)[0]) + 1e-9)
    for miss in (float(norm3(cross3(r, w))[0] / norm3(w)[0]), abs(float(cross2(r[:, :2], w[:, :2])[0])) / max(
            float(np.hypot(*w[0, :2])), 1e-300)):
        assume(abs(miss - release) > 1e-9 * (miss + release) + 1e-9)  # not on the threshold itself
    c = cross3(r, w)
    assume(abs(float(dot3(c, latched)[0])) > 1e-9 * float(norm3(c)[0]))  # nor on the side's boundary
    got = released_normal(r, w, latched, release)
    np.testing.assert_allclose(released_normal(_rotate(r, angle), _rotate(w, angle), _rotate(latched, angle), release),
                               _rotate(got, angle), atol=1e-9)
    flip, pseudo = np.array([1.0, -1.0, 1.0]), np.array([-1.0, 1.0, -1.0])
    np.testing.assert_allclose(released_normal(r * flip, w * flip, latched * pseudo, release), got * pseudo, atol=1e-12)
    r2, w2 = r[:, :2], w[:, :2]
    off_the_line = abs(float(cross2(r2, w2)[0])) > 1e-6 * float(np.hypot(*r2[0]) * np.hypot(*w2[0])) + 1e-9
    for side in (1.0, -1.0):
        planar = released_side(r2, w2, side, release)
        np.testing.assert_array_equal(released_side(r2 * flip[:2], w2 * flip[:2], -side, release), -planar)
        if off_the_line:  # v_rel along r: the side a rotation's rounding gives it is either
            np.testing.assert_array_equal(released_side(_rotate(r2, angle), _rotate(w2, angle), side, release), planar)


@pytest.mark.engine
@settings(max_examples=300, deadline=None)
@given(vec3, vel3, st.sampled_from([(0.0, 0.0, -1.0), (0.0, 0.0, 1.0), (0.6, 0.0, 0.8)]), st.floats(0.0, 3e3),
       st.sampled_from([1.0, -1.0]))
def test_the_kernels_mirror_the_release(r, w, latched, release, side):
    ref = released_normal(np.array([r]), np.array([w]), np.array([latched]), release)[0]
    np.testing.assert_allclose(K3.released_normal(*r, *w, *latched, release), ref, rtol=1e-15, atol=0.0)
    assert K3.released_side(r[0], r[1], w[0], w[1], side, release) == float(
        released_side(np.array([r[:2]]), np.array([w[:2]]), side, release)[0])


@pytest.mark.slow
@settings(max_examples=8, deadline=None)
@given(conflicts(), st.floats(2.2, 5.0), st.booleans())
def test_with_exact_states_the_side_is_never_released(enc, N, robust):
    """(R3) reduces to the paper's law: with exact states and a constant-velocity intruder, xi keeps its sign
    under (1) ((10)), so the relative velocity never reaches the other side of the line of sight, and a
    release at any miss (rho = 0) leaves the run as it is, step for step."""
    terms = dict(time_constant=3.0, one_sided=True) if robust else {}
    paper = simulate_encounters([enc], GuidanceConfig(gain=FixedGain(N), **terms), simulation=SIM)
    released = simulate_encounters([enc], GuidanceConfig(gain=FixedGain(N), side_release=0.0, **terms), simulation=SIM)
    assert paper.avoidance_entries[0] >= 1
    for name in ("min_separation", "accel_integral", "avoidance_time", "arrival_time", "theta_travel"):
        np.testing.assert_array_equal(getattr(released, name), getattr(paper, name), err_msg=name)


@pytest.mark.slow
@settings(max_examples=8, deadline=None)
@given(conflicts(), st.floats(2.2, 5.0), st.floats(1.0, 1.5), st.booleans())
def test_a_larger_volume_is_the_laws_around_it_and_keeps_the_guarantee_there(enc, N, f, robust):
    """(R4) is the law flown for the volume scaled by f: the run equals the one given the radius f R_P
    itself, step for step, so the paper's guarantee holds on the larger volume (never entered), while the
    result keeps R_P, the volume the metrics judge."""
    terms = dict(time_constant=3.0, one_sided=True, side_release=0.1) if robust else {}
    given_radius = simulate_encounters([enc], GuidanceConfig(safety_radius=f * 1000.0, gain=FixedGain(N), **terms),
                                       simulation=SIM)
    larger = simulate_encounters([enc], GuidanceConfig(gain=FixedGain(N), resolution_margin=f, **terms),
                                 simulation=SIM)
    assert larger.avoidance_entries[0] >= 1
    for name in ("min_separation", "accel_integral", "avoidance_time", "arrival_time", "theta_travel"):
        np.testing.assert_array_equal(getattr(larger, name), getattr(given_radius, name), err_msg=name)
    assert larger.min_separation[0] >= f * 1000.0 * (1.0 - LOS_TOLERANCE)
    assert np.all(larger.safety_radius == 1000.0) and np.all(given_radius.safety_radius == f * 1000.0)


def test_a_larger_volume_avoids_a_near_miss_the_papers_law_leaves():
    """A head-on pass 1,030 m abeam is no conflict of R_P = 1000 m, so the paper's law never acts; at
    f = 1.05 the law's radius is 1,050 m, and it turns until the miss is 1,050 m."""
    from pncag.model import Encounter

    enc = Encounter(ownship_position=(0.0, 0.0), ownship_velocity=(150.0, 0.0), goal=(30000.0, 0.0),
                    obstacle_position=(12000.0, 1030.0), obstacle_velocity=(-150.0, 0.0))
    paper = simulate_encounters([enc], GuidanceConfig(), simulation=SIM)
    larger = simulate_encounters([enc], GuidanceConfig(resolution_margin=1.05), simulation=SIM)
    assert paper.avoidance_entries[0] == 0 and paper.min_separation[0] == pytest.approx(1030.0, abs=1.0)
    assert larger.avoidance_entries[0] == 1
    assert larger.min_separation[0] == pytest.approx(1050.0, rel=2e-3)


@pytest.mark.slow
@settings(max_examples=8, deadline=None)
@given(conflicts(), st.floats(2.2, 5.0), st.booleans())
def test_with_one_intruder_the_choice_of_r5_and_r6_is_the_laws(enc, N, robust):
    """(R5) and (R6) act only in the choice among several intruders: flown in the several-intruder form with
    one intruder (an (M, 1, 2) scene, the form every multi-aircraft simulator uses), the graze, the reachable
    side and the union's velocity at a fallback leave the run as it is, step for step, with or without the
    other terms (one intruder has no other cone, so its choice is never a fallback)."""
    from pncag.policies import AircraftLimits
    from pncag.policies.pncag_law import PNCAGPolicy
    from pncag.sim.loop import simulate

    terms = dict(time_constant=3.0, one_sided=True, side_release=0.1, resolution_margin=1.05) if robust else {}
    scene = (np.array(enc.ownship_position)[None], np.array(enc.ownship_velocity)[None], np.array(enc.goal)[None],
             (np.array(enc.obstacle_position)[None, None], np.array(enc.obstacle_velocity)[None, None]))
    runs = [simulate(PNCAGPolicy(FixedGain(N), **terms, **r5), *scene, GuidanceConfig(), limits=AircraftLimits(),
                     simulation=SIM)
            for r5 in ({}, dict(graze_tolerance=0.5, reachable_side=True, union_fallback=True))]
    assert runs[0].avoidance_entries[0] >= 1
    for name in ("min_separation", "accel_integral", "avoidance_time", "arrival_time", "theta_travel"):
        np.testing.assert_array_equal(getattr(runs[1], name), getattr(runs[0], name), err_msg=name)


def test_the_yield_by_hand():
    # v_rel = (0, 100) and a target accelerating at (1, 0): the target's own change of v_rel is -a_T, which
    # rotates v_rel at cross2(v_rel, -a_T) / |v_rel|^2 = 100 / 10,000 = +0.01 rad/s (counter-clockwise)
    w, a = np.array([[0.0, 100.0]] * 6), np.array([[1.0, 0.0]] * 5 + [[math.nan, math.nan]])
    side = np.array([-1.0, 1.0, -1.0, -1.0, -1.0, -1.0])
    nearer = np.array([False, False, True, False, False, False])
    rate = np.array([0.003, 0.003, 0.003, 0.02, math.inf, 0.003])
    got_side, got_nearer = yielded_side(w, a, side, nearer, rate)
    # a far side against the rotation yields; one with it, a nearer side, a faster threshold, inf and an
    # unknown acceleration do not
    np.testing.assert_array_equal(got_side, [1.0, 1.0, -1.0, -1.0, -1.0, -1.0])
    np.testing.assert_array_equal(got_nearer, [True, False, True, False, False, False])
    # v_rel = 0: no rotation to yield to
    assert yielded_side(np.zeros((1, 2)), np.ones((1, 2)), np.array([1.0]), np.array([False]), 0.0)[0][0] == 1.0


@settings(max_examples=300, deadline=None)
@given(vel2, st.tuples(st.floats(-20, 20), st.floats(-20, 20)), st.sampled_from([1.0, -1.0]), st.booleans(),
       st.floats(0.0, 0.1), st.floats(-math.pi, math.pi))
def test_the_yield_turns_with_the_scene_and_a_mirror_swaps_the_side(w, a, side, nearer, rate, angle):
    """(R7) is frame-free: a rotation of the scene leaves it as it is, and a mirror (y -> -y) swaps the
    side it is given and the side it returns."""
    w, a = np.array([w]), np.array([a])
    w2 = float(np.sum(w * w))
    assume(w2 > 1.0)
    turn = float(cross2(w, -a)[0]) / w2
    assume(abs(abs(turn) - rate) > 1e-9)  # not on the threshold itself
    got = yielded_side(w, a, side, nearer, rate)
    rotated = yielded_side(_rotate(w, angle), _rotate(a, angle), side, nearer, rate)
    flip = np.array([1.0, -1.0])
    mirrored = yielded_side(w * flip, a * flip, -side, nearer, rate)
    for x, y in ((rotated, got), ((-mirrored[0], mirrored[1]), got)):
        np.testing.assert_array_equal(x[0], y[0])
        np.testing.assert_array_equal(x[1], y[1])


def test_the_reachable_sense_by_hand():
    """(R8) on a head-on at 200 m/s closing from 10 km, the circle of 1 km entered at 45 s and left at 55 s,
    the intruder 100 m below and climbing 1 m/s faster than the ownship's 7 m/s (``v_rel,z = -1``). Above,
    the relative altitude ``z = -100 + t`` must be at most -100 m: a change of +1 m/s at either end. Below
    (at least +100 m): -155 / 45 = -3.444 m/s at the entry. The smaller change is the climb; PN at N = 3
    makes 1.5 times it, ending at 8.5 m/s, past a limit of 7.62 m/s, while the descent ends at
    7 - 1.5 * 3.444 = 1.83 m/s."""
    r, w = np.array([[10000.0, 0.0, -100.0]]), np.array([[200.0, 0.0, -1.0]])
    up, t_in = vertical_deficit(r, w, 1000.0, 100.0, 1.0)
    down, _ = vertical_deficit(r, w, 1000.0, 100.0, -1.0)
    assert (up[0], down[0], t_in[0]) == pytest.approx((1.0, -155.0 / 45.0, 45.0), rel=1e-12)
    assert vertical_sense(r, w, 1000.0, 100.0)[0] == 1.0

    def sense(limit, N=3.0, v_z=7.0):
        return reachable_sense(r, w, 1000.0, 100.0, np.array([v_z]), limit, np.array([N]))[0]

    assert sense(math.inf) == 1.0  # no limit: the smaller change
    assert sense(7.62) == -1.0  # the climb ends past the limit, the descent within it
    assert sense(8.6) == 1.0  # both within it
    assert sense(8.6, N=2.0) == -1.0  # at N = 2 PN makes twice the change: the climb ends at 9 m/s
    # both past the limit: the one past it by less (the climb by 8.5 - 2 = 6.5 m/s, the descent by
    # |7 - 5.17| - 2 = -0.17, within)
    assert sense(2.0) == -1.0
    # an ownship descending at 20 m/s: both end past 5 m/s, the climb (|-18.5|) by less than the descent
    assert sense(5.0, v_z=-20.0) == 1.0


#: a vertical conflict: the horizontal path crosses the circle of 1 km (a miss of at most 0.9 of it) from
#: 3 to 20 km, at any bearing, with a relative altitude and vertical speed of either sign
vertical_conflicts = st.builds(
    lambda rng, bearing, speed, miss, r_z, w_z: (
        (rng * math.cos(bearing), rng * math.sin(bearing), r_z),
        (speed * math.cos(bearing + math.asin(miss * 1000.0 / rng)),
         speed * math.sin(bearing + math.asin(miss * 1000.0 / rng)), w_z)),
    st.floats(3000.0, 2e4), st.floats(-math.pi, math.pi), st.floats(50.0, 400.0), st.floats(-0.9, 0.9),
    st.floats(-500.0, 500.0), st.floats(-20.0, 20.0))


@settings(max_examples=300, deadline=None)
@given(vertical_conflicts, st.floats(-15.0, 15.0), st.floats(1.0, 20.0), st.floats(1.2, 6.0),
       st.floats(-math.pi, math.pi))
def test_the_reachable_sense_turns_with_the_scene_and_a_mirror_swaps_it(rw, v_z, limit, N, angle):
    """(R8) is frame-free: a rotation about the vertical leaves the sense as it is, and a mirror in the
    horizontal plane (z -> -z) swaps it (away from ties); with no limit it is the sense without (R8); and
    the sense it takes ends within the limit wherever one does."""
    r, w = rw
    r, w = np.array([r]), np.array([w])
    args = (1000.0, 150.0)
    up, _ = vertical_deficit(r, w, *args, 1.0)
    down, _ = vertical_deficit(r, w, *args, -1.0)
    f = N / (N - 1.0)
    over_up, over_down = max(abs(v_z + f * up[0]) - limit, 0.0), max(abs(v_z + f * down[0]) - limit, 0.0)
    assume(abs(abs(up[0]) - abs(down[0])) > 1e-9 and (over_up == over_down or abs(over_up - over_down) > 1e-9))
    got = reachable_sense(r, w, *args, np.array([v_z]), limit, np.array([N]))[0]
    turn = np.array([[math.cos(angle), -math.sin(angle), 0.0], [math.sin(angle), math.cos(angle), 0.0],
                     [0.0, 0.0, 1.0]])
    assert reachable_sense(r @ turn.T, w @ turn.T, *args, np.array([v_z]), limit, np.array([N]))[0] == got
    flip = np.array([1.0, 1.0, -1.0])
    assert reachable_sense(r * flip, w * flip, *args, np.array([-v_z]), limit, np.array([N]))[0] == -got
    assert reachable_sense(r, w, *args, np.array([v_z]), math.inf, np.array([N]))[0] == vertical_sense(r, w, *args)[0]
    if min(over_up, over_down) == 0.0:
        assert (over_up if got > 0 else over_down) == 0.0


@pytest.mark.engine
@settings(max_examples=300, deadline=None)
@given(vertical_conflicts, st.floats(-15.0, 15.0), st.floats(1.0, 20.0), st.floats(1.2, 6.0))
def test_the_kernel_mirrors_the_reachable_sense(rw, v_z, limit, N):
    r, w = rw
    want = reachable_sense(np.array([r]), np.array([w]), 1000.0, 150.0, np.array([v_z]), limit, np.array([N]),
                           N * 0.1)[0]
    assert K3.reachable_sense(*r, *w, 1000.0, 150.0, N * 0.1, v_z, limit, N) == want


def _vertical_runs(limits, senses=(True, False), n=100, seed=11):
    from pncag.policies.pncag_law import PNCAGPolicy
    from pncag.scenarios.generator import generate_encounters_3d
    from pncag.sim.loop import simulate

    e = generate_encounters_3d(n, np.random.default_rng(seed), "conflicts", 1000.0, 137.16)
    g = GuidanceConfig(half_height=137.16)
    p, v, goal, p_T, v_T = e.states()
    return e, [simulate(PNCAGPolicy(plane="vertical", reachable_sense=s), p, v, goal, (p_T, v_T), g, limits=limits,
                        simulation=SimulationConfig(dt=0.1, t_max=400.0)) for s in senses]


@pytest.mark.slow
def test_the_reachable_sense_keeps_the_cylinder_clear_under_a_transports_limits():
    """Under a transport's vertical limits (7.62 m/s, 0.25 g) the vertical law without (R8) enters the cylinder
    where the sense that needs the smaller change takes the ownship past 7.62 m/s; with (R8) none does."""
    from pncag.policies import AircraftLimits

    e, (reach, smaller) = _vertical_runs(AircraftLimits.transport())
    assert smaller.cylinder_los.sum() >= 10
    assert reach.cylinder_los.sum() == 0 and reach.cylinder_nmac.sum() == 0


@pytest.mark.slow
def test_without_a_vertical_limit_the_reachable_sense_changes_nothing():
    """With no vertical limit (R8) takes the sense that needs the smaller change: the runs are equal."""
    from pncag.policies import AircraftLimits

    _, (reach, smaller) = _vertical_runs(AircraftLimits(), n=60)
    assert reach.avoidance_entries.sum() >= 60
    for name in ("min_separation", "vertical_separation_at_min", "accel_integral", "avoidance_time", "arrival_time"):
        np.testing.assert_array_equal(getattr(reach, name), getattr(smaller, name), err_msg=name)


@pytest.mark.slow
def test_the_vertical_limits_example_prints_its_table_and_draws_its_figure(capsys, tmp_path):
    """examples/vertical_limits.py, the docs' command for (R8)'s table and figure, on eight conflicts: the
    paper's law and the method without (R8) enter the cylinder twice, once from a climb or descent past the
    transport's limit and once from within it; pncag-robust does not, and the figure is drawn."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "examples" / "vertical_limits.py"
    spec = importlib.util.spec_from_file_location("vertical_limits", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    figure = tmp_path / "r8.png"
    module.main(["--n", "8", "--seed", "7", "--figure", str(figure)])
    rows = [line.split(" | ") for line in capsys.readouterr().out.splitlines()[2:]]
    assert [r[0] for r in rows] == ["| pncag", "| pncag-robust without (R8)", "| pncag-robust"]
    assert [r[1:3] for r in rows] == [["2 of 8", "1"], ["2 of 8", "1"], ["0 of 8", "0"]]
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and figure.stat().st_size > 20_000
    with pytest.raises(SystemExit):
        module.main(["--n", "0"])


@pytest.mark.slow
def test_against_intruders_at_constant_velocity_the_yield_never_acts():
    """(R7) reads the target's acceleration: against intruders at constant velocity it is zero, and the
    method flies the same as without (R7), step for step (one ownship against three intruders)."""
    from pncag.policies import AircraftLimits
    from pncag.policies.registry import resolve
    from pncag.scenarios.geometries import k_intruder_encounters
    from pncag.sim.loop import simulate

    p, v, goal, pT, vT = k_intruder_encounters(12, 3, 11)
    entry = resolve("pncag-robust")
    runs = [simulate(entry.make(replace_options(entry.options(), yield_rate=rate)), p, v, goal, (pT, vT),
                     GuidanceConfig(), limits=AircraftLimits(), simulation=SIM)
            for rate in (0.003, 0.0, math.inf)]
    assert np.all(runs[0].avoidance_entries >= 1)
    for run in runs[1:]:
        for name in ("min_separation", "accel_integral", "avoidance_time", "arrival_time"):
            np.testing.assert_array_equal(getattr(run, name), getattr(runs[0], name), err_msg=name)


@pytest.mark.slow
def test_a_far_side_that_yields_ends_the_opposite_senses_of_a_head_on():
    """In ``head-on-crossing`` (every aircraft avoiding) the two head-on aircraft turn their relative velocity
    in opposite senses, one of them on a far side; with (R7) that side yields, and the three aircraft spend
    less than a fifth of the effort, lose no separation and arrive sooner."""
    from pncag.policies import AircraftLimits
    from pncag.policies.registry import resolve
    from pncag.scenarios.geometries import head_on_crossing
    from pncag.sim.loop import simulate

    sc = head_on_crossing()
    entry = resolve("pncag-robust")
    runs = {rate: simulate(entry.make(replace_options(entry.options(), yield_rate=rate)), sc.position, sc.velocity,
                           sc.goal, sc.intruders, GuidanceConfig(), limits=AircraftLimits(),
                           simulation=SimulationConfig(dt=0.1, t_max=600.0))
            for rate in (0.003, math.inf)}
    yielded, latched = runs[0.003], runs[math.inf]
    assert yielded.accel_integral.sum() < 0.2 * latched.accel_integral.sum()
    assert yielded.min_separation.min() >= 1000.0 - LOS_TOLERANCE
    assert np.all(yielded.arrived) and yielded.arrival_time.max() < latched.arrival_time.max() - 60.0


@pytest.mark.parametrize("kw, message", [
    (dict(yield_rate=-0.01), "yield_rate: expected a rate omega_y >= 0 rad/s (inf for the paper's law), found -0.01"),
    (dict(yield_rate="fast"), "yield_rate: expected a rate omega_y >= 0 rad/s"),
    (dict(graze_tolerance=-0.01), "graze_tolerance: expected a fraction in [0, 0.5] of the law's radius, found -0.01"),
    (dict(graze_tolerance=0.6), "graze_tolerance: expected a fraction in [0, 0.5] of the law's radius, found 0.6"),
    (dict(graze_tolerance="tiny"), "graze_tolerance: expected a fraction in [0, 0.5] of the law's radius, found 'tiny'"),
    (dict(reachable_side="yes"), "reachable_side: expected True or False, found 'yes'"),
    (dict(union_fallback=1), "union_fallback: expected True or False, found 1"),
    (dict(reachable_sense="yes"), "reachable_sense: expected True or False, found 'yes'"),
    (dict(resolution_margin=0.95), "resolution_margin: expected a factor in [1, 2], found 0.95"),
    (dict(resolution_margin=2.5), "resolution_margin: expected a factor in [1, 2], found 2.5"),
    (dict(resolution_margin="wide"), "resolution_margin: expected a factor in [1, 2], found 'wide'"),
    (dict(side_release=-0.1), "side_release: expected a fraction rho >= 0 of the law's radius (inf for the paper's "
                              "law), found -0.1"),
    (dict(side_release="half"), "side_release: expected a fraction rho >= 0 of the law's radius"),
    (dict(time_constant=0.0), "time_constant: expected a time tau > 0 s (inf for the paper's law), found 0"),
    (dict(time_constant=-2.0), "time_constant: expected a time tau > 0 s"),
    (dict(one_sided="yes"), "one_sided: expected True or False, found 'yes'"),
])
def test_bad_robust_options_are_named(kw, message):
    with pytest.raises(InputError, match=re.escape(message)):
        GuidanceConfig(**kw)
