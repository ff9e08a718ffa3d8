"""``pncag batch``: evaluate PNCAG on generated encounters with the compiled engine."""

from __future__ import annotations

from pathlib import Path

from ..output import write_atomic
from .common import CliError, ProgressBar, check_output_file, print_json, say
from .options import add_guidance, add_methods, guidance_from, methods_from

NAME = "batch"
HELP = "evaluate PNCAG (or another method of the compiled engine) on generated encounters"


def add_arguments(p) -> None:
    p.add_argument("--n", type=int, required=True, help="number of encounters")
    p.add_argument("--seed", type=int, required=True, help="seed of the encounter generator")
    p.add_argument("--set", choices=("conflicts", "mixed"), default="conflicts", help="encounter set (default conflicts)")
    add_methods(p, "batch", single=True, help_extra="; --K alone flies pncag-optimal")
    add_guidance(p, ("safety_radius",))
    add_guidance(p.add_mutually_exclusive_group(), ("nav_constant", "weight"))
    p.add_argument("--out", type=Path, metavar="FILE.parquet", help="write the per-encounter table")
    p.add_argument("--force", action="store_true", help="overwrite an existing --out file")
    p.add_argument("--json", action="store_true", help="print a JSON object instead of the table")


def run(args) -> None:
    from ..experiments.evaluation import check_evaluation

    # every option is checked, and the encounters drawn, before the engine is compiled (minutes on a cold cache)
    if args.method is None and args.weight is not None:
        args.method = "pncag-optimal"
    (spec,) = methods_from(args, "batch")
    if 2 not in spec.dimensions:
        raise CliError(f"--method: expected a method with a 2-D form (pncag batch flies generated planar encounters), "
                       f"found {spec.name}, which flies in 3-D only")
    guidance = spec.options(guidance_from(args))
    check_evaluation(args.n, args.set, guidance.safety_radius, names=("--n", "--set", "--safety-radius"))
    out = args.out
    if out is not None:
        check_output_file(out, "--out", ".parquet", args.force)
    from ..experiments.evaluation import evaluate

    ev = evaluate(args.n, args.seed, args.set, guidance=guidance, avoidance=spec.avoids,
                  progress=ProgressBar(f"{args.n} {args.set}"), notes=say)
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
