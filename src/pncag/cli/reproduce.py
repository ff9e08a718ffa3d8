"""``pncag reproduce``: the paper's Cases I-III, figures and tables."""

from __future__ import annotations

from pathlib import Path

from ..report import format_markdown, json_record
from ..reproduce import reproduce
from .common import finite, print_json

NAME = "reproduce"
HELP = "run the paper's Cases I-III, write figures and tables"


def add_arguments(p) -> None:
    p.add_argument("--out", type=Path, default=Path("out"), help="output folder (default: out)")
    p.add_argument("--safety-radius", type=finite, metavar="M", help="R_P [m] (default 1000)")
    gain = p.add_mutually_exclusive_group()
    gain.add_argument("--K", type=finite, help="cost weight K in [0, 1): N from eqs. (33)-(34)")
    gain.add_argument("--N", type=finite, help="navigation constant N > 1 (default 3)")
    p.add_argument("--dt", type=finite, metavar="S", help="RK4 step [s] (default 0.1)")
    p.add_argument("--json", action="store_true", help="print a JSON list instead of the table")


def run(args) -> None:
    records = reproduce(args.out, safety_radius=args.safety_radius, nav_constant=args.N, weight=args.K, dt=args.dt)
    if args.json:
        print_json([json_record(r) for r in records])
    else:
        print(format_markdown(records), end="")
