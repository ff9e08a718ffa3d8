"""``pncag batch``: evaluate PNCAG on generated encounters with the compiled engine."""

from __future__ import annotations

from pathlib import Path

from ..report import write_atomic
from .common import CliError, ProgressBar, check_output_file, finite, print_json, say

NAME = "batch"
HELP = "evaluate PNCAG on generated encounters with the compiled engine"


def add_arguments(p) -> None:
    p.add_argument("--n", type=int, required=True, help="number of encounters")
    p.add_argument("--seed", type=int, required=True, help="seed of the encounter generator")
    p.add_argument("--set", choices=("conflicts", "mixed"), default="conflicts", help="encounter set (default conflicts)")
    p.add_argument("--safety-radius", type=finite, default=1000.0, metavar="M", help="R_P [m] (default 1000)")
    gain = p.add_mutually_exclusive_group()
    gain.add_argument("--N", type=finite, help="navigation constant N > 1 (default 3)")
    gain.add_argument("--K", type=finite, help="cost weight K in [0, 1): N from eqs. (33)-(34)")
    p.add_argument("--out", type=Path, metavar="FILE.parquet", help="write the per-encounter table")
    p.add_argument("--force", action="store_true", help="overwrite an existing --out file")
    p.add_argument("--json", action="store_true", help="print a JSON object instead of the table")


def run(args) -> None:
    from ..evaluation import check_evaluation

    # every option is checked before the engine is compiled (a minute on a cold cache)
    check_evaluation(args.n, args.set, args.safety_radius, names=("--n", "--set", "--safety-radius"))
    out = args.out
    if out is not None:
        check_output_file(out, "--out", ".parquet", args.force)
    from ..evaluation import evaluate
    from ..sim.batch import compile_engine

    say(f"engine compiled or loaded from its cache in {compile_engine():.2f} s")
    ev = evaluate(args.n, args.seed, args.set, safety_radius=args.safety_radius, nav_constant=args.N, weight=args.K,
                  progress=ProgressBar(f"{args.n} {args.set}"))
    if out is not None:
        write_atomic(out, lambda tmp: ev.table.to_parquet(tmp, index=False))
        say(f"wrote {out}")
    s = ev.summary
    obj = {
        "n": s["n"],
        "los_rate": s["los_rate"],
        "los_rate_ci95": s["los_rate_ci95"],
        "nmac_rate": s["nmac_rate"],
        "min_separation_p01_m": s["min_separation_p01_m"],
        "min_separation_p50_m": s["min_separation_p50_m"],
        "elapsed_s": ev.elapsed_s,
        "encounter_steps_per_s": ev.encounter_steps_per_s,
    }
    if args.json:
        print_json(obj)
        return
    rows = [
        ("encounters", f"{s['n']}"),
        ("loss of separation", f"{s['los_rate']:.4%}  [{s['los_rate_ci95'][0]:.4%}, {s['los_rate_ci95'][1]:.4%}]"),
        ("NMAC", f"{s['nmac_rate']:.4%}  [{s['nmac_rate_ci95'][0]:.4%}, {s['nmac_rate_ci95'][1]:.4%}]"),
        ("DO-365 well-clear violation", f"{s['well_clear_violation_rate']:.4%}  [{s['well_clear_violation_rate_ci95'][0]:.4%}, {s['well_clear_violation_rate_ci95'][1]:.4%}]"),
        ("min separation p1 / p5 / p50 [m]", f"{s['min_separation_p01_m']:.3f} / {s['min_separation_p05_m']:.3f} / {s['min_separation_p50_m']:.3f}"),
        ("arrived", f"{s['arrived_rate']:.4%}"),
        ("mean time in avoidance [s]", f"{s['avoidance_time_mean_s']:.2f}"),
        ("mean integral \\|a\\| dt [m/s]", f"{s['accel_integral_mean_mps']:.3f}"),
        ("mean arrival delay [s]", "-" if s["arrival_delay_mean_s"] is None else f"{s['arrival_delay_mean_s']:.3f}"),
        ("more than one avoidance episode", f"{s['repeat_avoidance_rate']:.4%}"),
        ("elapsed [s]", f"{ev.elapsed_s:.2f} (both passes)"),
        ("encounter-steps per second", f"{ev.encounter_steps_per_s:.3g}"),
    ]
    width = max(len(k) for k, _ in rows)
    print("| metric | value (95 % Wilson interval) |\n|---|---|")
    for k, v in rows:
        print(f"| {k.ljust(width)} | {v} |")
