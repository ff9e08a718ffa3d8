"""The traffic engine against its sources: the closed loop (two aircraft, scenes), the NumPy functions unit
by unit, the grid against all pairs, and the same bits whatever the number of threads."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pncag.core.geometry import avoidance_direction, avoidance_side
from pncag.core.multi import choose_avoidance, penetration, time_to_circle
from pncag.core.robust import yielded_side
from pncag.model import GuidanceConfig, OtherAircraft, SimulationConfig
from pncag.policies.base import AircraftLimits
from pncag.policies.mvp import ModifiedVoltagePotential
from pncag.policies.pncag_law import PNCAGPolicy
from pncag.policies.registry import resolve
from pncag.scenarios.geometries import circle, converging, head_on_crossing
from pncag.scenarios.traffic import generate_traffic
from pncag.sim import kernels_traffic as kt
from pncag.sim.loop import simulate
from pncag.sim.traffic import Traffic, TrafficConfig, simulate_traffic

pytestmark = pytest.mark.engine

LIMITS = AircraftLimits.none(9.80665)
finite = st.floats(-5e4, 5e4, allow_nan=False)
speed = st.floats(-300, 300, allow_nan=False)


def _two(seed):
    """An equipped ownship and an aircraft flying straight across it, co-altitude within 50 m."""
    rng = np.random.default_rng(seed)
    p0, v0, g0 = np.array([0.0, 0.0, 3000.0]), np.array([0.0, 100.0, 0.0]), np.array([0.0, 20000.0, 3000.0])
    ang = rng.uniform(0, 2 * np.pi)
    vT = np.array([120 * np.cos(ang), 120 * np.sin(ang), 0.0])
    pT = p0 + v0 * 60 + np.array([rng.uniform(-800, 800), 0.0, rng.uniform(-50, 50)]) - vT * 60
    return p0, v0, g0, pT, vT


def _robust_policy(**kw):
    """The loop's policy of ``pncag-robust`` in the traffic engine: the entry's (R1) to (R7), resolving
    horizontally, with the test's gate. The tests' traffic resolves at a factor of 1, so the engine flies
    the entry's larger (R4)."""
    o = resolve("pncag-robust").options()
    for name in ("side_release", "resolution_margin", "graze_tolerance", "reachable_side", "union_fallback",
                 "yield_rate"):
        kw.setdefault(name, getattr(o, name))
    return PNCAGPolicy(plane="horizontal", time_constant=o.time_constant, one_sided=o.one_sided, **kw)


@pytest.mark.parametrize("method", ["pncag", "pncag-robust", "mvp"])
@pytest.mark.parametrize("seed", [0, 1])
def test_two_aircraft_are_the_single_encounter_of_the_closed_loop(method, seed):
    p0, v0, g0, pT, vT = _two(seed)
    traffic = Traffic(np.array([p0, pT]), np.array([v0, vT]), np.array([[g0], [pT + 1000 * vT]]), [1, 1], 0.0,
                      [True, False])
    look = 300.0 if method == "mvp" else math.inf
    cfg = TrafficConfig(method=method, safety_radius=1000.0, half_height=300.0, sensor_range=1e6, look_ahead=look,
                        dt=0.1, detect_every=0.1, limits=LIMITS, resolution_margin=1.0)
    got = simulate_traffic(traffic, cfg, duration=400.0)
    policy = {"pncag": lambda: PNCAGPolicy(plane="horizontal", detection_range=1e6),
              "pncag-robust": lambda: _robust_policy(detection_range=1e6),
              "mvp": lambda: ModifiedVoltagePotential(lookahead=300.0)}[method]()
    ref = simulate(policy, p0[None], v0[None], g0[None], (pT[None], vT[None]), guidance=GuidanceConfig(safety_radius=1000.0, half_height=300.0),
                   limits=LIMITS, simulation=SimulationConfig(dt=0.1, t_max=400))
    a = got.aircraft.iloc[0]
    assert ref.avoidance_entries[0] >= 1  # a real encounter
    assert a.arrived_s == pytest.approx(ref.arrival_time[0], abs=1e-9)
    assert a.accel_integral_mps == pytest.approx(ref.accel_integral[0], rel=1e-9)
    assert a.resolving_s == pytest.approx(ref.avoidance_time[0], abs=1e-9)
    assert got.pairs.min_separation_m.min() == pytest.approx(ref.min_horizontal_separation[0], rel=1e-9)
    assert bool(got.pairs.los.any()) == bool(ref.los[0])


@pytest.mark.parametrize("scene, method, rule", [
    (converging(4), "pncag", "nearer"), (head_on_crossing(), "pncag", "clear"), (converging(4), "mvp", "clear"),
    (head_on_crossing(), "mvp", "clear"), (converging(4), "pncag-robust", "nearer"),
    (circle(20), "pncag-robust", "clear")],
    ids=["converging-4-pncag-nearer", "head-on-crossing-pncag-clear", "converging-4-mvp", "head-on-crossing-mvp",
         "converging-4-pncag-robust-nearer", "circle-20-pncag-robust-clear"])
def test_a_scene_is_the_closed_loops_scene(scene, method, rule):
    N = len(scene)
    z = np.zeros((N, 1))
    P, V, G = (np.concatenate([x, z], axis=1) for x in (scene.position, scene.velocity, scene.goal))
    cfg = TrafficConfig(method=method, safety_radius=1000.0, half_height=300.0, sensor_range=1e6, look_ahead=120.0,
                        dt=0.1, detect_every=0.1, limits=LIMITS, side_rule=rule, resolution_margin=1.0)
    got = simulate_traffic(Traffic(P, V, G[:, None], np.ones(N, int), 0.0, True), cfg, duration=220.0)
    policy = {"pncag": lambda: PNCAGPolicy(plane="horizontal", detection_range=1e6, look_ahead=120.0, side_rule=rule),
              "pncag-robust": lambda: _robust_policy(detection_range=1e6, look_ahead=120.0, side_rule=rule),
              "mvp": lambda: ModifiedVoltagePotential(lookahead=120.0)}[method]()
    ref = simulate(policy, P, V, G, OtherAircraft.all_pairs(N), guidance=GuidanceConfig(safety_radius=1000.0, half_height=300.0), limits=LIMITS,
                   simulation=SimulationConfig(dt=0.1, t_max=220))
    np.testing.assert_allclose(got.aircraft.accel_integral_mps, ref.accel_integral, rtol=1e-9, atol=1e-9)
    np.testing.assert_array_equal(np.isnan(got.aircraft.arrived_s), np.isnan(ref.arrival_time))
    once = OtherAircraft.all_pairs(N).others > np.arange(N)[:, None]
    assert got.summary()["los_pairs"] == int((ref.pair_los & once).sum())
    if method != "mvp":  # horizontal resolution: the horizontal separations are the same
        assert got.summary()["min_separation_m"] == pytest.approx(float(ref.min_horizontal_separation.min()), rel=1e-9,
                                                                  abs=1e-9)
    if method == "pncag-robust" and rule == "clear":  # (R3) acts in this scene: its side is released
        latched = simulate(_robust_policy(detection_range=1e6, look_ahead=120.0, side_rule=rule, side_release=math.inf),
                           P, V, G, OtherAircraft.all_pairs(N),
                           guidance=GuidanceConfig(safety_radius=1000.0, half_height=300.0), limits=LIMITS,
                           simulation=SimulationConfig(dt=0.1, t_max=220))
        assert abs(latched.accel_integral.sum() - ref.accel_integral.sum()) > 1.0
    if method == "pncag-robust":  # (R4) acts: the law around R_P itself flies otherwise
        paper_volume = simulate(_robust_policy(detection_range=1e6, look_ahead=120.0, side_rule=rule,
                                               resolution_margin=1.0), P, V, G, OtherAircraft.all_pairs(N),
                                guidance=GuidanceConfig(safety_radius=1000.0, half_height=300.0), limits=LIMITS,
                                simulation=SimulationConfig(dt=0.1, t_max=220))
        assert abs(paper_volume.accel_integral.sum() - ref.accel_integral.sum()) > 1.0
    if method == "pncag-robust" and rule == "clear":  # (R5) acts in this scene: the choice without it differs
        plain_choice = simulate(_robust_policy(detection_range=1e6, look_ahead=120.0, side_rule=rule,
                                               graze_tolerance=0.0, reachable_side=False), P, V, G,
                                OtherAircraft.all_pairs(N), guidance=GuidanceConfig(safety_radius=1000.0, half_height=300.0),
                                limits=LIMITS, simulation=SimulationConfig(dt=0.1, t_max=220))
        assert abs(plain_choice.accel_integral.sum() - ref.accel_integral.sum()) > 1.0
    if method == "pncag-robust" and rule == "clear":  # (R6) acts in this scene: the fallback's law differs
        law_fallback = simulate(_robust_policy(detection_range=1e6, look_ahead=120.0, side_rule=rule,
                                               union_fallback=False), P, V, G, OtherAircraft.all_pairs(N),
                                guidance=GuidanceConfig(safety_radius=1000.0, half_height=300.0), limits=LIMITS,
                                simulation=SimulationConfig(dt=0.1, t_max=220))
        assert abs(law_fallback.accel_integral.sum() - ref.accel_integral.sum()) > 1.0
    if method == "pncag-robust" and rule == "clear":  # (R7) acts in this scene: a far side yields
        no_yield = simulate(_robust_policy(detection_range=1e6, look_ahead=120.0, side_rule=rule,
                                           yield_rate=math.inf), P, V, G, OtherAircraft.all_pairs(N),
                            guidance=GuidanceConfig(safety_radius=1000.0, half_height=300.0), limits=LIMITS,
                            simulation=SimulationConfig(dt=0.1, t_max=220))
        assert abs(no_yield.accel_integral.sum() - ref.accel_integral.sum()) > 1.0


@settings(max_examples=60, deadline=None)
@given(finite, finite, speed, speed, st.floats(100, 5000))
def test_planar_helpers_are_the_numpy_functions(rx, ry, wx, wy, R):
    r, w = np.array([[rx, ry]]), np.array([[wx, wy]])
    assert kt.penetration2(rx, ry, wx, wy, R) == pytest.approx(float(penetration(r, w, R)[0]), abs=1e-9)
    assert kt.time_to_circle2(rx, ry, wx, wy, R) == pytest.approx(float(time_to_circle(r, w, R)[0]), rel=1e-12)
    assert kt.side2(rx, ry, wx, wy) == float(avoidance_side(r, w)[0])
    for s in (1.0, -1.0):
        assert kt.direction2(rx, ry, R, s) == pytest.approx(tuple(avoidance_direction(r, R, np.array([s]))[0]),
                                                            abs=1e-12)


@settings(max_examples=300, deadline=None)
@given(speed, speed, st.floats(-20, 20), st.floats(-20, 20), st.sampled_from([1.0, -1.0]),
       st.sampled_from([0.0, 0.003, 0.03, math.inf]))
def test_the_compiled_yield_is_yielded_side(wx, wy, ax, ay, side, rate):
    got_side, got_nearer = yielded_side(np.array([[wx, wy]]), np.array([[ax, ay]]), side, False, rate)
    assert kt.yielded_side2(wx, wy, ax, ay, side, rate) == float(got_side[0])
    assert (kt.yielded_side2(wx, wy, ax, ay, side, rate) != side) == bool(got_nearer[0])


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(finite, finite, speed, speed), min_size=1, max_size=5), speed, speed,
       st.sampled_from(["clear", "nearer"]), st.sampled_from([0.0, 0.01, 0.2]), st.sampled_from([math.inf, 9.8, 0.5]))
def test_the_compiled_choice_is_choose_avoidance(others, vx0, vy0, rule, graze, accel):
    K = len(others)
    px = np.array([0.0] + [o[0] for o in others])
    py = np.array([0.0] + [o[1] for o in others])
    vx = np.array([vx0] + [o[2] for o in others])
    vy = np.array([vy0] + [o[3] for o in others])
    nb = np.arange(1, K + 1)[None, :]
    known = np.ones(K, dtype=bool)
    slot, side, fb = kt.choose2(0, px, py, vx, vy, nb, np.array([K]), known, 1000.0, rule == "nearer", graze, accel)
    r = np.stack([px[1:], py[1:]], axis=1)[None]
    vT = np.stack([vx[1:], vy[1:]], axis=1)[None]
    c = choose_avoidance(r, np.array([[vx0, vy0]]), vT, 1000.0, rule=rule, graze=graze,
                         accel_limit=None if accel == math.inf else accel)
    assert slot == int(c.index[0])
    if slot >= 0:
        assert side == float(c.side[0]) and fb == bool(c.fallback[0])


@pytest.mark.parametrize("n, density", [(300, 4.0), (2000, 7.0), (3000, 2.0)])
def test_the_grid_finds_the_pairs_that_all_pairs_find(n, density):
    tr = generate_traffic(n, 7, density)
    px, py = tr.position[:, 0].copy(), tr.position[:, 1].copy()
    alive = np.ones(n, dtype=bool)
    alive[::17] = False  # some not (yet) in the traffic
    rng_ = 60000.0
    out = []
    for grid in (True, False):
        nb, nb_d, nb_n = np.zeros((n, 64), np.int64), np.zeros((n, 64)), np.zeros(n, np.int64)
        if grid:
            mask = (1 << int(math.ceil(math.log2(2 * n)))) - 1
            start, order, cx, cy = kt.build_grid(px, py, alive, rng_, mask)
            kt.grid_neighbours(px, py, alive, start, order, cx, cy, mask, rng_, nb, nb_d, nb_n)
        else:
            kt.all_pairs_neighbours(px, py, alive, rng_, nb, nb_d, nb_n)
        out.append({(i, int(j)) for i in range(n) for j in nb[i, :nb_n[i]]})
    assert out[0] == out[1]
    assert len(out[0]) > n // 10  # traffic dense enough to have neighbours
    # the conflicting pairs of a whole run too
    runs = [simulate_traffic(tr, TrafficConfig(neighbours=k, max_neighbours=64), duration=120.0).pairs
            for k in ("grid", "all-pairs")]
    assert runs[0].equals(runs[1])


def test_same_seed_same_bits_whatever_the_number_of_threads():
    import numba

    tr = generate_traffic(1000, 11, 7.0)
    res = [simulate_traffic(tr, TrafficConfig(method=m), duration=180.0, threads=k)
           for m in ("pncag", "mvp") for k in (1, numba.config.NUMBA_NUM_THREADS)]
    for a, b in ((res[0], res[1]), (res[2], res[3])):
        assert a.pairs.equals(b.pairs)
        assert a.aircraft.equals(b.aircraft)
    assert res[0].summary()["conflict_pairs"] > 0
    assert generate_traffic(1000, 11, 7.0).position.tobytes() == tr.position.tobytes()


def test_resolution_removes_most_losses_and_pncag_beats_no_resolution():
    tr = generate_traffic(1000, 3, 7.0)
    s = {m: simulate_traffic(tr, TrafficConfig(method=m), duration=400.0).summary() for m in ("off", "pncag", "mvp")}
    assert s["off"]["los_pairs"] > 30
    assert s["pncag"]["los_pairs"] < s["off"]["los_pairs"] / 5
    assert s["mvp"]["los_pairs"] < s["off"]["los_pairs"] / 5
    assert s["pncag"]["simulated_s"] == 400.0 and s["pncag"]["realtime_factor"] > 1.0


def test_routes_creation_times_and_arrivals():
    # aircraft 1 created at 30 s; aircraft 0 turns at its first waypoint and arrives at its second
    tr = Traffic(np.array([[0.0, 0.0, 1000.0], [50000.0, 50000.0, 1000.0]]),
                 np.array([[100.0, 0.0, 0.0], [0.0, 100.0, 0.0]]),
                 np.array([[[10000.0, 0.0, 1000.0], [10000.0, 10000.0, 1000.0]],
                           [[50000.0, 60000.0, 1000.0], [np.nan, np.nan, np.nan]]]), [2, 1], [0.0, 30.0], True)
    r = simulate_traffic(tr, TrafficConfig(safety_radius=1000.0), duration=400.0, record_every=10.0)
    a = r.aircraft
    assert a.arrived_s[0] == pytest.approx(200.0, abs=25.0)  # 20 km and a turn at 100 m/s
    assert a.arrived_s[1] == pytest.approx(130.0, abs=1.0)  # created at 30 s, 10 km at 100 m/s
    # a fly-by turn cuts the corner: a little less than the route; a straight route: 1
    assert 0.9 < a.path_stretch[0] < 1.0 and a.path_stretch[1] == pytest.approx(1.0, abs=1e-3)
    assert np.isnan(r.tracks[0, 1, 0]) and np.isfinite(r.tracks[4, 1, 0])
    assert a.delay_s[1] == pytest.approx(0.0, abs=1.0)


@settings(max_examples=80, deadline=None)
@given(st.lists(st.tuples(finite, finite, speed, speed, st.booleans()), min_size=1, max_size=6), speed, speed,
       st.sampled_from([(0.0, math.inf), (50.0, 150.0), (90.0, 110.0)]))
def test_the_compiled_union_velocity_is_vo_choice(others, vx0, vy0, band):
    """(R6)'s velocity in the traffic engine (:func:`kt.union_velocity2`) is
    :func:`velocity_obstacle_choice_multi` on the known neighbours (the others absent), from the aircraft's own
    velocity, to the last bit where no two candidates tie."""
    from pncag.policies.velocity_obstacle import velocity_obstacle_choice_multi

    K = len(others)
    px = np.array([0.0] + [o[0] for o in others])
    py = np.array([0.0] + [o[1] for o in others])
    vx = np.array([vx0] + [o[2] for o in others])
    vy = np.array([vy0] + [o[3] for o in others])
    known = np.array([o[4] for o in others])
    nb = np.arange(1, K + 1)[None, :]
    got = kt.union_velocity2(0, px, py, vx, vy, nb, np.array([K]), known, 1000.0, band[0], band[1])
    pT = np.stack([px[1:], py[1:]], axis=1)[None]
    vT = np.stack([vx[1:], vy[1:]], axis=1)[None]
    pT = np.where(known[None, :, None], pT, np.nan)
    want, _ = velocity_obstacle_choice_multi(np.zeros((1, 2)), pT, vT, np.array([[vx0, vy0]]), np.array([1000.0]),
                                             np.array([band[0]]), np.array([band[1]]))
    np.testing.assert_allclose(got, want[0], rtol=1e-12, atol=1e-9)
