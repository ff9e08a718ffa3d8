"""``pncag compare``: every avoidance method on the same encounters; writes DIR/report.md."""

from __future__ import annotations

from pathlib import Path

from ..metrics import DELAY_THRESHOLD_S
from ..model.validate import check_count, check_positive
from ..policies.base import AircraftLimits
from ..scenarios.adsb import EPOCH_UNITS, TrackSource, check_per_track
from .common import CliError, finite, print_json, say
from .options import add_guidance, add_methods, guidance_from, methods_from

NAME = "compare"
HELP = "every avoidance method on the same encounters; writes DIR/report.md"


def add_arguments(p) -> None:
    p.add_argument("--n", type=int, default=200, help="generated encounters (default 200)")
    p.add_argument("--seed", type=int, default=0, help="seed of the generated and recorded encounters (default 0)")
    p.add_argument("--out", type=Path, default=Path("out/compare"), metavar="DIR", help="output folder (default out/compare)")
    add_methods(p, "compare", help_extra="; pncag-nearer flies in the sets of several intruders only")
    p.add_argument("--set", choices=("conflicts", "mixed"), default="conflicts", help="generated set (default conflicts)")
    add_guidance(p, ("safety_radius", "nav_constant", "weight", "accel_limit"),
                 defaults={"accel_limit": f"{AircraftLimits().accel_limit:g}, 1 g"},
                 helps={"accel_limit": "|a| limit of the aircraft, for every method [m/s^2]"})
    p.add_argument("--tracks", type=Path, metavar="FILE", help="ADS-B track file (CSV, Parquet, JSON) for the recorded set "
                   "(default: the bundled air-tanker fixture)")
    p.add_argument("--per-track", type=int, default=8, help="recorded encounters per track (default 8)")
    p.add_argument("--max-gap", type=finite, default=60.0, metavar="S",
                   help="longest time between two reports of one aircraft in --tracks [s] (default 60)")
    p.add_argument("--time-unit", choices=tuple(EPOCH_UNITS), metavar="UNIT",
                   help="unit of numeric timestamps in --tracks: s, ms, us or ns (default: told from their magnitude, "
                        "and said)")
    p.add_argument("--split-at-gaps", action="store_true",
                   help="split the tracks at longer gaps instead of rejecting the file")
    p.add_argument("--daa", type=Path, metavar="FILE.daa",
                   help="a NASA DAIDALUS encounter file: its encounters form a further 3-D set")
    p.add_argument("--surveillance", choices=("perfect", "adsb", "radar"), default="perfect",
                   help="what every method sees of the intruders: the truth, or a tracker's estimates from ADS-B "
                        "or an airborne radar (default perfect)")
    p.add_argument("--multi", action="store_true",
                   help="also fly the sets of several intruders: the standard multi-aircraft geometries (every "
                        "aircraft avoiding) and one ownship against 3 intruders (--n encounters); perfect surveillance")
    p.add_argument("--json", action="store_true", help="print a JSON list, one object per method")


def run(args) -> None:
    from ..experiments.comparison import json_summary, run_comparison, write_report

    check_count("--n", args.n)
    check_per_track("--per-track", args.per_track)
    methods = methods_from(args, "compare")
    guidance = guidance_from(args, names=("safety_radius", "nav_constant", "weight"))
    if args.accel_limit is not None:
        check_positive("--accel-limit", args.accel_limit, "an acceleration > 0 m/s^2")
    if args.tracks is not None and not args.tracks.is_file():
        raise CliError(f"--tracks: expected an ADS-B track file, found no such file {args.tracks}")
    check_positive("--max-gap", args.max_gap, "a time > 0 s")
    if args.daa is not None and not args.daa.is_file():
        raise CliError(f"--daa: expected a DAIDALUS encounter file (.daa), found no such file {args.daa}")
    if args.out.exists() and not args.out.is_dir():
        raise CliError(f"--out: expected a folder, found a file {args.out}")
    limits = AircraftLimits() if args.accel_limit is None else AircraftLimits(accel_limit=args.accel_limit)
    tracks = TrackSource(args.tracks, per_track=args.per_track, split_at_gaps=args.split_at_gaps,
                         max_gap_s=args.max_gap, time_unit=args.time_unit)
    try:
        comparison = run_comparison(
            args.n, args.seed, methods, encounter_set=args.set, guidance=guidance, limits=limits, tracks=tracks,
            daa=args.daa, surveillance=args.surveillance, multi=args.multi, progress=say,
        )
    except ImportError as exc:
        raise CliError(str(exc)) from None
    command = "pncag " + " ".join(args.argv)
    for path in write_report(comparison, args.out, command=command):
        say(f"wrote {path}")
    rows = json_summary(comparison)
    if args.json:
        print_json(rows)
        return
    print("| method | LoS rate [95 % CI] | NMAC rate | min sep p1 [m] | mean int \\|a\\| dt [m/s] | mean delay [s] "
          f"| delayed > {DELAY_THRESHOLD_S:g} s |\n|---|---|---|---|---|---|---|")
    for r in rows:
        lo, hi = r["los_rate_ci95"]
        delay = "-" if r["arrival_delay_mean_s"] is None else f"{r['arrival_delay_mean_s']:.2f}"
        share = "-" if r.get("arrival_delayed_share") is None else f"{r['arrival_delayed_share']:.1%}"
        print(f"| {r['method']} | {r['los_rate']:.2%} [{lo:.2%}, {hi:.2%}] | {r['nmac_rate']:.2%} | "
              f"{r['min_separation_p01_m']:.1f} | {r['accel_integral_mean_mps']:.2f} | {delay} | {share} |")
