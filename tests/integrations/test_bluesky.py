"""PNCAG inside BlueSky 1.1.1 (the ``bluesky`` extra, installed by ``make test``)."""

import json
import math
from types import SimpleNamespace

import numpy as np
import pytest

from pncag.cli import main
from pncag.integrations.bluesky_runner import BlueSkyCommandError, run_scenario
from pncag.integrations.bluesky_scenarios import head_on_scn, paper_case_scn, scenario_path, traffic_scn, \
    vertical_head_on_scn

#: compiles or runs the numba engine, the comparisons or BlueSky: left out of `make test-fast`
pytestmark = pytest.mark.engine


@pytest.mark.parametrize("name, zone", [("case_I", 1000.0), ("case_II", 1000.0), ("case_III", 1000.0), ("head_on", 5556.0)])
def test_pncag_resolves_paper_cases_and_head_on(name, zone):
    r = run_scenario(scenario_path(name), "PNCAG")
    assert r.conflicts >= 1
    assert r.los == 0
    assert zone <= r.min_separation_m < 1.1 * zone
    assert r.resolve_calls > 0 and 1.0 <= r.path_stretch < 1.02


def test_without_resolution_the_paper_case_loses_separation():
    r = run_scenario(scenario_path("case_II"), "OFF")
    assert r.los == 1 and r.min_separation_m < 100.0


def test_traffic_scenario_runs_and_reports():
    r = run_scenario(scenario_path("traffic_200"), "PNCAG")
    assert r.conflicts > 0 and math.isfinite(r.min_separation_m) and r.sim_s == pytest.approx(600.0, abs=1.0)
    assert len(r.min_separation_per_pair_m) > 0 and r.path_stretch >= 1.0


def test_shipped_scenarios_are_what_the_writer_writes():
    for name in ("I", "II", "III"):
        assert scenario_path(f"case_{name}").read_text() == paper_case_scn(name)
    assert scenario_path("head_on").read_text() == head_on_scn()
    assert scenario_path("vertical_head_on").read_text() == vertical_head_on_scn()
    assert scenario_path("traffic_200").read_text() == traffic_scn()


def test_plugin_is_discoverable_and_selectable():
    import ast

    from pncag.integrations import bluesky_plugin

    tree = ast.parse(open(bluesky_plugin.__file__).read())
    assert any(isinstance(n, ast.FunctionDef) and n.name == "init_plugin" for n in tree.body)
    assert bluesky_plugin.init_plugin() == {"plugin_name": "PNCAG", "plugin_type": "sim"}
    assert bluesky_plugin.PNCAG.__name__ == "PNCAG"  # RESO PNCAG selects it by class name


def test_bad_command_in_scenario_is_reported(tmp_path):
    scn = tmp_path / "bad.scn"
    scn.write_text("00:00:00.00>CRE AC1 A320 52 4 0 FL200 250\n00:00:00.00>CRE AC2 A320 52 4.1 180 FL200 250\n"
                   "00:00:00.00>FLYTOTHEMOON AC1\n00:01:00.00>QUIT\n")
    with pytest.raises(BlueSkyCommandError, match="FLYTOTHEMOON"):
        run_scenario(scn, "PNCAG")


def test_cli_json_and_errors(tmp_path, capsys):
    pairs = tmp_path / "pairs.csv"
    assert main(["bluesky", str(scenario_path("case_III")), "--json", "--pairs", str(pairs)]) == 0
    obj = json.loads(capsys.readouterr().out)
    lines = pairs.read_text().splitlines()
    assert lines[0] == "pair,min_separation_m" and lines[1].startswith("OBS-OWN,")
    assert float(lines[1].split(",")[1]) == pytest.approx(obj["min_separation_m"], abs=1e-3)
    assert list(obj) == ["reso", "conflicts", "los", "min_separation_m", "vertical_separation_at_min_m",
                         "path_stretch", "max_altitude_change_m", "wall_s"]
    assert obj["reso"] == "PNCAG" and obj["los"] == 0
    assert main(["bluesky", str(tmp_path / "absent.scn")]) == 2
    assert "no such file" in capsys.readouterr().err
    assert main(["bluesky", str(scenario_path("case_I")), "--reso", "ORCA"]) == 2
    assert ("--reso: expected one of OFF, PNCAG, PNCAGROBUST, PNCAG3D, MVP (BlueSky's names of the methods none, pncag, "
            "pncag-robust, pncag-3d, mvp), found 'ORCA'") in capsys.readouterr().err
    bad = tmp_path / "bad.scn"
    bad.write_text("00:00:00.00>CRE AC1 A320 52 4 0 FL200 250\n00:00:00.00>CRE AC2 A320 52 4.1 180 FL200 250\n"
                   "00:00:00.00>FLYTOTHEMOON AC1\n00:01:00.00>QUIT\n")
    assert main(["bluesky", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "BlueSky rejected a command" in err and "FLYTOTHEMOON" in err
    assert "Traceback (most recent call last)" not in err.split("pncag: error")[-1]
    noquit = tmp_path / "noquit.scn"
    noquit.write_text("00:00:00.00>CRE AC1 A320 52 4 0 FL200 250\n00:00:00.00>CRE AC2 A320 52 4.1 180 FL200 250\n")
    assert main(["bluesky", str(noquit)]) == 2
    assert "expected a QUIT in the scenario or a --duration" in capsys.readouterr().err


def test_resolve_benchmark_reports_both_methods(capsys):
    assert main(["bluesky-bench", "--sizes", "30", "--minutes", "1", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [(r["aircraft"], r["reso"]) for r in rows] == [(30, "PNCAG"), (30, "MVP")]
    for r in rows:
        assert r["resolve_calls"] > 0 and r["resolve_ms_per_call"] > 0 and r["resumenav_ms_per_call"] > 0
    assert main(["bluesky-bench", "--sizes", "1"]) == 2


def test_a_run_leaves_no_temporary_folder_behind(tmp_path):
    import os
    import subprocess
    import sys

    env = {**os.environ, "TMPDIR": str(tmp_path)}
    proc = subprocess.run([sys.executable, "-m", "pncag", "bluesky", str(scenario_path("case_III")), "--json"],
                          capture_output=True, text=True, env=env, check=False)
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["los"] == 0
    assert not list(tmp_path.glob("pncag-bluesky-*"))


def test_pairs_file_is_not_overwritten_without_force(tmp_path, capsys):
    pairs = tmp_path / "pairs.csv"
    pairs.write_text("earlier\n")
    assert main(["bluesky", str(scenario_path("case_III")), "--pairs", str(pairs)]) == 2
    assert f"--pairs: {pairs} exists; expected a new file, or --force to overwrite it" in capsys.readouterr().err
    assert pairs.read_text() == "earlier\n"
    assert main(["bluesky", str(scenario_path("case_III")), "--pairs", str(pairs), "--force", "--json"]) == 0
    assert pairs.read_text().startswith("pair,min_separation_m\n")


@pytest.mark.parametrize("content, fragment", [
    (bytes(range(256)) * 4, "expected a text scenario file (BlueSky .scn), found binary data at byte 128"),
    (b"", "expected at least two aircraft (CRE commands) for a separation to measure, found 0"),
    (b"# only a comment\n", "expected at least two aircraft (CRE commands) for a separation to measure, found 0"),
    (b"00:00:00.00>CRE AC1 A320 52 4 0 FL200 250\n00:01:00.00>QUIT\n", "expected at least two aircraft"),
    (b"00:00:00.00>CRE AC1 A320 95 4 0 FL200 250\n00:00:00.00>CRE AC2 A320 52 4.1 180 FL200 250\n",
     "line 1: CRE AC1: lat: expected a number in [-90, 90], found '95'"),
    (b"00:00:00.00>CRE AC1 A320 52 4 0 FL200 250\n00:00:00.00>CRE AC2 A320 52 190 180 FL200 250\n",
     "line 2: CRE AC2: lon: expected a number in [-180, 180], found '190'"),
    (b"00:00:00.00>CRE AC1 A320 52 4 0 FL200 abc\n00:00:00.00>CRE AC2 A320 52 4.1 180 FL200 250\n",
     "line 1: CRE AC1: spd: expected a number, found 'abc'"),
    (b"00:00:00.00>CRE AC1 A320 52 4\n", "line 1: CRE: expected acid, type, lat, lon, hdg, alt, spd, found 4 arguments"),
])
def test_scenario_files_bluesky_would_misread_are_refused(tmp_path, capsys, content, fragment):
    scn = tmp_path / "bad.scn"
    scn.write_bytes(content)
    assert main(["bluesky", str(scn), "--duration", "60", "--json"]) == 2
    out, err = capsys.readouterr()
    assert f"{scn}: {fragment}" in err and "Traceback" not in err and out == ""


def test_an_unknown_aircraft_type_is_flown_as_bluesky_flies_it(tmp_path, capsys):
    """BlueSky flies a type its performance model does not know as its default type, with a warning; so does
    ``pncag bluesky``, and it says so."""
    from pncag.integrations.bluesky_runner import check_scenario_text

    path = tmp_path / "odd.scn"
    path.write_text(head_on_scn().replace("CRE AC1 A320", "CRE AC1 XXXX9"))
    said = []
    check_scenario_text(path, warn=said.append)
    assert len(said) == 1 and "the aircraft type 'XXXX9' is not in BlueSky's performance model" in said[0]
    assert main(["bluesky", str(path), "--reso", "MVP", "--json"]) == 0
    out, err = capsys.readouterr()
    assert "BlueSky flies it as its default type, and so does this run" in err
    got = json.loads(out)
    assert got["reso"] == "MVP" and got["los"] == 0 and got["min_separation_m"] > 0


def test_shipped_scenarios_pass_the_check():
    from pncag.integrations.bluesky_runner import check_scenario_text

    for name in ("case_I", "case_II", "case_III", "head_on", "traffic_200"):
        assert "CRE" in check_scenario_text(scenario_path(name))


def test_pncag3d_resolves_vertically_where_that_is_the_better_way_and_horizontally_at_one_level():
    vertical = run_scenario(scenario_path("vertical_head_on"), "PNCAG3D")
    flat = run_scenario(scenario_path("vertical_head_on"), "PNCAG")
    assert vertical.los == 0 and flat.los == 0
    # the zone is 5 NM by 1,000 ft: a climb and a descent clear it, with no detour
    assert vertical.vertical_separation_at_min_m > 304.8 and vertical.max_altitude_change_m > 100.0
    assert vertical.path_stretch < 1.0001 < flat.path_stretch
    assert flat.min_separation_m > 9000.0 and flat.max_altitude_change_m == 0.0
    level = run_scenario(scenario_path("case_II"), "PNCAG3D")
    assert level.los == 0 and level.max_altitude_change_m == 0.0 and level.min_separation_m >= 1000.0


PAIR = "00:00:00.00>CRE AC1 A320 52 4 90 FL200 250\n00:00:00.00>CRE AC2 A320 52 4.5 270 FL200 250\n"


@pytest.mark.parametrize("line, reso, fragment", [
    ("00:00:00.00>RESO PNCAG\n", "MVP", "line 3: RESO PNCAG: the scenario sets its own resolution method, which "
                                        "would override --reso MVP"),
    ("00:00:00.00>RESO,OFF\n", "PNCAG", "line 3: RESO OFF: the scenario sets its own resolution method"),
    ("00:00:00.00>ASAS OFF\n", "MVP", "line 3: ASAS OFF: the scenario turns conflict detection off"),
])
def test_a_resolution_line_of_the_scenario_does_not_override_the_flag(tmp_path, capsys, line, reso, fragment):
    scn = tmp_path / "own_reso.scn"
    scn.write_text(PAIR + line + "00:05:00.00>QUIT\n")
    assert main(["bluesky", str(scn), "--reso", reso, "--json"]) == 2
    out, err = capsys.readouterr()
    assert f"{scn}: {fragment}" in err and "Traceback" not in err and out == ""


def test_a_resolution_line_that_agrees_with_the_flag_is_flown(tmp_path, capsys):
    scn = tmp_path / "same_reso.scn"
    scn.write_text(PAIR + "00:00:00.00>RESO MVP\n00:05:00.00>QUIT\n")
    assert main(["bluesky", str(scn), "--reso", "MVP", "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert r["reso"] == "MVP"


def test_the_robust_pncag_resolves_in_bluesky_with_its_own_terms():
    """``RESO PNCAGROBUST`` is the table's ``pncag-robust`` in BlueSky: the head-on pair is resolved, and (R1)
    turns earlier than the paper's law, so the closest approach differs."""
    robust = run_scenario(scenario_path("head_on"), "PNCAGROBUST")
    paper = run_scenario(scenario_path("head_on"), "PNCAG")
    assert robust.reso == "PNCAGROBUST" and robust.los == 0 and paper.los == 0
    assert robust.min_separation_m != pytest.approx(paper.min_separation_m, rel=1e-6)


@pytest.fixture(autouse=True)
def _reset_resolution_methods(monkeypatch):
    """BlueSky keeps one resolution entity between runs: a method a test makes and calls directly is reset
    before and after the test, so its episodes, union and resolution pairs do not reach a later run."""
    made = []
    from pncag.integrations.bluesky_runner import _init_bluesky

    _init_bluesky()
    from pncag.integrations import bluesky_plugin

    for cls in (bluesky_plugin.PNCAG, bluesky_plugin.PNCAG3D, bluesky_plugin.PNCAGROBUST):
        init = cls.__init__

        def tracked(self, _init=init):
            _init(self)
            made.append(self)
        monkeypatch.setattr(cls, "__init__", tracked)
    yield
    monkeypatch.undo()
    for method in made:
        method.reset()


def _traffic(east_north, velocity):
    """BlueSky's traffic arrays for aircraft at ``east_north`` [m] (around 52 N, 4 E, at 6,000 m) flying
    ``velocity`` (east, north) [m/s], as :meth:`PNCAG.resolve` reads them."""
    import pymap3d

    lat, lon, _ = pymap3d.enu2geodetic(east_north[:, 0], east_north[:, 1], 0.0, 52.0, 4.0, 0.0)
    n = len(east_north)
    trk = np.degrees(np.arctan2(velocity[:, 0], velocity[:, 1])) % 360
    alt = np.full(n, 6000.0)
    return SimpleNamespace(id=[f"AC{k}" for k in range(n)], lat=lat, lon=lon, alt=alt, vs=np.zeros(n),
                           gseast=velocity[:, 0].copy(), gsnorth=velocity[:, 1].copy(),
                           ap=SimpleNamespace(trk=trk, tas=np.hypot(velocity[:, 0], velocity[:, 1]), vs=np.zeros(n),
                                              alt=alt),
                           perf=SimpleNamespace(vmin=np.full(n, 1.0), vmax=np.full(n, 1000.0)))


@pytest.mark.parametrize("reso, east_speed, flips", [("PNCAGROBUST", 60.0, True), ("PNCAGROBUST", 20.0, False),
                                                     ("PNCAG", 60.0, False)])
def test_the_robust_pncags_side_follows_the_geometry_in_bluesky(reso, east_speed, flips):
    """(R3) in the plugin: AC1 20 km north and 600 m east of AC0, head-on at 200 m/s each. Then
    ``v_rel = (0, 400)`` and ``r x v_rel = 600 * 400 > 0``: the episode opens on side +1. AC1 then flies
    ``east_speed`` m/s west. ``v_rel = (east_speed, 400)`` then passes ``|600 * 400 - 20000 * east_speed| /
    |v_rel|`` on the other side of the line of sight: 2,373 m at 60 m/s and 400 m at 20 m/s. With
    BlueSky's zone of 5,556 m and its resolution factor, rho R is about 580 m, so only the first releases
    the side, and only for ``RESO PNCAGROBUST``."""
    from pncag.integrations.bluesky_runner import _init_bluesky

    _init_bluesky()
    from pncag.integrations import bluesky_plugin

    method = getattr(bluesky_plugin, reso)()
    assert method.side_release == (0.1 if reso == "PNCAGROBUST" else math.inf)
    assert 5556.0 * method.resofach * 0.1 == pytest.approx(583, abs=30)
    conf = SimpleNamespace(confpairs=[("AC0", "AC1")], rpz=np.array([5556.0, 5556.0]))
    at = np.array([[0.0, 0.0], [600.0, 20000.0]])
    method.resolve(conf, *[_traffic(at, np.array([[0.0, 200.0], [0.0, -200.0]]))] * 2)
    assert method.episode["AC0"][1] == 1.0
    method.resolve(conf, *[_traffic(at, np.array([[0.0, 200.0], [-east_speed, -200.0]]))] * 2)
    assert method.episode["AC0"][1] == (-1.0 if flips else 1.0)


@pytest.mark.parametrize("reso", ["PNCAGROBUST", "PNCAG"])
def test_a_pair_bluesky_no_longer_flags_is_still_resolved(reso, monkeypatch):
    """AC1 20 km north and 600 m east of AC0, head-on at 200 m/s each: inside the cone, so the law turns AC0
    off its route's track (north). Once that turn pushes the predicted miss past ``rpz``, BlueSky's detection
    drops the pair while conditions 1-3 do not hold yet (``resopairs`` keeps it). AC0's command is then the
    law's against AC1, the same as with the pair flagged, not the route's track; and BlueSky's step calls
    ``resolve`` with no pair flagged at all. A pair BlueSky flags later is chosen among all the aircraft's
    pairs, while a kept target BlueSky still flags stays. ``RESO PNCAG3D`` keeps acting on flagged pairs
    only."""
    from pncag.integrations.bluesky_runner import _init_bluesky

    _init_bluesky()
    from pncag.integrations import bluesky_plugin

    method = getattr(bluesky_plugin, reso)()
    method.reset()
    at = np.array([[0.0, 0.0], [600.0, 20000.0]])
    traffic = _traffic(at, np.array([[0.0, 200.0], [0.0, -200.0]]))
    both = [("AC0", "AC1"), ("AC1", "AC0")]
    flagged = SimpleNamespace(confpairs=both, rpz=np.full(2, 5556.0))
    trk, tas, _, _ = method.resolve(flagged, traffic, traffic)
    assert abs((trk[0] - traffic.ap.trk[0] + 180.0) % 360.0 - 180.0) > 1.0  # the law turns AC0 off north
    method.resopairs.update(both)
    dropped = SimpleNamespace(confpairs=[], rpz=np.full(2, 5556.0))
    trk2, tas2, _, _ = method.resolve(dropped, traffic, traffic)
    np.testing.assert_allclose([trk2[0], tas2[0]], [trk[0], tas[0]], rtol=0, atol=1e-9)
    assert method.episode["AC0"][0] == "AC1"
    # AC2, 5 km east and 5 km north flying west at 200 m/s, on a collision course reached in 25 s (AC1: 50 s).
    # Flagged with AC0 while AC1 is not, it is chosen among AC0's pairs; with AC1 flagged too, AC1 is kept.
    at3 = np.array([[0.0, 0.0], [600.0, 20000.0], [5000.0, 5000.0]])
    traffic3 = _traffic(at3, np.array([[0.0, 200.0], [0.0, -200.0], [-200.0, 0.0]]))
    new_pair = [("AC0", "AC2"), ("AC2", "AC0")]
    method.resolve(SimpleNamespace(confpairs=both + new_pair, rpz=np.full(3, 5556.0)), traffic3, traffic3)
    assert method.episode["AC0"][0] == "AC1"
    method.resolve(SimpleNamespace(confpairs=new_pair, rpz=np.full(3, 5556.0)), traffic3, traffic3)
    assert method.episode["AC0"][0] == "AC2"
    calls = []
    monkeypatch.setattr(method, "resolve", lambda *a: calls.append(a) or (trk2, tas2, traffic.ap.vs, traffic.ap.alt))
    monkeypatch.setattr(method, "resumenav", lambda *a: None)
    method.update(dropped, traffic, traffic)
    assert len(calls) == 1 and method.trk is trk2
    assert not bluesky_plugin.PNCAG3D.keep_resolving_pairs and bluesky_plugin.PNCAGROBUST.keep_resolving_pairs
    three = bluesky_plugin.PNCAG3D()
    three.resopairs.update(both)
    assert three._pairs(dropped) == [] and method._pairs(dropped) == sorted(both)


@pytest.mark.parametrize("resofach", [1.0, 1.05, 1.2])
def test_the_robust_pncag_resolves_at_least_at_its_own_factor_in_bluesky(resofach):
    """(R4) in the plugin: ``RESO PNCAGROBUST`` resolves around ``rpz`` times the larger of BlueSky's
    ``resofach`` and the entry's 1.05; ``RESO PNCAG`` around ``rpz * resofach``."""
    from pncag.integrations.bluesky_runner import _init_bluesky

    _init_bluesky()
    from pncag.integrations import bluesky_plugin

    conf = SimpleNamespace(rpz=np.array([5556.0, 4000.0]))
    robust, paper = bluesky_plugin.PNCAGROBUST(), bluesky_plugin.PNCAG()
    assert robust.resolution_margin == 1.05 and paper.resolution_margin == 1.0
    for method in (robust, paper):
        method.resofach = resofach
    i, j = np.array([0]), np.array([1])
    assert robust._zone(conf, i, j)[0] == pytest.approx(5556.0 * max(resofach, 1.05), rel=1e-12)
    assert paper._zone(conf, i, j)[0] == pytest.approx(5556.0 * resofach, rel=1e-12)


@pytest.mark.parametrize("reso, target", [("PNCAGROBUST", "AC2"), ("PNCAG", "AC1")])
def test_the_robust_pncags_grazed_target_yields_in_bluesky(reso, target):
    """(R5)'s graze in the plugin: AC1 head-on 30 km north, passing 0.995 of the zone abeam (a graze of
    0.5 %, reached in about 60 s); AC2 from the east on a collision course, reached in about 130 s.
    ``RESO PNCAG`` takes AC1, the first reached; ``RESO PNCAGROBUST``, at the entry's 0.01, the deeper AC2."""
    from pncag.integrations.bluesky_runner import _init_bluesky

    _init_bluesky()
    from pncag.integrations import bluesky_plugin

    method = getattr(bluesky_plugin, reso)()
    method.reset()  # BlueSky keeps one resolution entity: an earlier test's episode of AC0 would be kept
    assert method.graze_tolerance == (0.01 if reso == "PNCAGROBUST" else 0.0)
    R = 5556.0 * max(method.resofach, method.resolution_margin)
    conf = SimpleNamespace(confpairs=[("AC0", "AC1"), ("AC0", "AC2")], rpz=np.full(3, 5556.0))
    at = np.array([[0.0, 0.0], [0.995 * R, 30000.0], [30000.0, 30000.0]])
    velocity = np.array([[0.0, 200.0], [0.0, -200.0], [-200.0, 0.0]])
    method.resolve(conf, *[_traffic(at, velocity)] * 2)
    assert method.episode["AC0"][0] == target


@pytest.mark.parametrize("reso", ["PNCAGROBUST", "PNCAG"])
def test_the_robust_pncag_flies_outside_the_union_at_a_fallback_in_bluesky(reso):
    """(R6) in the plugin: AC1 head-on 30 km north and 300 m east, whose nearer tangent the choice takes; AC2
    ahead of AC0 on that tangent's plan, still (about 120 s from its zone, AC1 about 60 s), so the plan
    enters AC2's cone and the choice falls back. ``RESO PNCAGROBUST`` then commands a velocity outside both
    zones' cones (checked here from the positions and velocities themselves); ``RESO PNCAG`` flies the law
    against AC1, whose velocity one step on is still inside AC1's cone, turning towards the blocked tangent."""
    from pncag.core.geometry import avoidance_direction
    from pncag.integrations.bluesky_runner import _init_bluesky

    _init_bluesky()
    from pncag.integrations import bluesky_plugin

    method = getattr(bluesky_plugin, reso)()
    method.reset()
    R = 5556.0 * max(method.resofach, method.resolution_margin)
    r1, v0, v1 = np.array([300.0, 30000.0]), np.array([0.0, 200.0]), np.array([0.0, -200.0])
    u = avoidance_direction(r1[None], R, np.array([1.0]))[0]  # r x v_rel = 300 * 400 > 0: side +1
    plan = v1 + np.linalg.norm(v0 - v1) * u
    at = np.array([[0.0, 0.0], r1, plan * 150.0])
    velocity = np.array([v0, v1, [0.0, 0.0]])
    conf = SimpleNamespace(confpairs=[("AC0", "AC1"), ("AC0", "AC2")], rpz=np.full(3, 5556.0), hpz=np.full(3, 304.8),
                           dtlookahead=np.full(3, 300.0))
    trk, tas, _, _ = method.resolve(conf, *[_traffic(at, velocity)] * 2)
    assert method.fallbacks == 1 and method.episode["AC0"][0] == "AC1"
    cmd = tas[0] * np.array([np.sin(np.radians(trk[0])), np.cos(np.radians(trk[0]))])

    def inside(k):
        r, w = at[k], cmd - velocity[k]
        return r @ w > 0 and abs(r[0] * w[1] - r[1] * w[0]) / np.linalg.norm(w) < R * (1 - 1e-3)

    if reso == "PNCAGROBUST":
        assert "AC0" in method.union
        assert not inside(1) and not inside(2)
    else:
        assert not method.union and inside(1)


def test_the_union_of_the_robust_pncag_in_bluesky_sees_aircraft_not_yet_in_conflict():
    """(R6)'s intruders in the plugin are every aircraft within the zone's height whose closest approach or
    entry into the zone is within the look-ahead, closing, conflict pair or not:
    AC1 20 km ahead head-on (its zone 36 s away) is one; AC2 the same 600 m above (outside 1,000 ft) is not;
    AC3 20 km behind, flying away (its closest approach past, its cone behind), is not; AC4 200 km ahead,
    closing at 400 m/s (its zone 486 s away, its closest approach 500 s, beyond 300 s), is not."""
    from pncag.integrations.bluesky_runner import _init_bluesky

    _init_bluesky()
    from pncag.integrations import bluesky_plugin

    method = bluesky_plugin.PNCAGROBUST()
    at = np.array([[0.0, 0.0], [0.0, 20000.0], [0.0, 20000.0], [0.0, -20000.0], [0.0, 200000.0]])
    velocity = np.array([[0.0, 200.0], [0.0, -200.0], [0.0, -200.0], [0.0, -200.0], [0.0, -200.0]])
    traffic = _traffic(at, velocity)
    traffic.alt = np.array([6000.0, 6000.0, 6600.0, 6000.0, 6000.0])
    conf = SimpleNamespace(hpz=np.full(5, 304.8), dtlookahead=np.full(5, 300.0))
    pT, vT = method._known(conf, traffic, traffic, np.array([0]), np.array([[0.0, 200.0]]), np.array([5556.0]))
    seen = pT[0][np.all(np.isfinite(pT[0]), axis=1)]
    assert len(seen) == 1 and seen[0] == pytest.approx([0.0, 20000.0], abs=50.0)
    assert vT[0, 0] == pytest.approx([0.0, -200.0], abs=1e-6)
