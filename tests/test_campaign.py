"""pncag campaign and pncag encounters (pncag.experiments.campaign, pncag.cli)."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from pncag.experiments.campaign import JSON_KEYS, CampaignConfig, robust_margin, run_campaign, shortfalls, summarize_campaign
from pncag.cli import main
from pncag.core.guidance3d import CYLINDER_MARGIN
from pncag.model.surveillance import Surveillance
from pncag.scenarios.encounter_model import bundled_model

pytestmark = pytest.mark.engine


@pytest.fixture(scope="module")
def campaign():
    cfg = CampaignConfig(model=str(bundled_model()), n=160, seed=4, methods=("pncag", "pncag-margin", "mvp"),
                         surveillance=("perfect", "adsb"), chunk=70)
    calls = []
    c = run_campaign(cfg, progress=lambda done, total: calls.append((done, total)))
    return c, calls


def test_every_method_flies_the_same_encounters(campaign):
    c, calls = campaign
    t = c.table
    assert len(t) == 160 * 3 * 2
    by = t.groupby(["method", "surveillance"])
    assert by.size().eq(160).all()
    # the unequipped flags are the same rows for every method and surveillance
    ref = t[(t.method == "pncag") & (t.surveillance == "perfect")].set_index("encounter")
    for (_, _), g in by:
        g = g.set_index("encounter")
        pd.testing.assert_series_equal(g["nmac_unequipped"], ref["nmac_unequipped"])
        pd.testing.assert_series_equal(g["lowc_unequipped"], ref["lowc_unequipped"])
    # progress counted every run, in order, to the total
    assert calls[-1][0] == calls[-1][1] == 160 * (3 * 2 + 1)
    assert all(a[0] < b[0] for a, b in zip(calls, calls[1:]))


def test_the_summary_has_the_json_keys_and_consistent_counts(campaign):
    c, _ = campaign
    summary = summarize_campaign(c.table)
    assert len(summary) == 6
    for r in summary:
        assert set(JSON_KEYS) <= set(r)
        g = c.table[(c.table.method == r["method"]) & (c.table.surveillance == r["surveillance"])]
        assert r["nmac_equipped"] == int(g["nmac"].sum())
        assert r["induced_nmac"] == int((g["nmac"] & ~g["nmac_unequipped"]).sum())
        assert r["effort_mean"] == pytest.approx(g["effort_mps"].mean())
        if r["nmac_unequipped"]:
            assert r["risk_ratio"] == pytest.approx(r["nmac_equipped"] / r["nmac_unequipped"])
        lo, hi = r["lowc_ratio_ci95"]
        assert lo <= r["lowc_ratio"] <= hi
    assert any(r["effort_mean"] > 0 for r in summary)


def _delay_table(delays) -> pd.DataFrame:
    n = len(delays)
    zeros = np.zeros(n, dtype=bool)
    return pd.DataFrame({"method": "m", "surveillance": "perfect", "encounter": np.arange(n), "weight": 1.0,
                         "nmac": zeros, "nmac_unequipped": zeros, "lowc": zeros, "lowc_unequipped": zeros,
                         "los": zeros, "los_unequipped": zeros, "effort_mps": 0.0, "delay_s": delays,
                         "avoidance_entries": 0})


def test_the_summary_gives_the_delays_percentiles_and_the_share_delayed():
    """101 delays of 0, 1, ..., 100 s in a shuffled order, and one NaN: the p-th percentile is p s, and 90 of
    the 101 are above 10 s."""
    from pncag.experiments.campaign.stats import DELAY_PERCENTILES, DELAY_THRESHOLD_S

    delays = np.random.default_rng(4).permutation(np.append(np.arange(101.0), np.nan))
    (r,) = summarize_campaign(_delay_table(delays))
    assert DELAY_THRESHOLD_S == 10.0
    assert r["delay_percentiles_s"] == pytest.approx([float(p) for p in DELAY_PERCENTILES], abs=1e-12)
    assert r["delayed_share"] == pytest.approx(90 / 101)
    # one encounter far behind moves the mean, not the share
    (s,) = summarize_campaign(_delay_table(np.array([0.0, 0.0, 0.0, 400.0])))
    assert s["delayed_share"] == 0.25 and s["delay_percentiles_s"][50] == 0.0 and s["delay_percentiles_s"][100] == 400.0


def test_the_delay_figure_draws_each_records_share_delayed_by_more():
    import matplotlib.pyplot as plt

    from pncag.output.figures import plot_campaign_delay

    rows = [dict(method="a", surveillance="perfect", delay_percentiles_s=list(np.linspace(0.0, 50.0, 101))),
            dict(method="a", surveillance="adsb", delay_percentiles_s=list(np.linspace(0.0, 5.0, 101))),
            dict(method="b", surveillance="perfect", delay_percentiles_s=None)]
    fig, ax = plot_campaign_delay(rows, threshold=10.0)
    assert len(ax.lines) == 3  # b has no delays; the last line marks the threshold
    np.testing.assert_allclose(ax.lines[2].get_xdata(), [10.0, 10.0])
    x, y = ax.lines[0].get_data()
    np.testing.assert_allclose(x, np.linspace(0.0, 50.0, 101))
    np.testing.assert_allclose(y, 1.0 - np.arange(101) / 100.0)  # half the encounters beyond the median
    assert ax.lines[0].get_color() == ax.lines[1].get_color() and ax.lines[1].get_linestyle() == "--"
    plt.close(fig)


def test_the_robust_margin_grows_with_the_uncertainty():
    k0, dh0, dv0 = robust_margin(Surveillance.named("perfect"), 1219.2, 137.16)
    k1, dh1, dv1 = robust_margin(Surveillance.named("adsb"), 1219.2, 137.16)
    k2, _, _ = robust_margin(Surveillance.named("radar"), 1219.2, 137.16)
    assert CYLINDER_MARGIN < k0 < k1 < k2
    assert 0 < dh0 < dh1 and 0 < dv0 < dv1


def test_the_report_says_where_another_method_does_better():
    rows = [dict(method="pncag", surveillance="adsb", risk_ratio=0.1, lowc_ratio=0.7, induced_nmac=2, effort_mean=40.0,
                 induced_lowc=50, los_equipped=10, delay_mean_s=5.0),
            dict(method="mvp", surveillance="adsb", risk_ratio=0.2, lowc_ratio=0.5, induced_nmac=0, effort_mean=30.0,
                 induced_lowc=20, los_equipped=12, delay_mean_s=4.0)]
    text = " ".join(shortfalls(rows))
    assert "mvp beats pncag on the LoWC ratio" in text and "mvp induces fewer NMACs" in text
    assert "mvp spends less effort" in text and "on the risk ratio" not in text
    assert "mvp induces fewer losses of well clear than pncag with adsb surveillance: 20 against 50" in text
    assert "mvp delays the ownship less than pncag with adsb surveillance: 4.00 against 5.00 s" in text
    assert "loses the protection cylinder less often" not in text
    assert "delays fewer encounters" not in text  # neither record has the share
    rows[0]["delayed_share"], rows[1]["delayed_share"] = 0.172, 0.028
    assert ("mvp delays fewer encounters by more than 10 s than pncag with adsb surveillance: 2.8 % against 17.2 %."
            in " ".join(shortfalls(rows)))
    rows[1]["delayed_share"] = 0.171  # within 1 %: not a shortfall
    assert "delays fewer encounters" not in " ".join(shortfalls(rows))


def test_a_variant_of_pncag_is_judged_as_pncag_not_as_another_method(tmp_path):
    """A method file's variant of a PNCAG (here of pncag-robust) is one of ours: the report judges it against
    MVP's variant, and does not say it beats the paper's law."""
    from pncag.policies.registry import flies_pncag, forget_added, read_method_file

    f = tmp_path / "m.toml"
    f.write_text('[methods.slow]\nbase = "pncag-robust"\noptions = {time_constant = 9.0}\n'
                 '[methods.mvp-late]\nbase = "mvp"\n')
    try:
        read_method_file(f)
        assert flies_pncag("pncag") and flies_pncag("pncag-robust") and flies_pncag("slow")
        assert not flies_pncag("mvp") and not flies_pncag("mvp-late") and not flies_pncag("vo")
        row = dict(surveillance="adsb", risk_ratio=0.1, lowc_ratio=0.7, induced_nmac=2, effort_mean=40.0,
                   induced_lowc=50, los_equipped=10, delay_mean_s=5.0)
        rows = [dict(row, method="pncag"), dict(row, method="slow", lowc_ratio=0.4, effort_mean=20.0),
                dict(row, method="mvp-late", lowc_ratio=0.5)]
        text = " ".join(shortfalls(rows))
        assert "slow beats" not in text and "slow spends less effort" not in text
        assert "mvp-late beats pncag on the LoWC ratio with adsb surveillance: 0.500 against 0.700." in text
        assert "mvp-late beats slow" not in text  # 0.5 is not below slow's 0.4
        assert "pncag spends less effort than slow" not in text  # pncag is ours too
    finally:
        forget_added()


def test_the_command_writes_the_table_the_report_and_the_json(tmp_path, capsys):
    out = tmp_path / "camp"
    code = main(["campaign", "--n", "60", "--seed", "2", "--methods", "pncag,vo", "--surveillance", "adsb",
                 "--out", str(out), "--json", "--in-process"])
    assert code == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["method"] for r in rows] == ["pncag", "vo"]
    assert all(list(r) == list(JSON_KEYS) for r in rows)
    table = pd.read_parquet(out / "results.parquet")
    assert len(table) == 120 and set(table.surveillance) == {"adsb"}
    report = (out / "report.md").read_text()
    assert "| pncag | adsb |" in report and "## Where PNCAG falls short" in report
    for name in ("ratios.png", "effort.png", "delay.png", "separation_nmac.png", "summary.json"):
        assert (out / name).stat().st_size > 0
    assert "| mean delay [s] | delayed > 10 s |" in report
    # a later failing run leaves these files as they were
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    bad = tmp_path / "bad.txt"
    bad.write_text(bundled_model().read_text().replace("# r_initial", "# r_initiale", 1))
    assert main(["campaign", "--n", "10", "--model", str(bad), "--out", str(out)]) == 2
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


def test_pncag_encounters_writes_the_file(tmp_path, capsys):
    path = tmp_path / "e.parquet"
    assert main(["encounters", "--n", "25", "--seed", "3", "--out", str(path), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["encounters"] == 25 and summary["file"] == str(path)
    t = pd.read_parquet(path)
    assert len(t) == 25 and len(t["own_x"].iloc[0]) == 91
    assert np.all(t["hmd_m"] >= 0)


def test_weights_in_the_table_weight_the_ratios(campaign):
    c, _ = campaign
    t = c.table.copy()
    plain = {(r["method"], r["surveillance"]): r for r in summarize_campaign(t)}
    t["weight"] = np.where(t["hmd_m"] < 1000.0, 3.0, 1.0)
    weighted = summarize_campaign(t)
    for r in weighted:
        g = t[(t.method == r["method"]) & (t.surveillance == r["surveillance"])]
        if r["lowc_unequipped"]:
            want = (g["weight"] * g["lowc"]).sum() / (g["weight"] * g["lowc_unequipped"]).sum()
            assert r["lowc_ratio"] == pytest.approx(want)
        assert r["nmac_equipped"] == plain[(r["method"], r["surveillance"])]["nmac_equipped"]


def test_an_interrupted_campaign_leaves_the_earlier_results_whole(tmp_path, monkeypatch, capsys):
    out = tmp_path / "camp"
    assert main(["campaign", "--n", "20", "--seed", "1", "--methods", "pncag", "--out", str(out), "--in-process"]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    import pncag.sim.sampled as S

    calls = {"n": 0}
    real = S.simulate_sampled_methods  # a chunk's flights of the methods on the engine

    def interrupt_in_the_second_chunk(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 2:
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(S, "simulate_sampled_methods", interrupt_in_the_second_chunk)
    assert main(["campaign", "--n", "40", "--seed", "2", "--chunk", "20", "--methods", "pncag", "--out", str(out),
                 "--in-process"]) == 2
    err = capsys.readouterr().err
    assert "interrupted" in err and "Traceback" not in err
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["camp"]


def test_an_interrupted_encounters_file_is_not_left_half_written(tmp_path, monkeypatch, capsys):
    path = tmp_path / "e.parquet"
    assert main(["encounters", "--n", "10", "--seed", "1", "--out", str(path)]) == 0
    before = path.read_bytes()
    import pncag.scenarios.model_encounters as ME

    real = ME.build_encounters
    calls = {"n": 0}

    def interrupt(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 2:
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(ME, "build_encounters", interrupt)
    from pncag.scenarios.encounter_model import bundled_model, read_model

    with pytest.raises(KeyboardInterrupt):
        ME.write_encounters(read_model(bundled_model()), 30, 2, path, chunk=10)
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["e.parquet"]
