"""Generated traffic, BlueSky scenario files read and written, and the multi-aircraft geometries."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pncag.core.errors import InputError
from pncag.scenarios.geometries import (GEOMETRY_NAMES, combine, converging, k_intruder_encounters, standard_geometries,
                                        unique_pairs)
from pncag.scenarios.traffic import LEVELS, ScnError, _cas_from_tas, _tas, generate_traffic, read_scn, write_scn


def test_generated_traffic_starts_clear_and_is_seeded():
    tr = generate_traffic(900, 5, 6.0)
    d = np.hypot(*(tr.position[:, None, :2] - tr.position[None, :, :2]).transpose(2, 0, 1))
    same_level = tr.position[:, None, 2] == tr.position[None, :, 2]
    np.fill_diagonal(d, np.inf)
    assert d[same_level].min() >= 2 * 9260.0
    assert set(np.round(tr.position[:, 2], 6)) <= set(np.round(LEVELS, 6))
    speeds = np.linalg.norm(tr.velocity, axis=1)
    assert speeds.min() >= 200.0 and speeds.max() <= 250.0
    assert generate_traffic(900, 5, 6.0).velocity.tobytes() == tr.velocity.tobytes()
    assert generate_traffic(900, 6, 6.0).velocity.tobytes() != tr.velocity.tobytes()
    with pytest.raises(InputError, match="density: expected at most"):
        generate_traffic(100, 1, 50.0)


def test_a_written_scenario_reads_back_as_the_same_traffic(tmp_path):
    tr = generate_traffic(50, 2, 4.0)
    path = tmp_path / "t.scn"
    path.write_text(write_scn(tr, "MVP", zone_radius=9260.0, zone_height=304.8, dt=0.5))
    back = read_scn(path)
    assert back.reso == "MVP" and back.zone_radius == pytest.approx(9260.0) and back.dt == 0.5
    assert back.zone_height == pytest.approx(304.8)
    t = back.traffic
    assert t.names == tr.names
    np.testing.assert_allclose(t.position[:, 2], tr.position[:, 2], atol=0.5)  # whole feet
    # the tangent plane against the ellipsoid BlueSky flies on: within 0.1 % of the distance from the origin
    err = np.linalg.norm(t.position[:, :2] - tr.position[:, :2], axis=1)
    assert np.all(err <= 1e-3 * np.linalg.norm(tr.position[:, :2], axis=1) + 0.5)
    np.testing.assert_allclose(np.linalg.norm(t.velocity, axis=1), np.linalg.norm(tr.velocity, axis=1), rtol=1e-4)  # CAS to 0.01 kt


def test_true_and_calibrated_airspeeds_invert_each_other():
    for alt in (0.0, 5000.0, 9144.0, 12000.0):
        for tas in (100.0, 230.0):
            assert _tas(_cas_from_tas(tas, alt), alt) == pytest.approx(tas, rel=1e-9)
    assert _tas(250.0, 0.0) == pytest.approx(250.0 * 1852 / 3600, rel=1e-3)  # CAS = TAS at sea level


def test_scn_timed_commands_routes_and_settings(tmp_path):
    path = tmp_path / "s.scn"
    path.write_text("# a comment\n00:00:00.00>ASAS ON\n00:00:00.00>RESO PNCAG\n00:00:00.00>ZONER 3\n"
                    "00:00:00.00>CRE A B738 52.0 4.0 90 FL200 250\n00:00:00.00>ADDWPT A 52.0 4.5 FL200\n"
                    "00:00:00.00>DEST A 52.2 4.8\n00:00:20.00>CRE B A320 52.1 4.2 180 20000 250\n"
                    "00:00:30.00>HOLD\n")
    s = read_scn(path)
    assert s.reso == "PNCAG" and s.zone_radius == pytest.approx(3 * 1852.0) and s.held
    t = s.traffic
    assert list(t.created) == [0.0, 20.0] and list(t.n_waypoints) == [2, 1]
    assert t.velocity[0, 0] > 0 and abs(t.velocity[0, 1]) < 1e-9  # heading 90: east
    assert t.velocity[1, 1] < 0  # heading 180: south
    assert t.waypoints[0, 1, 1] > t.waypoints[0, 0, 1]  # DEST after the ADDWPT, further north


def test_a_malformed_scn_names_the_line(tmp_path):
    path = tmp_path / "m.scn"
    path.write_text("00:00:00.00>CRE A B738 52.0 4.0 90 FL200 250\n00:00:05.00>SPD A 300\n")
    with pytest.raises(ScnError, match=r"m.scn, line 2: expected one of the commands CRE"):
        read_scn(path)


def test_standard_geometries():
    scenes = standard_geometries()
    assert [s.name for s in scenes] == list(GEOMETRY_NAMES)
    for s in scenes[:4]:  # each heads for the opposite point through the centre
        np.testing.assert_allclose(s.goal, -s.position, atol=1e-9)
        u = s.velocity / np.linalg.norm(s.velocity, axis=1)[:, None]
        np.testing.assert_allclose(u, -s.position / np.linalg.norm(s.position, axis=1)[:, None], atol=1e-12)
    c = converging(8)
    t = np.linalg.norm(c.position, axis=1) / np.linalg.norm(c.velocity, axis=1)
    assert np.ptp(t) < 1e-9  # all at the centre together
    sc = combine(scenes)
    assert len(sc) == 3 + 4 + 8 + 20 + 3
    assert unique_pairs(sc.others).sum() == 3 + 6 + 28 + 190 + 3  # pairs only within a geometry
    for i in range(len(sc)):
        js = sc.others[i][sc.others[i] >= 0]
        assert np.all(sc.group[js] == sc.group[i])


def test_k_intruder_encounters_have_the_drawn_miss_distances():
    p, v, goal, pT, vT = k_intruder_encounters(50, 4, 3, safety_radius=1000.0)
    w = v[:, None] - vT
    r = pT - p[:, None]
    t_cpa = np.sum(r * w, axis=2) / np.sum(w * w, axis=2)
    miss = np.linalg.norm(r - w * t_cpa[..., None], axis=2)
    assert np.all(miss < 1000.0) and np.all((t_cpa >= 40.0 - 1e-9) & (t_cpa <= 120.0 + 1e-9))
    again = k_intruder_encounters(60, 4, 3, safety_radius=1000.0)
    np.testing.assert_array_equal(again[3][:50], pT)  # each encounter its own stream
    assert math.isclose(np.linalg.norm(v[0]), 100.0)
