"""Bad input, command by command: each row is a command, its input, the exit code and a fragment of the message.

Every row also checks that no traceback is printed, that no NaN or inf reaches standard output, and that an
earlier output file in the output folder is left as it was.
"""

from __future__ import annotations

import re

import pytest

from pncag.cli import main

EARLIER = "earlier results\n"

#: (id, argv after the command's output option is added, exit code, fragment of standard error)
CASES = [
    # the safety radius, the step and the gain, from the command line, go through the models' rules
    ("reproduce R_P puts the ownship inside the circle", ["reproduce", "--safety-radius", "1e9"], 2,
     "ownship.position: expected a start outside the safety circle of the obstacle (range > safety_radius = 1e+09 m), "
     "found range 14142.1 m"),
    ("reproduce R_P just above the start range", ["reproduce", "--safety-radius", "14143"], 2,
     "ownship.position: expected a start outside the safety circle"),
    ("reproduce R_P zero", ["reproduce", "--safety-radius", "0"], 2, "--safety-radius: expected a safety radius R_P > 0 m, found 0"),
    ("reproduce R_P negative", ["reproduce", "--safety-radius=-5"], 2, "--safety-radius: expected a safety radius R_P > 0 m, found -5"),
    ("reproduce R_P nan", ["reproduce", "--safety-radius", "nan"], 2, "--safety-radius: expected a finite number, found 'nan'"),
    ("reproduce dt unstable", ["reproduce", "--dt", "300"], 2, "dt: expected a step of at most 1 s"),
    ("reproduce dt just above the bound", ["reproduce", "--dt", "1.5"], 2, "dt: expected a step of at most 1 s"),
    ("reproduce dt runaway step count", ["reproduce", "--dt", "1e-9"], 2,
     "dt: expected at most 1000000 steps of t_max = 600 s (dt >= 0.0006 s), found 1e-09 s"),
    ("reproduce dt zero", ["reproduce", "--dt", "0"], 2, "--dt: expected a time step > 0 s, found 0"),
    ("reproduce dt inf", ["reproduce", "--dt", "inf"], 2, "--dt: expected a finite number, found 'inf'"),
    ("reproduce N at the convergence bound", ["reproduce", "--N", "1"], 2, "--N: expected a navigation constant N > 1"),
    ("reproduce K one", ["reproduce", "--K", "1"], 2, "--K: expected a cost weight K in [0, 1)"),
    ("reproduce K negative", ["reproduce", "--K=-0.1"], 2, "--K: expected a cost weight K in [0, 1)"),
    ("reproduce N and K", ["reproduce", "--N", "3", "--K", "0.5"], 2, "not allowed with argument"),
    ("optimal-n R_P puts the ownship inside the circle", ["optimal-n", "--case", "I", "--safety-radius", "1e9"], 2,
     "ownship.position: expected a start outside the safety circle"),
    ("optimal-n unknown case", ["optimal-n", "--case", "IV"], 2, "invalid choice: 'IV'"),
    # sizes that cannot fit are refused before anything is allocated
    ("compare 1e12 encounters", ["compare", "--n", "1000000000000", "--methods", "none,pncag"], 2,
     "1000000000000 generated encounters: expected a memory estimate within 80 % of the"),
    ("bench 1e12 encounters", ["bench", "--n", "1000000000000"], 2,
     "1000000000000 generated encounters: expected a memory estimate within 80 % of the"),
    ("batch 1e12 encounters", ["batch", "--n", "1000000000000", "--seed", "1"], 2,
     "batch of 1000000000000 encounters (0 recorded, 6000 steps): expected a memory estimate within 80 % of the"),
    # the generator cannot place encounters 2 R_P apart for a huge R_P: an error, not an endless redraw
    ("batch R_P beyond the generator", ["batch", "--n", "10", "--seed", "1", "--safety-radius", "1e5"], 2,
     "safety_radius: expected R_P below 30 km"),
    ("compare R_P beyond the generator", ["compare", "--n", "10", "--methods", "pncag", "--safety-radius", "1e5"], 2,
     "safety_radius: expected R_P below 30 km"),
    ("batch R_P the redraws cannot meet", ["batch", "--n", "10", "--seed", "1", "--safety-radius", "25000"], 2,
     "after 100 redraws"),
    ("compare no methods", ["compare", "--methods", ""], 2, "--methods: expected names among"),
    ("compare unknown method", ["compare", "--methods", "pncag,rvo"], 2, "found 'rvo'"),
    ("bluesky-bench 1e9 aircraft", ["bluesky-bench", "--sizes", "1000000000"], 2,
     "bluesky-bench with 1000000000 aircraft: expected a memory estimate within 80 % of the"),
    ("bluesky-bench one aircraft", ["bluesky-bench", "--sizes", "1"], 2, "expected at least 2 aircraft"),
    ("bluesky-bench no minutes", ["bluesky-bench", "--minutes", "0"], 2, "and 1 minute"),
    ("bluesky negative duration", ["bluesky", "x.scn", "--duration", "-5"], 2, "expected a BlueSky scenario file"),
    ("batch negative seed", ["batch", "--n", "10", "--seed", "-1"], 2, "--seed: expected a seed, a whole number >= 0, found -1"),
    ("compare negative seed", ["compare", "--n", "10", "--seed", "-1"], 2, "--seed: expected a seed, a whole number >= 0"),
    ("compare per-track zero", ["compare", "--per-track", "0"], 2, "--per-track: expected a whole number of encounters >= 1"),
    ("compare per-track huge", ["compare", "--n", "2", "--per-track", "1000000000000", "--methods", "pncag"], 2,
     "recorded encounters per track of 5 tracks: expected a memory estimate"),
    ("compare max-gap zero", ["compare", "--max-gap", "0"], 2, "--max-gap: expected a time > 0 s, found 0"),
    ("compare accel-limit zero", ["compare", "--accel-limit", "0"], 2, "--accel-limit: expected an acceleration > 0 m/s^2"),
    ("compare unknown set", ["compare", "--set", "bogus"], 2, "invalid choice: 'bogus'"),
    ("compare K nan", ["compare", "--K", "nan"], 2, "--K: expected a finite number, found 'nan'"),
    ("compare tracks missing", ["compare", "--tracks", "no/such.csv"], 2, "--tracks: expected an ADS-B track file"),
    ("compare module:Class not a policy", ["compare", "--methods", "os:path"], 2, "to name a subclass of pncag.policies.Policy"),
    ("batch n not whole", ["batch", "--n", "1.5", "--seed", "1"], 2, "invalid int value: '1.5'"),
    ("batch out not parquet", ["batch", "--n", "10", "--seed", "1", "--out", "x.csv"], 2, "--out: expected a file name ending in .parquet"),
    ("bench too few", ["bench", "--n", "5"], 2, "--n: expected at least 20 encounters"),
    ("simulate missing file", ["simulate", "no/such.toml"], 2, "expected a readable scenario file, found no such file"),
    ("optimal-n K one", ["optimal-n", "--case", "II", "--K", "1"], 2, "--K: expected a cost weight K in [0, 1)"),
    ("reproduce R_P negative sci", ["reproduce", "--safety-radius", "-1e-9"], 2,
     "--safety-radius: expected a safety radius R_P > 0 m, found -1e-09"),
    ("bluesky unknown reso", ["bluesky", "x.scn", "--reso", "orca"], 2, "invalid choice: 'ORCA'"),
]


def _out_option(argv, tmp_path):
    """The output option of the command, pointing into ``tmp_path`` (where an earlier file waits)."""
    command = argv[0]
    if "--out" in argv:
        return []
    if command in ("reproduce", "simulate"):
        return ["--out", str(tmp_path)]
    if command == "compare":
        return ["--out", str(tmp_path)]
    if command == "batch":
        return ["--out", str(tmp_path / "batch.parquet")]
    return []


@pytest.mark.parametrize("argv, code, fragment", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_input_is_named_and_loses_nothing(tmp_path, capsys, argv, code, fragment):
    earlier = tmp_path / "results.md"
    earlier.write_text(EARLIER)
    assert main([*argv, *_out_option(argv, tmp_path)]) == code
    out, err = capsys.readouterr()
    assert fragment in err, err
    assert "Traceback" not in err
    assert not re.search(r"\b(nan|inf|NaN|Infinity)\b", out)
    assert earlier.read_text() == EARLIER
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results.md"]


def test_goal_at_the_start_is_refused_in_a_scenario():
    import dataclasses

    from pncag.scenarios.cases import paper_case

    case = paper_case("I")
    enc = dataclasses.replace(case.encounter, goal=case.encounter.ownship_position)
    with pytest.raises(ValueError, match=r"ownship.goal: expected a goal more than goal_tolerance = 50 m from the start"):
        dataclasses.replace(case, encounter=enc)


@pytest.mark.parametrize("damage", ["cut in half", "corrupted"])
def test_a_damaged_gzip_track_file_is_named(tmp_path, capsys, damage):
    import gzip

    from pncag.scenarios.adsb import bundled_tracks_path

    data = gzip.compress(bundled_tracks_path().read_bytes())
    if damage == "cut in half":
        data = data[: len(data) // 2]
    else:
        data = data[:20] + bytes(b ^ 0x5A for b in data[20:200]) + data[200:]
    bad = tmp_path / "tracks.csv.gz"
    bad.write_bytes(data)
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    (out_dir / "report.md").write_text(EARLIER)
    assert main(["compare", "--n", "2", "--methods", "pncag", "--tracks", str(bad), "--out", str(out_dir)]) == 2
    err = capsys.readouterr().err
    assert f"{bad}: cannot be read as a table" in err and "Traceback" not in err
    assert (out_dir / "report.md").read_text() == EARLIER


def test_a_failed_write_names_the_users_path_not_the_temporary_file(tmp_path, capsys):
    target = tmp_path / "no_such_folder" / "out.parquet"
    from pncag.report import write_text_atomic

    with pytest.raises(OSError) as info:
        write_text_atomic(target, "x")
    assert info.value.filename == str(target)
    # and through the command line: the folder the user named, in one line
    assert main(["reproduce", "--out", "/proc/pncag-cannot-write-here"]) == 2
    err = capsys.readouterr().err
    assert "pncag: error: /proc/pncag-cannot-write-here" in err and "/." not in err and "Traceback" not in err


def _scenario_file(tmp_path, extra_top="", name="bad.toml", prefix=""):
    text = prefix + extra_top + """
[ownship]
position = [0.0, 0.0]
speed = 150.0
heading_deg = 90.0
goal = [0.0, 20000.0]

[[obstacles]]
position = [-4700.0, 14700.0]
speed = 100.0
heading_deg = -45.0
"""
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.parametrize("field_text, fragment", [
    ('name = "a/b"\n', "name: expected a name without '/'"),
    ('name = ".."\n', "name: expected a name without '/'"),
    ('name = ""\n', "name: expected a non-empty string"),
    ("[simulation]\ndt = 1e-9\n", "simulation.dt: expected at most 1000000 steps"),
    ("[simulation]\ndt = 5.0\n", "simulation.dt: expected a step of at most 1 s"),
    ("[guidance]\nsafety_radius = 1e6\n", "ownship.position: expected a start outside the safety circle"),
])
def test_scenario_file_fields_are_named(tmp_path, capsys, field_text, fragment):
    out = tmp_path / "out"
    out.mkdir()
    (out / "results.md").write_text(EARLIER)
    bad = _scenario_file(tmp_path, field_text)
    assert main(["simulate", str(bad), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"{bad}: {fragment}" in err and "Traceback" not in err
    assert (out / "results.md").read_text() == EARLIER and len(list(out.iterdir())) == 1


def test_a_byte_order_mark_is_accepted(tmp_path, capsys):
    good = _scenario_file(tmp_path, 'name = "bom"\n', prefix="\ufeff")
    assert good.read_bytes().startswith(b"\xef\xbb\xbf")
    assert main(["simulate", str(good), "--out", str(tmp_path / "out"), "--json"]) == 0
    assert '"min_separation_m"' in capsys.readouterr().out


def test_optimal_n_says_when_the_closed_loop_minimum_is_the_edge_of_its_range(capsys):
    assert main(["optimal-n", "--case", "I", "--K", "0.999"]) == 0
    out = capsys.readouterr().out
    assert "none inside the search range; the cost still falls at its edge N = 20" in out
    assert main(["optimal-n", "--case", "II", "--K", "0.75", "--json"]) == 0
    import json

    assert json.loads(capsys.readouterr().out)["N_direct_on_bound"] is False


@pytest.mark.parametrize("old, new, fragment", [
    ("speed = 150.0", "speed = 1e300", "ownship.speed: expected a speed of at most 1000 m/s, found 1e+300 m/s"),
    ("speed = 100.0", "speed = 5000.0", "obstacles[0].speed: expected a speed of at most 1000 m/s, found 5000 m/s"),
    ("goal = [0.0, 20000.0]", "goal = [0.0, 1e12]", "ownship.goal: expected coordinates within 1e+07 m of the origin"),
    ("goal = [0.0, 20000.0]", "goal = [0.0, 10.0]", "ownship.goal: expected a goal more than goal_tolerance = 50 m"),
])
def test_physically_absurd_scenarios_are_refused(tmp_path, capsys, old, new, fragment):
    bad = _scenario_file(tmp_path)
    bad.write_text(bad.read_text().replace(old, new))
    assert main(["simulate", str(bad), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert f"{bad}: {fragment}" in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()
