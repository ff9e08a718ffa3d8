"""``pncag reproduce``: the paper's Cases I-III, figures and tables."""

from __future__ import annotations

from pathlib import Path

from ..output import format_markdown, json_record
from ..experiments.reproduce import reproduce
from .common import finite, print_json
from .options import add_guidance

NAME = "reproduce"
HELP = "run the paper's Cases I-III, write figures and tables"


def add_arguments(p) -> None:
    p.add_argument("--out", type=Path, default=Path("out"), help="output folder (default: out)")
    add_guidance(p, ("safety_radius",))
    add_guidance(p.add_mutually_exclusive_group(), ("weight", "nav_constant"),
                 helps={"weight": "cost weight K in [0, 1): N from eqs. (33)-(34)"}, defaults={"weight": "none: N = 3"})
    p.add_argument("--dt", type=finite, metavar="S", help="RK4 step [s] (default 0.1)")
    p.add_argument("--json", action="store_true", help="print a JSON list instead of the table")


def run(args) -> None:
    records = reproduce(args.out, safety_radius=args.safety_radius, nav_constant=args.nav_constant, weight=args.weight,
                        dt=args.dt)
    if args.json:
        print_json([json_record(r) for r in records])
    else:
        print(format_markdown(records), end="")
