"""``pncag traffic``: N aircraft at once in the traffic engine, from a scenario, a BlueSky ``.scn`` or drawn at
random; writes DIR/pairs.parquet, DIR/aircraft.parquet, DIR/plan_view.png, DIR/report.md."""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

from .common import CliError, ProgressBar, check_output_file, check_output_folder, finite, print_json, say

from ..scenarios.geometries import GEOMETRY_NAMES as GEOMETRIES

NAME = "traffic"
HELP = "many aircraft at once in the traffic engine (PNCAG, MVP, DAIDALUS or no resolution); from a .scn or drawn at random"


def add_arguments(p) -> None:
    p.add_argument("scenario", type=Path, nargs="?", metavar="SCENARIO",
                   help="a BlueSky scenario (.scn, the commands CRE, DEST, ADDWPT, ASAS, RESO, ZONER, ZONEDH, DT, HOLD, "
                        "OP) or a scenario file of geometries (.toml is not taken: use a .scn)")
    p.add_argument("--generate", type=int, metavar="N", help="draw N aircraft at random instead of a scenario")
    p.add_argument("--geometry", choices=GEOMETRIES, metavar="NAME",
                   help=f"a standard geometry at traffic scale instead ({', '.join(GEOMETRIES)}): 10 times the "
                        "paper's distances (the converging ones start 100 km out), 230 m/s, FL200")
    p.add_argument("--seed", type=int, default=1, help="seed of --generate (default 1)")
    p.add_argument("--density", type=finite, default=None, metavar="D",
                   help="aircraft per 10,000 km^2 for --generate (default 4, or as many as fit for a few aircraft)")
    which = p.add_mutually_exclusive_group()
    which.add_argument("--method", default=None, metavar="NAME",
                       help="the method, from `pncag methods --command traffic` (default: the scenario's RESO, else "
                            "pncag); it wins over the scenario")
    which.add_argument("--reso", type=str.upper, default=None, metavar="RESO",
                       help="the method by BlueSky's name, as a scenario's RESO gives it (PNCAG, MVP, OFF)")
    p.add_argument("--duration", type=finite, default=None, metavar="S", help="simulated seconds (default 1800)")
    p.add_argument("--dt", type=finite, default=None, metavar="S",
                   help="integration step [s] (default the scenario's DT, else 1); detection every 1 s where dt divides "
                        "it, else every step")
    p.add_argument("--side-rule", choices=("nearer", "clear"), default="nearer",
                   help="PNCAG's side against several intruders (default nearer: both aircraft of a pair alike)")
    p.add_argument("--sensor-range", type=finite, default=100.0, metavar="KM", help="sensor range [km] (default 100)")
    p.add_argument("--out", type=Path, default=Path("out/traffic"), metavar="DIR", help="output folder (default out/traffic)")
    p.add_argument("--animate", type=Path, metavar="FILE", help="write an animation, FILE.gif or FILE.mp4")
    p.add_argument("--bluesky", action="store_true",
                   help="also fly the same traffic with MVP and without resolution, and through BlueSky 1.1.1 "
                        "(RESO MVP and the method's resolution; pncag for none and mvp), and print the side-by-side "
                        "table")
    p.add_argument("--json", action="store_true", help="print a JSON object (a list with --bluesky)")


def _method(args, scenario_reso):
    """The registry's entry the traffic flies: ``--method``, ``--reso`` (BlueSky's name), the scenario's RESO,
    else the default."""
    from ..core.errors import InputError
    from ..policies.registry import DEFAULTS, from_bluesky, resolve, resolve_list

    try:
        if args.method is not None:
            return resolve_list(args.method, "traffic", "--method")[0]
        if args.reso is not None:
            return from_bluesky(args.reso, "traffic")
        if scenario_reso:
            return from_bluesky(scenario_reso, "traffic", where=f"{args.scenario}: RESO")
        return resolve(DEFAULTS["traffic"][0], "traffic")
    except InputError as exc:
        raise CliError(str(exc)) from None


def run(args) -> None:

    from ..core.errors import InputError
    from ..sim.traffic import TRAFFIC_JSON_KEYS, TrafficConfig, simulate_traffic
    from ..scenarios.traffic import default_density, generate_traffic, read_scn
    from ..sim.traffic import MAX_AIRCRAFT, check_traffic_run
    from ..experiments.traffic import SIDE_BY_SIDE_KEYS, side_by_side
    from ..output.traffic import write_traffic_outputs

    given = [x is not None for x in (args.scenario, args.generate, args.geometry)]
    if sum(given) != 1:
        raise CliError("SCENARIO, --generate, --geometry: expected one of a scenario file, --generate N or "
                       "--geometry NAME, found " + ("several" if sum(given) > 1 else "none"))
    if args.density is not None and args.generate is None:
        raise CliError("--density: expected it with --generate only, found it with a scenario")
    check_output_folder(args.out, "--out")
    if args.animate is not None:  # the animation's target, checked before the run costs the earlier output
        if args.animate.suffix.lower() not in (".gif", ".mp4"):
            raise CliError(f"--animate: expected a file ending in .gif or .mp4, found {args.animate.name!r}")
        check_output_file(args.animate, "--animate", None, force=True)
    for name in ("duration", "dt", "sensor_range"):
        value = getattr(args, name)
        if value is not None and not value > 0:
            raise CliError(f"--{name.replace('_', '-')}: expected a number > 0, found {value:g}")
    kwargs = {}
    if args.scenario is not None:
        if args.scenario.suffix.lower() != ".scn":
            raise CliError(f"SCENARIO: expected a BlueSky scenario file ending in .scn, found {args.scenario.name!r}")
        scn = read_scn(args.scenario)
        traffic = scn.traffic
        source = f"{args.scenario} ({len(traffic)} aircraft)"
        spec = _method(args, scn.reso)
        if (args.reso or args.method) and scn.reso and spec.bluesky != scn.reso.upper():
            say(f"traffic: {'--reso ' + args.reso if args.reso else '--method ' + args.method} wins over the "
                f"scenario's RESO {scn.reso}")
        if scn.zone_radius is not None:
            kwargs["safety_radius"] = scn.zone_radius
        if scn.zone_height is not None:
            kwargs["half_height"] = scn.zone_height
        dt = args.dt if args.dt is not None else (scn.dt or 1.0)
        if scn.held:
            say("traffic: the scenario ends on HOLD; the engine runs it for --duration anyway")
    elif args.geometry is not None:
        from ..scenarios.traffic import geometry_traffic

        traffic = geometry_traffic(args.geometry)
        source = f"the geometry {args.geometry} at traffic scale ({len(traffic)} aircraft at FL200, 230 m/s)"
        spec = _method(args, None)
        dt = args.dt if args.dt is not None else 1.0
    else:
        if not 2 <= args.generate <= MAX_AIRCRAFT:
            raise CliError(f"--generate: expected 2 to {MAX_AIRCRAFT:,} aircraft, found {args.generate:,}")
        density = default_density(args.generate) if args.density is None else args.density
        try:
            traffic = generate_traffic(args.generate, args.seed, density)
        except InputError as exc:
            name, _, rest = str(exc).partition(":")
            raise CliError(f"--{ {'n': 'generate'}.get(name, name) }:{rest}") from None
        source = f"{args.generate} aircraft drawn with seed {args.seed} at {density:g} per 10,000 km^2"
        spec = _method(args, None)
        dt = args.dt if args.dt is not None else 1.0
    duration = 1800.0 if args.duration is None else args.duration
    # detection every second where dt divides it, else every step
    detect = 1.0 if dt <= 1.0 and abs(1.0 / dt - round(1.0 / dt)) < 1e-9 else dt
    try:
        config = TrafficConfig(method=spec.traffic, dt=dt, detect_every=detect,
                               side_rule=args.side_rule, sensor_range=args.sensor_range * 1000.0, **kwargs)
    except InputError as exc:
        name, _, rest = str(exc).partition(":")
        raise CliError(f"--{name.replace('_', '-')}:{rest}") from None
    try:
        check_traffic_run(len(traffic), duration, dt)
    except InputError as exc:
        name, _, rest = str(exc).partition(":")
        option = {"aircraft": "SCENARIO" if args.scenario is not None else "--generate"}.get(name, f"--{name}")
        if name == "duration" and args.dt is None and args.scenario is not None and scn.dt is not None:
            option = f"--duration (with the scenario's DT {scn.dt:g})"
        raise CliError(f"{option}:{rest}") from None
    say(f"traffic: {source}, method {spec.name}, {duration:g} s")
    bar = ProgressBar("traffic", unit="s")
    clock = {"said": time.perf_counter()}

    def progress(t: float, total: float) -> None:
        bar(int(t), int(math.ceil(total)))
        now = time.perf_counter()
        if not sys.stderr.isatty() and now - clock["said"] >= 30.0:
            clock["said"] = now
            say(f"traffic: {t:,.0f} of {total:,.0f} s simulated")

    from ..sim.traffic import _warm

    _warm()
    result = simulate_traffic(traffic, config, duration=duration, progress=progress,
                              record_every=max(10.0, duration / 600.0))
    if bar.bar is not None:
        bar.bar.close()
    command = "pncag " + " ".join(args.argv)
    for path in write_traffic_outputs(result, args.out, source, command=command, animate=args.animate):
        say(f"wrote {path}")
    summary = result.summary()
    if args.bluesky:
        try:
            rows = side_by_side(traffic, duration, config, progress=say,
                                method="pncag" if spec.name in ("none", "mvp") else spec.name)
        except ImportError as exc:
            raise CliError(f"--bluesky: expected the optional BlueSky extra (pip install 'pncag[bluesky]'), "
                           f"found: {exc}") from None
        if args.json:
            print_json([{k: r[k] for k in SIDE_BY_SIDE_KEYS} for r in rows])
            return
        print("| simulator | method | aircraft | conflict pairs | LoS pairs | NMAC pairs | min separation [m] | "
              "mean path stretch |\n|---|---|---|---|---|---|---|---|")
        for r in rows:
            ms = "-" if r["min_separation_m"] is None or not math.isfinite(r["min_separation_m"]) else \
                f"{r['min_separation_m']:.0f}"
            st = "-" if r["mean_path_stretch"] is None else f"{r['mean_path_stretch']:.4f}"
            print(f"| {r['simulator']} | {r['method']} | {r['aircraft']} | {r['conflict_pairs']} | {r['los_pairs']} | "
                  f"{r['nmac_pairs']} | {ms} | {st} |")
        return
    if args.json:
        print_json({k: summary[k] for k in TRAFFIC_JSON_KEYS} | {k: v for k, v in summary.items()
                                                                  if k not in TRAFFIC_JSON_KEYS})
        return
    print("| aircraft | conflict pairs | LoS pairs | NMAC pairs | min separation [m] | mean path stretch | "
          "real-time factor |\n|---|---|---|---|---|---|---|")
    ms = "-" if summary["min_separation_m"] is None else f"{summary['min_separation_m']:.0f}"
    st = "-" if summary["mean_path_stretch"] is None else f"{summary['mean_path_stretch']:.4f}"
    print(f"| {summary['aircraft']} | {summary['conflict_pairs']} | {summary['los_pairs']} | {summary['nmac_pairs']} | "
          f"{ms} | {st} | {summary['realtime_factor']:.1f} |")
