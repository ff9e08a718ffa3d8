"""Command-line interface: ``pncag reproduce | simulate | optimal-n``.

Bad input (values, files, fields) is reported on standard error as
``pncag: error: ...`` with exit code 2 and no traceback; so is an
interrupted run. Output files are written atomically, so files from
earlier runs are never left half-written.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from . import __version__
from .core.gains import ConvergenceError, check_nav_constant, check_weight
from .report import format_markdown, json_record, summary_record
from .reproduce import reproduce, write_outputs
from .scenarios.cases import CASE_NAMES, paper_case
from .scenarios.files import ScenarioError, load_scenario
from .sim.config import PaperOptimalGain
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
    result = scenario.run()
    (record,) = write_outputs([scenario.name if scenario.name else args.file.stem], [result], args.out)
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
        K = scenario.guidance.gain.weight if isinstance(scenario.guidance.gain, PaperOptimalGain) else DEFAULT_WEIGHT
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


_COMMANDS = {"reproduce": _cmd_reproduce, "simulate": _cmd_simulate, "optimal-n": _cmd_optimal_n}


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``pncag`` console script; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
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
