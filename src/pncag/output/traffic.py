"""What ``pncag traffic`` draws and writes: the per-pair and per-aircraft tables (Parquet), a plan view, an
animation (imageio), its summary, and the figure of the cost per step (``pncag traffic-bench``).

Each function takes the :class:`~pncag.sim.traffic.TrafficResult` of a run. Every file is written whole or not
at all (:mod:`pncag.output.files`): an interrupted run leaves the earlier outputs as they were.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..core.errors import InputError
from .files import write_atomic, write_figure_atomic, write_text_atomic
from .tables import machine_description

__all__ = ["plot_bench", "plot_plan_view", "write_animation", "write_traffic_outputs"]


def plot_plan_view(result, title: str = "Traffic, plan view"):
    """The tracks of every aircraft (grey), the pairs that lost separation (red, at their closest
    recorded positions), in km; the result must hold tracks (``record_every``)."""
    import matplotlib.pyplot as plt

    if result.tracks is None:
        raise InputError("result: expected recorded tracks (simulate_traffic(..., record_every=...)), found none")
    tr = result.tracks / 1000.0
    fig, ax = plt.subplots(figsize=(8, 8))
    N = tr.shape[1]
    step = max(1, N // 3000)  # at most 3,000 tracks drawn
    for i in range(0, N, step):
        ax.plot(tr[:, i, 0], tr[:, i, 1], color="0.6", lw=0.4)
    lost = result.pairs[result.pairs["los"]] if len(result.pairs) else result.pairs
    for _, row in lost.iterrows():
        a, b = int(row["i"]), int(row["j"])
        d = np.hypot(tr[:, a, 0] - tr[:, b, 0], tr[:, a, 1] - tr[:, b, 1])
        if not np.isfinite(d).any():
            continue
        k = int(np.nanargmin(d))
        ax.plot([tr[k, a, 0], tr[k, b, 0]], [tr[k, a, 1], tr[k, b, 1]], color="tab:red", lw=1.5)
        ax.plot(tr[k, a, 0], tr[k, a, 1], "o", color="tab:red", ms=3)
    s = result.summary()
    ax.set_title(f"{title}\n{s['aircraft']} aircraft, {result.config.method}: {s['conflict_pairs']} conflicts, "
                 f"{s['los_pairs']} pairs lost (red), {s['nmac_pairs']} NMAC")
    ax.set_xlabel("east [km]")
    ax.set_ylabel("north [km]")
    ax.set_aspect("equal", adjustable="datalim")
    fig.tight_layout()
    return fig


def write_animation(result, path: Path, fps: int = 12, max_frames: int = 240) -> Path:
    """A plan-view animation of the recorded tracks through imageio: ``.gif`` (Pillow) or ``.mp4``
    (imageio-ffmpeg). Aircraft resolving are not told apart; the last 10 positions trail each one."""
    import imageio.v3 as iio
    import matplotlib.pyplot as plt

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise InputError(f"--animate: expected a file ending in .gif or .mp4, found {path.name!r}")
    if result.tracks is None:
        raise InputError("result: expected recorded tracks for an animation, found none")
    tr = result.tracks / 1000.0
    T = tr.shape[0]
    frames_at = np.unique(np.linspace(0, T - 1, min(T, max_frames)).astype(int))
    finite = np.isfinite(tr[..., 0])
    lo = np.nanmin(tr[..., :2][finite], axis=0)
    hi = np.nanmax(tr[..., :2][finite], axis=0)
    frames = []
    fig, ax = plt.subplots(figsize=(6, 6), dpi=80)
    for k in frames_at:
        ax.clear()
        start = max(0, k - 10)
        ax.plot(tr[start:k + 1, :, 0], tr[start:k + 1, :, 1], color="0.7", lw=0.5)
        ax.plot(tr[k, :, 0], tr[k, :, 1], ".", color="tab:blue", ms=2)
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_aspect("equal")
        ax.set_title(f"t = {result.track_times[k]:.0f} s, {int(finite[k].sum())} aircraft")
        ax.set_xlabel("east [km]")
        ax.set_ylabel("north [km]")
        fig.canvas.draw()
        frames.append(np.asarray(fig.canvas.buffer_rgba())[..., :3].copy())
    plt.close(fig)
    video = np.stack(frames)
    if suffix == ".gif":
        write_atomic(path, lambda tmp: iio.imwrite(tmp, video, duration=1000.0 / fps, loop=0))
    else:  # imageio-ffmpeg
        write_atomic(path, lambda tmp: iio.imwrite(tmp, video, fps=fps, extension=".mp4"))
    return path


def _summary_markdown(result, source: str, command: str | None) -> str:
    s = result.summary()
    c = result.config
    lines = [
        "# Traffic run", "",
        f"Command: `{command}`" if command else "", "",
        f"Traffic: {source}. Machine: {machine_description()}.", "",
        f"Method {c.method} (PNCAG's side rule: {c.side_rule}); protection cylinder {c.safety_radius:g} m by "
        f"+-{c.half_height:g} m; sensor range {c.sensor_range / 1000:g} km; look-ahead {c.look_ahead:g} s; "
        f"integration every {c.dt:g} s, detection every {c.detect_every:g} s.", "",
        "| aircraft | conflict pairs | LoS pairs | NMAC pairs | min separation [m] | mean path stretch | simulated [s] "
        "| wall [s] | real-time factor |", "|---|---|---|---|---|---|---|---|---|",
        f"| {s['aircraft']} | {s['conflict_pairs']} | {s['los_pairs']} | {s['nmac_pairs']} | "
        f"{_fmt(s['min_separation_m'], '{:.0f}')} | {_fmt(s['mean_path_stretch'], '{:.4f}')} | {s['simulated_s']:.0f} | "
        f"{s['wall_s']:.1f} | {_fmt(s['realtime_factor'], '{:.1f}')} |", "",
        "The minimum separation is horizontal, between aircraft within the cylinder's height of each other; the "
        "path stretch is over the aircraft that arrived (flown distance over the route's length).", "",
    ]
    return "\n".join(lines)


def _fmt(x, spec: str) -> str:
    return "-" if x is None or (isinstance(x, float) and not math.isfinite(x)) else spec.format(x)


def write_traffic_outputs(result, out_dir: Path, source: str, command: str | None = None,
                          animate: Path | None = None) -> list[Path]:
    """``pairs.parquet``, ``aircraft.parquet``, ``plan_view.png``, ``report.md`` in ``out_dir`` (and the
    animation where asked for); returns the paths written."""
    import matplotlib.pyplot as plt

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, table in (("pairs.parquet", result.pairs), ("aircraft.parquet", result.aircraft)):
        write_atomic(out_dir / name, lambda tmp, table=table: table.to_parquet(tmp, index=False))
        paths.append(out_dir / name)
    if result.tracks is not None:
        fig = plot_plan_view(result)
        write_figure_atomic(fig, out_dir / "plan_view.png")
        plt.close(fig)
        paths.append(out_dir / "plan_view.png")
    if animate is not None:
        paths.append(write_animation(result, animate))
    write_text_atomic(out_dir / "report.md", _summary_markdown(result, source, command))
    paths.append(out_dir / "report.md")
    return paths


def plot_bench(rows: list[dict]):
    """The cost of one detection-and-resolution step against the number of aircraft, log-log, per engine,
    with the slopes of N and N^2 for reference."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 5))
    for engine in dict.fromkeys(r["engine"] for r in rows):
        pts = sorted((r["aircraft"], r["step_s"]) for r in rows if r["engine"] == engine)
        x, y = np.array(pts).T
        ax.loglog(x, y, "o-", label=engine)
    xs = np.array([min(r["aircraft"] for r in rows), max(r["aircraft"] for r in rows)], dtype=float)
    ref = min(r["step_s"] for r in rows)
    ax.loglog(xs, ref * xs / xs[0], "k:", lw=1, label="slope N")
    ax.loglog(xs, ref * (xs / xs[0]) ** 2, "k--", lw=1, label="slope N^2")
    ax.set_xlabel("aircraft")
    ax.set_ylabel("one detection-and-resolution step [s]")
    ax.set_title("Cost per step")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    return fig
