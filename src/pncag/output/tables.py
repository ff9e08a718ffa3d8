"""Summary records of simulated encounters, their Markdown and CSV tables, and the machine they ran on.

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
from pathlib import Path

from .files import write_text_atomic


__all__ = ["JSON_KEYS", "finite_or_none", "format_markdown", "json_record", "machine_description", "summary_record", "write_tables"]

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
