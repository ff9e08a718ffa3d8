"""Summary records of simulated encounters and the files they are written to.

Every file is written to a temporary name in the same folder and then
renamed over the target, so an interrupted run never leaves a half-written
file and earlier results stay intact.
"""

from __future__ import annotations

import csv
import io
import math
import os
import platform
import shutil
import tempfile
from pathlib import Path
from typing import Callable


__all__ = ["JSON_KEYS", "finite_or_none", "machine_description", "summary_record", "json_record", "format_markdown", "write_atomic", "write_text_atomic", "write_figure_atomic", "write_folder_atomic", "write_tables"]

#: Keys of the JSON object for one encounter (``reproduce --json``, ``simulate --json``).
JSON_KEYS = (
    "case",
    "N",
    "K",
    "min_separation_m",
    "t_min_separation_s",
    "avoidance_time_s",
    "max_accel_mps2",
    "arrival_time_s",
    "min_horizontal_separation_m",
    "vertical_separation_at_min_m",
    "los",
    "nmac",
)

_TABLE_COLUMNS = (
    ("case", "case", "{}"),
    ("N", "N", "{:.4f}"),
    ("K", "K", "{:g}"),
    ("min_separation_m", "min sep [m]", "{:.4f}"),
    ("min_separation_ratio", "min sep / R_P", "{:.6f}"),
    ("t_min_separation_s", "t(min sep) [s]", "{:.2f}"),
    ("avoidance_time_s", "avoidance [s]", "{:.1f}"),
    ("max_avoidance_accel_mps2", "max \\|a\\| avoid [m/s^2]", "{:.3f}"),
    ("max_accel_mps2", "max \\|a\\| [m/s^2]", "{:.3f}"),
    ("accel_integral_mps", "int \\|a\\| dt [m/s]", "{:.2f}"),
    ("max_cross_track_m", "max cross-track [m]", "{:.0f}"),
    ("arrival_time_s", "arrival [s]", "{:.2f}"),
    ("final_speed_mps", "final speed [m/s]", "{:.2f}"),
)
#: Further columns of a 3-D run
_TABLE_COLUMNS_3D = (
    ("min_horizontal_separation_m", "min horizontal sep [m]", "{:.2f}"),
    ("vertical_separation_at_min_m", "vertical sep then [m]", "{:.2f}"),
    ("los", "LoS", "{}"),
    ("nmac", "NMAC", "{}"),
)


def finite_or_none(x):
    """``x``, or None where it is None or a non-finite float (JSON has no NaN); in dicts, lists and tuples,
    every such value."""
    if isinstance(x, dict):
        return {k: finite_or_none(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [finite_or_none(v) for v in x]
    return None if x is None or (isinstance(x, float) and not math.isfinite(x)) else x


def summary_record(case: str, result, i: int = 0, weight: float | None = None) -> dict:
    """Encounter ``i`` of a :class:`~pncag.sim.result.SimulationResult` as a flat dict: :data:`JSON_KEYS`
    first, then extras. ``weight`` is K where N came from the cost (19)."""
    rec = result.record(i)
    R_P = rec["safety_radius_m"]
    t = result.trajectories.t if result.trajectories is not None else None
    return {
        "case": case,
        "N": rec["nav_constant"],
        "K": weight,
        "min_separation_m": rec["min_separation_m"],
        "t_min_separation_s": rec["t_min_separation_s"],
        "avoidance_time_s": rec["avoidance_time_s"],
        "max_accel_mps2": rec["max_accel_mps2"],
        "arrival_time_s": rec["arrival_time_s"],
        # in 2-D the separation is horizontal; in 3-D the volumes are cylinders (pncag.metrics)
        "min_horizontal_separation_m": rec.get("min_horizontal_separation_m", rec["min_separation_m"]),
        "vertical_separation_at_min_m": rec.get("vertical_separation_at_min_m", 0.0),
        "los": bool(result.los[i]),
        "nmac": bool(result.nmac[i]),
        "min_separation_ratio": rec["min_separation_m"] / R_P,
        "safety_radius_m": R_P,
        "max_avoidance_accel_mps2": rec["max_avoidance_accel_mps2"],
        "accel_integral_mps": rec["accel_integral_mps"],
        "max_cross_track_m": rec["max_cross_track_m"],
        "final_speed_mps": rec["final_speed_mps"],
        "arrived": rec["arrived"],
        "avoidance_entries": rec["avoidance_entries"],
        "avoidance_exits": rec["avoidance_exits"],
        "gain_fallbacks": rec["gain_fallbacks"],
        "dt_s": float(t[1] - t[0]) if t is not None and len(t) > 1 else None,
        "dimensions": result.dimensions,
    }


def json_record(record: dict) -> dict:
    """Only the :data:`JSON_KEYS` of a record, with non-finite numbers as null."""
    return {k: finite_or_none(record[k]) for k in JSON_KEYS}


def format_markdown(records: list[dict]) -> str:
    """A Markdown table of the records' main columns."""
    columns = _TABLE_COLUMNS + (_TABLE_COLUMNS_3D if any(r.get("dimensions") == 3 for r in records) else ())
    head = "| " + " | ".join(title for _, title, _ in columns) + " |"
    rule = "|" + "|".join("---" for _ in columns) + "|"
    rows = []
    for rec in records:
        cells = []
        for key, _, fmt in columns:
            value = rec.get(key)
            cells.append("-" if value is None else fmt.format(value))
        rows.append("| " + " | ".join(cells) + " |")
    return "\n".join([head, rule, *rows]) + "\n"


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


def write_tables(records: list[dict], out_dir: Path) -> list[Path]:
    """Write ``results.csv`` (every field) and ``results.md`` (main columns)."""
    out_dir = Path(out_dir)
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(records[0].keys()), lineterminator="\n")
    writer.writeheader()
    for rec in records:
        writer.writerow({k: ("" if v is None else v) for k, v in rec.items()})
    csv_path, md_path = out_dir / "results.csv", out_dir / "results.md"
    write_text_atomic(csv_path, buf.getvalue())
    write_text_atomic(md_path, format_markdown(records))
    return [csv_path, md_path]


def machine_description() -> str:
    """CPU model, logical CPUs and Python version."""
    model = platform.processor() or "unknown CPU"
    try:
        with open("/proc/cpuinfo", encoding="ascii", errors="replace") as fh:
            for line in fh:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return f"{model}, {os.cpu_count()} logical CPUs, Python {platform.python_version()}"
