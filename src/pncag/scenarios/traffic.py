"""Traffic for the traffic engine (:mod:`pncag.sim.traffic`): generated at random, or read from a BlueSky
scenario file (``.scn``), and written as one.

:func:`generate_traffic` draws ``n`` aircraft in a square whose side follows from the density (aircraft
per 10,000 km^2, a 100 km square), one per cell of a jittered lattice so that no two start within two
safety radii of each other; each flies a random heading at a speed uniform in [200, 250] m/s, at one of
three flight levels 2,000 ft apart (FL300, FL320, FL340: a protected zone of +-1,000 ft ends exactly at
the next level 1,000 ft away, where rounding decides whether two aircraft conflict), to a destination 300
to 600 km ahead. Every
aircraft has its stream ``default_rng([seed, i])``: the draw depends on ``n``, the seed and the density
alone.

:func:`read_scn` takes the commands of a BlueSky scenario that the engine needs (see
:data:`SCN_COMMANDS`) and rejects any other with its line number. Positions are converted from latitude
and longitude to east-north metres about the first aircraft's creation point with pymap3d
(``geodetic2enu``; about the origin a :func:`write_scn` file names in its first line, so that it reads back
as the traffic it was written from), and BlueSky's calibrated airspeeds to true airspeeds in the ISA atmosphere.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.constants import FOOT, G0, KNOT, NAUTICAL_MILE, ZONE_RADIUS
from ..core.errors import InputError
from ..model.validate import check_count, check_positive, check_seed
from ..sim.traffic import MAX_AIRCRAFT, MAX_DT, MIN_DT, Traffic

__all__ = ["DEFAULT_DENSITY", "MIN_DENSITY", "default_density", "max_density", "SCN_COMMANDS", "ScnError", "ScnTraffic", "generate_traffic", "geometry_traffic", "read_scn", "write_scn"]

#: Aircraft per 10,000 km^2 by default, and the least a generated traffic takes
DEFAULT_DENSITY = 4.0
MIN_DENSITY = 0.01
FT, KT, NM = FOOT, KNOT, NAUTICAL_MILE
#: The flight levels of generated traffic [m]: FL300, FL320, FL340
LEVELS = (30000 * FT, 32000 * FT, 34000 * FT)
#: The comment of a written scenario that gives its east-north frame's origin
_ORIGIN_TAG = "# pncag east-north origin:"
#: The BlueSky commands :func:`read_scn` takes; any other is rejected with its line
SCN_COMMANDS = ("CRE", "DEST", "ADDWPT", "ASAS", "RESO", "ZONER", "ZONEDH", "DT", "HOLD", "OP")


def max_density(n: int, safety_radius: float = ZONE_RADIUS) -> float:
    """The largest density [aircraft per 10,000 km^2] at which :func:`generate_traffic` places ``n`` aircraft:
    a lattice of ``ceil(sqrt(n))`` cells a side, each at least four safety radii wide."""
    cells = int(math.ceil(math.sqrt(n)))
    return n * 1e10 / (cells * 4.0 * safety_radius) ** 2


def default_density(n: int, safety_radius: float = ZONE_RADIUS) -> float:
    """:data:`DEFAULT_DENSITY`, or less where ``n`` aircraft do not fit at it (a few aircraft: the lattice
    has more cells than aircraft)."""
    return min(DEFAULT_DENSITY, max_density(n, safety_radius))


def generate_traffic(n: int, seed: int, density: float | None = None, equipped: bool = True,
                     safety_radius: float = ZONE_RADIUS) -> Traffic:
    """``n`` aircraft at ``density`` per 10,000 km^2 (see the module docs); None: :func:`default_density`."""
    n = check_count("n", n)
    if not 2 <= n <= MAX_AIRCRAFT:
        raise InputError(f"n: expected 2 to {MAX_AIRCRAFT:,} aircraft, found {n:,}")
    seed = check_seed("seed", seed)
    if density is None:
        density = default_density(n, safety_radius)
    density = check_positive("density", density, "aircraft per 10,000 km^2 > 0")
    if density < MIN_DENSITY:
        raise InputError(f"density: expected at least {MIN_DENSITY:g} aircraft per 10,000 km^2 (a square of at most "
                         f"{math.sqrt(n / MIN_DENSITY) * 100:,.0f} km for {n} aircraft), found {density:g}")
    side = math.sqrt(n / density) * 100e3
    cells = int(math.ceil(math.sqrt(n)))
    size = side / cells
    if size < 4.0 * safety_radius * (1.0 - 1e-12):
        raise InputError(f"density: expected at most {max_density(n, safety_radius):.3g} aircraft per 10,000 km^2 for "
                         f"{n} aircraft (each must start clear of the others' protected zones), found {density:g}")
    pos = np.empty((n, 3))
    vel = np.empty((n, 3))
    dest = np.empty((n, 1, 3))
    for i in range(n):
        rng = np.random.default_rng([seed, i])
        cx, cy = i % cells, i // cells
        jx, jy = rng.uniform(-0.5, 0.5, 2) * (size - 2.0 * safety_radius)
        x = (cx + 0.5) * size + jx - side / 2
        y = (cy + 0.5) * size + jy - side / 2
        z = LEVELS[int(rng.integers(len(LEVELS)))]
        heading = rng.uniform(0.0, 2.0 * math.pi)
        speed = rng.uniform(200.0, 250.0)
        dist = rng.uniform(300e3, 600e3)
        u = np.array([math.cos(heading), math.sin(heading), 0.0])
        pos[i] = (x, y, z)
        vel[i] = speed * u
        dest[i, 0] = pos[i] + dist * u
    return Traffic(pos, vel, dest, np.ones(n, dtype=np.int64), 0.0, equipped,
                   [f"AC{i:05d}" for i in range(n)])


@dataclass(frozen=True)
class ScnTraffic:
    """A BlueSky scenario read by :func:`read_scn`: the traffic and the settings it gives.

    Attributes
    ----------
    traffic : Traffic
    reso : str or None
        The last ``RESO`` method (``PNCAG``, ``MVP`` or ``OFF``), or None; ``ASAS OFF`` gives ``OFF``.
    zone_radius, zone_height : float or None
        ``ZONER`` [NM -> m] and ``ZONEDH`` [ft -> m, the half-height], or None.
    dt : float or None
        ``DT`` [s].
    held : bool
        Whether the scenario ends on ``HOLD`` without a later ``OP`` (the engine runs it anyway: noted).
    origin : tuple
        The latitude and longitude [deg] of the east-north frame's origin.
    """

    traffic: Traffic
    reso: str | None
    zone_radius: float | None
    zone_height: float | None
    dt: float | None
    held: bool
    origin: tuple


class ScnError(InputError):
    """A line of a ``.scn`` file the engine cannot take: the file, the line and what was found."""


#: The bounds of a .scn file's values, in its units: (low, high, what)
_BOUNDS = {
    "time": (0.0, 864000.0, "a time of at most 240 h"),
    "lat": (-90.0, 90.0, "a latitude in [-90, 90] deg"),
    "lon": (-180.0, 180.0, "a longitude in [-180, 180] deg"),
    "hdg": (-360.0, 360.0, "a heading in [-360, 360] deg"),
    "alt": (-2000.0, 100000.0, "an altitude in [-2,000, 100,000] ft (FL1000)"),
    "spd": (1e-9, 1000.0, "a calibrated airspeed in (0, 1,000] kt"),
    "zoner": (1e-9, 100.0, "a radius in (0, 100] NM"),
    "zonedh": (1e-9, 10000.0, "a half-height in (0, 10,000] ft"),
}


def _value(token: str, kind: str) -> float:
    """A number of a .scn line within its bounds (:data:`_BOUNDS`), or a ValueError that says what was
    expected."""
    lo, hi, what = _BOUNDS[kind]
    try:
        x = float(token)
    except ValueError:
        raise ValueError(f"{what}, found {token!r}") from None
    if not (math.isfinite(x) and lo <= x <= hi):
        raise ValueError(f"{what}, found {token}")
    return x


def _time(stamp: str) -> float:
    """``HH:MM:SS.ss`` -> seconds."""
    parts = stamp.strip().split(":")
    if len(parts) != 3:
        raise ValueError(stamp)
    h, m, s = parts
    if not (h.strip().isdigit() and m.strip().isdigit() and int(m) < 60):
        raise ValueError(stamp)
    seconds = float(s)
    if not (math.isfinite(seconds) and 0.0 <= seconds < 60.0):
        raise ValueError(stamp)
    return _value(repr(int(h) * 3600.0 + int(m) * 60.0 + seconds), "time")


def _tas(cas_kt: float, alt_m: float) -> float:
    """True airspeed [m/s] of a calibrated airspeed [kt] at an altitude [m] (ISA, below 11 km and above:
    the tropopause's temperature), compressible flow."""
    T0, p0, rho0, a0 = 288.15, 101325.0, 1.225, 340.294
    if alt_m <= 11000.0:
        T = T0 - 0.0065 * alt_m
        p = p0 * (T / T0) ** 5.25588
    else:
        T = 216.65
        p = 22632.06 * math.exp(-G0 / (287.05287 * T) * (alt_m - 11000.0))
    rho = p / (287.05287 * T)
    cas = cas_kt * KT
    qc = p0 * ((1.0 + 0.2 * (cas / a0) ** 2) ** 3.5 - 1.0)
    mach = math.sqrt(5.0 * ((qc / p + 1.0) ** (2.0 / 7.0) - 1.0))
    return mach * math.sqrt(1.4 * 287.05287 * T) if rho > 0 else cas


def _alt(token: str) -> float:
    """A BlueSky altitude: ``FL300`` or feet -> metres."""
    t = token.strip().upper()
    if t.startswith("FL"):
        try:
            feet = float(t[2:]) * 100.0
        except ValueError:
            raise ValueError(f"{_BOUNDS['alt'][2]}, found {token!r}") from None
        return _value(repr(feet), "alt") * FT
    return _value(t, "alt") * FT


#: A standard geometry at traffic scale (:func:`geometry_traffic`): 10 times the paper's distances, 230 m/s,
#: flight level 200
GEOMETRY_SCALE, GEOMETRY_SPEED, GEOMETRY_ALTITUDE = 10.0, 230.0, 20000.0 * FOOT


def geometry_traffic(name: str) -> Traffic:
    """A standard multi-aircraft geometry (:mod:`pncag.scenarios.geometries`) as traffic: every aircraft at
    :data:`GEOMETRY_ALTITUDE` in level flight to its goal, at 10 times the paper's distances and 230 m/s,
    named after the geometry."""
    from .geometries import geometry

    sc = geometry(name, scale=GEOMETRY_SCALE, speed=GEOMETRY_SPEED)
    z = np.full((len(sc), 1), GEOMETRY_ALTITUDE)
    return Traffic(np.concatenate([sc.position, z], axis=1), np.concatenate([sc.velocity, 0 * z], axis=1),
                   np.concatenate([sc.goal, z], axis=1)[:, None], np.ones(len(sc), dtype=int), 0.0, True,
                   [f"{name.replace('-', '')[:4].upper()}{i}" for i in range(len(sc))])


def read_scn(path: str | Path) -> ScnTraffic:
    """Read a BlueSky scenario file (see the module docs); a :class:`ScnError` names the line at fault."""
    import pymap3d

    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise ScnError(f"{path}: expected a BlueSky scenario file, found no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ScnError(f"{path}: expected a readable UTF-8 scenario file, found: {exc}") from None
    aircraft: dict[str, dict] = {}
    order: list[str] = []
    reso = zone_r = zone_h = dt = None
    held = False
    origin = None

    def fail(lineno: int, line: str, expected: str) -> None:
        raise ScnError(f"{path}, line {lineno}: expected {expected}, found {line.strip()!r}")

    for lineno, raw in enumerate(text.splitlines(), start=1):
        if raw.startswith(_ORIGIN_TAG):  # written by write_scn: the frame of the traffic it came from
            try:
                origin = tuple(float(x) for x in raw[len(_ORIGIN_TAG):].split()[:2])
            except ValueError:
                fail(lineno, raw, f"'{_ORIGIN_TAG} LAT LON'")
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        if ">" not in line:
            fail(lineno, raw, "a timed command 'HH:MM:SS.ss>COMMAND ...'")
        stamp, _, cmd = line.partition(">")
        try:
            t = _time(stamp)
        except ValueError:
            fail(lineno, raw, "a time HH:MM:SS.ss before '>'")
        words = [w for w in cmd.replace(",", " ").split() if w]
        if not words:
            fail(lineno, raw, "a command after '>'")
        name, args = words[0].upper(), words[1:]
        if name not in SCN_COMMANDS:
            fail(lineno, raw, f"one of the commands {', '.join(SCN_COMMANDS)} (the traffic engine takes only these)")
        try:
            if name == "CRE":
                if len(args) < 7:
                    raise ValueError("CRE acid type lat lon hdg alt spd")
                acid = args[0].upper()
                if acid in aircraft:
                    fail(lineno, raw, f"a new callsign (aircraft {acid} is created twice)")
                lat, lon, hdg = _value(args[2], "lat"), _value(args[3], "lon"), _value(args[4], "hdg")
                alt, spd = _alt(args[5]), _value(args[6], "spd")
                if origin is None:
                    origin = (lat, lon)
                aircraft[acid] = dict(t=t, lat=lat, lon=lon, hdg=hdg, alt=alt, cas=spd, route=[])
                order.append(acid)
            elif name in ("DEST", "ADDWPT"):
                if len(args) < 3:
                    raise ValueError(f"{name} acid lat lon [alt]")
                acid = args[0].upper()
                if acid not in aircraft:
                    fail(lineno, raw, f"an aircraft created before ({acid} is not)")
                lat, lon = _value(args[1], "lat"), _value(args[2], "lon")
                alt = _alt(args[3]) if len(args) > 3 and args[3].strip() else None
                aircraft[acid]["route"].append((lat, lon, alt, name))
            elif name == "ASAS":
                if not args or args[0].upper() not in ("ON", "OFF"):
                    raise ValueError("ASAS ON or ASAS OFF")
                if args[0].upper() == "OFF":
                    reso = "OFF"
            elif name == "RESO":
                if not args or args[0].upper() not in ("PNCAG", "MVP", "OFF"):
                    raise ValueError("RESO PNCAG, RESO MVP or RESO OFF")
                reso = args[0].upper()
            elif name == "ZONER":
                zone_r = _value(args[0], "zoner") * NM
            elif name == "ZONEDH":
                zone_h = _value(args[0], "zonedh") * FT
            elif name == "DT":
                try:
                    dt = float(args[0])
                except ValueError:
                    raise ValueError(f"a step in [{MIN_DT:g}, {MAX_DT:g}] s, found {args[0]!r}") from None
                if not (math.isfinite(dt) and MIN_DT <= dt <= MAX_DT):
                    raise ValueError(f"a step in [{MIN_DT:g}, {MAX_DT:g}] s, found {args[0]}")
            elif name == "HOLD":
                held = True
            elif name == "OP":
                held = False
        except (ValueError, IndexError) as exc:
            fail(lineno, raw, f"{name} with valid arguments ({exc})")
    if not aircraft:
        raise ScnError(f"{path}: expected at least one CRE command, found none")
    lat0, lon0 = origin
    N = len(order)
    W = max(1, max(len(aircraft[a]["route"]) for a in order))
    pos = np.empty((N, 3))
    vel = np.empty((N, 3))
    wps = np.full((N, W, 3), np.nan)
    n_wp = np.ones(N, dtype=np.int64)
    created = np.empty(N)
    for i, acid in enumerate(order):
        a = aircraft[acid]
        e, nn, _ = pymap3d.geodetic2enu(a["lat"], a["lon"], 0.0, lat0, lon0, 0.0)
        pos[i] = (e, nn, a["alt"])
        tas = _tas(a["cas"], a["alt"])
        hdg = math.radians(a["hdg"])  # compass: clockwise from north
        vel[i] = (tas * math.sin(hdg), tas * math.cos(hdg), 0.0)
        created[i] = a["t"]
        route = a["route"]
        # DEST is the last point whatever the order of the lines; ADDWPT points come before it
        dests = [r for r in route if r[3] == "DEST"]
        points = [r for r in route if r[3] == "ADDWPT"] + dests[-1:]
        if not points:  # no route: straight on, 1,000 km
            wps[i, 0] = pos[i] + 1e6 * vel[i] / tas
            continue
        for k, (la, lo, al, _) in enumerate(points):
            e, nn, _ = pymap3d.geodetic2enu(la, lo, 0.0, lat0, lon0, 0.0)
            wps[i, k] = (e, nn, a["alt"] if al is None else al)
        n_wp[i] = len(points)
    return ScnTraffic(Traffic(pos, vel, wps, n_wp, created, True, list(order)), reso, zone_r, zone_h, dt, held,
                      (lat0, lon0))


def write_scn(traffic: Traffic, reso: str, origin=(52.0, 4.0), zone_radius: float | None = None,
              zone_height: float | None = None, dt: float | None = None) -> str:
    """The text of a BlueSky scenario that creates ``traffic`` (CRE at each aircraft's creation time, with
    its calibrated airspeed for the true one, DEST at its last waypoint and ADDWPT at the others), with
    ``ASAS ON`` and ``RESO reso``: the same traffic for BlueSky (:func:`read_scn` reads it back)."""
    import pymap3d

    lat0, lon0 = origin
    lines = [f"{_ORIGIN_TAG} {lat0:.9f} {lon0:.9f}", "00:00:00.00>ASAS ON", f"00:00:00.00>RESO {reso}"]
    if zone_radius is not None:
        lines.append(f"00:00:00.00>ZONER {zone_radius / NM:.4f}")
    if zone_height is not None:
        lines.append(f"00:00:00.00>ZONEDH {zone_height / FT:.2f}")
    if dt is not None:
        lines.append(f"00:00:00.00>DT {dt:g}")
    for i in range(len(traffic)):
        x, y, z = traffic.position[i]
        lat, lon, _ = pymap3d.enu2geodetic(x, y, 0.0, lat0, lon0, 0.0)
        vx, vy, _ = traffic.velocity[i]
        tas = math.hypot(vx, vy)
        hdg = math.degrees(math.atan2(vx, vy)) % 360.0
        cas = _cas_from_tas(tas, z)
        t = traffic.created[i]
        stamp = f"{int(t // 3600):02d}:{int(t % 3600 // 60):02d}:{t % 60:05.2f}"
        name = traffic.names[i]
        lines.append(f"{stamp}>CRE {name} B738 {lat:.6f} {lon:.6f} {hdg:.2f} {z / FT:.0f} {cas:.2f}")
        n = int(traffic.n_waypoints[i])
        for k in range(n):
            wx, wy, wz = traffic.waypoints[i, k]
            la, lo, _ = pymap3d.enu2geodetic(wx, wy, 0.0, lat0, lon0, 0.0)
            cmd = "DEST" if k == n - 1 else "ADDWPT"
            lines.append(f"{stamp}>{cmd} {name} {la:.6f} {lo:.6f} {wz / FT:.0f}")
    return "\n".join(lines) + "\n"


def _cas_from_tas(tas: float, alt_m: float) -> float:
    """The calibrated airspeed [kt] of a true airspeed [m/s] (the inverse of :func:`_tas`, by bisection)."""
    lo, hi = 1.0, 2000.0
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        if _tas(mid, alt_m) < tas:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)
