"""The closed loop with several intruders per ownship: one intruder gives the single-intruder numbers, an
absent slot changes nothing, a batch of scenes is each scene alone, and the multi-intruder choice keeps
the chosen velocity out of the other cones."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pncag.core.guidance3d import ProtectionVolume, avoidance_direction3, avoidance_normal, to_sphere
from pncag.core.geometry import avoidance_direction, avoidance_side
from pncag.core.multi import choose_avoidance, penetration, time_to_circle
from pncag.model import GuidanceConfig, SimulationConfig
from pncag.policies import AircraftLimits, make_policy
from pncag.policies.pncag_law import PNCAGPolicy
from pncag.policies.velocity_obstacle import strictly_inside_cone, velocity_obstacle_choice_multi
from pncag.scenarios.geometries import combine, converging, head_on_crossing, k_intruder_encounters
from pncag.sim.loop import simulate

SIM = SimulationConfig(dt=0.1, t_max=200)
FIELDS = ("min_separation", "accel_integral", "arrival_time", "avoidance_time", "max_cross_track")


def _encounters(D, M=8, seed=4):
    rng = np.random.default_rng(seed)
    p = np.zeros((M, D))
    v = np.zeros((M, D))
    v[:, 1] = 100.0
    goal = np.zeros((M, D))
    goal[:, 1] = 15000.0
    pT = rng.uniform(-6000, 6000, (M, D))
    pT[:, 1] += 8000
    if D == 3:
        pT[:, 2] = rng.uniform(-200, 200, M)
    aim = np.zeros(D)
    aim[1] = 8000.0
    vT = (aim - pT) / 80.0
    return p, v, goal, pT, vT


def _same(a, b):
    for f in FIELDS:
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f), err_msg=f)


CASES = [("pncag", 2, {}), ("pncag", 3, {}), ("pncag-horizontal", 3, {"half_height": 150.0}), ("mvp", 2, {}),
         ("mvp", 3, {"half_height": 150.0}), ("vo", 2, {}), ("vo", 3, {"half_height": 150.0}), ("apf", 2, {}),
         ("orca", 2, {}), ("none", 2, {})]


def _policy(name):
    return PNCAGPolicy(plane="horizontal") if name == "pncag-horizontal" else make_policy(name)


@pytest.mark.slow
@pytest.mark.parametrize("name, D, extra", CASES, ids=[f"{c[0]}-{c[1]}d" for c in CASES])
def test_one_intruder_in_a_slot_and_an_absent_one_give_the_single_numbers(name, D, extra):
    p, v, goal, pT, vT = _encounters(D)
    kw = dict(guidance=GuidanceConfig(**extra), limits=AircraftLimits(), simulation=SIM)
    single = simulate(_policy(name), p, v, goal, (pT, vT), **kw)
    one = simulate(_policy(name), p, v, goal, (pT[:, None], vT[:, None]), **kw)
    nan = np.full_like(pT, np.nan)
    padded = simulate(_policy(name), p, v, goal, (np.stack([pT, nan], 1), np.stack([vT, nan], 1)), **kw)
    assert single.avoidance_entries.sum() > 0 or name == "none"
    _same(single, one)
    _same(single, padded)
    assert one.pair_min_separation.shape == (len(p), 1)
    np.testing.assert_array_equal(one.pair_min_separation[:, 0], single.min_separation)
    assert np.all(np.isinf(padded.pair_min_separation[:, 1]))


@pytest.mark.slow
@pytest.mark.parametrize("name", ["pncag", "pncag-nearer", "mvp"])
def test_a_batch_of_scenes_is_each_scene_alone(name):
    scenes = [converging(3), head_on_crossing(), converging(4)]
    both = combine(scenes)
    sim = SimulationConfig(dt=0.1, t_max=250)
    together = simulate(make_policy(name), both.position, both.velocity, both.goal, both.intruders, simulation=sim)
    start = 0
    for s in scenes:
        alone = simulate(make_policy(name), s.position, s.velocity, s.goal, s.intruders, simulation=sim)
        rows = slice(start, start + len(s))
        for f in FIELDS:
            np.testing.assert_allclose(getattr(together, f)[rows], getattr(alone, f), rtol=1e-12, atol=1e-9, err_msg=f)
        start += len(s)


@pytest.mark.slow
def test_rotating_a_k_intruder_encounter_changes_nothing():
    p, v, goal, pT, vT = k_intruder_encounters(12, 3, 8)
    a = 0.7
    Rm = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    base = simulate(make_policy("pncag"), p, v, goal, (pT, vT), simulation=SIM)
    rot = simulate(make_policy("pncag"), p @ Rm.T, v @ Rm.T, goal @ Rm.T, (pT @ Rm.T, vT @ Rm.T), simulation=SIM)
    np.testing.assert_allclose(rot.min_separation, base.min_separation, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(rot.accel_integral, base.accel_integral, rtol=1e-6, atol=1e-6)
    assert base.multi_fallbacks is not None and base.avoidance_entries.min() >= 1


vec = st.floats(-2e4, 2e4, allow_nan=False)
vel = st.floats(-250, 250, allow_nan=False)


@settings(max_examples=80, deadline=None)
@given(st.lists(st.tuples(vec, vec, vec, vel, vel, vel), min_size=2, max_size=5), vel, vel, vel,
       st.sampled_from([2, 3]), st.sampled_from([0.0, 0.05]), st.sampled_from([None, 9.80665, 1.0]))
def test_a_clear_side_keeps_the_chosen_velocity_out_of_every_other_cone(intruders, vx, vy, vz, D, graze, accel):
    """Also with (R5): a side that is not the fallback clears every other cone, and a far side taken under
    an acceleration limit is one the law turns onto before the target's circle."""
    arr = np.array(intruders)
    r = arr[None, :, :D]
    vT = arr[None, :, 3:3 + D]
    v = np.array([[vx, vy, vz][:D]])
    R = 1500.0
    c = choose_avoidance(r, v, vT, R, graze=graze, accel_limit=accel)
    if c.index[0] < 0:
        return
    j = int(c.index[0])
    w = v - vT[:, j]
    if D == 2:
        u = avoidance_direction(r[:, j], R, c.side)
        far = c.side[0] != avoidance_side(r[:, j], w)[0]
    else:
        u = avoidance_direction3(r[:, j], R, c.side[:, None] * avoidance_normal(r[:, j], w))
        far = c.side[0] < 0
    target = vT[:, j] + np.linalg.norm(w, axis=1)[:, None] * u
    d = penetration(r, target[:, None] - vT, R)[0]
    others = np.delete(d, j)
    if not c.fallback[0]:
        assert np.all(others <= 1e-6)
        assert c.worst[0] == 0.0
    else:
        assert c.worst[0] == pytest.approx(others.max(), rel=1e-9, abs=1e-9)
    if accel is not None and far:
        speed = np.linalg.norm(w[0])
        turn = math.acos(min(max(float(np.dot(w[0], u[0])) / speed, -1.0), 1.0)) * speed / accel
        assert turn <= time_to_circle(r[0, j], w[0], R) + 1e-9


def test_the_3d_choice_flies_the_single_laws_plane_with_one_intruder():
    r = np.array([[[5000.0, 8000.0, 300.0]]])
    vT = np.array([[[-125.0, -100.0, -5.5]]])  # v - r / 40: straight at the ownship
    v = np.array([[0.0, 100.0, 2.0]])
    vol = ProtectionVolume(1000.0, 150.0)
    c = choose_avoidance(to_sphere(r, vol), to_sphere(v, vol), to_sphere(vT, vol), vol.sphere_radius)
    assert c.index[0] == 0 and c.side[0] == 1.0 and not c.fallback[0]


def test_mvp_sums_and_vo_clears_the_union_of_cones():
    p = np.zeros((1, 2))
    v = np.array([[0.0, 100.0]])
    pT1, vT1 = np.array([[6000.0, 6000.0]]), np.array([[-100.0, 0.0]])
    pT2, vT2 = np.array([[-6000.0, 6000.0]]), np.array([[100.0, 0.0]])
    pol = make_policy("mvp")
    from pncag.policies.base import PolicyContext
    from pncag.model import NavigationConfig

    ctx = PolicyContext(goal=np.array([[0.0, 20000.0]]), safety_radius=np.array([1000.0]),
                        nominal_speed=np.array([100.0]), limits=AircraftLimits.none(), navigation=NavigationConfig(),
                        dt=0.1)
    changes = []
    for pt, vt in ((pT1, vT1), (pT2, vT2)):
        pol.reset(ctx)
        changes.append(v - pol.decide(0.0, p, v, pt, vt, np.array([True])).velocity)
    pol.reset(ctx)
    both = pol.decide(0.0, p, v, np.stack([pT1, pT2], 1), np.stack([vT1, vT2], 1), np.array([True]))
    np.testing.assert_allclose(v - both.velocity, changes[0] + changes[1], rtol=1e-12)
    pT = np.stack([pT1, pT2], 1)
    vT = np.stack([vT1, vT2], 1)
    v_cmd, in_cone = velocity_obstacle_choice_multi(p, pT, vT, v, np.array([1000.0]), np.array([70.0]),
                                                    np.array([130.0]))
    assert in_cone[0]
    for k in range(2):
        assert not strictly_inside_cone(pT[:, k] - p, v_cmd - vT[:, k], np.array([1000.0]))[0]


def _context(D=2, M=1):
    from pncag.model import NavigationConfig
    from pncag.policies.base import PolicyContext

    return PolicyContext(goal=np.tile([60000.0] + [0.0] * (D - 1), (M, 1)), safety_radius=np.full(M, 1000.0),
                         nominal_speed=np.full(M, 100.0), limits=AircraftLimits.none(), navigation=NavigationConfig(),
                         dt=0.1, half_height=None if D == 2 else np.full(M, 1000.0))


@pytest.mark.parametrize("D", [2, 3])
def test_against_several_intruders_r3_releases_a_nearer_side_and_keeps_a_far_one(D):
    """(R3) against several intruders acts on the kept target's side, and only on a side that was the
    target's nearer one when chosen. The ownship flies east at 100 m/s; A, 6 km ahead and 519 m right, flies
    west at 100 m/s: ``r x v_rel = 6000 * 0 - (-519) * 200 > 0``, so A's nearer tangent is the left one (+1).

    * With B (5,453 m ahead, 332 m left, at (-40, -15) m/s) the left tangent's plan enters B's cone, so
      the side rule takes A's right tangent (-1), the far one. On the same states at the next decision the
      relative velocity still lies on the left, beyond rho R = 0: the side is kept.
    * With A alone the side is the nearer one (+1). Once the ownship flies at (100, -40) m/s, ``v_rel = (200,
      -40)`` passes ``|6000 * (-40) + 519 * 200| / |v_rel| = 668 m`` on the right (``r x v_rel < 0``), above
      rho R = 100 m: the side is released to -1. With rho = 0.7 (700 m) it is kept.

    In 3-D (every altitude 0, a sphere of 1,000 m) the side is the plane's normal, ``+z`` for the left."""
    lift = (lambda x: np.asarray(x, dtype=float)) if D == 2 else (lambda x: np.append(np.asarray(x, dtype=float), 0.0))
    p = lift([0.0, 0.0])[None]
    v = lift([100.0, 0.0])[None]
    A, vA = lift([6000.0, -519.0]), lift([-100.0, 0.0])
    B, vB = lift([5453.0, 332.0]), lift([-40.0, -15.0])
    side = (lambda pol: pol.side[0]) if D == 2 else (lambda pol: float(np.sign(pol.normal[0, 2])))
    robust = dict(time_constant=3.0, one_sided=True, look_ahead=120.0)
    on = np.array([True])
    pol = PNCAGPolicy(side_release=0.0, **robust)
    pol.reset(_context(D))
    pT, vT = np.stack([A, B])[None], np.stack([vA, vB])[None]
    c = choose_avoidance(pT, v, vT, 1000.0)
    assert c.index[0] == 0 and c.side[0] == -1.0 and not c.fallback[0]  # the far side, clear of B's cone
    pol.decide(0.0, p, v, pT, vT, on)
    assert (pol.target[0], side(pol)) == (0, -1.0)
    pol.decide(0.1, p, v, pT, vT, on)
    assert pol.mode[0] == 1 and (pol.target[0], side(pol)) == (0, -1.0)
    for rho, released in ((0.1, True), (0.7, False)):
        pol = PNCAGPolicy(side_release=rho, **robust)
        pol.reset(_context(D))
        pol.decide(0.0, p, v, A[None, None], vA[None, None], on)
        assert (pol.target[0], side(pol)) == (0, 1.0)
        pol.decide(0.1, p, lift([100.0, -40.0])[None], A[None, None], vA[None, None], on)
        assert pol.mode[0] == 1 and side(pol) == (-1.0 if released else 1.0), rho


@pytest.mark.slow  # seconds of the NumPy loop: in make test, not in make test-fast
def test_r5_keeps_clear_where_the_far_side_was_taken_at_the_circle():
    """One ownship against three intruders (encounter 81 of seed 3): without (R5) the robust law rides
    intruder 0's circle of 1,050 m for 22 s; when intruder 1's cone blocks that tangent, it takes intruder
    0's far side from the circle itself, turns through the cone and passes 313 m from it. With (R5) that
    side is out of reach (the straight path is at the circle, the turn takes seconds), and no intruder
    comes within R_P. Both runs leave (R6) out, which acts at the fallback this choice makes."""
    from dataclasses import replace

    from pncag.policies.registry import resolve

    p, v, goal, pT, vT = (x[81:82] for x in k_intruder_encounters(82, 3, 3, 1000.0))
    robust = resolve("pncag-robust")
    runs = {}
    for name, r5 in (("with", {}), ("without", dict(graze_tolerance=0.0, reachable_side=False))):
        policy = robust.make(replace(robust.options(), union_fallback=False, **r5))
        runs[name] = simulate(policy, p, v, goal, (pT, vT), GuidanceConfig(), limits=AircraftLimits())
    assert runs["without"].min_separation[0] < 400.0
    assert runs["with"].min_separation[0] >= 1000.0


@pytest.mark.slow  # seconds of the NumPy loop: in make test, not in make test-fast
def test_r6_keeps_clear_where_no_side_of_the_target_clears_the_others():
    """One ownship against three intruders (encounter 41 of seed 3): the choice falls back (no side of the
    target's tangent clears the other cones), and the law, flown against the target alone, passes 547 m from
    an intruder. With (R6) the ownship flies the velocity nearest its own outside the union of the cones
    for those steps, and no intruder comes within R_P."""
    from dataclasses import replace

    from pncag.policies.registry import resolve

    p, v, goal, pT, vT = (x[41:42] for x in k_intruder_encounters(42, 3, 3, 1000.0))
    robust = resolve("pncag-robust")
    runs, policies = {}, {}
    for name, on in (("with", True), ("without", False)):
        policies[name] = robust.make(replace(robust.options(), union_fallback=on))
        runs[name] = simulate(policies[name], p, v, goal, (pT, vT), GuidanceConfig(), limits=AircraftLimits())
    assert runs["without"].multi_fallbacks[0] >= 1 and policies["without"].union_steps[0] == 0
    assert runs["without"].min_separation[0] < 600.0
    assert policies["with"].union_steps[0] > 0
    assert runs["with"].min_separation[0] >= 1000.0


@pytest.mark.slow  # seconds of the NumPy loop: in make test, not in make test-fast
@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_r6_flies_a_velocity_outside_every_known_cone(seed):
    """At a decision that falls back, (R6)'s velocity is checked against an enumeration of the band (41
    speeds by 720 headings): where some velocity of the grid clears every cone, (R6)'s clears them too, lies
    in the band, and is no farther from the ownship's velocity than the nearest clear one of the grid.
    Random scenes of three intruders that close on the ownship, the band [50, 150] m/s."""
    from pncag.model import NavigationConfig
    from pncag.policies.base import PolicyContext

    rng = np.random.default_rng(seed)
    M, K, R = 64, 3, 1000.0
    v = np.tile([0.0, 100.0], (M, 1))
    p = np.zeros((M, 2))
    t_hit = rng.uniform(20, 60, (M, K))
    vT = rng.uniform(-150, 150, (M, K, 2))
    pT = (v[:, None] - vT) * t_hit[..., None] + rng.normal(0, 400, (M, K, 2))
    policy = PNCAGPolicy(union_fallback=True)
    policy.reset(PolicyContext(goal=np.tile([0.0, 60000.0], (M, 1)), safety_radius=np.full(M, R),
                               nominal_speed=np.full(M, 100.0),
                               limits=AircraftLimits(min_speed_ratio=0.5, max_speed_ratio=1.5),
                               navigation=NavigationConfig(), dt=0.1))
    policy.decide(0.0, p, v, pT, vT, np.ones(M, dtype=bool))
    u = np.flatnonzero(policy.union)
    assert np.all(policy.multi_fallbacks[u] == 1)
    speeds, headings = np.linspace(50.0, 150.0, 41), np.linspace(0.0, 2 * np.pi, 720, endpoint=False)
    grid = (speeds[:, None, None] * np.stack([np.cos(headings), np.sin(headings)], axis=-1)[None]).reshape(-1, 2)
    for i in u:
        got = policy.union_velocity[i]
        clear = np.ones(len(grid), dtype=bool)
        for k in range(K):
            r, w = pT[i, k] - p[i], grid - vT[i, k]
            miss = np.abs(r[0] * w[:, 1] - r[1] * w[:, 0]) / np.linalg.norm(w, axis=1)
            clear &= ~((w @ r > 0.0) & (miss < R * (1 - 1e-6)))
        if not clear.any() or np.any(np.linalg.norm(pT[i] - p[i], axis=1) <= R):
            continue  # inside a circle VO's choice is the speed straight away from the intruder
        for k in range(K):
            assert not strictly_inside_cone(pT[i, k][None] - p[i][None], (got - vT[i, k])[None], R)[0], (i, k)
        assert 50.0 * (1 - 1e-9) <= np.linalg.norm(got) <= 150.0 * (1 + 1e-9)
        # the nearest such velocity: no clear velocity of the grid is nearer the ownship's own
        assert np.linalg.norm(got - v[i]) <= np.min(np.linalg.norm(grid[clear] - v[i], axis=1)) + 1e-6, i
