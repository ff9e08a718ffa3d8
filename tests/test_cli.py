"""The command line: outputs, JSON keys, argument errors and interrupted runs."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from pncag.cli import main
from pncag.output import JSON_KEYS

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    proc = subprocess.run([sys.executable, "-m", "pncag", "reproduce", "--out", str(out), "--json"],
                          capture_output=True, text=True, check=False)
    return out, proc


@pytest.mark.slow
def test_reproduce_writes_figures_tables_and_json(reproduced):
    out, proc = reproduced
    assert proc.returncode == 0, proc.stderr
    rows = json.loads(proc.stdout)
    assert [r["case"] for r in rows] == ["I", "II", "III", "I_climbing", "II_climbing", "III_climbing"]
    for r in rows:
        assert list(r) == list(JSON_KEYS)
        assert not r["los"] and not r["nmac"]
    for r in rows[:3]:  # the paper's: on the circle, level
        assert 999.0 <= r["min_separation_m"] <= 1010.0 and r["vertical_separation_at_min_m"] == 0.0
    for r in rows[3:]:  # around the ellipsoid that contains the cylinder: sqrt(2) R_P horizontally, here
        assert 1400.0 <= r["min_horizontal_separation_m"] <= 1420.0
    for name in ("case_I.png", "case_II.png", "case_III.png", "case_I_climbing.png", "results.csv", "results.md"):
        assert (out / name).stat().st_size > 0
    csv_lines = (out / "results.csv").read_text().splitlines()
    assert csv_lines[0].startswith("case,N,K,min_separation_m") and len(csv_lines) == 7
    assert (out / "results.md").read_text().count("\n") == 8


@pytest.mark.slow
def test_reproduce_prints_table(tmp_path, capsys):
    assert main(["reproduce", "--out", str(tmp_path), "--N", "4", "--dt", "0.2"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("| case | N |") and "| III | 4.0000 |" in out


@pytest.mark.slow
def test_simulate_json_uses_file_stem(tmp_path, capsys):
    assert main(["simulate", str(EXAMPLES / "case_I.toml"), "--out", str(tmp_path), "--json"]) == 0
    obj = json.loads(capsys.readouterr().out)
    assert list(obj) == list(JSON_KEYS) and obj["case"] == "case_I"
    assert obj["N"] == 3.0 and obj["K"] is None


@pytest.mark.slow
def test_optimal_n_json(capsys):
    assert main(["optimal-n", "--case", "II", "--K", "0.5", "--json"]) == 0
    obj = json.loads(capsys.readouterr().out)
    for key in ("N_paper", "theta_f_rad", "mu", "N_direct"):
        assert key in obj and isinstance(obj[key], float)
    assert obj["N_direct"] == pytest.approx(1 + 1 / 0.5**0.5, abs=0.02)


def test_optimal_n_of_a_non_conflict_is_a_clear_error(tmp_path, capsys):
    path = tmp_path / "calm.toml"
    path.write_text((EXAMPLES / "case_I.toml").read_text().replace("heading_deg = 0.0", "heading_deg = 180.0"))
    assert main(["optimal-n", str(path)]) == 2
    assert "never enters the obstacle cone" in capsys.readouterr().err


@pytest.mark.parametrize(
    "args, fragment",
    [
        (["reproduce", "--N", "1"], "--N: expected a navigation constant N > 1 (convergence condition, eq. (10)), found 1.0"),
        (["reproduce", "--N", "0.5"], "eq. (10)"),
        (["reproduce", "--K", "1"], "--K: expected a cost weight K in [0, 1)"),
        (["reproduce", "--safety-radius", "0"], "--safety-radius: expected a safety radius R_P > 0 m, found 0"),
        (["reproduce", "--dt", "-1"], "--dt: expected a time step > 0 s"),
        (["optimal-n", "--case", "I", "--K", "-0.5"], "--K: expected a cost weight K in [0, 1)"),
    ],
)
def test_bad_arguments_exit_2(tmp_path, capsys, args, fragment):
    assert main(args + (["--out", str(tmp_path)] if args[0] == "reproduce" else [])) == 2
    err = capsys.readouterr().err
    assert fragment in err and "Traceback" not in err
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize("args", [["reproduce", "--dt", "nan"], ["reproduce", "--N", "3", "--K", "0.5"], ["optimal-n", "--case", "IV"], ["bogus"]])
def test_argparse_errors_exit_2(capsys, args):
    assert main(args) == 2
    err = capsys.readouterr().err
    assert "error:" in err and "Traceback" not in err


def test_main_reads_only_argv(monkeypatch, capsys):
    monkeypatch.setattr(sys, "argv", ["pncag", "bogus", "--nothing"])
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.startswith("pncag ")


def test_an_unexpected_exception_is_a_bug_and_keeps_its_traceback(monkeypatch):
    from pncag.cli import reproduce as command

    def broken(*args, **kwargs):
        raise RuntimeError("a bug")

    monkeypatch.setattr(command, "reproduce", broken)
    with pytest.raises(RuntimeError, match="a bug"):
        main(["reproduce", "--out", "unused"])


def test_cli_reference_in_the_docs_is_generated_from_the_parser():
    from pncag.cli import reference_markdown

    page = Path(__file__).resolve().parents[1] / "docs" / "cli-reference.md"
    assert page.read_text() == reference_markdown(), "run `make cli-reference`"


@pytest.mark.slow
def test_console_script_prints_no_traceback(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[ownship]\nposition = [0, 0]\n")
    exe = Path(sys.executable).with_name("pncag")
    proc = subprocess.run([str(exe), "simulate", str(bad)], capture_output=True, text=True, check=False)
    assert proc.returncode == 2
    assert proc.stdout == ""
    assert "Traceback" not in proc.stderr
    assert f"{bad}: ownship.goal: missing" in proc.stderr and f"{bad}: obstacles: missing" in proc.stderr


@pytest.mark.slow
def test_failed_or_interrupted_run_leaves_earlier_results_intact(tmp_path, capsys, monkeypatch):
    assert main(["reproduce", "--out", str(tmp_path), "--dt", "0.2"]) == 0
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    # a rejected scenario writes nothing into the folder
    bad = tmp_path.parent / "bad.toml"
    bad.write_text("speed = 1\n")
    assert main(["simulate", str(bad), "--out", str(tmp_path)]) == 2
    # an interruption while the tables are written: the old tables stay whole
    from pncag.output import files as report

    real = report.os.replace

    def interrupt(src, dst):
        if str(dst).endswith("results.md"):
            raise KeyboardInterrupt
        return real(src, dst)

    monkeypatch.setattr(report.os, "replace", interrupt)
    assert main(["reproduce", "--out", str(tmp_path), "--dt", "0.2", "--N", "5"]) == 2
    err = capsys.readouterr().err
    assert "interrupted" in err and "Traceback" not in err
    after = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    assert set(after) == set(before)  # no temporary files left behind
    assert after["results.md"] == before["results.md"]


def test_progress_bar_is_quiet_when_stderr_is_not_a_terminal(capsys):
    from pncag.cli.common import ProgressBar

    bar = ProgressBar("test")
    for done in (10, 50, 100):
        bar(done, 100)
    assert bar.bar.disable  # tqdm, disabled: capsys is no terminal
    assert capsys.readouterr().err == ""


@pytest.mark.slow
def test_plots_keep_the_backend_the_user_chose(tmp_path):
    code = (
        "import matplotlib; matplotlib.use('svg')\n"
        "import pncag, pncag.output.figures\n"
        "res = pncag.simulate_encounter(pncag.paper_case('I').encounter, simulation=pncag.SimulationConfig(dt=0.5))\n"
        "res.plot(0)\n"
        "print(matplotlib.get_backend())\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "svg"


@pytest.mark.slow
def test_the_3d_example_resolves_vertically_around_the_ellipsoid_of_well_clear(tmp_path, capsys):
    assert main(["simulate", str(EXAMPLES / "descending_intruder.toml"), "--out", str(tmp_path), "--json"]) == 0
    obj = json.loads(capsys.readouterr().out)
    assert list(obj) == list(JSON_KEYS)
    assert obj["min_horizontal_separation_m"] < 100.0  # it passes over the intruder's track ...
    assert abs(obj["vertical_separation_at_min_m"] - 2**0.5 * 137.16) < 1.0  # ... sqrt(2) H_P below it
    assert obj["los"] is False and obj["nmac"] is False
    assert (tmp_path / "case_descending-intruder.png").stat().st_size > 0
