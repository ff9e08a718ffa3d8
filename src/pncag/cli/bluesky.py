"""``pncag bluesky``: run a BlueSky scenario headless with PNCAG, MVP or no resolution."""

from __future__ import annotations

from pathlib import Path

from ..model.validate import check_positive
from .common import CliError, check_output_file, finite, print_json, say

NAME = "bluesky"
HELP = "run a BlueSky scenario headless with PNCAG, MVP or no resolution"


#: The longest run [s]: BlueSky steps every 0.05 s, so a day is 1.7 million steps
MAX_DURATION = 86400.0


def add_arguments(p) -> None:
    p.add_argument("scenario", type=Path, metavar="SCENARIO.scn")
    which = p.add_mutually_exclusive_group()
    which.add_argument("--method", default=None, metavar="NAME",
                       help="the method, from `pncag methods --command bluesky` (default pncag: BlueSky's RESO PNCAG)")
    which.add_argument("--reso", type=str.upper, default=None, metavar="RESO",
                       help="the method by BlueSky's name (PNCAG, PNCAGROBUST, PNCAG3D, MVP, OFF)")
    p.add_argument("--duration", type=finite, metavar="S", help="simulated seconds (default: until QUIT)")
    p.add_argument("--pairs", type=Path, metavar="FILE.csv", help="write the minimum separation of every pair")
    p.add_argument("--force", action="store_true", help="overwrite an existing --pairs file")
    p.add_argument("--json", action="store_true", help="print a JSON object")


def run(args) -> None:
    try:
        from ..integrations.bluesky_runner import BlueSkyCommandError, run_scenario
    except ImportError as exc:
        raise CliError(f"bluesky: expected the optional BlueSky extra (pip install 'pncag[bluesky]'), found: {exc}") from None
    from ..core.errors import InputError
    from ..policies.registry import DEFAULTS, from_bluesky, resolve, resolve_list

    try:
        spec = resolve_list(args.method, "bluesky", "--method")[0] if args.method is not None else \
            from_bluesky(args.reso, "bluesky") if args.reso is not None else resolve(DEFAULTS["bluesky"][0], "bluesky")
    except InputError as exc:
        raise CliError(str(exc)) from None
    reso = spec.bluesky
    if args.duration is not None:
        check_positive("--duration", args.duration, "a time > 0 s")
        if args.duration > MAX_DURATION:
            raise CliError(f"--duration: expected at most {MAX_DURATION:,.0f} s (a day of simulated time), found "
                           f"{args.duration:g}")
    if not args.scenario.is_file():
        raise CliError(f"{args.scenario}: expected a BlueSky scenario file, found no such file")
    if args.pairs is not None:
        check_output_file(args.pairs, "--pairs", None, args.force)
    say(f"running {args.scenario} with RESO {reso} ...")
    try:
        result = run_scenario(args.scenario, reso, args.duration)
    except BlueSkyCommandError as exc:
        raise CliError(str(exc)) from None
    if args.pairs is not None:
        from ..output import write_text_atomic

        rows = sorted(result.min_separation_per_pair_m.items(), key=lambda kv: kv[1])
        write_text_atomic(args.pairs, "pair,min_separation_m\n" + "".join(f"{k},{v:.3f}\n" for k, v in rows))
        say(f"wrote {args.pairs}")
    if args.json:
        print_json(result.to_json())
        return
    print("| reso | conflicts | LoS | min horizontal separation [m] | vertical then [m] | path stretch | "
          "max altitude change [m] | wall [s] |\n|---|---|---|---|---|---|---|---|")
    print(f"| {result.reso} | {result.conflicts} | {result.los} | {result.min_separation_m:.1f} | "
          f"{result.vertical_separation_at_min_m:.1f} | {result.path_stretch:.5f} | {result.max_altitude_change_m:.1f} | "
          f"{result.wall_s:.2f} |")
    worst = sorted(result.min_separation_per_pair_m.items(), key=lambda kv: kv[1])[:10]
    if worst:
        print("\nclosest pairs: " + ", ".join(f"{k} {v:.0f} m" for k, v in worst))
