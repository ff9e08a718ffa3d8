"""``pncag encounters``: sample an encounter model's encounters into a Parquet file."""

from __future__ import annotations

from pathlib import Path

from ..model.validate import check_seed
from ..scenarios.encounter_model import EMPTY_RULES, PRIORS, ZERO_BIN_RULES
from .common import CliError, ProgressBar, check_output_file, print_json, say

NAME = "encounters"
HELP = "sample encounters (both aircraft's 3-D trajectories) from an encounter model into FILE.parquet"

#: at most this many encounters in one file
MAX_ENCOUNTERS = 10_000_000


def add_model_arguments(p, n_required: bool = True) -> None:
    """The options of the model and its encounters, shared with ``pncag campaign``."""
    p.add_argument("--model", type=Path, metavar="PATH",
                   help="model file in MIT Lincoln Laboratory's format (default: the bundled cor_v1.txt)")
    p.add_argument("--n", type=int, required=n_required, help="encounters")
    p.add_argument("--seed", type=int, default=0, help="seed; encounter i draws from (seed, i) alone (default 0)")
    p.add_argument("--duration", type=int, default=90, metavar="S", help="seconds of flight (default 90)")
    p.add_argument("--tca", type=int, default=60, metavar="S", help="time of closest approach [s] (default 60)")
    p.add_argument("--prior", choices=PRIORS, default="zero",
                   help="Dirichlet prior of the sampling (default zero)")
    p.add_argument("--empty-configuration", choices=EMPTY_RULES, default="first-bin", dest="empty",
                   help="what a parent configuration with no counts gives: the first bin, as the reference's "
                        "select_random.m (default), or a uniform bin")
    p.add_argument("--zero-bins", choices=ZERO_BIN_RULES, default="zero",
                   help="a value in a bin whose edges straddle 0: exactly 0, as the reference's dediscretize.m "
                        "(default), or uniform within the bin")


def add_arguments(p) -> None:
    add_model_arguments(p)
    p.add_argument("--out", type=Path, required=True, metavar="FILE.parquet", help="output file")
    p.add_argument("--force", action="store_true", help="overwrite an existing --out file")
    p.add_argument("--json", action="store_true", help="print a JSON summary")


def file_size(n: int, duration: int) -> float:
    """About how many bytes the Parquet file of ``n`` encounters of ``duration`` s takes: both aircraft's
    positions and velocities as doubles at every second (they hardly compress), and the sampled variables."""
    return float(n) * (4 * 3 * 8 * (max(int(duration), 0) + 1) + 400)


def check_model(path):
    from ..scenarios.encounter_model import bundled_model

    model = bundled_model() if path is None else path
    if Path(model).is_dir():
        raise CliError(f"--model: expected an encounter model file, found a folder {model}")
    if Path(model).exists() and not Path(model).is_file():
        raise CliError(f"--model: expected an encounter model file, found {model}, which is not a regular file")
    if not Path(model).is_file():
        raise CliError(f"--model: expected an encounter model file, found no such file {model}")
    return model


def run(args) -> None:
    from ..scenarios.encounter_model import read_model
    from ..scenarios.model_encounters import write_encounters

    if isinstance(args.n, bool) or not 1 <= args.n <= MAX_ENCOUNTERS:
        raise CliError(f"--n: expected a number of encounters in [1, {MAX_ENCOUNTERS:,}], found {args.n}")
    check_seed("--seed", args.seed)
    check_output_file(args.out, "--out", ".parquet", args.force, size_bytes=file_size(args.n, args.duration))
    model = read_model(check_model(args.model))
    summary = write_encounters(model, args.n, args.seed, args.out, duration=args.duration, t_ca=args.tca,
                               prior=args.prior, empty=args.empty, zero_bins=args.zero_bins,
                               progress=ProgressBar("encounters"))
    summary.update(file=str(args.out), model=str(model.path), seed=args.seed)
    say(f"wrote {args.out}: {summary['encounters']} encounters, {summary['nmac_at_tca']} inside the NMAC cylinder "
        f"at the closest approach")
    if args.json:
        print_json(summary)
