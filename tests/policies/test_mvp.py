"""MVP: equal to BlueSky's own MVP, and it moves the predicted closest approach to the edge of the zone."""

from types import SimpleNamespace

import numpy as np
import pytest

from pncag.core.geometry import closest_approach
from pncag.policies.mvp import mvp_velocity_change, state_based_conflict


def _conflicts(rng, n, R=1000.0):
    rows = []
    while len(rows) < n:
        d = rng.uniform(1.5, 30.0) * R
        qdr = rng.uniform(0, 360)
        d_rel = d * np.array([np.sin(np.radians(qdr)), np.cos(np.radians(qdr))])
        v = rng.uniform(60, 250) * np.array([np.cos(a := rng.uniform(-np.pi, np.pi)), np.sin(a)])
        miss = rng.uniform(0.0, 0.95) * R * rng.choice([-1, 1])
        t_cpa = rng.uniform(30, 200)
        # intruder velocity making the miss distance `miss` at t_cpa
        w = -(d_rel + miss * np.array([-d_rel[1], d_rel[0]]) / d) / t_cpa  # v_T - v
        rows.append((qdr, d, d_rel, v, v + w))
    return rows


def test_equals_bluesky_mvp():
    mvp = pytest.importorskip("bluesky.traffic.asas.mvp", reason="the bluesky extra is installed by make test")
    rng = np.random.default_rng(4)
    R = 1000.0
    for qdr, dist, d_rel, v1, v2 in _conflicts(rng, 200, R):
        v_rel = v2 - v1
        t_cpa = -np.dot(d_rel, v_rel) / np.dot(v_rel, v_rel)
        own = SimpleNamespace(gseast=np.array([v1[0]]), gsnorth=np.array([v1[1]]), vs=np.array([0.0]), alt=np.array([3000.0]))
        intr = SimpleNamespace(gseast=np.array([v2[0]]), gsnorth=np.array([v2[1]]), vs=np.array([0.0]), alt=np.array([3000.0]))
        conf = SimpleNamespace(rpz=np.array([R, R]), hpz=np.array([300.0, 300.0]), dtlookahead=np.array([300.0]))
        this = SimpleNamespace(resofach=1.0, resofacv=1.0)
        with np.errstate(invalid="ignore"):  # BlueSky divides 0 by 0 for the vertical part when vs = 0
            dv_bs, _ = mvp.MVP.MVP(this, own, intr, conf, qdr, dist, t_cpa, 100.0, 0, 0)
        dv = mvp_velocity_change(d_rel[None], v_rel[None], np.array([R]))[0]
        np.testing.assert_allclose(dv, dv_bs[:2], rtol=1e-10, atol=1e-12)


def test_moves_closest_approach_to_the_zone_edge():
    rng = np.random.default_rng(8)
    R = 1000.0
    rows = _conflicts(rng, 500, R)
    d_rel = np.array([r[2] for r in rows])
    v = np.array([r[3] for r in rows])
    v_T = np.array([r[4] for r in rows])
    dv = mvp_velocity_change(d_rel, v_T - v, np.full(len(rows), R))
    _, d_before = closest_approach(d_rel, v - v_T)
    _, d_after = closest_approach(d_rel, (v - dv) - v_T)
    assert np.all(d_before < R)
    # with the erratum the new straight-line miss distance is the zone radius
    exact = d_before > 10.0
    assert exact.sum() > 480
    np.testing.assert_allclose(d_after[exact], R, rtol=1e-9)
    # below 10 m BlueSky substitutes a 10 m miss normal to the line of sight: close to the edge, not on it
    assert np.all(d_after[~exact] > 0.95 * R)


def test_conflict_detection_matches_the_look_ahead():
    d_rel = np.array([[10_000.0, 0.0], [10_000.0, 0.0], [10_000.0, 0.0], [-10_000.0, 0.0]])
    v_rel = np.array([[-100.0, 0.0], [-10.0, 0.0], [-100.0, 0.0], [-100.0, 0.0]])  # v_T - v
    d_rel[2, 1] = 1500.0  # misses by 1.5 km
    got = state_based_conflict(d_rel, v_rel, np.full(4, 1000.0), lookahead=300.0)
    # 1: enters the zone at 90 s; 2: at 900 s, beyond the look-ahead; 3: never; 4: diverging
    assert got.tolist() == [True, False, False, False]


def test_equals_bluesky_mvp_in_3d_with_its_vertical_component():
    mvp = pytest.importorskip("bluesky.traffic.asas.mvp", reason="the bluesky extra is installed by make test")
    from pncag.policies.mvp import _entry_time, mvp_velocity_change_3d

    rng = np.random.default_rng(5)
    R, H, look = 1000.0, 150.0, 300.0
    checked = 0
    for qdr, dist, d_rel, v1, v2 in _conflicts(rng, 200, R):
        vs1, vs2 = rng.uniform(-8, 8, 2) * (rng.random(2) < 0.8)  # some level, most climbing or descending
        dz = rng.uniform(-2 * H, 2 * H)
        d3 = np.array([*d_rel, dz])
        v_rel = np.array([*(v2 - v1), vs2 - vs1])
        t_cpa = -np.dot(d_rel, v_rel[:2]) / np.dot(v_rel[:2], v_rel[:2])
        t_los = _entry_time(d3[None], v_rel[None], R, H)[0]
        own = SimpleNamespace(gseast=np.array([v1[0]]), gsnorth=np.array([v1[1]]), vs=np.array([vs1]), alt=np.array([3000.0]))
        intr = SimpleNamespace(gseast=np.array([v2[0]]), gsnorth=np.array([v2[1]]), vs=np.array([vs2]),
                               alt=np.array([3000.0 + dz]))
        conf = SimpleNamespace(rpz=np.array([R, R]), hpz=np.array([H, H]), dtlookahead=np.array([look]))
        this = SimpleNamespace(resofach=1.0, resofacv=1.0)
        with np.errstate(invalid="ignore", divide="ignore"):
            dv_bs, _ = mvp.MVP.MVP(this, own, intr, conf, qdr, dist, t_cpa, t_los, 0, 0)
        if not np.all(np.isfinite(dv_bs)):
            continue  # BlueSky divides by a zero time to the loss of separation inside the zone
        dv = mvp_velocity_change_3d(d3[None], v_rel[None], np.array([R]), np.array([H]), look)[0]
        np.testing.assert_allclose(dv[:2], dv_bs[:2], rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(dv[2], 0.5 * dv_bs[2], rtol=1e-10, atol=1e-12)  # halved, as BlueSky resolves
        checked += 1
    assert checked > 150


@pytest.mark.slow
def test_mvp_resolves_generated_3d_conflicts_around_the_cylinder():
    from pncag.policies import AircraftLimits
    from pncag.policies.mvp import ModifiedVoltagePotential
    from pncag.scenarios.generator import generate_encounters_3d
    from pncag.model import GuidanceConfig
    from pncag.sim.loop import simulate

    g = generate_encounters_3d(120, np.random.default_rng(21), "conflicts", 1000.0, 150.0)
    P, V, G, PT, VT = g.states()
    r = simulate(ModifiedVoltagePotential(), P, V, G, (PT, VT), guidance=GuidanceConfig(half_height=150.0), limits=AircraftLimits())
    assert r.los.mean() < 0.05 and r.arrived.all()
