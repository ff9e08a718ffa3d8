"""Batch evaluation: metrics, intervals, determinism and the batch/bench commands."""

import json
import math

import numpy as np
import pandas as pd
import pytest

from pncag.cli import main
from pncag.experiments.evaluation import evaluate
from pncag.metrics import wilson_interval

#: compiles or runs the numba engine, the comparisons or BlueSky: left out of `make test-fast`
pytestmark = pytest.mark.engine


def test_wilson_interval_reference_values():
    # Wilson (1927) score interval; 95 %: 10 successes of 100 -> [0.0552, 0.1744]
    lo, hi = wilson_interval(10, 100)
    assert lo == pytest.approx(0.05522, abs=1e-4) and hi == pytest.approx(0.17437, abs=1e-4)
    assert wilson_interval(0, 50)[0] == 0.0 and wilson_interval(50, 50)[1] == 1.0


def test_metrics_are_consistent():
    ev = evaluate(1500, 9, "mixed")
    t = ev.table
    assert len(t) == 1500 and ev.summary["n"] == 1500
    np.testing.assert_allclose(t["unmitigated_miss_m"], t["hmd_m"], rtol=1e-6, atol=1e-3)
    conflict = t["hmd_m"] < 1000.0
    assert (t.loc[conflict, "avoidance_entries"] >= 1).all()
    assert (t.loc[~conflict, "avoidance_time_s"] == 0).all()
    assert (t.loc[~conflict, "arrival_delay_s"].abs() < 1e-6).all()
    assert (t["los"] == (t["min_separation_m"] < 1000.0 * (1 - 1e-4))).all()
    assert (t["nmac"] <= t["los"]).all()
    # with R_P = 1000 m below DMOD = 1219.2 m, every resolved conflict violates DO-365 well clear
    assert t.loc[conflict, "well_clear_violation"].all()
    s = ev.summary
    assert s["min_separation_p01_m"] <= s["min_separation_p50_m"]
    lo, hi = s["los_rate_ci95"]
    assert lo <= s["los_rate"] <= hi


def test_batch_command_json_parquet_and_repeatability(tmp_path, capsys):
    out = tmp_path / "r.parquet"
    assert main(["batch", "--n", "800", "--seed", "11", "--out", str(out), "--json"]) == 0
    obj = json.loads(capsys.readouterr().out)
    assert list(obj) == ["n", "los_rate", "los_rate_ci95", "nmac_rate", "min_separation_p01_m",
                         "min_separation_p50_m", "elapsed_s", "encounter_steps_per_s"]
    assert obj["n"] == 800 and len(obj["los_rate_ci95"]) == 2
    first = pd.read_parquet(out)
    # not overwritten without --force, and left intact
    assert main(["batch", "--n", "10", "--seed", "1", "--out", str(out)]) == 2
    assert "exists" in capsys.readouterr().err
    pd.testing.assert_frame_equal(pd.read_parquet(out), first)
    assert main(["batch", "--n", "800", "--seed", "11", "--out", str(out), "--force"]) == 0
    pd.testing.assert_frame_equal(pd.read_parquet(out), first)  # bit for bit


@pytest.mark.parametrize("args, fragment", [
    (["--n", "0", "--seed", "1"], "--n: expected a whole number of encounters >= 1, found 0"),
    (["--n", "-5", "--seed", "1"], "--n: expected a whole number of encounters >= 1, found -5"),
    (["--n", "10", "--seed", "1", "--N", "1"], "eq. (10)"),
    (["--n", "10", "--seed", "1", "--safety-radius", "0"], "--safety-radius"),
    (["--n", "10", "--seed", "1", "--out", "x.csv"], "ending in .parquet"),
    (["--n", "10000000000", "--seed", "1"], "memory estimate"),
])
def test_batch_bad_input_exits_2(capsys, args, fragment):
    assert main(["batch", *args]) == 2
    err = capsys.readouterr().err
    assert fragment in err and "Traceback" not in err


def test_bench_reports_ratios(capsys):
    assert main(["bench", "--n", "60", "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    for key in ("engine_steps_per_s", "loop_steps_per_s", "solve_ivp_steps_per_s", "speedup_vs_solve_ivp", "peak_rss_mb"):
        assert key in r and r[key] > 0 and math.isfinite(r[key])
    assert r["speedup_vs_solve_ivp"] == pytest.approx(r["engine_steps_per_s"] / r["solve_ivp_steps_per_s"])
    for key in ("engine_3d_steps_per_s", "loop_3d_steps_per_s", "speedup_3d_vs_loop", "engine_3d_vs_2d"):
        assert key in r and r[key] > 0 and math.isfinite(r[key])
    assert r["engine_3d_vs_2d"] == pytest.approx(r["engine_3d_steps_per_s"] / r["engine_steps_per_s"])
    assert r["engine_3d_los"] == 0  # generated 3-D conflicts, no acceleration limit
    for key in ("model_engine_encounters_per_s", "model_loop_encounters_per_s", "speedup_model_vs_loop"):
        assert key in r and r[key] > 0 and math.isfinite(r[key])
    assert r["speedup_model_vs_loop"] == pytest.approx(r["model_engine_encounters_per_s"]
                                                       / r["model_loop_encounters_per_s"])


def test_bench_campaign_flies_each_method_on_the_engine_and_the_loop(capsys):
    """``pncag bench --campaign``: one row per method and surveillance, the engine's rate beside the loop's
    on the same encounters, and the ratio between them."""
    assert main(["bench", "--campaign", "pncag-robust,mvp,vo,apf", "--n", "24", "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert [(q["method"], q["surveillance"]) for q in r["rows"]] == [
        (m, s) for s in ("perfect", "adsb") for m in ("pncag-robust", "mvp", "vo", "apf")]
    for q in r["rows"]:
        assert q["engine"] == "sampled" and q["n_engine"] == q["n_loop"] == 24
        assert q["engine_per_s"] > 0 and q["loop_per_s"] > 0
        assert q["speedup"] == pytest.approx(q["engine_per_s"] / q["loop_per_s"])
    assert r["machine"] and r["threads"] >= 1 and set(r["track_per_s"]) == {"perfect", "adsb"}
    # the unequipped flight and the engine methods together, beside the same flights one after the other
    # (their seconds summed: the unequipped flight's and each method's alone)
    assert [(q["surveillance"], q["methods"]) for q in r["shared"]] == [
        (s, ["pncag-robust", "mvp", "vo", "apf"]) for s in ("perfect", "adsb")]
    for q in r["shared"]:
        alone = [x["engine_per_s"] for x in r["rows"] if x["surveillance"] == q["surveillance"]]
        assert q["alone_per_s"] == pytest.approx(1.0 / (1.0 / q["unequipped_per_s"] + sum(1.0 / x for x in alone)))
        assert q["shared_per_s"] > 0 and q["speedup"] == pytest.approx(q["shared_per_s"] / q["alone_per_s"])
    assert main(["bench", "--campaign", "orca", "--n", "20"]) == 0  # a library: on the loop alone
    out = capsys.readouterr().out
    assert "| method | surveillance | engine |" in out and "| orca | perfect | — | — |" in out
    assert "together, encounters/s" not in out  # no method on the engine: nothing flown together


@pytest.mark.parametrize("args, fragment", [
    (["--campaign", "nope"], "--campaign: expected"),
    (["--campaign", "pncag", "--n", "5"], "--n: expected at least 20 encounters, found 5"),
    (["--campaign", "--decision-cost"], "--campaign, --decision-cost: expected one of them, found 2"),
])
def test_bench_campaign_bad_input_exits_2(capsys, args, fragment):
    assert main(["bench", *args]) == 2
    err = capsys.readouterr().err
    assert fragment in err and "Traceback" not in err


def test_progress_counts_encounters_over_both_passes():
    calls = []
    evaluate(40, 3, "conflicts", progress=lambda done, total: calls.append((done, total)))
    # one call per group of tiles in each pass: the unmitigated flight, then PNCAG
    assert calls == [(40, 80), (80, 80)]
