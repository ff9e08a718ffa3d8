"""The comparison: every method on the same encounters, the report, the JSON and the honesty rule."""

import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from pncag.cli import main
from pncag.experiments.comparison import JSON_KEYS, beats_pncag, json_summary, run_comparison, write_report
from pncag.policies import METHOD_NAMES
from pncag.scenarios.adsb import TrackSource

#: compiles or runs the numba engine, the comparisons or BlueSky: left out of `make test-fast`
pytestmark = pytest.mark.engine


@pytest.fixture(scope="module")
def comparison():
    return run_comparison(16, seed=2, tracks=TrackSource(per_track=1))


def test_every_method_flies_every_set_and_the_3d_set_where_it_has_a_3d_form(comparison):
    s = comparison.summary
    assert sorted(s["set"].unique()) == ["cases", "generated", "generated_3d", "recorded"]
    for name in ("generated", "cases", "recorded"):
        assert s[s["set"] == name]["method"].tolist() == list(METHOD_NAMES)
    three = list(METHOD_NAMES)  # every built-in method has a 3-D form
    assert s[s["set"] == "generated_3d"]["method"].tolist() == three
    assert comparison.settings["planar_only"] == sorted(set(METHOD_NAMES) - set(three))
    r3 = comparison.results["generated_3d"]
    assert r3["none"].los.mean() == 1.0 and not r3["pncag"].los.any()  # conflicts, resolved in 3-D
    assert r3["mvp"].los.mean() < 0.2 and r3["vo"].los.mean() < 0.2
    assert r3["pncag"].dimensions == 3
    cases = comparison.results["cases"]
    # unmitigated, the paper's cases collide; PNCAG keeps R_P
    assert np.all(cases["none"].min_separation < 10.0)
    assert np.all(cases["pncag"].min_separation > 999.9)
    # the delay is measured against the unmitigated flight of the same encounter
    t = comparison.table
    none = t[(t["set"] == "generated") & (t["method"] == "none")]
    assert np.all(none["arrival_delay_s"] == 0.0)
    assert len(t) == len(METHOD_NAMES) * (16 + 3 + 5) + len(three) * 16


def test_json_has_the_keys_of_the_issue(comparison):
    rows = json_summary(comparison)
    assert [r["method"] for r in rows] == list(METHOD_NAMES)
    for r in rows:
        assert list(r)[: len(JSON_KEYS)] == list(JSON_KEYS)
        assert 0.0 <= r["los_rate"] <= 1.0
        assert r["generated_3d_los_rate"] is not None  # every built-in method has a 3-D form
    json.dumps(rows)


def test_report_files(comparison, tmp_path):
    paths = write_report(comparison, tmp_path, command="pncag compare --n 16")
    text = (tmp_path / "report.md").read_text()
    for p in paths:
        assert p.stat().st_size > 0
        if p.suffix == ".png":
            assert f"]({p.name})" in text
    assert "## Where another method beats PNCAG" in text
    assert text.count("| pncag |") == 4  # generated, recorded, cases and 3-D tables
    assert "Every method flew it." in text
    table = pd.read_parquet(tmp_path / "encounters.parquet")
    assert len(table) == len(comparison.table)
    # each row's share delayed by more than 10 s, counted here from the encounters' delays
    assert "| mean arrival delay [s] | delayed > 10 s | arrived |" in text
    for set_name in ("generated", "recorded"):
        t = comparison.table[comparison.table["set"] == set_name]
        for m, g in t.groupby("method", sort=False):
            d = g["arrival_delay_s"].dropna()
            share = f"{(d > 10.0).sum() / len(d):.1%}"
            row = next(line for line in text.splitlines() if line.startswith(f"| {m} | ")
                       and f"| {g['arrival_delay_s'].mean():.2f} |" in line)
            assert f"| {share} |" in row, (set_name, m, row)


def test_the_report_says_where_another_method_beats_the_robust_pncag_too(tmp_path):
    """With ``pncag-robust`` flown, the report gives the shortfalls of each PNCAG against every other method
    flown: VO's effort on the generated set, beside the paper's law's, is judged against both."""
    c = run_comparison(8, seed=3, methods=["none", "pncag", "pncag-robust", "vo"], tracks=TrackSource(per_track=1))
    write_report(c, tmp_path)
    text = (tmp_path / "report.md").read_text()
    part = text[text.index("## Where another method beats PNCAG"):text.index("## Figures")]
    assert "### Against `pncag`" in part and "### Against `pncag-robust`" in part
    robust = part[part.index("### Against `pncag-robust`"):]
    for set_name in ("generated", "recorded", "cases", "generated_3d"):
        lines = beats_pncag(c.summary, set_name, reference="pncag-robust")
        expected = " ".join(lines) if lines else "no method beats pncag-robust on any metric."
        assert f"**{set_name}**: {expected}" in robust
    assert any("beats pncag-robust" in line for s in ("generated", "recorded", "cases", "generated_3d")
               for line in beats_pncag(c.summary, s, reference="pncag-robust"))


def test_a_report_without_a_pncag_says_it_compares_nothing(tmp_path):
    """Without ``pncag`` or ``pncag-robust`` flown, the section says there is no reference, instead of
    saying that no method beats one that was not flown."""
    c = run_comparison(2, seed=3, methods=["none", "vo"], tracks=TrackSource(per_track=1))
    write_report(c, tmp_path)
    text = (tmp_path / "report.md").read_text()
    part = text[text.index("## Where another method beats PNCAG"):text.index("## Figures")]
    assert "Neither pncag nor pncag-robust was flown, so there is nothing to compare here." in part
    assert "no method beats" not in part and "pncag-direct flies" not in part


def test_beats_pncag_counts_cheaper_methods_only_when_they_are_as_safe():
    rows = []
    for method, los, effort in (("none", 1.0, 0.0), ("pncag", 0.1, 10.0), ("vo", 0.0, 12.0), ("apf", 0.5, 5.0),
                                ("mvp", 0.1, 8.0)):
        rows.append({"set": "generated", "method": method, "los_rate": los, "los_rate_ci95": [0.0, 1.0],
                     "nmac_rate": 0.0, "nmac_rate_ci95": [0.0, 0.1], "min_separation_p01_m": 900.0 + 50 * (method == "vo"),
                     "accel_integral_mean_mps": effort, "max_cross_track_mean_m": 100.0, "arrival_delay_mean_s": 1.0,
                     "time_per_decision_us": 1.0})
    lines = beats_pncag(pd.DataFrame(rows), "generated")
    assert any(line.startswith("vo beats pncag on LoS rate") for line in lines)
    assert any(line.startswith("mvp beats pncag on mean integral |a| dt") for line in lines)
    assert not any(line.startswith("apf") for line in lines)  # cheaper, but less safe
    assert not any(line.startswith("none") for line in lines)
    assert any(line.startswith("vo beats pncag on min separation p1: 950.0 m against 900.0 m") for line in lines)
    # above R_P, more separation is not better
    above = pd.DataFrame(rows).assign(min_separation_p01_m=lambda d: 1000.0 + (d["method"] == "vo"))
    assert not any("min separation" in line for line in beats_pncag(above, "generated"))


def test_beats_pncag_names_a_method_that_delays_fewer_encounters_by_more_than_10_s():
    """The same mean delay, but 2.8 % of the encounters delayed by more than 10 s against 17.2 %: the report
    says so; 17.1 % against 17.2 % is within the 1 % and is not said."""
    rows = []
    for method, share in (("none", 0.0), ("pncag-robust", 0.172), ("vo", 0.028), ("mvp", 0.171)):
        rows.append({"set": "generated", "method": method, "los_rate": 0.0, "los_rate_ci95": [0.0, 0.1],
                     "nmac_rate": 0.0, "nmac_rate_ci95": [0.0, 0.1], "min_separation_p01_m": 1000.0,
                     "accel_integral_mean_mps": 10.0, "max_cross_track_mean_m": 100.0, "arrival_delay_mean_s": 1.0,
                     "arrival_delayed_share": share, "time_per_decision_us": 1.0})
    lines = beats_pncag(pd.DataFrame(rows), "generated", reference="pncag-robust")
    assert lines == ["vo beats pncag-robust on share delayed by more than 10 s: 2.8% against 17.2%."]
    # a summary without the share (written before it was) is judged on the rest
    old = pd.DataFrame(rows).drop(columns="arrival_delayed_share")
    assert beats_pncag(old, "generated", reference="pncag-robust") == []


def test_bad_arguments():
    with pytest.raises(ValueError, match="method: expected one of"):
        run_comparison(4, methods=["pncag", "rvo2"])
    with pytest.raises(ValueError, match="n: expected"):
        run_comparison(0)
    from pncag.core.gains import PaperOptimalGain
    from pncag.model import GuidanceConfig

    with pytest.raises(ValueError, match="guidance: expected a FixedGain"):
        run_comparison(4, guidance=GuidanceConfig(gain=PaperOptimalGain(0.5)))
    with pytest.raises(ValueError, match="pncag compare cannot fly 'pncag-3d'"):
        run_comparison(4, methods=["pncag-3d"])


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--methods", "pncag,bogus"], "--methods: expected one of none, pncag"),
        (["--methods", ""], "--methods: expected names among"),
        (["--methods", "os:path"], "--methods: expected 'os:path' to name a subclass of pncag.policies.Policy"),
        (["--methods", "no_such_module_xyz:Thing"], "--methods: cannot load 'no_such_module_xyz:Thing'"),
        (["--N", "0"], "--N: expected a navigation constant N > 1"),
        (["--N", "-2"], "--N: expected a navigation constant N > 1"),
        (["--n", "0"], "--n: expected a whole number of encounters >= 1, found 0"),
        (["--tracks", "no/such/file.csv"], "--tracks: expected an ADS-B track file"),
        (["--K", "1.5"], "--K"),
    ],
)
def test_cli_bad_input_exits_2_without_writing(tmp_path, capsys, argv, message):
    report = tmp_path / "report.md"
    report.write_text("earlier results\n")
    assert main(["compare", "--out", str(tmp_path), *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert report.read_text() == "earlier results\n"


def test_cli_bad_track_file_is_named(tmp_path, capsys):
    bad = tmp_path / "tracks.csv"
    bad.write_text("timestamp,icao24,latitude\n2020-01-01 00:00:00,abc,1.0\n")
    assert main(["compare", "--n", "2", "--out", str(tmp_path / "out"), "--tracks", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "tracks.csv: column 'longitude' is missing" in err


def test_cli_json_and_progress(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "pncag", "compare", "--n", "3", "--seed", "1", "--per-track", "1",
         "--methods", "pncag,vo", "--out", str(tmp_path), "--json"],
        capture_output=True, text=True, check=False,
    )
    assert proc.returncode == 0, proc.stderr
    rows = json.loads(proc.stdout)
    assert [r["method"] for r in rows] == ["none", "pncag", "vo"]
    assert all(list(r)[:6] == list(JSON_KEYS) for r in rows)
    assert "[ 9/12] recorded" in proc.stderr and "[12/12] generated_3d vo" in proc.stderr and "not flown" not in proc.stderr and "[10/12] generated_3d none" in proc.stderr and "wrote" in proc.stderr
    assert (tmp_path / "report.md").is_file()
    for r in rows:  # the share of the encounters delayed by more than 10 s, beside the mean
        assert r["arrival_delayed_share"] is None or 0.0 <= r["arrival_delayed_share"] <= 1.0
    assert rows[0]["arrival_delayed_share"] == 0.0  # none is its own baseline


def test_cli_gap_in_tracks_is_rejected_or_split(tmp_path, capsys):
    from pncag.scenarios.adsb import bundled_tracks_path

    df = pd.read_csv(bundled_tracks_path(), dtype={"icao24": str})
    gappy = tmp_path / "gappy.csv"
    df.drop(index=range(20, 26)).to_csv(gappy, index=False)
    argv = ["compare", "--n", "2", "--per-track", "1", "--methods", "pncag", "--tracks", str(gappy)]
    assert main([*argv, "--out", str(tmp_path / "a")]) == 2
    err = capsys.readouterr().err
    assert "gappy.csv: row 21, column 'timestamp'" in err and "--split-at-gaps" in err
    assert main([*argv, "--out", str(tmp_path / "b"), "--split-at-gaps", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["method"] for r in rows] == ["none", "pncag"]
    assert "(6 encounters against ADS-B tracks" in (tmp_path / "b" / "report.md").read_text()


@pytest.mark.engine
@pytest.mark.parametrize("how", ["module:Class", "entry point"])
def test_a_users_method_reaches_the_report(tmp_path, capsys, monkeypatch, how):
    from importlib.metadata import EntryPoint

    from pncag.policies import registry

    name = "tests.policies.turn_right:TurnRight"
    if how == "entry point":
        ep = EntryPoint(name="turn-right", value=name, group=registry.ENTRY_POINT_GROUP)
        monkeypatch.setattr(registry, "entry_points", lambda group: [ep] if group == registry.ENTRY_POINT_GROUP else [])
        name = "turn-right"
    assert main(["compare", "--n", "4", "--seed", "2", "--per-track", "1", "--methods", name,
                 "--out", str(tmp_path), "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["method"] for r in rows] == ["none", name]
    mine = rows[-1]
    assert 0.0 <= mine["los_rate"] <= 1.0 and mine["accel_integral_mean_mps"] > 0  # it flew, and turned
    report = (tmp_path / "report.md").read_text()
    assert f"| {name} |" in report


def test_an_interrupted_report_leaves_the_earlier_folder_whole(tmp_path, monkeypatch):
    out = tmp_path / "compare"
    assert main(["compare", "--n", "2", "--seed", "3", "--per-track", "1", "--methods", "vo", "--out", str(out)]) == 0
    (out / "notes.txt").write_text("mine\n")  # a user's file in the folder is carried over
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    from pncag.experiments import comparison

    real = comparison.report_markdown
    real_run, flown = comparison.run_comparison, []

    def fly_once(*args, **kwargs):  # the run after the interrupt writes what the interrupted one flew
        if not flown:
            flown.append(real_run(*args, **kwargs))
        return flown[0]

    monkeypatch.setattr(comparison, "run_comparison", fly_once)

    def interrupt(*args, **kwargs):  # every figure of the new run is written by now
        raise KeyboardInterrupt

    monkeypatch.setattr(comparison, "report_markdown", interrupt)
    assert main(["compare", "--n", "2", "--seed", "4", "--per-track", "1", "--methods", "mvp", "--out", str(out)]) == 2
    after = {p.name: p.read_bytes() for p in out.iterdir()}
    assert after == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["compare"]  # no temporary folder left
    monkeypatch.setattr(comparison, "report_markdown", real)
    assert main(["compare", "--n", "2", "--seed", "4", "--per-track", "1", "--methods", "mvp", "--out", str(out)]) == 0
    assert len(flown) == 1
    assert (out / "notes.txt").read_text() == "mine\n" and b"mvp" in (out / "report.md").read_bytes()


def test_a_winner_statement_says_whether_the_intervals_overlap():
    rows = []
    for method, k in (("pncag", 522), ("vo", 520), ("mvp", 400)):
        rows.append({"set": "generated", "method": method, "n": 1000, "los_rate": k / 1000,
                     "los_rate_ci95": list(__import__("pncag.metrics", fromlist=["x"]).wilson_interval(k, 1000)),
                     "nmac_rate": 0.0, "nmac_rate_ci95": [0.0, 0.0038], "min_separation_p01_m": 900.0,
                     "accel_integral_mean_mps": 20.0, "max_cross_track_mean_m": 300.0, "arrival_delay_mean_s": 1.0,
                     "time_per_decision_us": 1.0})
    lines = beats_pncag(pd.DataFrame(rows), "generated")
    vo = next(line for line in lines if line.startswith("vo beats pncag on LoS"))
    mvp = next(line for line in lines if line.startswith("mvp beats pncag on LoS"))
    assert "which overlap: the difference is within the sampling noise" in vo
    assert "which do not overlap" in mvp


def test_the_report_describes_the_tracks_it_was_given(tmp_path):
    from pncag.scenarios.adsb import bundled_tracks_path

    df = pd.read_csv(bundled_tracks_path(), dtype={"icao24": str})
    one = df[df["flight_id"] == df["flight_id"].iloc[0]]
    path = tmp_path / "one_aircraft.csv"
    one.to_csv(path, index=False)
    assert main(["compare", "--n", "2", "--per-track", "2", "--methods", "pncag", "--tracks", str(path),
                 "--out", str(tmp_path / "out")]) == 0
    report = (tmp_path / "out" / "report.md").read_text()
    assert f"Each intruder replays one of 1 recorded tracks of {path}" in report
    assert "air-tanker" not in report


def test_every_method_sees_the_same_tracked_states(monkeypatch):
    """With --surveillance adsb every method flies against the one tracker output: the tracks are made once
    per set (the same object for every method), and the run is repeatable."""
    import pncag.experiments.comparison as C

    seen = []
    real = C.simulate

    def spy(policy, *args, perceived=None, **kw):
        seen.append(perceived)
        return real(policy, *args, perceived=perceived, **kw)

    monkeypatch.setattr(C, "simulate", spy)
    from pncag.model import SimulationConfig

    short = SimulationConfig(dt=0.1, t_max=150.0)
    a = run_comparison(6, seed=3, methods=("pncag", "mvp"), tracks=TrackSource(per_track=1), surveillance="adsb", simulation=short)
    by_set = {}
    for p in seen:
        assert p is not None
        by_set.setdefault(id(p), 0)
        by_set[id(p)] += 1
    assert set(by_set.values()) == {3}  # none, pncag and mvp: one track object per set
    b = run_comparison(6, seed=3, methods=("pncag", "mvp"), tracks=TrackSource(per_track=1), surveillance="adsb", simulation=short)
    pd.testing.assert_frame_equal(a.table, b.table)
    perfect = run_comparison(6, seed=3, methods=("pncag",), tracks=TrackSource(per_track=1), simulation=short)
    g = a.table[(a.table.set == "generated") & (a.table.method == "pncag")]["min_separation_m"].to_numpy()
    g0 = perfect.table[(perfect.table.set == "generated") & (perfect.table.method == "pncag")]["min_separation_m"].to_numpy()
    assert not np.allclose(g, g0) and a.settings["surveillance"] == "adsb"


def test_a_decision_is_one_active_ownship_at_one_step_and_its_cost_is_against_pncag_of_the_same_run():
    from pncag.experiments.decision_cost import decision_cost

    r = decision_cost(("mvp",), n=3, seed=5)
    rows = {(q["method"], q["dimension"]): q for q in r["rows"]}
    assert set(rows) == {(m, d) for m in ("pncag", "mvp") for d in (2, 3)}
    for (m, d), q in rows.items():
        # the loop decides once per step for every active encounter (and once more at the arrival): a decision
        # per 0.1 s of flight
        steps = round(q["flight_s"] / 0.1)
        assert steps <= q["decisions"] <= steps + 3
        assert q["us_per_decision"] == pytest.approx(1e6 * q["guidance_s"] / q["decisions"])
        ref = rows[("pncag", d)]
        assert q["decision_vs_pncag"] == pytest.approx(q["us_per_decision"] / ref["us_per_decision"])
    assert rows[("pncag", 2)]["decision_vs_pncag"] == 1.0
