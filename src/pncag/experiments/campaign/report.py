"""The campaign's report: its Markdown table, report.md, summary.json and figures, and the folder written
whole."""

from __future__ import annotations

import math
from dataclasses import asdict

import pandas as pd

from .config import Campaign, CampaignConfig
from .stats import DELAY_THRESHOLD_S, shortfalls, summarize_campaign


def _fmt_ratio(r: dict, key: str) -> str:
    v, (lo, hi) = r[key], r[f"{key}_ci95"]
    if v is None:
        return "-"
    hi_s = "inf" if hi is None or not math.isfinite(hi) else f"{hi:.3f}"
    return f"{v:.3f} [{(lo or 0.0):.3f}, {hi_s}]"


def _fmt_share(x) -> str:
    return "-" if x is None else f"{100.0 * x:.1f} %"


def summary_table(summary: list[dict]) -> str:
    """The campaign's table in Markdown."""
    head = ("| method | surveillance | NMAC unequipped | NMAC equipped | risk ratio [95 % CI] | LoWC ratio [95 % CI] "
            "| induced NMAC | induced LoWC | LoS (R_P) | mean effort [m/s] [95 % CI] | mean delay [s] "
            f"| delayed > {DELAY_THRESHOLD_S:g} s |\n"
            "|---|---|---|---|---|---|---|---|---|---|---|---|")
    rows = [head]
    for r in summary:
        e_lo, e_hi = r["effort_ci95"]
        rows.append(f"| {r['method']} | {r['surveillance']} | {r['nmac_unequipped']} | {r['nmac_equipped']} | "
                    f"{_fmt_ratio(r, 'risk_ratio')} | {_fmt_ratio(r, 'lowc_ratio')} | {r['induced_nmac']} | "
                    f"{r['induced_lowc']} | {r['los_equipped']} | {r['effort_mean']:.2f} [{e_lo:.2f}, {e_hi:.2f}] | "
                    f"{r['delay_mean_s']:.2f} | {_fmt_share(r.get('delayed_share'))} |")
    return "\n".join(rows)


def report_markdown(cfg: CampaignConfig, summary: list[dict], figures: dict[str, str], command: str | None, *,
                    margins: dict, throughput: dict, elapsed_s: float, run_lines=()) -> str:
    """The campaign's ``report.md``: the set-up, the table, where PNCAG falls short, the throughput, the
    figures; ``run_lines`` (Markdown lines) describe how it was run, after the throughput."""
    from ...output import machine_description

    margin_lines = [f"- {kind}: k = {k:.4f} (the cylinder inflated by {dh:.1f} m horizontally and {dv:.1f} m "
                    f"vertically)" for kind, (k, dh, dv) in margins.items()]
    tp = throughput
    lines = [
        "# Safety campaign on an encounter model",
        "",
        f"Command: `{command}`" if command else "",
        "",
        f"Machine: {machine_description()}. Wall time: {elapsed_s:.1f} s.",
        "",
        f"Model: `{cfg.model}` (prior `{cfg.prior}`, empty configurations `{cfg.empty}`, zero bins "
        f"`{cfg.zero_bins}`). {cfg.n} encounters, seed {cfg.seed}, each "
        f"{cfg.duration:g} s with the closest approach at {cfg.t_ca:g} s, flown unequipped and equipped with "
        f"each method, RK4 at dt = {cfg.dt:g} s. Protection cylinder {cfg.safety_radius:g} m by "
        f"{cfg.half_height:g} m (DO-365's DMOD and ZTHR); NMAC: 500 ft by 100 ft; LoWC: DO-365 well clear "
        f"(DMOD, HMD*, tau_mod* 35 s, ZTHR). Acceleration limit {cfg.accel_limit:.2f} m/s^2 (or the ownship "
        f"trajectory's own largest). pncag: N = {cfg.nav_constant:g}; pncag-optimal: (33)-(34) at K = "
        f"{cfg.weight:g}.",
        "",
        "Robust margin of pncag-margin, by surveillance (`pncag.experiments.campaign.robust_margin`):",
        "",
        *margin_lines,
        "",
        "Intervals: ratios by two exact Clopper-Pearson intervals at 97.5 % combined (Bonferroni; at least "
        "95 % coverage whatever the pairing), the effort by Student's t. Induced: an event equipped in an "
        "encounter that had none unequipped.",
        "",
        summary_table(summary),
        "",
        "## Where PNCAG falls short",
        "",
        *([f"- {x}" for x in shortfalls(summary)] or ["- No other method does better on these metrics."]),
        "",
        "## Throughput",
        "",
        "Seconds of each stage summed over the chunks (over the workers, on Dask).",
        "",
        "| stage | seconds | encounters per second |",
        "|---|---|---|",
        *[f"| {k} | {tp['seconds'][k]:.1f} | {tp['encounters_per_s'][k]} |" for k in tp.get("seconds", {})],
        "",
        *run_lines,
        "## Figures",
        "",
    ]
    for title, name in figures.items():
        lines += [f"### {title}", "", f"![{title}]({name})", ""]
    return "\n".join(lines)


def write_report(folder, cfg: CampaignConfig, summary: list[dict], separation: pd.DataFrame, *, margins: dict,
                 throughput: dict, elapsed_s: float, command: str | None, running: list[dict] | None = None,
                 run_lines=(), extra: dict | None = None) -> list[str]:
    """Write the figures, ``summary.json`` and ``report.md`` of a campaign into ``folder``, each file
    atomically; returns their names. ``separation``: the rows of the encounters that were NMACs unequipped
    (for the separation figure); ``running``: the running estimate of the risk ratio
    (:class:`pncag.experiments.campaign.runner.RunningSummary`'s history), drawn against the encounters flown; ``extra``
    is added to ``summary.json``."""
    import json
    from pathlib import Path

    import matplotlib.pyplot as plt

    from ...output.figures import (plot_campaign_delay, plot_campaign_effort, plot_campaign_ratios,
                                   plot_campaign_separation, plot_running_risk)
    from ...output import finite_or_none, write_figure_atomic, write_text_atomic

    folder = Path(folder)
    names, figures = [], {}
    plots = [(lambda: plot_campaign_ratios(summary)[0], "ratios.png", "Risk and LoWC ratios"),
             (lambda: plot_campaign_effort(summary)[0], "effort.png", "Effort against LoWC ratio"),
             (lambda: plot_campaign_delay(summary, DELAY_THRESHOLD_S)[0], "delay.png",
              "The share of encounters delayed by more than a given time"),
             (lambda: plot_campaign_separation(separation)[0], "separation_nmac.png",
              "Least horizontal separation in the unequipped NMACs")]
    if running:
        plots.append((lambda: plot_running_risk(running), "running_risk.png",
                      "The running estimate of the risk ratio against the encounters flown"))
    for fn, name, title in plots:
        fig = fn()
        write_figure_atomic(fig, folder / name)
        plt.close(fig)
        figures[title] = name
        names.append(name)
    payload = {"config": asdict(cfg), "margins": margins, "throughput": throughput, "elapsed_s": elapsed_s,
               "methods": summary, **(extra or {})}
    if running:
        payload["running"] = running
    write_text_atomic(folder / "summary.json", json.dumps(finite_or_none(payload), indent=2, allow_nan=False,
                                                          default=str))
    names.append("summary.json")
    write_text_atomic(folder / "report.md", report_markdown(cfg, summary, figures, command, margins=margins,
                                                            throughput=throughput, elapsed_s=elapsed_s,
                                                            run_lines=run_lines))
    names.append("report.md")
    return names


def write_campaign(campaign: Campaign, out_dir, command: str | None = None) -> tuple[list, list[dict]]:
    """Write ``results.parquet`` (per encounter, method and surveillance), ``summary.json``, ``report.md``
    and its figures into ``out_dir``, swapped in whole (:func:`pncag.output.write_folder_atomic`). Returns
    the files written and the summary (:func:`summarize_campaign`)."""
    from pathlib import Path

    from ...output import write_folder_atomic

    out_dir = Path(out_dir)
    summary = summarize_campaign(campaign.table, seed=campaign.config.seed)
    names = []

    def fill(folder):
        campaign.table.to_parquet(folder / "results.parquet", index=False)
        names.append("results.parquet")
        separation = campaign.table[campaign.table["nmac_unequipped"]]
        names.extend(write_report(folder, campaign.config, summary, separation, margins=campaign.margins,
                                  throughput=campaign.throughput, elapsed_s=campaign.elapsed_s, command=command))

    write_folder_atomic(out_dir, fill)
    return [out_dir / n for n in names], summary
