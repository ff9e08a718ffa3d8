"""What every command shares: the error it raises, number parsing, option checks, progress, JSON."""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import sys
from pathlib import Path

from tqdm import tqdm

from ..core.errors import InputError
from ..model.validate import check_positive, check_seed

__all__ = ["CliError", "ProgressBar", "check_common", "check_disk", "check_output_file", "check_output_folder", "finite",
           "finite_or_inf", "print_json", "say"]


class CliError(InputError):
    """A bad option: printed as ``pncag: error: ...``, exit code 2."""


def finite_or_inf(text: str) -> float:
    """argparse type: a finite float, or ``inf`` (no limit)."""
    if text.strip().lower() in ("inf", "+inf", "infinity"):
        return math.inf
    return finite(text)


def finite(text: str) -> float:
    """argparse type: a finite float."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, found {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, found {text!r}")
    return value


def check_common(args) -> None:
    """The options several commands share, checked by the rules of the models they feed."""
    if getattr(args, "dt", None) is not None:
        check_positive("--dt", args.dt, "a time step > 0 s")
    if getattr(args, "seed", None) is not None:
        check_seed("--seed", args.seed)


def check_output_file(path: Path, option: str, suffix: str | None, force: bool, size_bytes: float = 0.0) -> None:
    """An output file named by ``option``, checked before anything runs: a name ending ``suffix`` (any
    where None), not a
    folder nor a device, new unless ``force``, in an existing folder that can be written, with room for
    about ``size_bytes`` (an estimate) on its disk. The file itself is written atomically later."""
    if str(path) in ("", "."):
        raise CliError(f"{option}: expected a file name, found an empty name")
    if suffix is not None and path.suffix.lower() != suffix:
        raise CliError(f"{option}: expected a file name ending in {suffix}, found {path}")
    if path.is_dir():
        raise CliError(f"{option}: expected a file, found a folder {path}")
    if path.exists() and not path.is_file():
        raise CliError(f"{option}: expected a regular file, found {path}, which is not one (a device?)")
    if path.exists() and not force:
        raise CliError(f"{option}: {path} exists; expected a new file, or --force to overwrite it")
    folder = path.parent
    if not folder.is_dir():
        raise CliError(f"{option}: expected an existing folder for {path}, found no folder {folder}")
    if not os.access(folder, os.W_OK):
        raise CliError(f"{option}: expected a folder that can be written, found {folder} read-only")
    check_disk(folder, option, size_bytes)


def check_disk(folder: Path, option: str, size_bytes: float) -> None:
    """Room for about ``size_bytes`` on the disk of ``folder`` (or of the nearest folder above it that
    exists), or a CliError naming ``option``."""
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent
    if size_bytes > 0:
        free = shutil.disk_usage(folder).free
        if size_bytes > 0.9 * free:
            raise CliError(f"{option}: expected room for about {size_bytes / 1e9:,.1f} GB on the disk of {folder}, "
                           f"found {free / 1e9:,.1f} GB free")


def check_output_folder(path: Path, option: str) -> None:
    """An output folder named by ``option``, checked before anything runs: a name (not empty), not a file,
    and, where it or the nearest folder above it exists, one that can be written."""
    if str(path) in ("", "."):
        raise CliError(f"{option}: expected a folder name, found {str(path)!r} (name a folder, such as out/run)")
    if path.exists() and not path.is_dir():
        raise CliError(f"{option}: expected a folder, found a file {path}")
    above = path
    while not above.exists() and above != above.parent:
        above = above.parent
    if above.exists() and (not above.is_dir() or not os.access(above, os.W_OK | os.X_OK)):
        raise CliError(f"{option}: expected a folder that can be written, found {above} "
                       + ("read-only" if above.is_dir() else "not a folder"))


def say(message: str) -> None:
    """One progress line on standard error."""
    print(message, file=sys.stderr, flush=True)


def print_json(obj) -> None:
    """The JSON of ``obj`` on standard output, flushed here: a full disk or a closed pipe is named now, not
    when the interpreter exits."""
    try:
        sys.stdout.write(json.dumps(obj, indent=2, allow_nan=False) + "\n")
        sys.stdout.flush()
    except OSError as exc:
        raise CliError(f"--json: expected to write the JSON to standard output, found {exc.strerror or exc}") from None


class ProgressBar:
    """A tqdm progress bar on standard error for ``progress(done, total)`` callbacks; quiet unless standard error
    is a terminal (logs and pipes get the command's own progress lines instead)."""

    def __init__(self, label: str, unit: str = "encounter"):
        self.label = label
        self.unit = unit
        self.bar = None

    def __call__(self, done: int, total: int, postfix: str | None = None) -> None:
        if self.bar is None:
            self.bar = tqdm(total=total, desc=self.label, unit=self.unit, file=sys.stderr,
                            disable=not sys.stderr.isatty(), dynamic_ncols=True)
        if postfix:
            self.bar.set_postfix_str(postfix, refresh=False)
        self.bar.update(done - self.bar.n)
        if done >= total:
            self.bar.close()
