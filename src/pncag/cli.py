"""Command-line interface: ``pncag reproduce | simulate | optimal-n | batch | bench | compare | bluesky``.

Bad input (values, files, fields) is reported on standard error as
``pncag: error: ...`` with exit code 2 and no traceback; so is an
interrupted run. Output files are written atomically, so files from
earlier runs are never left half-written.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
from pathlib import Path

from tqdm import tqdm

from . import __version__
from .core.gains import ConvergenceError, check_nav_constant, check_weight
from .report import format_markdown, json_record, write_atomic
from .reproduce import reproduce, run_scenario, scenario_weight, write_outputs
from .scenarios.cases import CASE_NAMES, paper_case
from .scenarios.files import ScenarioError, load_scenario
from .sim.tuning import compare_optimal_gains

__all__ = ["main", "build_parser"]

#: K used by ``optimal-n`` when neither --K nor the scenario gives one: N = 3 is its optimum.
DEFAULT_WEIGHT = 0.75


class CliError(Exception):
    """A user error: printed as ``pncag: error: ...``, exit code 2."""


def _finite(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, found {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, found {text!r}")
    return value


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (one sub-command each)."""
    parser = argparse.ArgumentParser(
        prog="pncag", description="Proportional-navigation collision avoidance guidance (Han & Bang, 2004)."
    )
    parser.add_argument("--version", action="version", version=f"pncag {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    rep = sub.add_parser("reproduce", help="run the paper's Cases I-III, write figures and tables")
    rep.add_argument("--out", type=Path, default=Path("out"), help="output folder (default: out)")
    rep.add_argument("--safety-radius", type=_finite, metavar="M", help="R_P [m] (default 1000)")
    gain = rep.add_mutually_exclusive_group()
    gain.add_argument("--K", type=_finite, help="cost weight K in [0, 1): N from eqs. (33)-(34)")
    gain.add_argument("--N", type=_finite, help="navigation constant N > 1 (default 3)")
    rep.add_argument("--dt", type=_finite, metavar="S", help="RK4 step [s] (default 0.1)")
    rep.add_argument("--json", action="store_true", help="print a JSON list instead of the table")

    sim = sub.add_parser("simulate", help="simulate one scenario file")
    sim.add_argument("file", type=Path, metavar="FILE.toml")
    sim.add_argument("--out", type=Path, default=Path("out"), help="output folder (default: out)")
    sim.add_argument("--json", action="store_true", help="print a JSON object instead of the table")

    opt = sub.add_parser("optimal-n", help="optimal navigation constant: eqs. (33)-(34) and closed loop")
    where = opt.add_mutually_exclusive_group(required=True)
    where.add_argument("--case", choices=CASE_NAMES, help="one of the paper's cases")
    where.add_argument("file", type=Path, nargs="?", metavar="FILE.toml", help="a scenario file")
    opt.add_argument("--K", type=_finite, help=f"cost weight K in [0, 1) (default: the file's, else {DEFAULT_WEIGHT})")
    opt.add_argument("--safety-radius", type=_finite, metavar="M", help="R_P [m]")
    opt.add_argument("--json", action="store_true", help="print a JSON object")

    bat = sub.add_parser("batch", help="evaluate PNCAG on generated encounters with the compiled engine")
    bat.add_argument("--n", type=int, required=True, help="number of encounters")
    bat.add_argument("--seed", type=int, required=True, help="seed of the encounter generator")
    bat.add_argument("--set", choices=("conflicts", "mixed"), default="conflicts", help="encounter set (default conflicts)")
    bat.add_argument("--safety-radius", type=_finite, default=1000.0, metavar="M", help="R_P [m] (default 1000)")
    bgain = bat.add_mutually_exclusive_group()
    bgain.add_argument("--N", type=_finite, help="navigation constant N > 1 (default 3)")
    bgain.add_argument("--K", type=_finite, help="cost weight K in [0, 1): N from eqs. (33)-(34)")
    bat.add_argument("--out", type=Path, metavar="FILE.parquet", help="write the per-encounter table")
    bat.add_argument("--force", action="store_true", help="overwrite an existing --out file")
    bat.add_argument("--json", action="store_true", help="print a JSON object instead of the table")

    blu = sub.add_parser("bluesky", help="run a BlueSky scenario headless with PNCAG, MVP or no resolution")
    blu.add_argument("scenario", type=Path, metavar="SCENARIO.scn")
    blu.add_argument("--reso", default="PNCAG", help="PNCAG (default), MVP or OFF")
    blu.add_argument("--duration", type=_finite, metavar="S", help="simulated seconds (default: until QUIT)")
    blu.add_argument("--pairs", type=Path, metavar="FILE.csv", help="write the minimum separation of every pair")
    blu.add_argument("--json", action="store_true", help="print a JSON object")

    bbe = sub.add_parser("bluesky-bench", help="time PNCAG against MVP per resolve call inside BlueSky")
    bbe.add_argument("--sizes", type=int, nargs="+", default=[500, 2000], help="aircraft counts (default 500 2000)")
    bbe.add_argument("--minutes", type=int, default=2, help="simulated minutes per run (default 2)")
    bbe.add_argument("--json", action="store_true", help="print a JSON list")

    cmp_ = sub.add_parser("compare", help="every avoidance method on the same encounters; writes DIR/report.md")
    cmp_.add_argument("--n", type=int, default=200, help="generated encounters (default 200)")
    cmp_.add_argument("--seed", type=int, default=0, help="seed of the generated and recorded encounters (default 0)")
    cmp_.add_argument("--out", type=Path, default=Path("out/compare"), metavar="DIR", help="output folder (default out/compare)")
    cmp_.add_argument("--methods", default=None, metavar="A,B,...",
                      help="comma-separated methods (default all: none, pncag, pncag-optimal, pncag-direct, vo, orca, mvp, apf)")
    cmp_.add_argument("--set", choices=("conflicts", "mixed"), default="conflicts", help="generated set (default conflicts)")
    cmp_.add_argument("--safety-radius", type=_finite, default=1000.0, metavar="M", help="R_P [m] (default 1000)")
    cmp_.add_argument("--N", type=_finite, default=3.0, help="N of pncag (default 3)")
    cmp_.add_argument("--K", type=_finite, default=0.75, help="K of pncag-optimal and pncag-direct (default 0.75)")
    cmp_.add_argument("--accel-limit", type=_finite, metavar="MPS2", help="|a| limit for every method [m/s^2] (default 9.80665)")
    cmp_.add_argument("--tracks", type=Path, metavar="FILE", help="ADS-B track file (CSV, Parquet, JSON) for the recorded set "
                      "(default: the bundled air-tanker fixture)")
    cmp_.add_argument("--per-track", type=int, default=8, help="recorded encounters per track (default 8)")
    cmp_.add_argument("--max-gap", type=_finite, default=60.0, metavar="S",
                      help="longest time between two reports of one aircraft in --tracks [s] (default 60)")
    cmp_.add_argument("--split-at-gaps", action="store_true",
                      help="split the tracks at longer gaps instead of rejecting the file")
    cmp_.add_argument("--json", action="store_true", help="print a JSON list, one object per method")

    ben = sub.add_parser("bench", help="engine vs reference loop vs solve_ivp on the same encounters")
    ben.add_argument("--n", type=int, default=100_000, help="encounters for the engine (default 100000)")
    ben.add_argument("--json", action="store_true", help="print a JSON object")
    return parser


def _check_common(args) -> None:
    if getattr(args, "safety_radius", None) is not None and args.safety_radius <= 0:
        raise CliError(f"--safety-radius: expected a safety radius R_P > 0 m, found {args.safety_radius:g}")
    if getattr(args, "dt", None) is not None and args.dt <= 0:
        raise CliError(f"--dt: expected a time step > 0 s, found {args.dt:g}")
    if getattr(args, "N", None) is not None:
        try:
            check_nav_constant(args.N, "--N")
        except ConvergenceError as exc:
            raise CliError(str(exc)) from None
    if getattr(args, "K", None) is not None:
        try:
            check_weight(args.K, "--K")
        except ValueError as exc:
            raise CliError(str(exc)) from None


def _print_json(obj) -> None:
    print(json.dumps(obj, indent=2, allow_nan=False))


def _cmd_reproduce(args) -> None:
    records = reproduce(args.out, safety_radius=args.safety_radius, nav_constant=args.N, weight=args.K, dt=args.dt)
    if args.json:
        _print_json([json_record(r) for r in records])
    else:
        print(format_markdown(records), end="")


def _cmd_simulate(args) -> None:
    scenario = load_scenario(args.file)
    print(f"simulating {args.file} ...", file=sys.stderr, flush=True)
    result = run_scenario(scenario)
    named = dataclasses.replace(scenario, name=scenario.name or args.file.stem)
    (record,) = write_outputs([named], result, args.out)
    record["case"] = args.file.stem
    if args.json:
        _print_json(json_record(record))
    else:
        print(format_markdown([record]), end="")


def _cmd_optimal_n(args) -> None:
    if args.case is not None:
        scenario = paper_case(args.case)
        label = f"case {args.case}"
    else:
        scenario = load_scenario(args.file)
        label = str(args.file)
    K = args.K
    if K is None:
        K = scenario_weight(scenario)
        K = DEFAULT_WEIGHT if K is None else K
    scenario = scenario.with_options(safety_radius=args.safety_radius)
    print(f"{label}: solving (33)-(34) and minimising the closed-loop cost (19) for K = {K:g} ...", file=sys.stderr, flush=True)
    g = compare_optimal_gains(scenario.encounter, K, scenario.guidance, scenario.navigation, scenario.simulation)
    out = {
        "N_paper": g.N_paper,
        "theta_f_rad": g.theta_f,
        "mu": g.mu,
        "N_direct": g.N_direct,
        "K": g.K,
        "N_closed_form": g.N_closed_form,
        "residual_33_34": g.residual,
        "xi_0_rad": g.xi_0,
        "cost_paper": g.cost_paper,
        "cost_direct": g.cost_direct,
        "cost_closed_form": g.cost_closed_form,
    }
    if args.json:
        _print_json(out)
        return
    print(f"{label}, K = {g.K:g}")
    print(f"  eqs. (33)-(34):   N = {g.N_paper:.6f}  theta_f = {g.theta_f:.6f} rad  mu = {g.mu:.6f}  residual = {g.residual:.1e}")
    print(f"  closed-loop min:  N = {g.N_direct:.6f}")
    print(f"  1 + 1/sqrt(1-K):  N = {g.N_closed_form:.6f}")
    print(f"  closed-loop cost (19): paper {g.cost_paper:.6g}, direct {g.cost_direct:.6g}, closed form {g.cost_closed_form:.6g}")


class ProgressBar:
    """A tqdm progress bar on standard error for ``progress(done, total)`` callbacks; quiet unless standard error
    is a terminal (logs and pipes get the command's own progress lines instead)."""

    def __init__(self, label: str, unit: str = "encounter"):
        self.label = label
        self.unit = unit
        self.bar = None

    def __call__(self, done: int, total: int) -> None:
        if self.bar is None:
            self.bar = tqdm(total=total, desc=self.label, unit=self.unit, file=sys.stderr,
                            disable=not sys.stderr.isatty(), dynamic_ncols=True)
        self.bar.update(done - self.bar.n)
        if done >= total:
            self.bar.close()


def _cmd_batch(args) -> None:
    from .evaluation import evaluate

    if args.n <= 0:
        raise CliError(f"--n: expected a number of encounters >= 1, found {args.n}")
    out = args.out
    if out is not None:
        if out.suffix != ".parquet":
            raise CliError(f"--out: expected a file name ending in .parquet, found {str(out)!r}")
        if out.exists() and not args.force:
            raise CliError(f"--out: {out} exists; expected a new file, or --force to overwrite it")
        if not out.parent.is_dir():
            raise CliError(f"--out: expected an existing folder for {out}, found no folder {out.parent}")
    from .sim.batch import compile_engine

    print(f"engine compiled or loaded from its cache in {compile_engine():.2f} s", file=sys.stderr, flush=True)
    ev = evaluate(args.n, args.seed, args.set, safety_radius=args.safety_radius, nav_constant=args.N, weight=args.K,
                  progress=ProgressBar(f"{args.n} {args.set}"))
    if out is not None:
        write_atomic(out, lambda tmp: ev.table.to_parquet(tmp, index=False))
        print(f"wrote {out}", file=sys.stderr)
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
        _print_json(obj)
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


def _cmd_bench(args) -> None:
    from .bench import run_benchmark

    if args.n < 20:
        raise CliError(f"--n: expected at least 20 encounters, found {args.n}")
    # reference subsets: 20 loop and 3 solve_ivp encounters at the default --n, fewer for small runs
    r = run_benchmark(args.n, loop_subset=max(2, min(20, args.n // 5000)), ivp_subset=max(1, min(3, args.n // 30000)),
                      progress=lambda msg: print(msg, file=sys.stderr, flush=True))
    if args.json:
        _print_json(r)
        return
    print(f"machine: {r['machine']}, numba threads: {r['threads']}")
    print(f"engine compile (or cache load): {r['compile_or_load_s']:.2f} s")
    print("| simulator | encounters | encounter-steps/s | engine speed-up |\n|---|---|---|---|")
    print(f"| batched engine (numba) | {r['n_engine']} | {r['engine_steps_per_s']:.3g} | 1 |")
    print(f"| reference simulator, Python loop | {r['n_loop']} | {r['loop_steps_per_s']:.3g} | {r['speedup_vs_loop']:.0f}x |")
    print(f"| scipy solve_ivp per encounter | {r['n_solve_ivp']} | {r['solve_ivp_steps_per_s']:.3g} | {r['speedup_vs_solve_ivp']:.0f}x |")
    print(f"peak RSS: {r['peak_rss_mb']:.0f} MB")


def _cmd_compare(args) -> None:
    from .comparison import json_summary, run_comparison, write_report
    from .policies import METHOD_NAMES, AircraftLimits

    if args.n <= 0:
        raise CliError(f"--n: expected a number of encounters >= 1, found {args.n}")
    if args.per_track <= 0:
        raise CliError(f"--per-track: expected a number of encounters >= 1, found {args.per_track}")
    methods = METHOD_NAMES if args.methods is None else tuple(m.strip() for m in args.methods.split(",") if m.strip())
    unknown = [m for m in methods if m not in METHOD_NAMES]
    if unknown or not methods:
        raise CliError(f"--methods: expected names among {', '.join(METHOD_NAMES)}, found {unknown[0] if unknown else 'none'!r}")
    if args.accel_limit is not None and args.accel_limit <= 0:
        raise CliError(f"--accel-limit: expected an acceleration > 0 m/s^2, found {args.accel_limit:g}")
    if args.tracks is not None and not args.tracks.is_file():
        raise CliError(f"--tracks: expected an ADS-B track file, found no such file {args.tracks}")
    if args.max_gap <= 0:
        raise CliError(f"--max-gap: expected a time > 0 s, found {args.max_gap:g}")
    if args.out.exists() and not args.out.is_dir():
        raise CliError(f"--out: expected a folder, found a file {args.out}")
    limits = AircraftLimits() if args.accel_limit is None else AircraftLimits(accel_limit=args.accel_limit)
    try:
        comparison = run_comparison(
            args.n, args.seed, methods, encounter_set=args.set, safety_radius=args.safety_radius, nav_constant=args.N,
            weight=args.K, limits=limits, tracks=args.tracks, per_track=args.per_track,
            split_at_gaps=args.split_at_gaps, max_gap_s=args.max_gap, progress=lambda line: print(line, file=sys.stderr, flush=True),
        )
    except ImportError as exc:
        raise CliError(str(exc)) from None
    command = "pncag compare " + " ".join(sys.argv[2:]) if sys.argv[1:2] == ["compare"] else None
    for path in write_report(comparison, args.out, command=command):
        print(f"wrote {path}", file=sys.stderr)
    rows = json_summary(comparison)
    if args.json:
        _print_json(rows)
        return
    print("| method | LoS rate [95 % CI] | NMAC rate | min sep p1 [m] | mean int \\|a\\| dt [m/s] | mean delay [s] |\n"
          "|---|---|---|---|---|---|")
    for r in rows:
        lo, hi = r["los_rate_ci95"]
        delay = "-" if r["delay_mean_s"] is None else f"{r['delay_mean_s']:.2f}"
        print(f"| {r['method']} | {r['los_rate']:.2%} [{lo:.2%}, {hi:.2%}] | {r['nmac_rate']:.2%} | "
              f"{r['min_sep_p01_m']:.1f} | {r['effort_mean']:.2f} | {delay} |")


def _cmd_bluesky(args) -> None:
    try:
        from .integrations.bluesky_runner import METHODS, BlueSkyCommandError, run_scenario
    except ImportError as exc:
        raise CliError(f"bluesky: expected the optional BlueSky extra (pip install 'pncag[bluesky]'), found: {exc}") from None
    reso = args.reso.upper()
    if reso not in METHODS:
        raise CliError(f"--reso: expected one of {', '.join(METHODS)}, found {args.reso!r}")
    if not args.scenario.is_file():
        raise CliError(f"{args.scenario}: expected a BlueSky scenario file, found no such file")
    if args.pairs is not None and not args.pairs.parent.is_dir():
        raise CliError(f"--pairs: expected an existing folder for {args.pairs}, found no folder {args.pairs.parent}")
    print(f"running {args.scenario} with RESO {reso} ...", file=sys.stderr, flush=True)
    try:
        result = run_scenario(args.scenario, reso, args.duration)
    except BlueSkyCommandError as exc:
        raise CliError(str(exc)) from None
    if args.pairs is not None:
        from .report import write_text_atomic

        rows = sorted(result.min_separation_per_pair_m.items(), key=lambda kv: kv[1])
        write_text_atomic(args.pairs, "pair,min_separation_m\n" + "".join(f"{k},{v:.3f}\n" for k, v in rows))
        print(f"wrote {args.pairs}", file=sys.stderr)
    if args.json:
        _print_json(result.to_json())
        return
    print("| reso | conflicts | LoS | min separation [m] | path stretch | wall [s] |\n|---|---|---|---|---|---|")
    print(f"| {result.reso} | {result.conflicts} | {result.los} | {result.min_separation_m:.1f} | "
          f"{result.path_stretch:.5f} | {result.wall_s:.2f} |")
    worst = sorted(result.min_separation_per_pair_m.items(), key=lambda kv: kv[1])[:10]
    if worst:
        print("\nclosest pairs: " + ", ".join(f"{k} {v:.0f} m" for k, v in worst))


def _cmd_bluesky_bench(args) -> None:
    try:
        from .integrations.bluesky_runner import resolve_benchmark
    except ImportError as exc:
        raise CliError(f"bluesky-bench: expected the optional BlueSky extra (pip install 'pncag[bluesky]'), found: {exc}") from None
    if any(n < 2 for n in args.sizes) or args.minutes < 1:
        raise CliError(f"--sizes, --minutes: expected at least 2 aircraft and 1 minute, found {args.sizes} and {args.minutes}")
    rows = resolve_benchmark(args.sizes, args.minutes, progress=lambda m: print(m, file=sys.stderr, flush=True))
    if args.json:
        _print_json(rows)
        return
    print("| aircraft | reso | resolve [ms/call] | resumenav [ms/call] | conflicts | LoS | wall [s] |\n|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['aircraft']} | {r['reso']} | {r['resolve_ms_per_call']:.2f} | {r['resumenav_ms_per_call']:.2f} | "
              f"{r['conflicts']} | {r['los']} | {r['wall_s']:.1f} |")


_COMMANDS = {
    "bluesky": _cmd_bluesky,
    "bluesky-bench": _cmd_bluesky_bench,
    "reproduce": _cmd_reproduce,
    "simulate": _cmd_simulate,
    "optimal-n": _cmd_optimal_n,
    "batch": _cmd_batch,
    "bench": _cmd_bench,
    "compare": _cmd_compare,
}


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``pncag`` console script; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    import matplotlib

    matplotlib.use("Agg")  # the command line writes figures to files; a library user keeps their backend
    try:
        _check_common(args)
        _COMMANDS[args.command](args)
    except (CliError, ScenarioError, ValueError) as exc:
        print(f"pncag: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        where = f" {exc.filename}" if exc.filename else ""
        print(f"pncag: error:{where}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("pncag: error: interrupted; files written before the interruption are complete and intact", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
