"""Figures in the manner of the paper's Figs. 5-7.

matplotlib is imported when a function here is called, with whatever backend
the process has (so figures show in Jupyter); only the command line selects the
non-interactive Agg backend. Every function returns its figure and axes.
"""

from __future__ import annotations

import numpy as np

from ..core.guidance import Mode
from ..core.constants import NMAC_DISTANCE

__all__ = ["plot_campaign_delay", "plot_campaign_effort", "plot_campaign_ratios", "plot_campaign_separation",
           "plot_case_overlay", "plot_effort_vs_separation", "plot_encounter", "plot_encounter_3d",
           "plot_separation_distribution"]


def _pyplot():
    import matplotlib.pyplot as plt

    return plt


def _avoidance_spans(t: np.ndarray, mode: np.ndarray) -> list[tuple[float, float]]:
    spans = []
    inside = mode == Mode.AVOIDANCE
    start = None
    for i, flag in enumerate(inside):
        if flag and start is None:
            start = t[i]
        if not flag and start is not None:
            spans.append((start, t[i]))
            start = None
    if start is not None:
        spans.append((start, t[-1]))
    return spans


def plot_encounter(result, i: int = 0, title: str | None = None, weight: float | None = None, goal=None):
    """Five panels: inertial and relative trajectories, angles, command, range.

    * inertial trajectories of both aircraft [km], with the safety circle
      drawn around the obstacle at the time of closest approach;
    * the relative trajectory (ownship seen from the obstacle) around the
      safety circle;
    * psi_rel and theta against time [deg], avoidance mode shaded;
    * the commanded acceleration against time [m/s^2];
    * the range against time, with R_P marked.

    A sixth cell holds the summary numbers.

    Parameters
    ----------
    result : SimulationResult
        With encounter ``i`` recorded (:class:`~pncag.sim.result.SimulationResult`).
    i : int
        Which encounter of the result.
    title : str, optional
    weight : float, optional
        K, to show beside N when N came from the cost (19).
    goal : array_like, shape (2,), optional
        The ownship's goal [m], marked when given.

    Returns
    -------
    fig, axes : matplotlib Figure and dict of Axes keyed by panel name
    """
    plt = _pyplot()
    tr = result.trajectories.series(i)
    R_P = float(result.safety_radius[i])
    t = tr["t"]
    own = tr["p"] / 1e3
    obs = tr["p_T"] / 1e3
    mode = tr["mode"]
    rec = result.record(i)
    t_min, min_sep = rec["t_min_separation_s"], rec["min_separation_m"]
    spans = _avoidance_spans(t, mode)
    fig, ax = plt.subplot_mosaic(
        [["traj", "rel", "text"], ["angles", "accel", "range"]], figsize=(15, 9), layout="constrained"
    )
    circle = np.linspace(0.0, 2.0 * np.pi, 361)
    cx, cy = np.cos(circle) * R_P / 1e3, np.sin(circle) * R_P / 1e3

    a = ax["traj"]
    a.plot(own[:, 0], own[:, 1], color="C0", label="ownship")
    a.plot(obs[:, 0], obs[:, 1], color="C3", label="obstacle")
    more = result.trajectories.intruders
    if more is not None:  # several obstacles: the others' paths too
        k = result.trajectories.row(i)
        n = len(t)
        for j in range(1, more.shape[2]):
            a.plot(more[k, :n, j, 0] / 1e3, more[k, :n, j, 1] / 1e3, color="C3", ls=":",
                   label="other obstacles" if j == 1 else None)
    i_min = int(np.argmin(np.abs(t - t_min)))
    p_T_min = (tr["p_T"][0] + tr["v_T"][0] * t_min) / 1e3
    a.plot(p_T_min[0] + cx, p_T_min[1] + cy, "k--", lw=0.8, label=f"safety circle at t = {t_min:.1f} s")
    a.plot(*own[i_min], "o", color="C0", ms=4)
    if goal is not None:
        a.plot(*(np.asarray(goal) / 1e3), "k*", ms=10, label="goal")
    a.plot(*own[0], "s", color="C0", ms=5)
    a.plot(*obs[0], "s", color="C3", ms=5)
    a.set(xlabel="x [km]", ylabel="y [km]", title="Inertial trajectories")
    a.set_aspect("equal", adjustable="datalim")
    a.legend(fontsize=8, loc="best")

    a = ax["rel"]
    rel = (tr["p"] - tr["p_T"]) / 1e3
    a.plot(cx, cy, "k--", lw=0.8, label=f"R_P = {R_P:g} m")
    a.plot(rel[:, 0], rel[:, 1], color="0.6", lw=1, label="navigation")
    avoid = np.where(mode == Mode.AVOIDANCE, 1.0, np.nan)
    a.plot(rel[:, 0] * avoid, rel[:, 1] * avoid, color="C1", lw=2, label="avoidance")
    a.plot(0, 0, "+", color="C3")
    a.set(xlabel="x - x_T [km]", ylabel="y - y_T [km]", title="Relative trajectory", aspect="equal")
    lim = 4 * R_P / 1e3
    a.set_xlim(-lim, lim)
    a.set_ylim(-lim, lim)
    a.legend(fontsize=8, loc="best")

    def shade(axis):
        for lo, hi in spans:
            axis.axvspan(lo, hi, color="C1", alpha=0.15, lw=0)

    a = ax["angles"]
    shade(a)
    v_rel = tr["v"] - tr["v_T"]
    a.plot(t, np.degrees(np.unwrap(np.arctan2(v_rel[:, 1], v_rel[:, 0]))), label="psi_rel")
    # theta is drawn where it steers (avoidance); elsewhere it is only the nearer tangent
    theta_deg = np.degrees(np.unwrap(result.trajectories.theta(i, R_P)))
    a.plot(t, np.where(mode == Mode.AVOIDANCE, theta_deg, np.nan), "--", label="theta (avoidance)")
    a.set(xlabel="t [s]", ylabel="angle [deg]", title="psi_rel and theta (avoidance shaded)")
    a.legend(fontsize=8)

    a = ax["accel"]
    shade(a)
    a.plot(t, tr["accel"], color="C2")
    a.set(xlabel="t [s]", ylabel="a [m/s^2]", title="Commanded acceleration")

    a = ax["range"]
    shade(a)
    a.plot(t, np.hypot(*(tr["p_T"] - tr["p"]).T) / 1e3, color="C0")
    a.axhline(R_P / 1e3, color="k", ls="--", lw=0.8, label="R_P")
    a.plot(t_min, min_sep / 1e3, "o", color="C3", ms=4, label=f"min {min_sep:.1f} m")
    a.set(xlabel="t [s]", ylabel="range [km]", title="Range")
    a.legend(fontsize=8)

    a = ax["text"]
    a.axis("off")
    lines = [
        f"N = {rec['nav_constant']:.4g}" if rec["nav_constant"] is not None else "N = - (no avoidance)",
        f"K = {weight:g}" if weight is not None else "K = - (fixed N)",
        f"min separation = {min_sep:.2f} m at t = {t_min:.2f} s",
        f"time in avoidance = {rec['avoidance_time_s']:.1f} s",
        f"max |a| = {rec['max_accel_mps2']:.3f} m/s^2 (avoidance {rec['max_avoidance_accel_mps2']:.3f})",
        f"int |a| dt = {rec['accel_integral_mps']:.2f} m/s",
        f"max cross-track = {rec['max_cross_track_m']:.0f} m",
        f"arrival = {rec['arrival_time_s']:.1f} s" if rec["arrival_time_s"] is not None else "goal not reached",
        f"final speed = {rec['final_speed_mps']:.2f} m/s",
    ]
    a.text(0.02, 0.95, "\n".join(lines), va="top", family="monospace", fontsize=10, transform=a.transAxes)
    if title:
        fig.suptitle(title)
    return fig, ax


def plot_encounter_3d(result, i: int = 0, title: str | None = None, weight: float | None = None, goal=None):
    """A 3-D encounter: plan and profile, the separations against time, the command and a summary.

    * plan view (x, y) of both aircraft [km], avoidance drawn thick, the protection circle around the
      intruder at the time of the least horizontal separation;
    * profile: the altitudes against time [m], with the intruder's protection band ``z_T +- H_P``;
    * horizontal and vertical separations against time, with ``R_P`` and ``H_P`` marked, avoidance shaded;
    * the commanded acceleration against time;
    * the summary numbers.
    """
    plt = _pyplot()
    tr = result.trajectories.series(i)
    R_P = float(result.safety_radius[i])
    H_P = float(result.half_height[i])
    t, mode = tr["t"], tr["mode"]
    own, obs = tr["p"], tr["p_T"]
    rec = result.record(i)
    spans = _avoidance_spans(t, mode)
    fig, ax = plt.subplot_mosaic([["plan", "profile", "text"], ["sep", "vsep", "accel"]], figsize=(15, 9),
                                 layout="constrained")
    avoid = np.where(mode == Mode.AVOIDANCE, 1.0, np.nan)
    dh = np.hypot(*(obs - own)[:, :2].T)
    k = int(np.nanargmin(dh))

    a = ax["plan"]
    a.plot(own[:, 0] / 1e3, own[:, 1] / 1e3, color="C0", label="ownship")
    a.plot(own[:, 0] / 1e3 * avoid, own[:, 1] / 1e3 * avoid, color="C1", lw=2.5, label="avoidance")
    a.plot(obs[:, 0] / 1e3, obs[:, 1] / 1e3, color="C3", label="intruder")
    circle = np.linspace(0.0, 2.0 * np.pi, 361)
    a.plot((obs[k, 0] + R_P * np.cos(circle)) / 1e3, (obs[k, 1] + R_P * np.sin(circle)) / 1e3, "k--", lw=0.8,
           label=f"R_P at t = {t[k]:.1f} s")
    if goal is not None:
        a.plot(goal[0] / 1e3, goal[1] / 1e3, "k*", ms=10, label="goal")
    a.set(xlabel="x [km]", ylabel="y [km]", title="Plan")
    a.set_aspect("equal", adjustable="datalim")
    a.legend(fontsize=8)

    def shade(axis):
        for lo, hi in spans:
            axis.axvspan(lo, hi, color="C1", alpha=0.15, lw=0)

    a = ax["profile"]
    shade(a)
    a.fill_between(t, obs[:, 2] - H_P, obs[:, 2] + H_P, color="C3", alpha=0.15, lw=0, label="intruder +- H_P")
    a.plot(t, obs[:, 2], color="C3", label="intruder")
    a.plot(t, own[:, 2], color="C0", label="ownship")
    a.set(xlabel="t [s]", ylabel="altitude z [m]", title="Profile (avoidance shaded)")
    a.legend(fontsize=8)

    a = ax["sep"]
    shade(a)
    a.plot(t, dh / 1e3, color="C0", label="horizontal")
    a.axhline(R_P / 1e3, color="k", ls="--", lw=0.8, label="R_P")
    a.set(xlabel="t [s]", ylabel="separation [km]", title="Horizontal separation")
    a.legend(fontsize=8)

    a = ax["vsep"]
    shade(a)
    a.plot(t, np.abs(obs[:, 2] - own[:, 2]), color="C0", label="|z_T - z|")
    a.axhline(H_P, color="k", ls="--", lw=0.8, label="H_P")
    a.set(xlabel="t [s]", ylabel="separation [m]", title="Vertical separation")
    a.legend(fontsize=8)

    a = ax["accel"]
    shade(a)
    a.plot(t, tr["accel"], color="C2")
    a.set(xlabel="t [s]", ylabel="|a| normal [m/s^2]", title="Commanded acceleration")

    a = ax["text"]
    a.axis("off")
    lines = [
        f"N = {rec['nav_constant']:.4g}" if rec["nav_constant"] is not None else "N = - (no avoidance)",
        f"K = {weight:g}" if weight is not None else "K = - (fixed N)",
        f"R_P = {R_P:g} m, H_P = {H_P:g} m",
        f"min range = {rec['min_separation_m']:.2f} m at t = {rec['t_min_separation_s']:.2f} s",
        f"min horizontal = {rec['min_horizontal_separation_m']:.2f} m",
        f"vertical then = {rec['vertical_separation_at_min_m']:.2f} m",
        f"LoS = {bool(result.los[i])}, NMAC = {bool(result.nmac[i])}",
        f"time in avoidance = {rec['avoidance_time_s']:.1f} s",
        f"max |a| = {rec['max_accel_mps2']:.3f} m/s^2",
        f"int |a| dt = {rec['accel_integral_mps']:.2f} m/s",
        f"arrival = {rec['arrival_time_s']:.1f} s" if rec["arrival_time_s"] is not None else "goal not reached",
    ]
    a.text(0.02, 0.95, "\n".join(lines), va="top", family="monospace", fontsize=10, transform=a.transAxes)
    if title:
        fig.suptitle(title)
    return fig, ax


def _method_styles(names):
    cmap = _pyplot().get_cmap("tab10")
    colours = [cmap(i) for i in (0, 1, 2, 3, 4, 5, 6, 8, 9)]  # no grey: it marks the intruder
    return {m: dict(color=colours[i % len(colours)], lw=2.2 if m == "pncag" else 1.3) for i, m in enumerate(names)}


def plot_separation_distribution(results: dict, safety_radius: float, title: str | None = None):
    """Empirical distribution of the minimum separation, one curve per method (``results[method]`` a
    :class:`~pncag.sim.result.SimulationResult`), with R_P and the NMAC distance marked; the right panel
    zooms on R_P +- 5 %, where the methods that resolve differ."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5), constrained_layout=True)
    styles = _method_styles(results)
    for ax in axes:
        for m, res in results.items():
            sep = np.sort(res.min_separation)
            ax.step(sep, np.arange(1, len(sep) + 1) / len(sep), where="post", label=m, **styles[m])
        ax.axvline(safety_radius, color="k", ls="--", lw=1, label="R_P")
        ax.set_xlabel("minimum separation [m]")
        ax.set_ylabel("fraction of encounters at or below")
        ax.grid(alpha=0.3)
    axes[0].axvline(NMAC_DISTANCE, color="r", ls=":", lw=1, label="NMAC")
    axes[0].set_xlim(left=0)
    axes[0].legend(fontsize=8, ncol=2)
    axes[0].set_title(title or "Minimum separation")
    axes[1].set_xlim(0.95 * safety_radius, 1.05 * safety_radius)
    axes[1].set_title("near R_P")
    return fig


def plot_effort_vs_separation(results: dict, safety_radius: float):
    """Left: ``integral |a| dt`` against the minimum separation, one colour per method, on a log scale
    (efforts below 0.01 m/s, i.e. no manoeuvre, are drawn at 0.01). The methods that resolve all end near
    R_P, so the right panel spreads them out: effort against the unmitigated miss distance (the minimum
    separation of ``results["none"]``), i.e. how far each encounter had to be moved."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5), constrained_layout=True)
    styles = _method_styles(results)
    base = results.get("none")
    for m, res in results.items():
        effort = np.maximum(res.accel_integral, 1e-2)
        axes[0].scatter(res.min_separation, effort, s=6, alpha=0.5, color=styles[m]["color"], label=m)
        if base is not None and m != "none":
            axes[1].scatter(base.min_separation, effort, s=6, alpha=0.5, color=styles[m]["color"], label=m)
    axes[0].axvline(safety_radius, color="k", ls="--", lw=1)
    axes[0].set_xlabel("minimum separation [m]")
    axes[0].set_title("Effort against separation")
    axes[0].legend(fontsize=8, ncol=2, markerscale=2)
    axes[1].set_xlabel("unmitigated miss distance [m]")
    axes[1].set_title("Effort against the miss distance to be resolved")
    for ax in axes:
        ax.set_yscale("log")
        ax.set_ylabel("integral |a| dt [m/s]")
        ax.grid(alpha=0.3, which="both")
    return fig


def plot_case_overlay(results: dict, index: int, safety_radius: float, title: str | None = None):
    """Every method's ownship path for one recorded encounter (``trajectories`` of each result), the intruder's
    path, and the safety circle around the intruder at each method's closest approach."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 6.5), constrained_layout=True)
    styles = _method_styles(results)
    longest = None
    for m, res in results.items():
        tr = res.trajectories
        k = tr.row(index)
        own = tr.state[k, :, 0:2] / 1000.0
        ax.plot(own[:, 0], own[:, 1], label=f"{m} ({res.min_separation[index]:.0f} m)", **styles[m])
        intr = tr.state[k, :, 4:6]
        if longest is None or np.isfinite(intr[:, 0]).sum() > np.isfinite(longest[:, 0]).sum():
            longest = intr
    ax.plot(longest[:, 0] / 1000.0, longest[:, 1] / 1000.0, color="0.3", ls="--", lw=1.2, label="intruder")
    res = results.get("pncag", next(iter(results.values())))
    tr = res.trajectories
    k = tr.row(index)
    i_min = int(np.argmin(np.abs(tr.t - res.t_min_separation[index])))
    c = tr.state[k, i_min, 4:6] / 1000.0
    phi = np.linspace(0, 2 * np.pi, 200)
    ax.plot(c[0] + safety_radius / 1000.0 * np.cos(phi), c[1] + safety_radius / 1000.0 * np.sin(phi),
            color="0.3", lw=0.8, label="R_P at pncag's closest approach")
    ax.set_aspect("equal")
    ax.set_xlabel("east [km]")
    ax.set_ylabel("north [km]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title(title or f"Encounter {index}")
    return fig


def plot_campaign_ratios(summary: list[dict]):
    """The risk ratio and the LoWC ratio of each method and surveillance, with their 95 % intervals (a
    campaign's :func:`pncag.experiments.campaign.summarize_campaign`)."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    labels = [f"{r['method']}\n{r['surveillance']}" for r in summary]
    y = np.arange(len(summary))
    for ax, key, title in ((axes[0], "risk_ratio", "Risk ratio (NMAC)"), (axes[1], "lowc_ratio", "LoWC ratio")):
        for k, r in enumerate(summary):
            v = r[key]
            lo, hi = r[f"{key}_ci95"]
            if v is None:
                continue
            hi_plot = hi if hi is not None and np.isfinite(hi) else v
            ax.errorbar([v], [k], xerr=[[v - (lo or 0.0)], [hi_plot - v]], fmt="o", capsize=3,
                        color="C0" if r["surveillance"] == "perfect" else "C3")
        ax.axvline(1.0, color="0.5", lw=0.8, ls="--")
        ax.set_yticks(y)
        ax.set_yticklabels(labels, fontsize=7)
        ax.set_xlabel(title + " [95 % CI]")
        ax.invert_yaxis()
        ax.grid(alpha=0.3)
    axes[0].set_title("blue: perfect surveillance, red: noisy", fontsize=9)
    fig.tight_layout()
    return fig, axes


def plot_campaign_effort(summary: list[dict]):
    """Mean effort against the LoWC ratio, one point per method and surveillance."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for r in summary:
        if r["lowc_ratio"] is None:
            continue
        marker = "o" if r["surveillance"] == "perfect" else "s"
        ax.plot(r["lowc_ratio"], r["effort_mean"], marker, ms=7, label=f"{r['method']} ({r['surveillance']})")
    ax.set_xlabel("LoWC ratio")
    ax.set_ylabel("mean extra integral |a| dt [m/s]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig, ax


def plot_campaign_delay(summary: list[dict], threshold: float | None = None):
    """The share of encounters delayed by more than a given time, per method and surveillance, from each
    record's ``delay_percentiles_s`` (:func:`pncag.experiments.campaign.summarize_campaign`): where the mean
    delay comes from. Solid lines are perfect surveillance, dashed ones noisy; a method keeps its colour.
    ``threshold`` [s], if given, is marked (the report's share delayed by more)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    colours = {m: f"C{k % 10}" for k, m in enumerate(dict.fromkeys(r["method"] for r in summary))}
    drawn = 0
    for r in summary:
        q = r.get("delay_percentiles_s")
        if not q:
            continue
        x = np.asarray(q, dtype=float)
        above = 1.0 - np.linspace(0.0, 1.0, len(x))
        ax.plot(x, above, color=colours[r["method"]], ls="-" if r["surveillance"] == "perfect" else "--",
                label=f"{r['method']} ({r['surveillance']})")
        drawn += 1
    if threshold is not None:
        ax.axvline(threshold, color="0.5", lw=0.8, ls=":")
    ax.set_xscale("symlog", linthresh=1.0)
    ax.set_xlim(left=0.0)
    ax.set_ylim(0.0, 1.0)
    ax.set_xlabel("delay at the end of the encounter [s]")
    ax.set_ylabel("share of encounters delayed by more")
    ax.grid(alpha=0.3)
    if drawn:
        ax.legend(fontsize=7)
    else:
        ax.text(0.5, 0.5, "no delay measured", transform=ax.transAxes, ha="center")
    fig.tight_layout()
    return fig, ax


def plot_campaign_separation(table, nmac_distance: float = NMAC_DISTANCE):
    """The distribution of the least horizontal separation in the encounters that were NMACs unequipped,
    per method and surveillance."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    base = table[table["nmac_unequipped"]]
    for (method, surv), g in base.groupby(["method", "surveillance"], sort=False):
        x = np.sort(g["min_horizontal_separation_m"].to_numpy())
        if len(x):
            ax.step(x, np.arange(1, len(x) + 1) / len(x), where="post", label=f"{method} ({surv})")
    first = base.drop_duplicates("encounter")
    if len(first):
        x = np.sort(first["min_h_unequipped_m"].to_numpy())
        ax.step(x, np.arange(1, len(x) + 1) / len(x), where="post", color="k", ls="--", label="unequipped")
    ax.axvline(nmac_distance, color="0.5", lw=0.8)
    ax.set_xscale("symlog", linthresh=10.0)
    ax.set_xlabel("least horizontal separation [m]")
    ax.set_ylabel("fraction of the unequipped NMACs")
    ax.grid(alpha=0.3)
    if len(first):
        ax.legend(fontsize=7)
    else:
        ax.text(0.5, 0.5, "no NMAC unequipped", transform=ax.transAxes, ha="center")
    fig.tight_layout()
    return fig, ax


def plot_scenes(results: dict, scene, safety_radius: float):
    """A grid of plan views: one row per geometry of ``scene`` (:class:`~pncag.scenarios.geometries.Scene`),
    one column per method; each aircraft's path, its start marked, and the paths of aircraft that lost
    separation with another in red."""
    plt = _pyplot()
    groups = list(dict.fromkeys(scene.group))
    methods = list(results)
    fig, axes = plt.subplots(len(groups), len(methods), figsize=(2.1 * len(methods), 2.1 * len(groups)),
                             squeeze=False, constrained_layout=True)
    for c, m in enumerate(methods):
        res = results[m]
        tr = res.trajectories
        lost = np.asarray(res.pair_los).any(axis=1)
        for r, g in enumerate(groups):
            ax = axes[r, c]
            for i in np.flatnonzero(scene.group == g):
                k = tr.row(int(i))
                n = int(tr.samples[k])
                xy = tr.state[k, :n, 0:2] / 1000.0
                ax.plot(xy[:, 0], xy[:, 1], lw=0.8, color="tab:red" if lost[i] else "tab:blue")
                ax.plot(xy[0, 0], xy[0, 1], ".", color="0.3", ms=3)
            ax.set_aspect("equal")
            ax.set_xticks([])
            ax.set_yticks([])
            if r == 0:
                ax.set_title(m, fontsize=8)
            if c == 0:
                ax.set_ylabel(g, fontsize=8)
    fig.suptitle(f"Every aircraft avoids (R_P = {safety_radius:g} m); red: an aircraft that lost separation",
                 fontsize=9)
    return fig



def plot_running_risk(history: list[dict]):
    """The running estimate of each method's risk ratio with its 95 % interval against the number of
    encounters flown (``pncag campaign`` on Dask: one point per chunk). Both axes are logarithmic; while a
    method has no NMAC equipped its estimate (0) is not drawn, and a lower bound of 0 is drawn at the
    bottom of the axes. Where no ratio has a finite positive value yet (no NMAC unequipped, as in a short
    campaign), the axes say so instead."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.5), constrained_layout=True)
    keys = list(dict.fromkeys((h["method"], h["surveillance"]) for h in history))
    positive = [v for h in history for v in (h["risk_ratio"], h["lo"], h["hi"]) if np.isfinite(v) and v > 0]
    if not positive:
        flown = max((h["encounters"] for h in history), default=0)
        ax.text(0.5, 0.5, f"no risk ratio to draw yet: no NMAC unequipped in {flown:,} encounters",
                ha="center", va="center", transform=ax.transAxes)
        ax.set_axis_off()
        ax.set_title("The running estimate of the risk ratio")
        return fig
    floor = min(positive) / 2
    for m, s in keys:
        pts = sorted((h["encounters"], h["risk_ratio"], h["lo"], h["hi"]) for h in history
                     if h["method"] == m and h["surveillance"] == s)
        n, rr, lo, hi = (np.array(x, dtype=float) for x in zip(*pts))
        style = "o-" if len(n) <= 60 else "-"
        line, = ax.plot(n, np.where(rr > 0, rr, np.nan), style, ms=3, label=f"{m} ({s}): {rr[-1]:.3f}")
        ax.fill_between(n, np.maximum(lo, floor), np.where(np.isfinite(hi), hi, np.nan), color=line.get_color(),
                        alpha=0.15)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_ylim(bottom=floor)
    ax.set_xlabel("encounters flown")
    ax.set_ylabel("risk ratio (95 % interval)")
    ax.set_title("The running estimate of the risk ratio")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    return fig
