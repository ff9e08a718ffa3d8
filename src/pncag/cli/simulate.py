"""``pncag simulate``: one scenario file, or a NASA DAIDALUS encounter file."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from ..output import format_markdown, json_record
from ..experiments.reproduce import run_daa, run_scenario, write_outputs, write_runs
from ..scenarios.files import load_scenario
from ..model.options import WELL_CLEAR
from ..core.errors import InputError
from .common import CliError, print_json, say
from .options import GUIDANCE_OPTIONS, add_guidance, guidance_from

NAME = "simulate"
HELP = "simulate one scenario file (.toml), or the encounters of a NASA DAIDALUS file (.daa)"

_DAA_OPTIONS = ("safety_radius", "half_height", "detection_range", "look_ahead")


def add_arguments(p) -> None:
    p.add_argument("file", type=Path, metavar="FILE", help="a scenario file (.toml) or a DAIDALUS file (.daa)")
    p.add_argument("--out", type=Path, default=Path("out"), help="output folder (default: out)")
    p.add_argument("--json", action="store_true",
                   help="print a JSON object instead of the table (a list, one per intruder, for a .daa file with "
                        "several)")
    p.add_argument("--method", default=None, metavar="NAME",
                   help="with a .daa file: the method to fly (default pncag; `pncag methods --command compare` "
                        "lists them, daidalus among them)")
    add_guidance(p, _DAA_OPTIONS, base=WELL_CLEAR, group="DAIDALUS files (a .toml file sets these in its [guidance])",
                 defaults={"safety_radius": f"{WELL_CLEAR.safety_radius:g}: DO-365's 4,000 ft",
                           "half_height": f"{WELL_CLEAR.half_height:g}: DO-365's 450 ft"})


def run(args) -> None:
    given = [name for name in _DAA_OPTIONS if getattr(args, name) is not None]
    if args.file.suffix.lower() == ".daa":
        _run_daa(args)
        return
    if args.method is not None:
        raise CliError(f"--method: expected it with a .daa file only (a scenario file is flown by PNCAG), found it "
                       f"with {args.file}")
    if given:
        option = GUIDANCE_OPTIONS[given[0]].flag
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
    from ..policies.registry import resolve
    from ..scenarios.daidalus import daa_encounters

    guidance = guidance_from(args, base=WELL_CLEAR, names=_DAA_OPTIONS)
    method = args.method or "pncag"
    try:  # an unknown name is refused before the file is read
        resolve(method, "compare")
    except InputError as exc:
        raise CliError(f"--method: {str(exc).removeprefix('method: ')}") from None
    encounters = daa_encounters(args.file)
    say(f"simulating {args.file} with {method}: ownship {encounters.ownship.name} against "
        f"{', '.join(tr.name for tr in encounters.intruders)} ...")
    result = run_daa(encounters, guidance, method=method)
    entries = [(f"{args.file.stem}_{tr.name}", result, i, None, encounters.goal[i])
               for i, tr in enumerate(encounters.intruders)]
    records = write_runs(entries, args.out)
    if args.json:
        objs = [json_record(r) for r in records]
        print_json(objs[0] if len(objs) == 1 else objs)
    else:
        print(format_markdown(records), end="")
