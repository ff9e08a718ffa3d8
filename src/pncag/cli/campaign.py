"""``pncag campaign``: every method on the same encounter-model encounters, unequipped and equipped; the risk
ratio, the LoWC ratio, induced NMACs and the effort. Writes DIR/results.parquet, DIR/report.md."""

from __future__ import annotations

import sys
import time
from pathlib import Path

from ..model.validate import check_seed
from .common import CliError, ProgressBar, finite, print_json, say
from .encounters import add_model_arguments, check_model

NAME = "campaign"
HELP = "risk ratio, LoWC ratio and induced risk of each method on an encounter model; writes DIR/report.md"


def add_arguments(p) -> None:
    from ..campaign import DEFAULT_METHODS

    add_model_arguments(p)
    p.add_argument("--methods", default=",".join(DEFAULT_METHODS), metavar="A,B,...",
                   help=f"comma-separated methods (default {','.join(DEFAULT_METHODS)}; also pncag-horizontal, orca, apf, "
                        "module:Class)")
    p.add_argument("--surveillance", default="perfect", metavar="KIND[,KIND]",
                   help="perfect, adsb or radar, or several comma-separated on the same encounters (default perfect)")
    p.add_argument("--out", type=Path, default=Path("out/campaign"), metavar="DIR", help="output folder (default out/campaign)")
    p.add_argument("--chunk", type=int, default=5000, help="encounters sampled and flown at once (default 5000)")
    p.add_argument("--accel-limit", type=finite, default=None, metavar="MPS2",
                   help="the ownship's |a| limit [m/s^2] (default 0.25 g; its own trajectory's largest where larger)")
    p.add_argument("--N", type=finite, default=3.0, help="N of pncag and pncag-margin (default 3)")
    p.add_argument("--K", type=finite, default=0.75, help="K of pncag-optimal (default 0.75)")
    p.add_argument("--json", action="store_true", help="print a JSON list, one object per method and surveillance")
    p.epilog = ("A run counts one encounter flown by one method with one surveillance, or unequipped. The progress "
                "bar shows runs; without a terminal a line every 30 s.")


def run(args) -> None:
    from ..campaign import JSON_KEYS, CampaignConfig, run_campaign, summarize_campaign, summary_table, write_campaign
    from ..core.errors import InputError

    check_seed("--seed", args.seed)
    if args.out.exists() and not args.out.is_dir():
        raise CliError(f"--out: expected a folder, found a file {args.out}")
    methods = tuple(m.strip() for m in args.methods.split(",") if m.strip())
    survs = tuple(s.strip() for s in args.surveillance.split(",") if s.strip())
    extra = {} if args.accel_limit is None else {"accel_limit": args.accel_limit}
    try:
        cfg = CampaignConfig(model=str(check_model(args.model)), n=args.n, seed=args.seed, methods=methods,
                             surveillance=survs, chunk=args.chunk, nav_constant=args.N, weight=args.K,
                             duration=float(args.duration), t_ca=float(args.tca), prior=args.prior, **extra)
    except InputError as exc:
        name, _, rest = str(exc).partition(":")
        option = {"nav_constant": "N", "weight": "K", "t_ca": "tca"}.get(name, name.replace("_", "-"))
        raise CliError(f"--{option}:{rest}") from None
    for m in cfg.methods:
        if ":" in m:
            from ..policies import make_policy

            try:
                make_policy(m)
            except InputError as exc:
                raise CliError(f"--methods: {exc}") from None
    from ..scenarios.encounter_model import read_model

    model = read_model(cfg.model)  # a malformed model is named before anything is flown
    say(f"campaign: {cfg.n} encounters of {cfg.model}, methods {', '.join(cfg.methods)}, surveillance "
        f"{', '.join(cfg.surveillance)}")
    bar = ProgressBar("campaign", unit="run")
    clock = {"start": time.perf_counter(), "said": time.perf_counter()}

    def progress(done: int, total: int) -> None:
        bar(done, total)
        now = time.perf_counter()
        if not sys.stderr.isatty() and (now - clock["said"] >= 30.0 or done == total):
            clock["said"] = now
            rate = done / max(now - clock["start"], 1e-9)
            say(f"campaign: {done:,} of {total:,} runs ({rate:,.0f} runs/s)")

    try:
        campaign = run_campaign(cfg, progress=progress, model=model)
    except ImportError as exc:
        raise CliError(str(exc)) from None
    finally:
        if bar.bar is not None:
            bar.bar.close()
    command = "pncag " + " ".join(args.argv)
    for path in write_campaign(campaign, args.out, command=command):
        say(f"wrote {path}")
    summary = summarize_campaign(campaign.table, seed=cfg.seed)
    tp = campaign.throughput["encounters_per_s"]
    say("throughput [encounters/s]: " + ", ".join(f"{k} {v}" for k, v in tp.items()))
    if args.json:
        print_json([{k: r[k] for k in JSON_KEYS} for r in summary])
        return
    print(summary_table(summary))
