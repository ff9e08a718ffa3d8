"""``pncag campaign``: every method on the same encounter-model encounters, unequipped and equipped; the risk
ratio, the LoWC ratio, induced NMACs and the effort.

By default the campaign runs in chunks on a Dask ``LocalCluster`` (:mod:`pncag.experiments.campaign.runner`): DIR/chunks/ (one
Parquet file per chunk), DIR/manifest.json, resumable with ``--resume DIR``. ``--in-process`` flies it in
this process instead and writes DIR/results.parquet. Both write DIR/report.md, its figures and
DIR/summary.json."""

from __future__ import annotations

import sys
import time
from pathlib import Path

from ..model.validate import check_seed
from .common import CliError, ProgressBar, check_disk, check_output_folder, print_json, say
from .options import add_guidance, add_methods, methods_from
from .encounters import add_model_arguments, check_model

NAME = "campaign"
HELP = "risk ratio, LoWC ratio and induced risk of each method on an encounter model (on Dask); writes DIR/report.md"
#: encounters per chunk in process, where no option gives it
IN_PROCESS_CHUNK = 5000


def add_arguments(p) -> None:
    from ..experiments.campaign.runner import DEFAULT_CHUNK

    add_model_arguments(p, n_required=False)
    add_methods(p, "campaign")
    p.add_argument("--surveillance", default="perfect", metavar="KIND[,KIND]",
                   help="perfect, adsb or radar, or several comma-separated on the same encounters (default perfect)")
    p.add_argument("--out", type=Path, default=Path("out/campaign"), metavar="DIR", help="output folder (default out/campaign)")
    p.add_argument("--chunk", type=int, default=None,
                   help=f"encounters per chunk (default on Dask {DEFAULT_CHUNK:,}, fewer where that would leave a "
                        f"worker idle; in process {IN_PROCESS_CHUNK:,})")
    add_guidance(p, ("accel_limit", "nav_constant", "weight"),
                 defaults={"accel_limit": "0.25 g; its own trajectory's largest where larger"},
                 helps={"accel_limit": "the ownship's |a| limit [m/s^2]"})
    p.add_argument("--workers", type=int, default=None, metavar="K",
                   help="Dask worker processes of the local cluster (default one per core)")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="fly the chunks on a running Dask scheduler")
    p.add_argument("--resume", type=Path, metavar="DIR",
                   help="carry on the Dask campaign of DIR where it stopped (its manifest's parameters; any option "
                        "given must agree with them); on a finished campaign, write its report again")
    p.add_argument("--in-process", action="store_true",
                   help="fly in this process without Dask (DIR/results.parquet, not resumable)")
    p.add_argument("--json", action="store_true", help="print a JSON list, one object per method and surveillance")
    p.epilog = ("On Dask the progress bar counts encounters; in process it counts runs (one encounter flown by one "
                "method with one surveillance, or unequipped). Without a terminal, a line every 30 s.")


def run(args) -> None:
    if args.in_process and (args.workers is not None or args.scheduler is not None or args.resume is not None):
        given = [o for o, v in (("--workers", args.workers), ("--scheduler", args.scheduler),
                                ("--resume", args.resume)) if v is not None]
        raise CliError(f"--in-process: expected no Dask option with it, found {', '.join(given)}")
    if args.workers is not None and not 1 <= args.workers <= 64:
        raise CliError(f"--workers: expected 1 to 64 worker processes, found {args.workers}")
    if args.scheduler is not None and args.workers is not None:
        raise CliError("--workers, --scheduler: expected one of them, found both")
    if args.scheduler is not None:
        check_scheduler_address(args.scheduler)
    if args.resume is not None:
        cfg = _config_to_resume(args)
        out = args.resume
    else:
        if args.n is None:
            raise CliError("--n: expected the number of encounters (or --resume DIR), found none")
        check_seed("--seed", args.seed)
        cfg = _config_from_args(args)
        out = args.out
    check_output_folder(out, "--resume" if args.resume is not None else "--out")
    from ..experiments.campaign import disk_estimate

    check_disk(out, "--resume" if args.resume is not None else "--out", disk_estimate(cfg))
    from ..scenarios.encounter_model import read_model

    model = read_model(cfg.model)  # a malformed model is named before anything is flown
    explicit = args.workers is not None or args.scheduler is not None or args.resume is not None
    on_dask = not args.in_process and _dask_available()
    if not args.in_process and not on_dask:
        if explicit:
            raise CliError("campaign on Dask: expected the optional dask extra (pip install 'pncag[dask]'), found "
                           "it not installed; --in-process flies without it")
        say("campaign: the dask extra is not installed (pip install 'pncag[dask]'): flying in this process, "
            "without chunk files or --resume")
    if not on_dask:
        if (out / "manifest.json").exists():
            raise CliError(f"--out: expected a folder without a Dask campaign in it, found {out / 'manifest.json'} "
                           f"(pncag campaign --resume {out} carries it on)")
        _run_in_process(args, cfg, model, out)
    else:
        _run_dask(args, cfg, out)


def _dask_available() -> bool:
    from ..experiments.campaign.runner import dask_available

    return dask_available()


def _run_in_process(args, cfg, model, out: Path) -> None:
    from ..experiments.campaign import run_campaign, write_campaign

    say(f"campaign: {cfg.n} encounters of {cfg.model} in this process, methods {', '.join(cfg.methods)}, "
        f"surveillance {', '.join(cfg.surveillance)}")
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
    finally:
        if bar.bar is not None:
            bar.bar.close()
    paths, summary = write_campaign(campaign, out, command=_command(args))
    for path in paths:
        say(f"wrote {path}")
    tp = campaign.throughput["encounters_per_s"]
    say("throughput [encounters/s]: " + ", ".join(f"{k} {v}" for k, v in tp.items()))
    _print_summary(args, summary)


def check_scheduler_address(address: str) -> None:
    """``--scheduler``, checked by :func:`pncag.experiments.campaign.runner.check_scheduler_address`."""
    from ..core.errors import InputError
    from ..experiments.campaign.runner import check_scheduler_address as check

    try:
        check(address)
    except InputError as exc:
        raise CliError(f"--scheduler: {exc}") from None


def _command(args) -> str:
    return "pncag " + " ".join(args.argv)


def _print_summary(args, summary) -> None:
    from ..experiments.campaign import JSON_KEYS, summary_table
    from ..output import finite_or_none

    if args.json:
        print_json([{k: r[k] for k in JSON_KEYS} for r in finite_or_none(summary)])
        return
    print(summary_table(summary))


#: the command-line options of the campaign's parameters, and their configuration fields
_OPTIONS = {"--model": "model", "--n": "n", "--seed": "seed", "--methods": "methods", "--surveillance": "surveillance",
            "--chunk": "chunk", "--duration": "duration", "--tca": "t_ca", "--prior": "prior",
            "--empty-configuration": "empty", "--zero-bins": "zero_bins",
            "--accel-limit": "accel_limit", "--N": "nav_constant", "--K": "weight", "--method-file": "method_files"}


def _given(args) -> set[str]:
    """The parameter options written on the command line (not defaulted)."""
    return {opt for opt in _OPTIONS for tok in args.argv if tok == opt or tok.startswith(opt + "=")}


def _config_to_resume(args):
    """The manifest's configuration of ``--resume DIR``, with the options given (which must agree)."""
    import dataclasses

    from ..experiments.campaign.runner import config_from_manifest

    out = args.resume
    if "--out" in args.argv and args.out != out:
        raise CliError(f"--out: expected the folder of --resume ({out}) or none, found {args.out}")
    given = _given(args)
    base = config_from_manifest(out, model=str(check_model(args.model)) if "--model" in given else None)
    values = {}
    if given - {"--model"}:
        fresh = _config_from_args(args)
        values = {_OPTIONS[o]: getattr(fresh, _OPTIONS[o]) for o in given - {"--model"}}
    return dataclasses.replace(base, **values)


def _run_dask(args, cfg, out: Path) -> None:
    """The campaign on Dask (:mod:`pncag.experiments.campaign.runner`): chunk files, a manifest, resumable; then the report."""
    import dataclasses

    from ..experiments.campaign.runner import chunk_size, format_estimate, run_distributed, write_folder_report

    from ..experiments.campaign.runner import default_workers

    workers = args.workers or default_workers()
    resume = args.resume is not None
    if not resume:
        if (out / "results.parquet").exists():
            raise CliError(f"--out: expected a folder without a campaign in it, found {out / 'results.parquet'} "
                           f"(an in-process campaign's); give another folder")
        if "--chunk" not in _given(args):
            cfg = dataclasses.replace(cfg, chunk=chunk_size(cfg.n, workers))
    where = f"the scheduler {args.scheduler}" if args.scheduler else f"{workers} local workers"
    say(f"campaign on Dask ({where}): {cfg.n:,} encounters of {cfg.model} in chunks of {cfg.chunk:,}, methods "
        f"{', '.join(cfg.methods)}, surveillance {', '.join(cfg.surveillance)}")
    bar = ProgressBar("campaign", unit="encounter")
    clock = {"said": time.perf_counter()}

    def progress(done: int, total: int, rate: float, estimate: list) -> None:
        text = format_estimate(estimate)
        bar(done, total, text)
        now = time.perf_counter()
        if not sys.stderr.isatty() and (now - clock["said"] >= 30.0 or done == total):
            clock["said"] = now
            say(f"campaign: {done:,} of {total:,} encounters ({rate:,.0f} encounters/s); {text}")

    try:
        res = run_distributed(cfg, out, workers=workers, scheduler=args.scheduler, resume=resume,
                              progress=progress, say=say, command=_command(args))
    finally:
        if bar.bar is not None:
            bar.bar.close()
    if res["encounters_per_s"]:
        say(f"campaign: {res['encounters_flown']:,} encounters in {res['wall_s']:.1f} s, "
            f"{res['encounters_per_s']:,.0f} encounters/s on Dask")
    paths, summary = write_folder_report(out, cfg, res, command=_command(args))
    say(f"wrote {', '.join(str(p) for p in paths)} and {out / 'chunks'} ({len(res['manifest']['chunks'])} files)")
    _print_summary(args, summary)


def _config_from_args(args):
    from ..experiments.campaign import CampaignConfig
    from ..core.errors import InputError

    methods = tuple(m.name for m in methods_from(args, "campaign"))
    survs = tuple(s.strip() for s in args.surveillance.split(",") if s.strip())
    # the options not given keep CampaignConfig's defaults, written there once
    extra = {name: getattr(args, name) for name in ("accel_limit", "nav_constant", "weight")
             if getattr(args, name) is not None}
    try:
        return CampaignConfig(model=str(check_model(args.model)), n=args.n if args.n is not None else 1,
                              seed=args.seed, methods=methods, surveillance=survs,
                              chunk=IN_PROCESS_CHUNK if args.chunk is None else args.chunk,
                              duration=float(args.duration), t_ca=float(args.tca),
                              prior=args.prior, empty=args.empty, zero_bins=args.zero_bins,
                              method_files=tuple(str(Path(f).resolve()) for f in args.method_file or ()), **extra)
    except InputError as exc:
        name, _, rest = str(exc).partition(":")
        option = {"nav_constant": "N", "weight": "K", "t_ca": "tca", "empty": "empty-configuration"}.get(
            name, name.replace("_", "-"))
        raise CliError(f"--{option}:{rest}") from None
