"""``pncag simulate``: one scenario file, or a NASA DAIDALUS encounter file."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

from ..model import GuidanceConfig
from ..report import format_markdown, json_record
from ..reproduce import DAA_HALF_HEIGHT, DAA_SAFETY_RADIUS, run_daa, run_scenario, write_outputs, write_runs
from ..scenarios.files import load_scenario
from .common import CliError, finite, finite_or_inf, print_json, say

NAME = "simulate"
HELP = "simulate one scenario file (.toml), or the encounters of a NASA DAIDALUS file (.daa)"

_DAA_OPTIONS = ("safety_radius", "vertical_half_height", "detection_range", "look_ahead")


def add_arguments(p) -> None:
    p.add_argument("file", type=Path, metavar="FILE", help="a scenario file (.toml) or a DAIDALUS file (.daa)")
    p.add_argument("--out", type=Path, default=Path("out"), help="output folder (default: out)")
    p.add_argument("--json", action="store_true",
                   help="print a JSON object instead of the table (a list, one per intruder, for a .daa file with "
                        "several)")
    daa = p.add_argument_group("DAIDALUS files (a .toml file sets these in its [guidance])")
    daa.add_argument("--safety-radius", type=finite, metavar="M",
                     help=f"R_P of the protection cylinder [m] (default {DAA_SAFETY_RADIUS:g}: DO-365's 4,000 ft)")
    daa.add_argument("--vertical-half-height", type=finite, metavar="M",
                     help=f"H_P of the protection cylinder [m] (default {DAA_HALF_HEIGHT:g}: DO-365's 450 ft)")
    daa.add_argument("--detection-range", type=finite_or_inf, metavar="M",
                     help="start avoidance only within this range [m] (default inf: any)")
    daa.add_argument("--look-ahead", type=finite_or_inf, metavar="S",
                     help="start avoidance only for a conflict at most this far ahead [s] (default inf: any)")


def run(args) -> None:
    given = [name for name in _DAA_OPTIONS if getattr(args, name) is not None]
    if args.file.suffix.lower() == ".daa":
        _run_daa(args)
        return
    if given:
        option = "--" + given[0].replace("_", "-")
        raise CliError(f"{option}: expected it with a .daa file only (a scenario file sets it in [guidance]), "
                       f"found it with {args.file}")
    scenario = load_scenario(args.file)
    say(f"simulating {args.file} ...")
    result = run_scenario(scenario)
    named = dataclasses.replace(scenario, name=scenario.name or args.file.stem)
    (record,) = write_outputs([named], result, args.out)
    record["case"] = args.file.stem
    if args.json:
        print_json(json_record(record))
    else:
        print(format_markdown([record]), end="")


def _run_daa(args) -> None:
    from ..scenarios.daidalus import daa_encounters

    try:
        guidance = GuidanceConfig(
            safety_radius=DAA_SAFETY_RADIUS if args.safety_radius is None else args.safety_radius,
            vertical_half_height=DAA_HALF_HEIGHT if args.vertical_half_height is None else args.vertical_half_height,
            detection_range=math.inf if args.detection_range is None else args.detection_range,
            look_ahead=math.inf if args.look_ahead is None else args.look_ahead,
        )
    except ValueError as exc:  # name the option, not the field
        field, _, message = str(exc).partition(": ")
        raise CliError(f"--{field.replace('_', '-')}: {message}") from None
    encounters = daa_encounters(args.file)
    say(f"simulating {args.file}: ownship {encounters.ownship.name} against "
        f"{', '.join(tr.name for tr in encounters.intruders)} ...")
    result = run_daa(encounters, guidance)
    entries = [(f"{args.file.stem}_{tr.name}", result, i, None, encounters.goal[i])
               for i, tr in enumerate(encounters.intruders)]
    records = write_runs(entries, args.out)
    if args.json:
        objs = [json_record(r) for r in records]
        print_json(objs[0] if len(objs) == 1 else objs)
    else:
        print(format_markdown(records), end="")
