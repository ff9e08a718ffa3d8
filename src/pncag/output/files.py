"""Files written whole or not at all.

Every file is written to a temporary name in the same folder and then renamed over the target, so an
interrupted run never leaves a half-written file and earlier results stay intact; a folder is filled
beside its target and swapped in whole."""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path
from typing import Callable


def write_atomic(path: Path, write: Callable[[str], None]) -> None:
    """Have ``write(tmp)`` write a temporary file beside ``path``, then rename it over ``path``.

    An interrupted or failed write leaves ``path`` as it was and no
    temporary file behind.
    """
    path = Path(path)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix, dir=path.parent)
    except OSError as exc:  # name the file the user asked for, not the temporary one
        raise OSError(exc.errno, f"cannot write here: {exc.strerror}", str(path)) from None
    os.close(fd)
    try:
        write(tmp)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp creates 0600; give the file the usual permissions
        os.replace(tmp, path)
    except BaseException as exc:
        if os.path.exists(tmp):
            os.unlink(tmp)
        if isinstance(exc, OSError):
            raise OSError(exc.errno, f"cannot write: {exc.strerror or exc}", str(path)) from None
        raise


def write_folder_atomic(out_dir: Path, fill: Callable[[Path], None]) -> None:
    """Have ``fill(folder)`` write a set of files into a new folder beside ``out_dir``, then swap it in whole.

    Files already in ``out_dir`` that ``fill`` does not write are carried over. The old folder is renamed
    aside, the new one renamed into place and the old one removed, so an interrupted or failed run leaves
    ``out_dir`` exactly as it was (and no temporary folder behind), never a mix of old and new files.
    """
    out_dir = Path(out_dir)
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    try:
        staging = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.new-", dir=out_dir.parent))
    except OSError as exc:
        raise OSError(exc.errno, f"cannot write here: {exc.strerror}", str(out_dir)) from None
    try:
        fill(staging)
        if out_dir.exists():
            for old in out_dir.iterdir():
                if not (staging / old.name).exists():
                    (shutil.copytree if old.is_dir() else shutil.copy2)(old, staging / old.name)
            aside = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.old-", dir=out_dir.parent))
            os.replace(out_dir, aside / out_dir.name)
            os.replace(staging, out_dir)
            shutil.rmtree(aside, ignore_errors=True)
        else:
            os.replace(staging, out_dir)
        os.chmod(out_dir, 0o777 & ~_umask())  # mkdtemp creates 0700; give the folder the usual permissions
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_text_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically (:func:`write_atomic`)."""

    def write(tmp: str) -> None:
        with open(tmp, "w", encoding="utf-8", newline="") as fh:
            fh.write(text)

    write_atomic(path, write)


def write_figure_atomic(fig, path: Path, dpi: int = 110) -> None:
    """Save a matplotlib figure as PNG atomically (:func:`write_atomic`)."""
    write_atomic(path, lambda tmp: fig.savefig(tmp, dpi=dpi, format="png"))
