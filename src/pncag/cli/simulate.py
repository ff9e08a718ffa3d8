"""``pncag simulate``: one scenario file."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from ..report import format_markdown, json_record
from ..reproduce import run_scenario, write_outputs
from ..scenarios.files import load_scenario
from .common import print_json, say

NAME = "simulate"
HELP = "simulate one scenario file"


def add_arguments(p) -> None:
    p.add_argument("file", type=Path, metavar="FILE.toml")
    p.add_argument("--out", type=Path, default=Path("out"), help="output folder (default: out)")
    p.add_argument("--json", action="store_true", help="print a JSON object instead of the table")


def run(args) -> None:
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
