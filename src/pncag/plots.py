"""Figures in the manner of the paper's Figs. 5-7.

matplotlib is imported when a function here is called, with the
non-interactive Agg backend unless another one is already selected.
"""

from __future__ import annotations

import numpy as np

from .core.guidance import Mode
from .sim.encounter import EncounterResult

__all__ = ["plot_encounter"]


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
