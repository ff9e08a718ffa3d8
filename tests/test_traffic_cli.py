"""``pncag traffic`` and ``pncag traffic-bench`` end to end, with BlueSky on the same traffic (the bluesky
extra, installed by ``make test``), and ``pncag compare --multi``."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from pncag.cli import main
from pncag.integrations.bluesky_runner import run_scenario
from pncag.scenarios.geometries import converging
from pncag.scenarios.traffic import write_scn
from pncag.sim.traffic import TRAFFIC_JSON_KEYS, Traffic
from pncag.experiments.traffic import BENCH_KEYS, SIDE_BY_SIDE_KEYS

pytestmark = pytest.mark.engine


def test_generated_traffic_writes_tables_figures_and_json(tmp_path, capsys):
    out = tmp_path / "t"
    assert main(["traffic", "--generate", "300", "--seed", "2", "--duration", "180", "--out", str(out),
                 "--animate", str(tmp_path / "a.gif"), "--json"]) == 0
    got = json.loads(capsys.readouterr().out)
    assert list(got)[:len(TRAFFIC_JSON_KEYS)] == list(TRAFFIC_JSON_KEYS)
    assert got["aircraft"] == 300 and got["simulated_s"] == 180.0 and got["realtime_factor"] > 1.0
    assert got["wall_s"] > 0 and got["method"] == "pncag"
    pairs = pd.read_parquet(out / "pairs.parquet")
    assert len(pairs) and {"i", "j", "min_separation_m", "conflict", "los", "nmac"} <= set(pairs.columns)
    assert int(pairs.conflict.sum()) == got["conflict_pairs"] and (pairs.i < pairs.j).all()
    assert len(pd.read_parquet(out / "aircraft.parquet")) == 300
    assert (out / "plan_view.png").stat().st_size > 10_000 and "Traffic run" in (out / "report.md").read_text()
    import imageio.v3 as iio

    frames = iio.imread(tmp_path / "a.gif", index=None)
    assert frames.shape[0] > 10


def test_an_mp4_animation(tmp_path, capsys):
    assert main(["traffic", "--generate", "30", "--duration", "120", "--out", str(tmp_path / "t"),
                 "--animate", str(tmp_path / "a.mp4")]) == 0
    assert (tmp_path / "a.mp4").stat().st_size > 1000


def test_a_scn_runs_and_the_flag_wins_over_its_reso(tmp_path, capsys):
    sc = converging(4, 60000.0, 230.0)
    z = np.full((4, 1), 6096.0)
    tr = Traffic(np.hstack([sc.position, z]), np.hstack([sc.velocity, 0 * z]), np.hstack([sc.goal, z])[:, None],
                 [1] * 4, 0.0, True, [f"S{i}" for i in range(4)])
    path = tmp_path / "super4.scn"
    path.write_text(write_scn(tr, "MVP", zone_radius=9260.0))
    assert main(["traffic", str(path), "--reso", "PNCAG", "--duration", "900", "--out", str(tmp_path / "o"),
                 "--json"]) == 0
    cap = capsys.readouterr()
    got = json.loads(cap.out)
    assert "--reso PNCAG wins over the scenario's RESO MVP" in cap.err
    assert got["method"] == "pncag" and got["conflict_pairs"] == 6
    assert main(["traffic", str(path), "--reso", "OFF", "--duration", "900", "--out", str(tmp_path / "o"), "--json"]) == 0
    off = json.loads(capsys.readouterr().out)
    assert off["los_pairs"] == 6 and got["los_pairs"] < off["los_pairs"]


@pytest.mark.parametrize("method", [None, "pncag-robust"])
def test_side_by_side_with_bluesky(tmp_path, capsys, method):
    flag = [] if method is None else ["--method", method]
    assert main(["traffic", "--generate", "120", "--seed", "4", "--duration", "240", "--out", str(tmp_path / "o"),
                 "--bluesky", "--json", *flag]) == 0
    rows = json.loads(capsys.readouterr().out)
    name = method or "pncag"  # the method named, beside MVP and no resolution, in both simulators
    assert [(r["simulator"], r["method"]) for r in rows] == [
        ("pncag traffic", name), ("pncag traffic", "mvp"), ("pncag traffic", "off"), ("BlueSky 1.1.1", "mvp"),
        ("BlueSky 1.1.1", name)]
    for r in rows:
        assert list(r) == list(SIDE_BY_SIDE_KEYS) and r["aircraft"] == 120
    assert rows[3]["conflict_pairs"] > 0  # BlueSky flew the same traffic into conflicts


def test_traffic_bench_rows_and_the_speedup(tmp_path, capsys):
    assert main(["traffic-bench", "--sizes", "200", "400", "--bluesky-sizes", "200", "--duration", "20",
                 "--bluesky-steps", "2", "--out", str(tmp_path / "b"), "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    engines = {(r["aircraft"], r["engine"]) for r in rows}
    assert engines == {(200, "bluesky-mvp"), (200, "pncag-traffic-pncag"), (200, "pncag-traffic-mvp"),
                       (400, "pncag-traffic-pncag"), (400, "pncag-traffic-mvp")}
    for r in rows:
        assert list(r)[:4] == list(BENCH_KEYS) and r["step_s"] > 0 and r["realtime_factor"] > 0
        assert ("speedup_vs_bluesky" in r) == (r["aircraft"] == 200 and r["engine"] != "bluesky-mvp")
    assert (tmp_path / "b" / "cost_per_step.png").is_file()
    saved = json.loads((tmp_path / "b" / "bench.json").read_text())
    assert "machine" in saved and len(saved["rows"]) == 5


def test_bluesky_super_conflict_with_the_multi_intruder_plugin(tmp_path):
    sc = converging(8, 100000.0, 230.0)
    z = np.full((8, 1), 6096.0)
    tr = Traffic(np.hstack([sc.position, z]), np.hstack([sc.velocity, 0 * z]), np.hstack([sc.goal, z])[:, None],
                 [1] * 8, 0.0, True, [f"S{i}" for i in range(8)])
    results = {}
    for reso in ("OFF", "PNCAG"):
        path = tmp_path / f"super8_{reso}.scn"
        path.write_text(write_scn(tr, reso, zone_radius=9260.0) + "00:14:00.00>QUIT\n")
        results[reso] = run_scenario(path, reso)
    assert results["OFF"].los == 28
    assert results["PNCAG"].los < 14 and results["PNCAG"].resolve_calls > 0


def test_compare_multi_flies_every_method_on_the_geometries(tmp_path, capsys):
    out = tmp_path / "c"
    assert main(["compare", "--n", "2", "--seed", "1", "--per-track", "1", "--methods", "pncag-nearer,mvp",
                 "--multi", "--out", str(out), "--json"]) == 0
    # pncag-nearer takes several intruders only: it is not flown in the generated set of one intruder
    assert [r["method"] for r in json.loads(capsys.readouterr().out)] == ["none", "mvp"]
    text = (out / "report.md").read_text()
    assert "## Several aircraft: the standard geometries" in text
    for g in ("converging-3", "converging-4", "converging-8", "circle-20", "head-on-crossing"):
        for m in ("none", "pncag-nearer", "mvp"):
            assert f"| {g} | {m} |" in text
    assert (out / "geometries.png").is_file()


def test_a_few_generated_aircraft_fit_at_the_default_density(tmp_path, capsys):
    """Two or three aircraft need a lattice of four cells: the default density becomes what fits, where
    --density is not given; given, the bound is the one for that many aircraft."""
    from pncag.scenarios.traffic import DEFAULT_DENSITY, default_density, max_density

    assert default_density(2) < DEFAULT_DENSITY == default_density(2000)
    # four cells of four 9,260 m radii for two aircraft: 2 / (2 * 37.04 km)^2 per 10,000 km^2
    assert max_density(2) == pytest.approx(2e10 / (2 * 4 * 9260.0) ** 2)
    assert main(["traffic", "--generate", "2", "--duration", "60", "--out", str(tmp_path / "two"), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["aircraft"] == 2
    assert main(["traffic", "--generate", "2", "--density", "4", "--out", str(tmp_path / "x")]) == 2
    assert "--density: expected at most 3.64 aircraft per 10,000 km^2 for 2 aircraft" in capsys.readouterr().err
    assert main(["traffic-bench", "--sizes", "2", "--bluesky-sizes", "--duration", "30", "--out",
                 str(tmp_path / "b"), "--json"]) == 0
