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

    add_model_arguments(p, n_required=False)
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
    p.add_argument("--workers", type=int, default=None, metavar="K",
                   help="fly the chunks on a Dask LocalCluster of K worker processes (the dask extra), each chunk "
                        "one Parquet file and the run resumable; default: in this process")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="fly the chunks on a running Dask scheduler")
    p.add_argument("--resume", type=Path, metavar="DIR",
                   help="carry on the Dask campaign of DIR where it stopped (its manifest's parameters; any option "
                        "given must agree with them)")
    p.add_argument("--json", action="store_true", help="print a JSON list, one object per method and surveillance")
    p.epilog = ("A run counts one encounter flown by one method with one surveillance, or unequipped. The progress "
                "bar shows runs; without a terminal a line every 30 s.")


def run(args) -> None:
    from ..campaign import JSON_KEYS, CampaignConfig, run_campaign, summarize_campaign, summary_table, write_campaign
    from ..core.errors import InputError

    if args.resume is not None or args.workers is not None or args.scheduler is not None:
        _run_dask(args)
        return
    if args.n is None:
        raise CliError("--n: expected the number of encounters (or --resume DIR), found none")

    check_seed("--seed", args.seed)
    if args.out.exists() and not args.out.is_dir():
        raise CliError(f"--out: expected a folder, found a file {args.out}")
    cfg = _config_from_args(args)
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


#: the command-line options of the campaign's parameters, and their configuration fields
_OPTIONS = {"--model": "model", "--n": "n", "--seed": "seed", "--methods": "methods", "--surveillance": "surveillance",
            "--chunk": "chunk", "--duration": "duration", "--tca": "t_ca", "--prior": "prior",
            "--accel-limit": "accel_limit", "--N": "nav_constant", "--K": "weight"}


def _given(args) -> set[str]:
    """The parameter options written on the command line (not defaulted)."""
    return {opt for opt in _OPTIONS for tok in args.argv if tok == opt or tok.startswith(opt + "=")}


def _run_dask(args) -> None:
    """The campaign on Dask (:mod:`pncag.distributed`): chunk files, a manifest, resumable."""
    import dataclasses
    import json

    from ..campaign import JSON_KEYS, summarize_campaign, summary_table
    from ..distributed import chunk_size, config_from_manifest, read_table, run_distributed

    if args.workers is not None and not 1 <= args.workers <= 64:
        raise CliError(f"--workers: expected 1 to 64 worker processes, found {args.workers}")
    if args.scheduler is not None and args.workers is not None:
        raise CliError("--workers, --scheduler: expected one of them, found both")
    if args.scheduler is not None and not args.scheduler.startswith(("tcp://", "tls://", "inproc://")):
        raise CliError(f"--scheduler: expected an address tcp://HOST:PORT, found {args.scheduler!r}")
    workers = args.workers or 2
    given = _given(args)
    if args.resume is not None:
        out = args.resume
        if "--out" in args.argv and args.out != out:
            raise CliError(f"--out: expected the folder of --resume ({out}) or none, found {args.out}")
        base = config_from_manifest(out)
        values = {}
        if given:
            fresh = _config_from_args(args)
            values = {_OPTIONS[o]: getattr(fresh, _OPTIONS[o]) for o in given}
        cfg = dataclasses.replace(base, **values)
    else:
        out = args.out
        if args.n is None:
            raise CliError("--n: expected the number of encounters (or --resume DIR), found none")
        cfg = _config_from_args(args)
        if "--chunk" not in given:
            cfg = dataclasses.replace(cfg, chunk=chunk_size(cfg.n, workers))
    if out.exists() and not out.is_dir():
        raise CliError(f"--out: expected a folder, found a file {out}")
    say(f"campaign on Dask: {cfg.n:,} encounters of {cfg.model} in chunks of {cfg.chunk:,}, methods "
        f"{', '.join(cfg.methods)}, surveillance {', '.join(cfg.surveillance)}")
    bar = ProgressBar("campaign", unit="encounter")
    clock = {"said": time.perf_counter()}

    def progress(done: int, total: int, rate: float) -> None:
        bar(done, total)
        now = time.perf_counter()
        if not sys.stderr.isatty() and (now - clock["said"] >= 30.0 or done == total):
            clock["said"] = now
            say(f"campaign: {done:,} of {total:,} encounters ({rate:,.0f} encounters/s)")

    try:
        res = run_distributed(cfg, out, workers=workers, scheduler=args.scheduler, resume=args.resume is not None,
                              progress=progress, say=say)
    except ImportError as exc:
        raise CliError(str(exc)) from None
    finally:
        if bar.bar is not None:
            bar.bar.close()
    cols = ["method", "surveillance", "encounter", "weight", "nmac", "nmac_unequipped", "lowc", "lowc_unequipped",
            "los", "los_unequipped", "effort_mps", "delay_s", "avoidance_entries"]
    summary = summarize_campaign(read_table(out, columns=cols), seed=cfg.seed)
    from ..plots import plot_running_risk
    from ..report import write_figure_atomic, write_text_atomic
    import matplotlib.pyplot as plt

    fig = plot_running_risk(res["running"].history)
    write_figure_atomic(fig, out / "running_risk.png")
    plt.close(fig)
    payload = {"config": dataclasses.asdict(cfg), "wall_s": res["wall_s"],
               "encounters_per_s": res["encounters_per_s"], "throughput": res["throughput"], "methods": summary,
               "running": res["running"].history}
    write_text_atomic(out / "summary.json", json.dumps(_nan_to_none(payload), indent=2, default=str, allow_nan=False))
    say(f"wrote {out / 'running_risk.png'} and {out / 'summary.json'}")
    if res["encounters_per_s"]:
        say(f"campaign: {res['encounters_per_s']:,.0f} encounters/s on Dask")
    if args.json:
        print_json([{k: r[k] for k in JSON_KEYS} for r in _nan_to_none(summary)])
        return
    print(summary_table(summary))


def _config_from_args(args):
    from ..campaign import CampaignConfig
    from ..core.errors import InputError

    methods = tuple(m.strip() for m in args.methods.split(",") if m.strip())
    survs = tuple(s.strip() for s in args.surveillance.split(",") if s.strip())
    extra = {} if args.accel_limit is None else {"accel_limit": args.accel_limit}
    try:
        return CampaignConfig(model=str(check_model(args.model)), n=args.n if args.n is not None else 1,
                              seed=args.seed, methods=methods, surveillance=survs, chunk=args.chunk,
                              nav_constant=args.N, weight=args.K, duration=float(args.duration), t_ca=float(args.tca),
                              prior=args.prior, **extra)
    except InputError as exc:
        name, _, rest = str(exc).partition(":")
        option = {"nav_constant": "N", "weight": "K", "t_ca": "tca"}.get(name, name.replace("_", "-"))
        raise CliError(f"--{option}:{rest}") from None


def _nan_to_none(obj):
    import math

    if isinstance(obj, float):
        return None if not math.isfinite(obj) else obj
    if isinstance(obj, dict):
        return {k: _nan_to_none(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_nan_to_none(v) for v in obj]
    return obj
