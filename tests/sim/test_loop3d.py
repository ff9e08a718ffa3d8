"""The closed loop in 3-D: the planar reduction of Cases I-III and of random encounters, the protection
volume kept clear, the sensor range and the look-ahead, vertical limits, and invariance."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pncag.core.gains import DirectOptimalGain, FixedGain, PaperOptimalGain
from pncag.core.guidance3d import CYLINDER_MARGIN
from pncag.model import GuidanceConfig, SimulationConfig
from pncag.policies import AircraftLimits, PNCAGPolicy
from pncag.scenarios.cases import paper_cases
from pncag.scenarios.generator import generate_encounters, generate_encounters_3d
from pncag.sim.loop import simulate

FIELDS = ("min_separation", "t_min_separation", "avoidance_time", "avoidance_entries", "accel_integral", "max_accel",
          "max_cross_track", "arrival_time", "final_speed", "nav_constant", "xi_0", "theta_travel", "well_clear_violation")


def lift(a, z=0.0):
    a = np.asarray(a, dtype=float)
    return np.concatenate([a, np.full(a.shape[:-1] + (1,), z)], axis=-1)


def case_states():
    e = [c.encounter for c in paper_cases()]
    return tuple(np.array([getattr(x, f) for x in e]) for f in
                 ("ownship_position", "ownship_velocity", "goal", "obstacle_position", "obstacle_velocity"))


def assert_same(r2, r3, rtol=1e-12):
    for f in FIELDS:
        a, b = np.asarray(getattr(r2, f), dtype=float), np.asarray(getattr(r3, f), dtype=float)
        np.testing.assert_allclose(b, a, rtol=rtol, atol=1e-12 * np.nanmax(np.abs(a)) if np.any(np.isfinite(a)) else 0,
                                   err_msg=f)


@pytest.mark.slow
@pytest.mark.parametrize("gain", [FixedGain(3.0), PaperOptimalGain(0.75), DirectOptimalGain(0.6)], ids=repr)
def test_cases_I_to_III_in_a_horizontal_plane_of_3d_are_the_planar_results(gain):
    P, V, G, PT, VT = case_states()
    r2 = simulate(PNCAGPolicy(gain), P, V, G, (PT, VT), record=True)
    r3 = simulate(PNCAGPolicy(gain), lift(P), lift(V), lift(G), (lift(PT), lift(VT)), record=True)
    assert_same(r2, r3)
    np.testing.assert_allclose(r3.trajectories.state[..., [0, 1, 3, 4]], r2.trajectories.state[..., [0, 1, 2, 3]],
                               rtol=1e-12, atol=1e-9)
    assert np.all(r3.trajectories.state[..., 2][np.isfinite(r3.trajectories.state[..., 2])] == 0.0)
    np.testing.assert_array_equal(r3.min_horizontal_separation, r3.min_separation)
    np.testing.assert_array_equal(r3.los, r2.los)


@pytest.mark.slow
def test_random_planar_encounters_at_any_level_are_the_planar_results_with_limits():
    g = generate_encounters(20, np.random.default_rng(4), "mixed", 800.0)
    P, V, G, PT, VT = g.states()
    limits = AircraftLimits()
    r2 = simulate(PNCAGPolicy(), P, V, G, (PT, VT), guidance=GuidanceConfig(safety_radius=800.0), limits=limits)
    r3 = simulate(PNCAGPolicy(), lift(P, 3000.0), lift(V), lift(G, 3000.0), (lift(PT, 3000.0), lift(VT)),
                  guidance=GuidanceConfig(safety_radius=800.0), limits=limits)
    assert_same(r2, r3)


@pytest.mark.slow
@pytest.mark.parametrize("plane, half_height, margin", [
    ("any", None, None), ("any", 300.0, None), ("horizontal", 300.0, None),
])
def test_generated_3d_conflicts_never_enter_the_protection_volume(plane, half_height, margin):
    g = generate_encounters_3d(300, np.random.default_rng(21), "conflicts", 1000.0, half_height)
    P, V, G, PT, VT = g.states()
    unmitigated = simulate(PNCAGPolicy(detection_range=1.0, look_ahead=1e-9), P, V, G, (PT, VT), guidance=GuidanceConfig(half_height=half_height))
    assert unmitigated.avoidance_entries.sum() == 0 and unmitigated.los.mean() > 0.95  # they are conflicts
    r = simulate(PNCAGPolicy(plane=plane, margin=margin), P, V, G, (PT, VT), guidance=GuidanceConfig(half_height=half_height))
    assert not r.los.any() and not r.nmac.any()
    assert r.arrived.all()


@pytest.mark.slow
def test_the_inscribed_ellipsoid_stays_clear_but_cuts_the_cylinders_corners():
    g = generate_encounters_3d(150, np.random.default_rng(5), "conflicts", 1000.0, 300.0)
    P, V, G, PT, VT = g.states()
    inscribed = simulate(PNCAGPolicy(margin=1.0), P, V, G, (PT, VT), guidance=GuidanceConfig(half_height=300.0), record=True)
    contained = simulate(PNCAGPolicy(), P, V, G, (PT, VT), guidance=GuidanceConfig(half_height=300.0))
    assert inscribed.los.any() and not contained.los.any()
    # the ellipsoid of semi-axes R_P, H_P is kept clear at every sample (to the grazing tolerance)
    tr = inscribed.trajectories
    r = tr.state[..., 6:9] - tr.state[..., 0:3]
    scaled = np.sqrt(r[..., 0] ** 2 + r[..., 1] ** 2 + (r[..., 2] * 1000.0 / 300.0) ** 2)
    assert np.nanmin(scaled) > 1000.0 * (1 - 1e-4)
    assert CYLINDER_MARGIN == pytest.approx(2**0.5)


def head_on(distance=86000.0):
    p = np.array([[0.0, 0.0, 1000.0]])
    v = np.array([[100.0, 0.0, 0.0]])
    goal = np.array([[55000.0, 0.0, 1000.0]])
    pT = np.array([[distance, 0.0, 1000.0]])
    vT = np.array([[-100.0, 0.0, 0.0]])
    return p, v, goal, pT, vT


@pytest.mark.slow
@pytest.mark.parametrize("dimension", [2, 3])
def test_the_86_km_head_on_with_a_look_ahead_reaches_its_goal(dimension):
    p, v, goal, pT, vT = (x[:, :dimension] for x in head_on())
    paper = simulate(PNCAGPolicy(), p, v, goal, (pT, vT), record=True)
    assert paper.avoidance_time[0] == pytest.approx(430.0, abs=0.2)  # in avoidance from t = 0 until it passes
    s = paper.trajectories.series(0)
    assert s["mode"][0] == 1
    sensed = simulate(PNCAGPolicy(detection_range=20000.0, look_ahead=60.0), p, v, goal, (pT, vT), record=True)
    s = sensed.trajectories.series(0)
    first = s["t"][np.argmax(s["mode"] == 1)]
    r_then = np.linalg.norm((s["p_T"] - s["p"])[np.argmax(s["mode"] == 1)])
    # entered at the look-ahead: 60 s at 200 m/s closing from the circle of 1,000 m (within one step)
    assert 13000.0 - 200.0 * 0.1 <= r_then <= 13000.0 + 200.0 * 0.1
    assert first == pytest.approx((86000.0 - 13000.0) / 200.0, abs=0.11)
    assert sensed.arrived[0] and sensed.avoidance_time[0] < 100.0
    assert not sensed.los[0] and sensed.min_separation[0] == pytest.approx(1000.0, rel=1e-4)
    assert sensed.max_accel[0] > paper.max_accel[0]  # acting later costs a harder turn


@pytest.mark.slow
def test_avoidance_starts_only_within_the_detection_range():
    p, v, goal, pT, vT = head_on()
    r = simulate(PNCAGPolicy(detection_range=5000.0), p, v, goal, (pT, vT), record=True)
    s = r.trajectories.series(0)
    k = np.argmax(s["mode"] == 1)
    assert np.linalg.norm((s["p_T"] - s["p"])[k]) <= 5000.0 and np.linalg.norm((s["p_T"] - s["p"])[k - 1]) > 5000.0


@pytest.mark.slow
def test_vertical_limits_hold_and_the_horizontal_plane_gives_no_vertical_command():
    g = generate_encounters_3d(100, np.random.default_rng(9), "conflicts", 1000.0, 300.0)
    P, V, G, PT, VT = g.states()
    limits = AircraftLimits.transport()
    r = simulate(PNCAGPolicy(), P, V, G, (PT, VT), guidance=GuidanceConfig(half_height=300.0), limits=limits, record=True)
    vz = r.trajectories.state[..., 5]
    # the draws start within the limit (10.16 m/s > 7.62 m/s for some); beyond it a_z can only bring |v_z| back
    start = np.abs(V[:, 2])
    over = np.nanmax(np.abs(vz), axis=1)
    # the limit is checked at each RK4 stage, so one step may pass it by at most a_z,max dt
    assert np.all(over <= np.maximum(start, limits.vertical_speed_limit) + limits.vertical_accel_limit * 0.1)
    assert np.any(over > limits.vertical_speed_limit - 0.01)  # the limit was reached
    az = np.diff(vz, axis=1) / 0.1
    assert np.nanmax(np.abs(az)) <= limits.vertical_accel_limit * (1 + 1e-9)
    flat = simulate(PNCAGPolicy(plane="horizontal"), P, V, G, (PT, VT), guidance=GuidanceConfig(half_height=300.0), record=True,
                    limits=AircraftLimits.none())
    tr = flat.trajectories
    avoid = tr.mode == 1
    dvz = np.abs(np.diff(tr.state[..., 5], axis=1))
    assert np.nanmax(np.where(avoid[:, :-1] & avoid[:, 1:], dvz, 0.0)) < 1e-9  # no vertical command in avoidance


def rotation(q):
    q = np.asarray(q, dtype=float) / np.linalg.norm(q)
    w, x, y, z = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def _with_images(Q, d, p, v, goal, p_T, v_T):
    """The encounters and their images under ``x -> Q x + d`` in one batch, as :func:`simulate` takes them
    (a batch's rows are its encounters flown alone): the first half the encounters, the second their images."""
    def both(x, shift):
        return np.concatenate([x, x @ Q.T + shift])

    return both(p, d), both(v, 0.0), both(goal, d), (both(p_T, d), both(v_T, 0.0))


@pytest.mark.slow
@settings(max_examples=6, deadline=None)
@given(q=st.lists(st.floats(-1, 1), min_size=4, max_size=4).filter(lambda q: sum(c * c for c in q) > 0.1),
       shift=st.lists(st.floats(-5e4, 5e4), min_size=3, max_size=3), mirror=st.booleans(), seed=st.integers(0, 999))
def test_a_sphere_encounter_is_invariant_under_rotation_translation_and_mirroring(q, shift, mirror, seed):
    g = generate_encounters_3d(4, np.random.default_rng(seed), "conflicts", 1000.0)
    P, V, G, PT, VT = g.states()
    Q = rotation(q) @ (np.diag([1.0, 1.0, -1.0]) if mirror else np.eye(3))
    d = np.asarray(shift)
    both = simulate(PNCAGPolicy(), *_with_images(Q, d, P, V, G, PT, VT))
    base, moved = both.take(np.arange(4)), both.take(np.arange(4, 8))
    for f in ("min_separation", "accel_integral", "arrival_time", "avoidance_time", "theta_travel"):
        np.testing.assert_allclose(getattr(moved, f), getattr(base, f), rtol=1e-7, atol=1e-6, err_msg=f)
    np.testing.assert_array_equal(moved.los, base.los)


def test_a_planar_method_refuses_a_3d_scene():
    from pncag.core.errors import InputError
    from pncag.policies.base import CommandKind, Decision, Policy

    class Planar(Policy):  # a user's method with no 3-D form
        name = "mine"
        commands = CommandKind.VELOCITY

        def decide(self, t, p, v, p_T, v_T, active):
            return Decision(resolving=np.zeros(len(p), dtype=bool), velocity=v)

    p, v, goal, pT, vT = head_on()
    with pytest.raises(InputError, match=r"mine: expected a scene in 2-D \(the method has no 3-D form\), found a 3-D one"):
        simulate(Planar(), p, v, goal, (pT, vT))


@pytest.mark.slow
@pytest.mark.parametrize("method", ["orca", "apf", "vo", "mvp"])
def test_every_baseline_flies_3d_conflicts(method):
    from pncag.policies import make_policy

    g = generate_encounters_3d(40, np.random.default_rng(8), "conflicts", 1000.0, 150.0)
    P, V, G, PT, VT = g.states()
    limits = AircraftLimits()
    r = simulate(make_policy(method), P, V, G, (PT, VT), guidance=GuidanceConfig(half_height=150.0), limits=limits)
    u = simulate(make_policy("none"), P, V, G, (PT, VT), guidance=GuidanceConfig(half_height=150.0), limits=limits)
    assert r.dimensions == 3 and u.los.all()  # every one a conflict unflown
    assert r.los.sum() < u.los.sum()  # the method resolves some of them in 3-D
    assert np.isfinite(r.accel_integral).all() and (r.avoidance_entries > 0).any()


@pytest.mark.slow
def test_a_3d_result_keeps_its_fields_through_take_and_pandas():
    g = generate_encounters_3d(5, np.random.default_rng(2), "mixed", 1000.0, 150.0)
    r = simulate(PNCAGPolicy(), *g.states()[:3], g.states()[3:], guidance=GuidanceConfig(half_height=150.0))
    assert r.dimensions == 3
    one = r.take([3])
    assert one.min_horizontal_separation[0] == r.min_horizontal_separation[3]
    table = r.to_pandas()
    for col in ("min_horizontal_separation_m", "vertical_separation_at_min_m", "half_height_m", "los", "nmac"):
        assert col in table.columns
    assert dataclasses.replace(r, cylinder_los=None).los.shape == (5,)


@pytest.mark.slow
def test_a_3d_batch_equals_its_encounters_flown_one_by_one():
    g = generate_encounters_3d(6, np.random.default_rng(31), "mixed", 1000.0, 200.0)
    P, V, G, PT, VT = g.states()
    batch = simulate(PNCAGPolicy(), P, V, G, (PT, VT), guidance=GuidanceConfig(half_height=200.0))
    for i in range(6):
        one = simulate(PNCAGPolicy(), P[[i]], V[[i]], G[[i]], (PT[[i]], VT[[i]]), guidance=GuidanceConfig(half_height=200.0))
        for f in FIELDS + ("min_horizontal_separation", "vertical_separation_at_min", "cylinder_los", "cylinder_nmac"):
            np.testing.assert_array_equal(np.asarray(getattr(one, f))[0], np.asarray(getattr(batch, f))[i], err_msg=f)


@pytest.mark.engine
def test_the_compiled_engine_flies_the_3d_head_on_as_the_loop_does():
    from pncag.sim.batch import simulate_batch

    p, v, goal, pT, vT = head_on()
    engine = simulate_batch(p, v, goal, pT, vT)
    loop = simulate(PNCAGPolicy(), p, v, goal, (pT, vT))
    assert engine.dimensions == 3 and engine.avoidance_entries[0] >= 1
    np.testing.assert_allclose(engine.min_separation, loop.min_separation, rtol=1e-9)
    np.testing.assert_allclose(engine.accel_integral, loop.accel_integral, rtol=1e-9)


@pytest.mark.engine
def test_fly_3d_conflicts_counts_what_the_loop_flies():
    from pncag.experiments.evaluation import fly_3d_conflicts

    calls = []
    out = fly_3d_conflicts(60, 3, 137.16, chunk=25, engine=False,
                           progress=lambda done, total: calls.append((done, total)))
    assert calls == [(25, 60), (50, 60), (60, 60)]
    assert out["n"] == 60 and out["los"] == 0 and out["arrived"] == 60
    assert out["unmitigated_los"] == 60  # every one a conflict, unless avoided
    # the compiled engine counts the same
    on_engine = fly_3d_conflicts(60, 3, 137.16, chunk=25)
    assert {k: on_engine[k] for k in ("los", "nmac", "arrived", "unmitigated_los")} == \
        {k: out[k] for k in ("los", "nmac", "arrived", "unmitigated_los")}
    assert on_engine["min_range_m"] == pytest.approx(out["min_range_m"], rel=1e-9)


@pytest.mark.slow
@settings(max_examples=5, deadline=None)
@given(angle=st.floats(-3.14, 3.14), shift=st.tuples(st.floats(-1e4, 1e4), st.floats(-1e4, 1e4), st.floats(-500, 500)),
       mirror=st.booleans())
def test_vertical_resolution_is_invariant_under_rotation_translation_and_mirror(angle, shift, mirror):
    p, v, goal, pT, vT = head_on(30000.0)
    pT = pT + np.array([[0.0, 300.0, 40.0]])  # a near head-on, the intruder a little above
    c, s = np.cos(angle), np.sin(angle)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ (np.diag([1.0, -1.0, 1.0]) if mirror else np.eye(3))
    d = np.array([shift])
    both = simulate(PNCAGPolicy(plane="vertical"), *_with_images(rot, d, p, v, goal, pT, vT),
                    guidance=GuidanceConfig(half_height=137.16), simulation=SimulationConfig(t_max=250.0))
    base, moved = both.take([0]), both.take([1])  # 100 s past the closest approach: the episode is over
    assert base.avoidance_entries[0] == 1 and base.avoidance_exits[0] == 1 and not base.los[0]
    for name in ("min_separation", "min_horizontal_separation", "vertical_separation_at_min", "accel_integral"):
        np.testing.assert_allclose(getattr(moved, name), getattr(base, name), rtol=1e-6, atol=1e-6, err_msg=name)


@pytest.mark.slow
def test_vertical_resolution_changes_only_the_vertical_speed_and_clears_the_cylinder():
    p, v, goal, pT, vT = head_on(30000.0)
    r = simulate(PNCAGPolicy(plane="vertical"), p, v, goal, (pT, vT), guidance=GuidanceConfig(half_height=137.16), record=True)
    s = r.trajectories.series(0)
    avoiding = s["mode"] == 1
    assert avoiding.any() and not r.los[0]
    # during the episode the horizontal velocity is held: heading and ground speed
    vh = s["v"][avoiding][:, :2]
    np.testing.assert_allclose(vh, np.broadcast_to(vh[0], vh.shape), atol=1e-9)
    # the head-on at one level is a tie: the climb, to k H_P above at the horizontal closest approach
    assert s["p"][avoiding][-1, 2] > 1000.0
    # over the window where the horizontal separation is below R_P, the least vertical one is k H_P: it
    # grazes the aim at the window's ends
    rel = s["p_T"] - s["p"]
    window = np.hypot(rel[:, 0], rel[:, 1]) < 1000.0
    assert np.abs(rel[window, 2]).min() == pytest.approx(CYLINDER_MARGIN * 137.16, rel=2e-3)


def test_vertical_resolution_refuses_the_papers_gain():
    from pncag.core.errors import InputError

    p, v, goal, pT, vT = head_on(30000.0)
    with pytest.raises(InputError, match="gain: expected FixedGain or DirectOptimalGain with plane='vertical'"):
        simulate(PNCAGPolicy(PaperOptimalGain(0.5), plane="vertical"), p, v, goal, (pT, vT), guidance=GuidanceConfig(half_height=137.16))
