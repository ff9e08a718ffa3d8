"""``pncag traffic-bench``: the traffic engine's cost per detection-and-resolution step and its real-time factor
from 500 to 20,000 aircraft, with BlueSky 1.1.1 timed on the same traffic in the same run."""

from __future__ import annotations

from pathlib import Path

from .common import CliError, print_json, say

NAME = "traffic-bench"
HELP = "cost per step and real-time factor of the traffic engine against BlueSky, on the same traffic"


def add_arguments(p) -> None:
    p.add_argument("--sizes", type=int, nargs="+", default=[500, 1000, 2000, 5000, 10000, 20000],
                   help="aircraft counts of the traffic engine (default 500 1000 2000 5000 10000 20000)")
    p.add_argument("--bluesky-sizes", type=int, nargs="*", default=[500, 2000, 5000],
                   help="aircraft counts of BlueSky (default 500 2000 5000; none to skip it)")
    p.add_argument("--seed", type=int, default=1, help="seed of the traffic (default 1)")
    p.add_argument("--duration", type=float, default=120.0, metavar="S",
                   help="simulated seconds of each engine run (default 120)")
    p.add_argument("--bluesky-steps", type=int, default=3, help="BlueSky detection steps timed (default 3)")
    p.add_argument("--out", type=Path, default=Path("out/traffic-bench"), metavar="DIR",
                   help="folder of the figure and the table (default out/traffic-bench)")
    p.add_argument("--json", action="store_true", help="print a JSON list, one row per size and engine")


def run(args) -> None:
    import json

    import matplotlib.pyplot as plt

    from ..model.validate import check_count, check_seed
    from ..output import machine_description, write_figure_atomic, write_text_atomic
    from ..experiments.traffic import BENCH_KEYS, bench_traffic
    from ..output.traffic import plot_bench

    check_seed("--seed", args.seed)
    for name, values, top in (("--sizes", args.sizes, 50000), ("--bluesky-sizes", args.bluesky_sizes, 10000)):
        for n in values:
            check_count(name, n, minimum=2, what="aircraft", maximum=top,
                        why="BlueSky compares every pair" if "bluesky" in name else "memory and time")
    if not args.sizes:
        raise CliError("--sizes: expected at least one aircraft count, found none")
    if not args.duration > 0:
        raise CliError(f"--duration: expected a time > 0 s, found {args.duration:g}")
    check_count("--bluesky-steps", args.bluesky_steps, minimum=1, what="steps", maximum=100, why="each one is timed")
    if args.out.exists() and not args.out.is_dir():
        raise CliError(f"--out: expected a folder, found a file {args.out}")
    try:
        rows = bench_traffic(args.sizes, args.bluesky_sizes, seed=args.seed, duration=args.duration,
                             bluesky_steps=args.bluesky_steps, progress=say)
    except ImportError as exc:
        raise CliError(f"--bluesky-sizes: expected the optional BlueSky extra (pip install 'pncag[bluesky]'), "
                       f"found: {exc}; pass --bluesky-sizes with no value to skip it") from None
    args.out.mkdir(parents=True, exist_ok=True)
    fig = plot_bench(rows)
    write_figure_atomic(fig, args.out / "cost_per_step.png")
    plt.close(fig)
    write_text_atomic(args.out / "bench.json", json.dumps({"machine": machine_description(), "rows": rows}, indent=2))
    say(f"wrote {args.out / 'cost_per_step.png'} and {args.out / 'bench.json'}")
    if args.json:
        print_json([{k: r[k] for k in BENCH_KEYS} | ({"speedup_vs_bluesky": r["speedup_vs_bluesky"]}
                                                     if "speedup_vs_bluesky" in r else {}) for r in rows])
        return
    print("| aircraft | engine | step [s] | real-time factor | speed-up vs BlueSky |\n|---|---|---|---|---|")
    for r in rows:
        sp = f"{r['speedup_vs_bluesky']:.0f}x" if "speedup_vs_bluesky" in r else "-"
        print(f"| {r['aircraft']} | {r['engine']} | {r['step_s']:.4g} | {r['realtime_factor']:.1f} | {sp} |")
