"""Bad input beyond the table: the library's own errors, damaged files, failed writes, edge results."""

from __future__ import annotations

import pytest

from pncag.cli import main

EARLIER = "earlier results\n"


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


@pytest.mark.slow
def test_a_failed_write_names_the_users_path_not_the_temporary_file(tmp_path, capsys):
    target = tmp_path / "no_such_folder" / "out.parquet"
    from pncag.output import write_text_atomic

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


@pytest.mark.slow
def test_a_byte_order_mark_is_accepted(tmp_path, capsys):
    good = _scenario_file(tmp_path, 'name = "bom"\n', prefix="\ufeff")
    assert good.read_bytes().startswith(b"\xef\xbb\xbf")
    assert main(["simulate", str(good), "--out", str(tmp_path / "out"), "--json"]) == 0
    assert '"min_separation_m"' in capsys.readouterr().out


@pytest.mark.slow
def test_optimal_n_says_when_the_closed_loop_minimum_is_the_edge_of_its_range(capsys):
    assert main(["optimal-n", "--case", "I", "--K", "0.999"]) == 0
    out = capsys.readouterr().out
    assert "none inside the search range; the cost still falls at its edge N = 20" in out
    assert main(["optimal-n", "--case", "II", "--K", "0.75", "--json"]) == 0
    import json

    assert json.loads(capsys.readouterr().out)["N_direct_on_bound"] is False
