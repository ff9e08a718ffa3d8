"""The ``daidalus`` method (uses ../shared/vendor/daidalus through the daidalus extra): DAIDALUS's guidance
flown in the closed loop, on conflicts whose answers are known, and by the commands that fly it."""

import json
import math

import numpy as np
import pytest

from pncag.cli import main
from pncag.core.constants import DMOD, ZTHR
from pncag.core.errors import InputError
from pncag.model import GuidanceConfig, SimulationConfig
from pncag.model.intruders import ConstantVelocityIntruders
from pncag.policies.base import AircraftLimits
from pncag.policies.daidalus import DaidalusPolicy, PilotModel
from pncag.sim.loop import simulate

pytestmark = pytest.mark.slow

V = 60.0  # m/s
T_CPA = 120.0  # s
LIMITS = AircraftLimits(accel_limit=0.25 * 9.80665)


def crossing(angles, dz=0.0):
    """Ownships north at V from the origin; intruders at V meeting them at t = T_CPA from the given angles
    (0: head-on), ``dz`` above."""
    M = len(angles)
    p = np.zeros((M, 3)) if dz is not None else np.zeros((M, 2))
    v = np.tile([0.0, V, 0.0], (M, 1))
    goal = np.tile([0.0, 20_000.0, 0.0], (M, 1))
    meet = np.array([0.0, V * T_CPA, dz])
    vT = np.stack([V * np.sin(np.pi + angles), V * np.cos(np.pi + angles), np.zeros(M)], 1)
    return p, v, goal, meet - vT * T_CPA, vT


def fly(policy, p, v, goal, pT, vT, D=2, **kw):
    g = GuidanceConfig(safety_radius=DMOD, half_height=None if D == 2 else ZTHR)
    return simulate(policy, p[:, :D], v[:, :D], goal[:, :D], ConstantVelocityIntruders(pT[:, :D], vT[:, :D]), g,
                    limits=LIMITS, simulation=SimulationConfig(t_max=600.0), record=True, **kw)


def test_daidalus_keeps_well_clear_of_straight_line_conflicts_turning_at_its_rate():
    angles = np.linspace(0.0, np.pi, 8, endpoint=False) + 0.01
    p, v, goal, pT, vT = crossing(angles)
    from pncag.policies.nominal import NoAvoidance

    assert fly(NoAvoidance(), p, v, goal, pT, vT).well_clear_violation.all()
    r = fly(DaidalusPolicy(), p, v, goal, pT, vT)
    assert not r.well_clear_violation.any()
    assert np.all(r.min_separation > DMOD)
    assert np.all(r.avoidance_entries == 1)  # one resolution, then home when the bands clear the way
    assert np.all(r.arrival_time > 0)
    # the turn at DAIDALUS's 3 deg/s (V omega = 3.1 m/s^2 at 60 m/s), within the 0.25 g limit
    assert np.all(r.max_avoidance_accel <= V * math.radians(3.0) * 1.05)


def test_the_do365_pilot_starts_5_s_after_the_automation():
    p, v, goal, pT, vT = crossing(np.array([0.01, 0.8]))
    times = []
    for pilot in ("automation", "do365"):
        r = fly(DaidalusPolicy(pilot=pilot), p, v, goal, pT, vT)
        tr = r.trajectories
        times.append(tr.t[np.argmax(tr.mode == 1, axis=1)])
        assert not r.well_clear_violation.any()
    np.testing.assert_allclose(times[1] - times[0], 5.0, atol=1e-6)
    assert PilotModel.named("do365") == PilotModel(5.0, 3.0)


def test_a_vertical_resolution_changes_the_vertical_speed_only():
    p, v, goal, pT, vT = crossing(np.array([0.01, 0.5]), dz=50.0)
    r = fly(DaidalusPolicy(plane="vertical"), p, v, goal, pT, vT, D=3)
    tr = r.trajectories
    resolving = tr.mode == 1
    assert resolving.any(axis=1).all()
    vel = tr.state[..., 3:6]
    assert np.nanmax(np.abs(vel[..., 0][resolving])) < 1e-6  # no turn: still north
    assert np.nanmax(np.abs(vel[..., 2])) > 1.0  # a climb or a descent
    assert not r.well_clear_violation.any()


def test_every_intruder_is_given_to_daidalus():
    """One ownship against two intruders converging from either side: avoiding one alone flies into the
    other; DAIDALUS given both keeps well clear of both."""
    p, v, goal, pT, vT = crossing(np.array([0.6, -0.6]))
    pT, vT = pT[None, :, :2], vT[None, :, :2]
    g = GuidanceConfig(safety_radius=DMOD)
    r = simulate(DaidalusPolicy(), p[:1, :2], v[:1, :2], goal[:1, :2], ConstantVelocityIntruders(pT, vT), g,
                 limits=LIMITS, simulation=SimulationConfig(t_max=300.0))
    assert r.pair_min_separation.shape == (1, 2)
    assert not r.well_clear_violation.any() and np.all(r.pair_min_separation > DMOD)


@pytest.mark.parametrize("kw, fragment", [
    ({"period": 0.0}, "period: expected a time > 0 s, found 0.0"),
    ({"plane": "up"}, "plane: expected any, horizontal or vertical, found 'up'"),
    ({"pilot": "ace"}, "pilot: expected one of automation, do365, found 'ace'"),
    ({"pilot": PilotModel}, None),
])
def test_bad_options_are_named(kw, fragment):
    if fragment is None:
        with pytest.raises(InputError, match=r"pilot.first: expected a delay >= 0 s, found -1"):
            PilotModel(-1.0, 0.0)
        return
    with pytest.raises(InputError, match=fragment):
        DaidalusPolicy(**kw)


@pytest.mark.engine
def test_the_commands_fly_daidalus(tmp_path, capsys):
    out = tmp_path / "campaign"
    assert main(["campaign", "--n", "12", "--seed", "3", "--methods", "pncag,daidalus,daidalus-pilot",
                 "--surveillance", "perfect,adsb", "--in-process", "--out", str(out), "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    got = {(r["method"], r["surveillance"]) for r in rows}
    assert got == {(m, s) for m in ("pncag", "daidalus", "daidalus-pilot") for s in ("perfect", "adsb")}
    import pandas as pd

    table = pd.read_parquet(out / "results.parquet")
    d = table[table["method"] == "daidalus"]
    assert len(d) == 24 and d["avoidance_entries"].sum() > 0
    # the time of the first loss of well clear is given exactly where there is one
    assert (d["lowc"] == d["lowc_time_s"].notna()).all()


def test_a_daidalus_decision_is_one_update_a_period():
    from pncag.experiments.decision_cost import decision_cost

    r = decision_cost(("daidalus",), n=2, seed=5)
    for q in r["rows"]:
        if q["method"] == "daidalus":
            # one update of DAIDALUS per second of flight of each encounter (and one at the start)
            assert q["flight_s"] - 2 <= q["decisions"] <= q["flight_s"] + 2
            assert q["decision_vs_pncag"] > 1.0  # a Java call sequence per ownship against a vectorised law


def test_daidalus_given_a_cylinder_alerts_on_that_cylinder_alone():
    from pncag.daidalus import Daidalus

    levels = {}
    for volume in (None, (1000.0, 150.0)):
        daa = Daidalus()
        if volume:
            daa.set_volume(*volume)
        daa.set_ownship((0.0, 0.0, 3000.0), (0.0, 100.0, 0.0))
        beside = daa.add_traffic((1100.0, 0.0, 3000.0), (0.0, 100.0, 0.0))  # 1,100 m abeam, not closing
        ahead = daa.add_traffic((0.0, 1.0e4, 3100.0), (0.0, -100.0, 0.0))  # head-on, 100 m above
        levels[volume] = (daa.alert_level(beside), daa.alert_level(ahead), daa.time_to_violation(ahead))
    # DO-365: 1,100 m is within DMOD (4,000 ft = 1,219 m): a warning; the cylinder of 1,000 m: no alert
    assert levels[None][0] == 3 and levels[(1000.0, 150.0)][0] == 0
    # the head-on intruder enters the 1,000 m cylinder (100 m < 150 m) after (10,000 - 1,000) / 200 s
    assert levels[(1000.0, 150.0)][1] >= 2
    assert levels[(1000.0, 150.0)][2] == pytest.approx(45.0, abs=0.01)
    with pytest.raises(InputError, match="radius: expected a distance > 0 m"):
        Daidalus().set_volume(0.0, 150.0)
    with pytest.raises(InputError, match="volume: expected two distances > 0 m"):
        DaidalusPolicy(volume=(1000.0, -1.0))


def test_the_example_daa_file_is_flown_clear_of_both_intruders(tmp_path, capsys):
    from pathlib import Path

    example = Path(__file__).resolve().parents[2] / "examples" / "two_intruders.daa"
    assert main(["simulate", str(example), "--out", str(tmp_path / "none"), "--method", "none", "--json"]) == 0
    unequipped = {r["case"]: r for r in json.loads(capsys.readouterr().out)}
    assert main(["simulate", str(example), "--out", str(tmp_path / "daa"), "--method", "daidalus", "--json"]) == 0
    flown = {r["case"]: r for r in json.loads(capsys.readouterr().out)}
    assert set(flown) == set(unequipped) == {"two_intruders_crossing", "two_intruders_head_on"}
    # unequipped, the crossing intruder collides at t = 60 s and the head-on one passes 30 m above
    assert unequipped["two_intruders_crossing"]["nmac"] and unequipped["two_intruders_head_on"]["nmac"]
    for case, r in flown.items():
        assert not r["nmac"], case
        assert r["avoidance_time_s"] > 0, case


def test_every_aircraft_of_a_converging_scene_flies_daidalus_and_arrives():
    # three aircraft converging on one point, each avoiding the others with its own DAIDALUS: in 2-D, where
    # the return looks for a conflict-free direction and may find none
    from pncag.core.constants import NMAC_DISTANCE
    from pncag.scenarios.geometries import geometry

    sc = geometry("converging-3")
    res = simulate(DaidalusPolicy(), sc.position, sc.velocity, sc.goal, sc.intruders, GuidanceConfig(),
                   simulation=SimulationConfig(dt=0.1, t_max=600.0))
    assert np.all(np.isfinite(res.arrival_time))
    assert np.all(res.min_separation > NMAC_DISTANCE)
    assert np.all(res.avoidance_entries >= 1)


@pytest.mark.engine
@pytest.mark.parametrize("seed", [0, 1])
def test_daidalus_in_the_traffic_engine_is_the_closed_loops_single_encounter(seed):
    # the traffic engine decides DAIDALUS in Python at each detection; with a detection every step it is the
    # loop's encounter, as it is for PNCAG and MVP (tests/sim/test_traffic.py)
    from pncag.sim.traffic import Traffic, TrafficConfig, simulate_traffic
    from tests.sim.test_traffic import _two

    p0, v0, g0, pT, vT = _two(seed)
    limits = AircraftLimits.none(9.80665)
    traffic = Traffic(np.array([p0, pT]), np.array([v0, vT]), np.array([[g0], [pT + 1000 * vT]]), [1, 1], 0.0,
                      [True, False])
    cfg = TrafficConfig(method="daidalus-cylinder", safety_radius=1000.0, half_height=300.0, sensor_range=1e6,
                        dt=0.1, detect_every=0.1, limits=limits, resolution_margin=1.0)
    got = simulate_traffic(traffic, cfg, duration=400.0)
    ref = simulate(DaidalusPolicy(plane="horizontal", volume=(1000.0, 300.0)), p0[None], v0[None], g0[None],
                   (pT[None], vT[None]), GuidanceConfig(safety_radius=1000.0, half_height=300.0), limits=limits,
                   simulation=SimulationConfig(dt=0.1, t_max=400))
    a = got.aircraft.iloc[0]
    assert ref.avoidance_entries[0] >= 1  # a real encounter
    assert not ref.los[0]
    assert a.arrived_s == pytest.approx(ref.arrival_time[0], abs=1e-9)
    assert a.accel_integral_mps == pytest.approx(ref.accel_integral[0], rel=1e-9)
    assert a.resolving_s == pytest.approx(ref.avoidance_time[0], abs=1e-9)
    assert got.pairs.min_separation_m.min() == pytest.approx(ref.min_horizontal_separation[0], rel=1e-9)


@pytest.mark.engine
def test_pncag_traffic_flies_daidalus(tmp_path, capsys):
    out = tmp_path / "traffic"
    assert main(["traffic", "--generate", "6", "--seed", "3", "--method", "daidalus-cylinder", "--duration", "300",
                 "--out", str(out), "--json"]) == 0
    got = json.loads(capsys.readouterr().out)
    assert got["method"] == "daidalus-cylinder" and got["aircraft"] == 6
    assert (out / "pairs.parquet").is_file() and (out / "aircraft.parquet").is_file()
