"""NASA DAIDALUS encounter files (``.daa``), read as encounters.

The format, as DAIDALUS writes and reads it:

* lines starting with ``#`` are comments, and blank lines are skipped;
* the first other line names the columns, e.g. ``NAME, lat, lon, alt, trk, gs, vs, time``, or with
  ``vx, vy, vz`` in place of ``trk, gs, vs`` (and ``sx, sy, sz``, local Cartesian positions, in place of
  ``lat, lon, alt``);
* the next gives their units in brackets: ``[deg]``, ``[ft]``, ``[knot]``, ``[fpm]``, ``[s]``, ``[nmi]``,
  ``[m]``, ``[m/s]``, ``[none]`` or ``unitless``;
* then one line per aircraft per time. The first aircraft named is the ownship.

Columns are separated by commas or by whitespace. Further columns (``heading``, ``airspeed``, ``alerter``,
uncertainty columns such as ``s_EW_std``) are ignored. A malformed file is refused with its line number and
column (:class:`DaaFileError`).

:func:`read_daa` converts every state to SI units in a local east-north-up frame centred on the ownship's
first position (``pymap3d.geodetic2enu`` for east and north; the altitude as z; ``trk`` is clockwise from
north). :func:`daa_encounters` turns a
file into one encounter per intruder: the ownship starts from its first state with its goal on its initial
course, at the distance its recorded track covers; the intruder follows its recorded positions,
interpolated (:class:`pncag.model.intruders.RecordedIntruders`), or, with a single state, flies on at its
recorded velocity. An intruder whose first state comes after the ownship's exists only from then
(:class:`pncag.model.intruders.AppearingIntruders`): before it, no method sees it and no separation is
scored; after its last state it flies on at its last velocity.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.errors import InputError
from ..model.encounter import MAX_SPEED
from ..model.intruders import AppearingIntruders, ConstantVelocityIntruders, RecordedIntruders

__all__ = ["DaaFileError", "DaaTrack", "DaaEncounters", "UNITS", "daa_encounters", "read_daa"]

#: Unit name (lower case) -> factor to SI (m, m/s, s, rad stay degrees: angles are converted apart)
UNITS = {
    "deg": 1.0, "rad": math.degrees(1.0),
    "ft": 0.3048, "m": 1.0, "nmi": 1852.0, "nm": 1852.0, "km": 1000.0,
    "knot": 1852.0 / 3600.0, "knots": 1852.0 / 3600.0, "kn": 1852.0 / 3600.0, "kts": 1852.0 / 3600.0,
    "fpm": 0.3048 / 60.0, "ft/min": 0.3048 / 60.0, "m/s": 1.0, "mps": 1.0,
    "s": 1.0, "sec": 1.0, "min": 60.0, "h": 3600.0, "hr": 3600.0,
    "none": 1.0, "unitless": 1.0, "unspecified": 1.0,
}
_KIND = {
    "lat": "angle", "lon": "angle", "trk": "angle",
    "alt": "length", "sx": "length", "sy": "length", "sz": "length",
    "gs": "speed", "vs": "speed", "vx": "speed", "vy": "speed", "vz": "speed",
    "time": "time",
}
_OF_KIND = {
    "angle": ("deg", "rad"),
    "length": ("ft", "m", "nmi", "nm", "km"),
    "speed": ("knot", "knots", "kn", "kts", "fpm", "ft/min", "m/s", "mps"),
    "time": ("s", "sec", "min", "h", "hr"),
}


#: The bounds of a state's values after conversion to SI: (low, high, what)
_BOUNDS = {
    "sx": (-1e7, 1e7, "a position within 10,000 km"),
    "sy": (-1e7, 1e7, "a position within 10,000 km"),
    "sz": (-1000.0, 30000.0, "an altitude in [-1,000, 30,000] m"),
    "alt": (-1000.0, 30000.0, "an altitude in [-1,000, 30,000] m"),
    "time": (-1e9, 1e9, "a time within 1e9 s"),
}
#: The longest span of a file's states [s], and the longest aircraft name
MAX_SPAN = 86400.0
MAX_NAME = 64


class DaaFileError(InputError):
    """A ``.daa`` file that cannot be used; the message names the file, the line and the column."""


@dataclass(frozen=True)
class DaaTrack:
    """One aircraft's states in the local frame, SI units.

    Attributes
    ----------
    name : str
    t : ndarray, shape (n,)
        Seconds since the file's first time, strictly increasing.
    position, velocity : ndarray, shape (n, 3)
        East, north, up [m] and [m/s].
    """

    name: str
    t: np.ndarray
    position: np.ndarray
    velocity: np.ndarray


@dataclass(frozen=True)
class DaaEncounters:
    """A ``.daa`` file as encounters of its ownship with each intruder (arrays of shape (M, 3))."""

    ownship: DaaTrack
    intruders: list[DaaTrack]
    ownship_position: np.ndarray
    ownship_velocity: np.ndarray
    goal: np.ndarray
    intruder_model: RecordedIntruders | ConstantVelocityIntruders

    def __len__(self) -> int:
        return len(self.intruders)


def _split(line: str) -> list[str]:
    return [c for c in re.split(r"[,\s]+", line.strip()) if c]


def read_daa(path) -> tuple[DaaTrack, list[DaaTrack]]:
    """The ownship's track and the intruders' tracks of a ``.daa`` file (see the module docs)."""
    import pymap3d

    path = Path(path)
    if not path.is_file():
        raise DaaFileError(f"{path}: expected a DAIDALUS encounter file (.daa), found no such file")
    try:
        text = path.read_bytes().decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise DaaFileError(f"{path}: expected text, found an invalid byte at offset {exc.start}") from None
    lines = [(n, raw) for n, raw in enumerate(text.splitlines(), start=1)
             if raw.strip() and not raw.lstrip().startswith("#")]
    if len(lines) < 3:
        raise DaaFileError(f"{path}: expected a header line, a units line and states, found {len(lines)} "
                           "lines besides comments")
    (n_head, head), (n_units, units_line) = lines[0], lines[1]
    columns = [c.lower() for c in _split(head)]
    where = {c: i for i, c in enumerate(columns)}
    if "name" not in where:
        raise DaaFileError(f"{path}: line {n_head}: expected a header with a NAME column, found {head.strip()!r}")
    geodetic = all(c in where for c in ("lat", "lon", "alt"))
    cartesian = all(c in where for c in ("sx", "sy", "sz"))
    polar = all(c in where for c in ("trk", "gs", "vs"))
    vector = all(c in where for c in ("vx", "vy", "vz"))
    for ok, want in ((geodetic or cartesian, "lat, lon, alt (or sx, sy, sz)"),
                     (polar or vector, "trk, gs, vs (or vx, vy, vz)"), ("time" in where, "time")):
        if not ok:
            raise DaaFileError(f"{path}: line {n_head}: expected the columns {want}, found {', '.join(columns)}")
    units = [u.strip("[]").lower() for u in _split(units_line)]
    if len(units) != len(columns):
        raise DaaFileError(f"{path}: line {n_units}: expected {len(columns)} units, one per column of line "
                           f"{n_head}, found {len(units)}")
    pos_cols = ("lat", "lon", "alt") if geodetic else ("sx", "sy", "sz")
    vel_cols = ("trk", "gs", "vs") if polar else ("vx", "vy", "vz")
    used = (*pos_cols, *vel_cols, "time")
    factor = {}
    for c in used:
        unit = units[where[c]]
        allowed = _OF_KIND[_KIND[c]]
        if unit not in allowed:
            raise DaaFileError(f"{path}: line {n_units}, column {c!r}: expected a unit among "
                               f"{', '.join(f'[{u}]' for u in allowed)}, found [{unit}]")
        factor[c] = UNITS[unit]

    rows: dict[str, list] = {}
    for n, raw in lines[2:]:
        cells = _split(raw)
        if len(cells) < len(columns):
            raise DaaFileError(f"{path}: line {n}: expected {len(columns)} columns ({', '.join(columns)}), found "
                               f"{len(cells)}")
        values = {}
        for c in used:
            cell = cells[where[c]]
            try:
                x = float(cell)
            except ValueError:
                raise DaaFileError(f"{path}: line {n}, column {c!r}: expected a number, found {cell!r}") from None
            if not math.isfinite(x):
                raise DaaFileError(f"{path}: line {n}, column {c!r}: expected a finite number, found {cell!r}")
            values[c] = x * factor[c]
        if geodetic and not -90.0 <= values["lat"] <= 90.0:
            raise DaaFileError(f"{path}: line {n}, column 'lat': expected degrees in [-90, 90], found "
                               f"{cells[where['lat']]!r}")
        if geodetic and not -180.0 <= values["lon"] <= 360.0:
            raise DaaFileError(f"{path}: line {n}, column 'lon': expected degrees in [-180, 360], found "
                               f"{cells[where['lon']]!r}")
        if polar and values["gs"] < 0.0:
            raise DaaFileError(f"{path}: line {n}, column 'gs': expected a ground speed >= 0, found "
                               f"{cells[where['gs']]!r}")
        for c, (lo, hi, what) in _BOUNDS.items():
            if c in values and not lo <= values[c] <= hi:
                raise DaaFileError(f"{path}: line {n}, column {c!r}: expected {what}, found {cells[where[c]]!r}")
        name = cells[where["name"]]
        if not (len(name) <= MAX_NAME and name.isprintable() and "/" not in name and "\\" not in name):
            raise DaaFileError(f"{path}: line {n}, column 'name': expected a name of at most {MAX_NAME} printable "
                               f"characters without '/' (it names the output files), found {name[:40]!r}"
                               + (f" ({len(name)} characters)" if len(name) > MAX_NAME else ""))
        rows.setdefault(name, []).append((n, values))

    names = list(rows)
    if len(names) < 2:
        raise DaaFileError(f"{path}: expected an ownship and at least one intruder (two names), found "
                           f"{len(names)}: {', '.join(names)}")
    t0 = min(v["time"] for states in rows.values() for _, v in states)
    t1 = max(v["time"] for states in rows.values() for _, v in states)
    if t1 - t0 > MAX_SPAN:
        raise DaaFileError(f"{path}: column 'time': expected the states within {MAX_SPAN:,.0f} s of each other, found "
                           f"{t1 - t0:g} s between the first and the last")
    first = rows[names[0]][0][1]
    tracks = []
    for name in names:
        states = rows[name]
        t = np.array([v["time"] for _, v in states]) - t0
        if np.any(np.diff(t) <= 0.0):
            k = int(np.argmax(np.diff(t) <= 0.0)) + 1
            raise DaaFileError(f"{path}: line {states[k][0]}, column 'time': expected times increasing along "
                               f"{name}'s states, found {states[k][1]['time']:g} s after {states[k - 1][1]['time']:g} s")
        if geodetic:
            lat = np.array([v["lat"] for _, v in states])
            lon = np.array([v["lon"] for _, v in states])
            alt = np.array([v["alt"] for _, v in states])
            # horizontal: east and north on the ellipsoid's tangent plane at the ownship's first position;
            # vertical: the altitude itself, so that a vertical separation is the altitude difference the
            # field measures (the tangent plane's "up" drops by d^2 / 2R: 10 m at 11 km)
            e, nn, _ = pymap3d.geodetic2enu(lat, lon, np.zeros_like(alt), first["lat"], first["lon"], 0.0)
            position = np.column_stack([e, nn, alt])
        else:
            position = np.array([[v["sx"], v["sy"], v["sz"]] for _, v in states])
        if polar:
            trk = np.radians([v["trk"] for _, v in states])
            gs = np.array([v["gs"] for _, v in states])
            velocity = np.column_stack([gs * np.sin(trk), gs * np.cos(trk), [v["vs"] for _, v in states]])
        else:
            velocity = np.array([[v["vx"], v["vy"], v["vz"]] for _, v in states])
        speed = np.linalg.norm(velocity, axis=1)
        if np.any(speed > MAX_SPEED):
            k = int(np.argmax(speed > MAX_SPEED))
            raise DaaFileError(f"{path}: line {states[k][0]}: expected a speed of at most {MAX_SPEED:g} m/s, "
                               f"found {speed[k]:g} m/s")
        tracks.append(DaaTrack(name=name, t=t, position=position, velocity=velocity))
    return tracks[0], tracks[1:]


def daa_encounters(path) -> DaaEncounters:
    """A ``.daa`` file as one encounter per intruder (see the module docs)."""
    own, intruders = read_daa(path)
    if len(own.t) < 2:
        raise DaaFileError(f"{path}: expected at least 2 states of the ownship {own.name} (its recorded track sets "
                           f"the distance to its goal), found 1")
    if np.linalg.norm(own.velocity[0]) == 0.0:
        raise DaaFileError(f"{path}: expected a moving ownship, found {own.name} at zero speed in its first state")
    covered = float(np.sum(np.linalg.norm(np.diff(own.position, axis=0), axis=1)))
    if covered <= 0.0:
        raise DaaFileError(f"{path}: expected the ownship {own.name} to move along its recorded track, found it "
                           "at one place")
    M = len(intruders)
    course = own.velocity[0] / np.linalg.norm(own.velocity[0])
    p0 = np.tile(own.position[0], (M, 1))
    v0 = np.tile(own.velocity[0], (M, 1))
    goal = p0 + covered * course
    # the intruders' clock starts at the ownship's first state
    start = own.t[0]
    if all(len(tr.t) >= 2 for tr in intruders):
        model = RecordedIntruders([(tr.t - start, tr.position) for tr in intruders])
    elif all(len(tr.t) == 1 for tr in intruders):
        model = ConstantVelocityIntruders(
            np.array([tr.position[0] - tr.velocity[0] * (tr.t[0] - start) for tr in intruders]),
            np.array([tr.velocity[0] for tr in intruders]))
    else:
        one = next(tr for tr in intruders if len(tr.t) == 1)
        raise DaaFileError(f"{path}: expected every intruder with one state or every one with several, found "
                           f"{one.name} with one among others with several")
    first = np.array([tr.t[0] - start for tr in intruders])
    if np.any(first > 0.0):  # an aircraft that appears after the start exists only from its first state
        model = AppearingIntruders(model, first)
    return DaaEncounters(ownship=own, intruders=intruders, ownship_position=p0, ownship_velocity=v0, goal=goal,
                         intruder_model=model)
