"""Figures in the manner of the paper's Figs. 5-7.

matplotlib is imported when a function here is called, with the
non-interactive Agg backend unless another one is already selected.
"""

from __future__ import annotations

import numpy as np

from .core.guidance import Mode
from .sim.encounter import EncounterResult

__all__ = ["plot_encounter", "plot_separation_distribution", "plot_effort_vs_separation", "plot_case_overlay"]


def _pyplot():
    import matplotlib

    if matplotlib.get_backend().lower() not in ("agg", "pdf", "svg", "ps", "cairo"):
        matplotlib.use("Agg")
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


def plot_encounter(result: EncounterResult, title: str | None = None):
    """Five panels: inertial and relative trajectories, angles, command, range.

    * inertial trajectories of both aircraft [km], with the safety circle
      drawn around the obstacle at the time of closest approach;
    * the relative trajectory (ownship seen from the obstacle) around the
      safety circle;
    * psi_rel and theta against time [deg], avoidance mode shaded;
    * the commanded acceleration against time [m/s^2];
    * the range against time, with R_P marked.

    A sixth cell holds the summary numbers.

    Returns
    -------
    fig, axes : matplotlib Figure and dict of Axes keyed by panel name
    """
    plt = _pyplot()
    s = result.summary
    R_P = result.guidance.safety_radius
    t = result.t
    own = result.ownship_position / 1e3
    obs = result.obstacle_position / 1e3
    spans = _avoidance_spans(t, result.mode)
    fig, ax = plt.subplot_mosaic(
        [["traj", "rel", "text"], ["angles", "accel", "range"]], figsize=(15, 9), layout="constrained"
    )
    circle = np.linspace(0.0, 2.0 * np.pi, 361)
    cx, cy = np.cos(circle) * R_P / 1e3, np.sin(circle) * R_P / 1e3

    a = ax["traj"]
    a.plot(own[:, 0], own[:, 1], color="C0", label="ownship")
    a.plot(obs[:, 0], obs[:, 1], color="C3", label="obstacle")
    i_min = int(np.argmin(np.abs(t - s.t_min_separation)))
    p_T_min = (result.obstacle_position[0] + result.obstacle_velocity[0] * s.t_min_separation) / 1e3
    a.plot(p_T_min[0] + cx, p_T_min[1] + cy, "k--", lw=0.8, label=f"safety circle at t = {s.t_min_separation:.1f} s")
    a.plot(*own[i_min], "o", color="C0", ms=4)
    a.plot(*(np.asarray(result.encounter.goal) / 1e3), "k*", ms=10, label="goal")
    a.plot(*own[0], "s", color="C0", ms=5)
    a.plot(*obs[0], "s", color="C3", ms=5)
    a.set(xlabel="x [km]", ylabel="y [km]", title="Inertial trajectories")
    a.set_aspect("equal", adjustable="datalim")
    a.legend(fontsize=8, loc="best")

    a = ax["rel"]
    rel = (result.ownship_position - result.obstacle_position) / 1e3
    a.plot(cx, cy, "k--", lw=0.8, label=f"R_P = {R_P:g} m")
    a.plot(rel[:, 0], rel[:, 1], color="0.6", lw=1, label="navigation")
    avoid = np.where(result.mode == Mode.AVOIDANCE, 1.0, np.nan)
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
    a.plot(t, np.degrees(np.unwrap(result.psi_rel)), label="psi_rel")
    # theta is drawn where it steers (avoidance); elsewhere it is only the nearer tangent
    theta_deg = np.degrees(np.unwrap(result.theta))
    a.plot(t, np.where(result.mode == Mode.AVOIDANCE, theta_deg, np.nan), "--", label="theta (avoidance)")
    a.set(xlabel="t [s]", ylabel="angle [deg]", title="psi_rel and theta (avoidance shaded)")
    a.legend(fontsize=8)

    a = ax["accel"]
    shade(a)
    a.plot(t, result.accel, color="C2")
    a.set(xlabel="t [s]", ylabel="a [m/s^2]", title="Commanded acceleration")

    a = ax["range"]
    shade(a)
    a.plot(t, result.range / 1e3, color="C0")
    a.axhline(R_P / 1e3, color="k", ls="--", lw=0.8, label="R_P")
    a.plot(s.t_min_separation, s.min_separation / 1e3, "o", color="C3", ms=4, label=f"min {s.min_separation:.1f} m")
    a.set(xlabel="t [s]", ylabel="range [km]", title="Range")
    a.legend(fontsize=8)

    a = ax["text"]
    a.axis("off")
    lines = [
        f"N = {s.nav_constant:.4g}" if s.nav_constant is not None else "N = - (no avoidance)",
        f"K = {s.weight:g}" if s.weight is not None else "K = - (fixed N)",
        f"min separation = {s.min_separation:.2f} m at t = {s.t_min_separation:.2f} s",
        f"time in avoidance = {s.avoidance_time:.1f} s",
        f"max |a| = {s.max_accel:.3f} m/s^2 (avoidance {s.max_avoidance_accel:.3f})",
        f"int |a| dt = {s.accel_integral:.2f} m/s",
        f"max cross-track = {s.max_cross_track:.0f} m",
        f"arrival = {s.arrival_time:.1f} s" if s.arrival_time is not None else "goal not reached",
        f"final speed = {s.final_speed:.2f} m/s",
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
    :class:`~pncag.sim.flight.FlightResult`), with R_P and the NMAC distance marked; the right panel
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
    axes[0].axvline(152.4, color="r", ls=":", lw=1, label="NMAC")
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
        k = int(np.flatnonzero(tr["index"] == index)[0])
        own = tr["ownship"][k] / 1000.0
        ax.plot(own[:, 0], own[:, 1], label=f"{m} ({res.min_separation[index]:.0f} m)", **styles[m])
        intr = tr["intruder"][k]
        if longest is None or np.isfinite(intr[:, 0]).sum() > np.isfinite(longest[:, 0]).sum():
            longest = intr
    ax.plot(longest[:, 0] / 1000.0, longest[:, 1] / 1000.0, color="0.3", ls="--", lw=1.2, label="intruder")
    res = results.get("pncag", next(iter(results.values())))
    tr = res.trajectories
    k = int(np.flatnonzero(tr["index"] == index)[0])
    i_min = int(np.argmin(np.abs(tr["t"] - res.t_min_separation[index])))
    c = tr["intruder"][k][i_min] / 1000.0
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
