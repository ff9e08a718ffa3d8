"""``pncag methods``: the table of methods, the engines that fly each one and the commands that can."""

from __future__ import annotations

from .common import print_json
from .options import add_method_file

NAME = "methods"
HELP = "the table of methods: the engines that fly each one, its dimensions, and the commands that can fly it"


def add_arguments(p) -> None:
    from ..policies.registry import COMMAND_ENGINES

    p.add_argument("--command", dest="only", choices=tuple(COMMAND_ENGINES), metavar="COMMAND",
                   help=f"only the methods this command can fly: one of {', '.join(COMMAND_ENGINES)}")
    p.add_argument("--json", action="store_true", help="print a JSON list, one object per method")
    p.epilog = ("Engines: loop (the NumPy closed loop), batch (the compiled engine), sampled (the compiled engine on "
                "sampled trajectories), traffic (the compiled traffic engine), bluesky (BlueSky's plugins). "
                "Commands: compare flies on the loop; campaign on sampled, else the loop; batch on batch; traffic "
                "on traffic; bluesky on bluesky.")
    add_method_file(p)


def run(args) -> None:
    from ..policies.registry import method_table, read_method_file

    for path in args.method_file or ():
        read_method_file(path)
    rows = method_table(args.only)
    if args.json:
        print_json(rows)
        return
    print("| method | engines | dimensions | several intruders | commands | default in | summary |\n"
          "|---|---|---|---|---|---|---|")
    for r in rows:
        dims = "-" if r["dimensions"] is None else ", ".join(f"{d}-D" for d in r["dimensions"])
        multi = "-" if r["several_intruders"] is None else ("yes" if r["several_intruders"] else "no")
        origin = "" if r["origin"] == "built-in" else f" ({r['origin']})"
        print(f"| {r['name']} | {', '.join(r['engines'])} | {dims} | {multi} | {', '.join(r['commands'])} | "
              f"{', '.join(r['default_in']) or '-'} | {r['summary']}{origin} |")
