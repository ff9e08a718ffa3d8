"""Recorded aircraft tracks (ADS-B) and encounters against them.

:func:`read_tracks` reads any table with the OpenSky / ``traffic`` column
names: ``timestamp``, ``icao24``, ``latitude``, ``longitude`` (degrees) are
required; ``flight_id`` and ``callsign`` are used when present. CSV, Parquet
and JSON records (optionally gzipped) are read with pandas. Positions are
converted to a local east-north-up frame (WGS-84, :func:`pymap3d.geodetic2enu`)
centred on the mean position of each track (or on a given origin), on the
ellipsoid surface: the model is horizontal, so altitude is not used.

The file is checked before use, and every problem is reported with the
file, the row (data rows counted from 1, in file order) and the column:

* a missing required column, or an empty table;
* an empty or non-finite value, a timestamp that does not parse, a
  latitude outside [-90, 90] or a longitude outside [-180, 180];
* within one aircraft's track (``flight_id``, else ``icao24``), a timestamp
  that repeats or goes backwards (the file must be sorted in time);
* a gap between reports longer than ``max_gap_s`` (default 60 s); with
  ``split_at_gaps=True`` the track is split there instead;
* a report that implies more than :data:`MAX_HOP_SPEED` (10 km/s) from the
  previous one. Hops above 1,000 m/s, which real exports hold (a few km
  within a second), are kept and counted in ``notes``.

:func:`recorded_encounters` places an ownship on a collision course with a
recorded track: it flies straight at constant speed through the point where
the recorded aircraft is at a chosen time, so that without avoidance they
would meet there. The intruder replays the track
(:class:`pncag.model.intruders.RecordedIntruders`), so its velocity is not
constant: this tests PNCAG's constant-velocity assumption.
"""

from __future__ import annotations

import math
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd

from ..core.errors import InputError
from ..model.encounter import MAX_SPEED
from ..model.intruders import RecordedIntruders
from ..model.validate import check_count, check_memory_need
from ..model.options import DEFAULT_SAFETY_RADIUS

__all__ = [
    "DEFAULT_MAX_GAP_S",
    "EPOCH_UNITS",
    "MAX_HOP_SPEED",
    "MAX_PER_TRACK",
    "REQUIRED_COLUMNS",
    "RecordedEncounters",
    "Track",
    "TrackFileError",
    "TrackSource",
    "bundled_tracks_path",
    "check_per_track",
    "read_tracks",
    "recorded_encounters",
]

REQUIRED_COLUMNS = ("timestamp", "icao24", "latitude", "longitude")
DEFAULT_MAX_GAP_S = 60.0
#: Units of numeric (epoch) timestamps, by the name ``time_unit`` takes.
EPOCH_UNITS = {"s": "seconds", "ms": "milliseconds", "us": "microseconds", "ns": "nanoseconds"}
#: Most recorded encounters drawn per track. Each is flown by the NumPy policy loop once per method, and
#: the start times are drawn along one track, so many more draws repeat the same stretches of it.
MAX_PER_TRACK = 1000
#: Fastest apparent speed between two reports of one aircraft that is kept [m/s]: ten times
#: :data:`~pncag.model.encounter.MAX_SPEED`. Real exports hold jumps of a few km within a second, which are
#: kept and counted in the notes; beyond this, the report is refused as a wrong digit or another aircraft's.
MAX_HOP_SPEED = 10.0 * MAX_SPEED


def check_per_track(name: str, value) -> int:
    """``value`` as an int, or an InputError naming ``name`` unless it is a whole number in [1, MAX_PER_TRACK]."""
    return check_count(name, value, maximum=MAX_PER_TRACK, why="each is flown by the NumPy loop once per method, "
                       "and more draws repeat the same stretches of a track")


class TrackFileError(InputError):
    """A track file that cannot be used; the message names the file, row and column."""


@dataclass(frozen=True)
class Track:
    """One aircraft's track in the local frame.

    Attributes
    ----------
    name : str
        ``flight_id`` (or ``icao24``), with ``#k`` appended for the k-th
        piece after a split at a gap.
    callsign : str
    start : pandas.Timestamp
        Time of the first report.
    t : ndarray, shape (n,)
        Seconds since ``start``, strictly increasing.
    position : ndarray, shape (n, 2)
        East and north [m] in the track's local frame.
    """

    name: str
    callsign: str
    start: pd.Timestamp
    t: np.ndarray
    position: np.ndarray

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0])


def bundled_tracks_path() -> Path:
    """The fixture shipped with the package: air tankers over California, September 2020 (see its README)."""
    return Path(__file__).resolve().parent.parent / "data" / "calfire_tankers.csv"


def _check_reading(max_gap_s, time_unit) -> None:
    """An InputError naming the option unless :func:`read_tracks` can read with these."""
    if time_unit is not None and time_unit not in EPOCH_UNITS:
        raise InputError(f"time_unit: expected one of {', '.join(EPOCH_UNITS)}, found {time_unit!r}")
    if not (isinstance(max_gap_s, (int, float)) and math.isfinite(max_gap_s) and max_gap_s > 0):
        raise InputError(f"max_gap_s: expected a time > 0 s, found {max_gap_s!r}")


@dataclass(frozen=True)
class TrackSource:
    """A recorded set's source: a track file, how it is read (:func:`read_tracks`) and how many encounters are
    drawn from each of its tracks (:func:`recorded_encounters`), checked here once.

    Attributes
    ----------
    path : Path or None
        The track file; None for the bundled fixture (:func:`bundled_tracks_path`).
    per_track : int
        Encounters drawn per track, in [1, :data:`MAX_PER_TRACK`] (default 8).
    split_at_gaps, max_gap_s, time_unit
        As :func:`read_tracks` takes them.
    """

    path: Path | None = None
    per_track: int = 8
    split_at_gaps: bool = False
    max_gap_s: float = DEFAULT_MAX_GAP_S
    time_unit: str | None = None

    def __post_init__(self) -> None:
        if self.path is not None:
            object.__setattr__(self, "path", Path(self.path))
        object.__setattr__(self, "per_track", check_per_track("per_track", self.per_track))
        _check_reading(self.max_gap_s, self.time_unit)

    @property
    def file(self) -> Path:
        """The file read: ``path``, or the bundled fixture."""
        return bundled_tracks_path() if self.path is None else self.path

    def read(self, notes: Callable[[str], None] | None = None) -> list[Track]:
        """The file's tracks (:func:`read_tracks`)."""
        return read_tracks(self.file, max_gap_s=self.max_gap_s, split_at_gaps=self.split_at_gaps,
                           time_unit=self.time_unit, notes=notes)


def _read_table(path: Path) -> pd.DataFrame:
    name = path.name.lower()
    for suffix in (".gz", ".bz2", ".xz", ".zst"):
        if name.endswith(suffix):
            name = name[: -len(suffix)]
    try:
        if name.endswith(".csv"):
            return pd.read_csv(path, dtype={"icao24": str, "flight_id": str, "callsign": str})
        if name.endswith(".parquet"):
            return pd.read_parquet(path)
        if name.endswith(".json") or name.endswith(".jsonl"):
            return pd.read_json(path, dtype={"icao24": str}, lines=name.endswith(".jsonl"))
    except FileNotFoundError:
        raise TrackFileError(f"{path}: no such file") from None
    except (ValueError, OSError, UnicodeDecodeError, EOFError, zlib.error, pd.errors.ParserError) as exc:
        # a cut-off compressed file ends in EOFError, a corrupted one in zlib.error
        reason = f"{type(exc).__name__}: {exc}" if isinstance(exc, (EOFError, zlib.error)) else str(exc)
        raise TrackFileError(f"{path}: cannot be read as a table ({reason or 'truncated'})") from None
    raise TrackFileError(f"{path}: expected a .csv, .parquet, .json or .jsonl file (optionally .gz), found {path.name!r}")


def _cell(value) -> str:
    """A cell's value as the user wrote it (a NumPy scalar as a plain number), quoted if it is text."""
    return repr(value.item() if isinstance(value, np.generic) else value)


def _fail(path: Path, row: int, column: str, expected: str, found, quote: bool = True) -> TrackFileError:
    """The error for one cell; ``found`` is the cell's value (quoted), or with ``quote=False`` a description."""
    found = _cell(found) if quote else found
    return TrackFileError(f"{path}: row {row + 1}, column {column!r}: expected {expected}, found {found}")


def read_tracks(
    path,
    *,
    max_gap_s: float = DEFAULT_MAX_GAP_S,
    split_at_gaps: bool = False,
    min_reports: int = 2,
    origin: tuple[float, float] | None = None,
    time_unit: str | None = None,
    notes: Callable[[str], None] | None = None,
) -> list[Track]:
    """Read and check a track file (see the module docs); one :class:`Track` per aircraft (or piece).

    Parameters
    ----------
    path : str or Path
    max_gap_s : float
        Longest allowed time between consecutive reports of one aircraft [s].
    split_at_gaps : bool
        Split a track at longer gaps instead of rejecting the file; pieces
        with fewer than ``min_reports`` reports are dropped.
    origin : (latitude, longitude), optional
        Origin of one local frame for all tracks [deg]; default a frame per
        track, centred on its mean position.
    time_unit : {"s", "ms", "us", "ns"}, optional
        Unit of numeric (epoch) timestamps; by default it is told from their
        magnitude (epoch seconds of this century are about 1e9, milliseconds
        1e12, microseconds 1e15, nanoseconds 1e18). Text timestamps may mix
        time-zone offsets: all are converted to UTC.
    notes : callable, optional
        Receives one line for what the reader did that the user should know:
        the time unit it chose, and how many reports it put back in time order.

    Notes
    -----
    Exports grouped by flight or callsign rather than sorted by time are
    common: each aircraft's reports are sorted by time before any check. Two
    reports of one aircraft at the same time are rejected (a duplicate, or a
    contradiction where the positions differ).
    """
    import pymap3d

    path = Path(path)
    _check_reading(max_gap_s, time_unit)
    if not path.is_file():
        raise TrackFileError(f"{path}: no such file")
    df = _read_table(path)
    missing = [c for c in REQUIRED_COLUMNS if c not in df.columns]
    if missing:
        raise TrackFileError(
            f"{path}: column {missing[0]!r} is missing: expected the columns {', '.join(REQUIRED_COLUMNS)}, "
            f"found {', '.join(map(str, df.columns)) or 'none'}"
        )
    if len(df) == 0:
        raise TrackFileError(f"{path}: expected at least {min_reports} position reports, found an empty table")
    df = df.reset_index(drop=True)
    for col in REQUIRED_COLUMNS:
        empty = df[col].isna().to_numpy()
        if empty.any():
            raise _fail(path, int(np.argmax(empty)), col, "a value", "an empty cell", quote=False)
    raw = df["timestamp"]
    if pd.api.types.is_numeric_dtype(raw):
        unit = time_unit or _epoch_unit(raw.to_numpy(dtype=float))
        stamps = pd.to_datetime(raw, unit=unit, errors="coerce", utc=True)
        if notes is not None:
            notes(f"{path}: numeric timestamps read as epoch {EPOCH_UNITS[unit]}")
    else:
        # utc=True: a file may mix time-zone offsets (and naive times are taken as UTC)
        stamps = pd.to_datetime(raw, errors="coerce", utc=True, format="mixed")
    bad = stamps.isna().to_numpy()
    if bad.any():
        i = int(np.argmax(bad))
        raise _fail(path, i, "timestamp", "a date and time", df["timestamp"].iloc[i])
    # a date outside 1970-2100 is a unit read wrongly (epoch milliseconds taken as seconds)
    low, high = pd.Timestamp("1970-01-01", tz="UTC"), pd.Timestamp("2100-01-01", tz="UTC")
    bad = ((stamps < low) | (stamps >= high)).to_numpy()
    if bad.any():
        i = int(np.argmax(bad))
        unit = f", read as epoch {EPOCH_UNITS[unit]} (--time-unit)" if pd.api.types.is_numeric_dtype(raw) else ""
        raise _fail(path, i, "timestamp", f"a date from 1970 to 2100{unit}",
                    f"{_cell(df['timestamp'].iloc[i])}, which is {stamps.iloc[i]}", quote=False)
    for col, lo, hi in (("latitude", -90.0, 90.0), ("longitude", -180.0, 180.0)):
        values = pd.to_numeric(df[col], errors="coerce").to_numpy(dtype=float)
        bad = ~(np.isfinite(values) & (values >= lo) & (values <= hi))
        if bad.any():
            i = int(np.argmax(bad))
            raise _fail(path, i, col, f"degrees in [{lo:g}, {hi:g}]", df[col].iloc[i])
    lat = df["latitude"].to_numpy(dtype=float)
    lon = df["longitude"].to_numpy(dtype=float)
    key = df["flight_id"].astype(str) if "flight_id" in df.columns else df["icao24"].astype(str)
    seconds = (stamps - stamps.min()).dt.total_seconds().to_numpy()

    tracks: list[Track] = []
    reordered = 0
    jumps = []
    for name, rows in df.groupby(key, sort=False).indices.items():
        rows = np.sort(rows)
        order = np.argsort(seconds[rows], kind="stable")  # each aircraft's reports in time order
        reordered += int(np.sum(order != np.arange(len(rows))))
        rows = rows[order]
        ts = seconds[rows]
        step = np.diff(ts)
        if np.any(step <= 0):
            j = int(np.argmax(step <= 0))
            same = lat[rows[j]] == lat[rows[j + 1]] and lon[rows[j]] == lon[rows[j + 1]]
            what = "a duplicate of" if same else "a contradiction of (another position at the same time)"
            raise _fail(
                path, int(rows[j + 1]), "timestamp",
                f"one report per time along the track of {name}",
                f"{stamps.iloc[rows[j + 1]]}, {what} row {int(rows[j]) + 1}", quote=False,
            )
        breaks = np.flatnonzero(step > max_gap_s)
        if breaks.size and not split_at_gaps:
            j = int(breaks[0])
            raise _fail(
                path, int(rows[j + 1]), "timestamp",
                f"at most {max_gap_s:g} s after the previous report of {name} (or split the tracks at gaps: "
                "split_at_gaps=True, pncag compare --split-at-gaps)",
                f"a gap of {step[j]:g} s", quote=False,
            )
        pieces = np.split(rows, breaks + 1)
        callsign = str(df["callsign"].iloc[rows[0]]).strip() if "callsign" in df.columns else str(name)
        lat0, lon0 = origin if origin is not None else (float(lat[rows].mean()), float(lon[rows].mean()))
        east, north, _ = pymap3d.geodetic2enu(lat[rows], lon[rows], np.zeros(len(rows)), lat0, lon0, 0.0)
        # a report no aircraft could reach from the previous one: ADS-B exports hold some (positions that
        # jump by a few km within a second, next to plausible ones), so they are counted and said; ten times
        # as fast is a wrong digit or another aircraft's reports, and is refused
        hop = np.hypot(np.diff(east), np.diff(north)) / step
        hop[breaks] = 0.0
        if np.any(hop > MAX_HOP_SPEED):
            j = int(np.argmax(hop > MAX_HOP_SPEED))
            raise _fail(
                path, int(rows[j + 1]), "latitude",
                f"a position within {MAX_HOP_SPEED:g} m/s of the previous report of {name} (row {int(rows[j]) + 1})",
                f"{hop[j]:.0f} m/s over {step[j]:g} s", quote=False,
            )
        fast = np.flatnonzero(hop > MAX_SPEED)
        if fast.size:
            jumps.append((int(fast.size), str(name), int(rows[fast[0] + 1]), float(hop[fast[0]])))
        local = dict(zip(rows, np.stack([east, north], axis=1)))
        for k, piece in enumerate(pieces):
            if len(piece) < min_reports:
                continue
            label = str(name) if len(pieces) == 1 else f"{name}#{k}"
            tracks.append(
                Track(
                    name=label,
                    callsign=callsign,
                    start=stamps.iloc[piece[0]],
                    t=seconds[piece] - seconds[piece[0]],
                    position=np.array([local[i] for i in piece]),
                )
            )
    if not tracks:
        raise TrackFileError(f"{path}: expected at least one track of {min_reports} or more reports, found none")
    if jumps and notes is not None:
        count, name, row, speed = jumps[0]
        notes(f"{path}: {sum(j[0] for j in jumps)} reports in {len(jumps)} tracks imply more than {MAX_SPEED:g} m/s "
              f"from the previous report (the first: row {row + 1}, {speed:.0f} m/s, track {name}); kept, as "
              "recorded")
    if reordered and notes is not None:
        notes(f"{path}: put {reordered} reports back in time order within their aircraft's track")
    return tracks


def _epoch_unit(values: np.ndarray) -> str:
    """The unit of epoch timestamps from their magnitude (this century: about 1e9 s, 1e12 ms, 1e15 us, 1e18 ns)."""
    m = float(np.nanmedian(np.abs(values))) if values.size else 0.0
    for unit, low in (("ns", 1e17), ("us", 1e14), ("ms", 1e11), ("s", 0.0)):
        if m >= low:
            return unit
    return "s"


@dataclass(frozen=True)
class RecordedEncounters:
    """Ownships on collision courses with recorded tracks.

    ``ownship_position``, ``ownship_velocity`` and ``goal`` are (M, 2);
    ``intruders`` replays the tracks on the simulation clock; ``track`` names
    each encounter's recorded aircraft and ``t_collision`` [s] is when the
    unmitigated ownship would reach the recorded aircraft's position.
    """

    ownship_position: np.ndarray
    ownship_velocity: np.ndarray
    goal: np.ndarray
    intruders: RecordedIntruders
    track: list[str]
    t_collision: np.ndarray
    intruder_speed: np.ndarray

    def __len__(self) -> int:
        return len(self.goal)


def recorded_encounters(
    tracks: list[Track],
    rng: np.random.Generator,
    per_track: int = 8,
    *,
    lead_time: float = 90.0,
    ownship_speed: tuple[float, float] = (60.0, 150.0),
    safety_radius: float = DEFAULT_SAFETY_RADIUS,
    min_angle: float = math.radians(20.0),
) -> RecordedEncounters:
    """Draw ``per_track`` collision-course encounters against each usable track.

    For each draw a collision time ``t_c`` is chosen uniformly in the track
    such that the track covers ``[t_c - lead_time, t_c + 30 s]``; the
    ownship's speed is uniform in ``ownship_speed`` [m/s] and its heading
    differs from the recorded aircraft's course at ``t_c`` by an angle
    uniform in ``[min_angle, pi]`` (either side). It starts ``lead_time``
    seconds before the collision point, on that line, with its goal as far
    beyond it. Draws starting within ``2 R_P`` of the intruder are drawn
    again. Tracks shorter than ``lead_time + 30 s`` are skipped.
    """
    if not isinstance(rng, np.random.Generator):
        raise TypeError(f"rng: expected a numpy.random.Generator, found {type(rng).__name__}")
    per_track = check_per_track("per_track", per_track)
    # a Python loop per encounter: refuse what would not fit (or finish) before starting it
    check_memory_need(f"{per_track} recorded encounters per track of {len(tracks)} tracks",
                      per_track * len(tracks) * 2000, "ask for fewer encounters per track")
    tail = 30.0
    usable = [tr for tr in tracks if tr.duration >= lead_time + tail]
    if not usable:
        longest = max((tr.duration for tr in tracks), default=0.0)
        raise InputError(f"tracks: expected at least one track of {lead_time + tail:g} s or more ({lead_time:g} s "
                         f"before the encounter and {tail:g} s after), found none among {len(tracks)} tracks "
                         f"(the longest lasts {longest:g} s)")
    starts, vels, goals, replays, names, t_cs, speeds = [], [], [], [], [], [], []
    for tr in usable:
        single = RecordedIntruders([(tr.t, tr.position)])
        for _ in range(per_track):
            for _attempt in range(100):
                t_c = rng.uniform(tr.t[0] + lead_time, tr.t[-1] - tail)
                speed = rng.uniform(*ownship_speed)
                angle = rng.uniform(min_angle, math.pi) * (1.0 if rng.random() < 0.5 else -1.0)
                p_c, v_c = single.state(t_c)
                course = math.atan2(v_c[0, 1], v_c[0, 0]) + angle
                v_own = speed * np.array([math.cos(course), math.sin(course)])
                start = p_c[0] - v_own * lead_time
                p0, _ = single.state(t_c - lead_time)
                if np.hypot(*(p0[0] - start)) >= 2.0 * safety_radius:
                    break
            else:  # pragma: no cover - needs a track that never separates
                raise InputError(f"track {tr.name}: no collision course starting 2 R_P apart in 100 draws")
            t0 = t_c - lead_time
            starts.append(start)
            vels.append(v_own)
            goals.append(p_c[0] + v_own * lead_time)
            replays.append((tr.t - t0, tr.position))
            names.append(tr.name)
            t_cs.append(lead_time)
            speeds.append(float(np.hypot(*v_c[0])))
    return RecordedEncounters(
        ownship_position=np.array(starts),
        ownship_velocity=np.array(vels),
        goal=np.array(goals),
        intruders=RecordedIntruders(replays),
        track=names,
        t_collision=np.array(t_cs),
        intruder_speed=np.array(speeds),
    )
