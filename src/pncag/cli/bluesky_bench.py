"""``pncag bluesky-bench``: time PNCAG against MVP per resolve call inside BlueSky."""

from __future__ import annotations

from .common import CliError, print_json, say

NAME = "bluesky-bench"
HELP = "time PNCAG against MVP per resolve call inside BlueSky"


def add_arguments(p) -> None:
    p.add_argument("--sizes", type=int, nargs="+", default=[500, 2000], help="aircraft counts (default 500 2000)")
    p.add_argument("--minutes", type=int, default=2, help="simulated minutes per run (default 2)")
    p.add_argument("--json", action="store_true", help="print a JSON list")


def run(args) -> None:
    try:
        from ..integrations.bluesky_runner import check_benchmark_sizes, resolve_benchmark
    except ImportError as exc:
        raise CliError(f"bluesky-bench: expected the optional BlueSky extra (pip install 'pncag[bluesky]'), found: {exc}") from None
    check_benchmark_sizes(args.sizes, args.minutes, names=("--sizes", "--minutes"))
    rows = resolve_benchmark(args.sizes, args.minutes, progress=say)
    if args.json:
        print_json(rows)
        return
    print("| aircraft | reso | resolve [ms/call] | resumenav [ms/call] | conflicts | LoS | wall [s] |\n|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['aircraft']} | {r['reso']} | {r['resolve_ms_per_call']:.2f} | {r['resumenav_ms_per_call']:.2f} | "
              f"{r['conflicts']} | {r['los']} | {r['wall_s']:.1f} |")
