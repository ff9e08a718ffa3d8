"""The bad-input table (:mod:`.table`), row by row.

Each row also checks that no traceback is printed, that no NaN or inf reaches standard output, and that
the earlier output file in the output folder (and every input file) is left as it was, with nothing added.
"""

from __future__ import annotations

import re

import pytest

from pncag.cli import COMMANDS, main

from .inputs import one_aircraft, tracks, TRACK_ROWS
from .table import BY_COMMAND, ROWS

EARLIER = "earlier results\n"


def _out_option(argv) -> list[str]:
    """The output option of the command, pointing at the folder where the earlier file waits."""
    if not argv or "--out" in argv:
        return []
    if argv[0] in ("reproduce", "simulate", "compare", "campaign", "traffic"):
        return ["--out", "{d}"]
    if argv[0] == "batch":
        return ["--out", "{d}/batch.parquet"]
    return []


def _write(folder, files) -> dict:
    for name, content in files.items():
        (folder / name).write_bytes(content if isinstance(content, bytes) else content.encode("utf-8"))
    (folder / "results.md").write_text(EARLIER)
    return {p.name: p.read_bytes() for p in folder.iterdir() if p.is_file()}


def _params():
    for row in ROWS:
        marks = ([pytest.mark.engine] if row.engine else []) + ([pytest.mark.slow] if row.slow else [])
        yield pytest.param(row, id=row.id, marks=marks)


@pytest.mark.parametrize("row", list(_params()))
def test_bad_input_is_named_and_loses_nothing(tmp_path, capsys, row):
    before = _write(tmp_path, row.files)
    argv = [a.replace("{d}", str(tmp_path)) for a in (*row.argv, *_out_option(row.argv))]
    assert main(argv) == row.code
    out, err = capsys.readouterr()
    assert row.fragment.replace("{d}", str(tmp_path)) in err, err
    assert "Traceback" not in err
    assert not re.search(r"\b(nan|inf|NaN|Infinity)\b", out), out
    after = {p.name: p.read_bytes() for p in tmp_path.iterdir() if p.is_file()}
    assert after == before
    assert [p for p in tmp_path.iterdir() if p.is_dir()] == []


def test_the_table_covers_every_command_with_200_rows():
    assert len(ROWS) >= 200
    assert len({r.id for r in ROWS}) == len(ROWS)
    covered = {r.argv[0] for r in ROWS if r.argv}
    assert {m.NAME for m in COMMANDS} <= covered
    assert all(len(BY_COMMAND[m.NAME]) >= 5 for m in COMMANDS)


#: Inputs users have that are accepted, with what the run says about them on standard error.
ACCEPTED = [
    ("epoch seconds", one_aircraft(lambda k: 1599688800 + 10 * k), (), "numeric timestamps read as epoch seconds"),
    ("epoch milliseconds", one_aircraft(lambda k: 1599688800000 + 10000 * k), (), "read as epoch milliseconds"),
    ("epoch milliseconds, said", one_aircraft(lambda k: 1599688800000 + 10000 * k), ("--time-unit", "ms"),
     "read as epoch milliseconds"),
    ("mixed time zones", one_aircraft(lambda k: f"2020-09-09T{22 + k % 2}:{k // 6:02d}:{(k % 6) * 10:02d}"
                                               f"{'+01:00' if k % 2 else 'Z'}"), (), "recorded"),
    ("grouped by flight, not by time", tracks(TRACK_ROWS[60:] + TRACK_ROWS[30:60] + TRACK_ROWS[:30]), (),
     "reports back in time order"),
    ("a gap, split", tracks(TRACK_ROWS[:20] + TRACK_ROWS[30:]), ("--split-at-gaps",), "recorded"),
]


@pytest.mark.slow
@pytest.mark.parametrize("text, extra, fragment", [a[1:] for a in ACCEPTED], ids=[a[0] for a in ACCEPTED])
def test_track_files_as_users_have_them_are_read_and_the_reading_is_said(tmp_path, capsys, text, extra, fragment):
    path = tmp_path / "tracks.csv"
    path.write_text(text)
    out_dir = tmp_path / "out"
    assert main(["compare", "--n", "2", "--methods", "none", "--tracks", str(path), "--out", str(out_dir), *extra]) == 0
    err = capsys.readouterr().err
    assert fragment in err and "Traceback" not in err
    assert (out_dir / "report.md").is_file()
