"""BlueSky scenario files shipped with pncag, and the code that writes them.

* ``case_I.scn``, ``case_II.scn``, ``case_III.scn``: the paper's Cases I-III
  (Tables 2-3, :mod:`pncag.scenarios.cases`) placed on a local east-north
  plane around 52 N 4 E. Both aircraft are B744s at FL200, at true
  airspeeds of 100, 150 or 200 m/s (ownship) and 100 m/s (obstacle), given
  to ``CRE`` as the calibrated airspeeds that BlueSky's ISA model turns into
  those true airspeeds. The ownship (``OWN``) flies north to a waypoint at
  its goal, 20 km ahead; the obstacle (``OBS``) holds its heading and does
  not resolve (``RESOOFF OBS``), as in the paper. The protected zone is
  ``R_P = 1000 m`` (``ZONER 0.53996`` NM), looked ahead 120 s.
* ``head_on.scn``: two A320s at FL200 and 280 kt CAS, 40 NM apart, nose to
  nose; both resolve. Zone 3 NM.
* ``vertical_head_on.scn``: two A320s nose to nose 40 NM apart at FL200 and 20,300 ft, 280 kt CAS; zone
  5 NM by 1,000 ft. A climb or descent of about 1,100 ft clears the zone, a turn must move 5 NM sideways:
  the vertical resolution is the better one (``RESO PNCAG3D``).
* ``traffic_200.scn``: 200 aircraft at FL200 with random positions in a
  400 km square, random headings and speeds of 230-300 kt CAS (seed 200),
  each flying to a waypoint 150 km ahead; default zone (5 NM) and
  look-ahead (300 s); 10 minutes.

Run ``python -m pncag.integrations.bluesky_scenarios`` to write them again.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pymap3d

from ..scenarios.cases import CASE_NAMES, paper_case

__all__ = ["SCENARIO_DIR", "scenario_path", "paper_case_scn", "head_on_scn", "traffic_scn", "vertical_head_on_scn",
           "write_all"]

SCENARIO_DIR = Path(__file__).resolve().parent / "scenarios"
LAT0, LON0 = 52.0, 4.0
_KT = 0.514444
_FT = 0.3048


def scenario_path(name: str) -> Path:
    """Path of a shipped scenario (``case_I``, ``head_on``, ...)."""
    return SCENARIO_DIR / f"{name}.scn"


def _latlon(x: float, y: float) -> tuple[float, float]:
    """Latitude and longitude [deg] of the point ``x`` east, ``y`` north [m] of (LAT0, LON0), WGS-84 (pymap3d)."""
    lat, lon, _ = pymap3d.enu2geodetic(x, y, 0.0, LAT0, LON0, 0.0)
    return float(lat), float(lon)


def _cas_kt(tas: float, alt_ft: float) -> float:
    """CAS [kt] giving ``tas`` [m/s] at ``alt_ft`` in the ISA troposphere (BlueSky's model)."""
    h = alt_ft * _FT
    T = 288.15 - 0.0065 * h
    p = 101325.0 * (T / 288.15) ** 5.2558797
    rho = p / (287.05287 * T)
    rho0, p0 = 1.225, 101325.0
    qdyn = p * ((1.0 + rho * tas * tas / (7.0 * p)) ** 3.5 - 1.0)
    cas = math.sqrt(7.0 * p0 / rho0 * ((qdyn / p0 + 1.0) ** (2.0 / 7.0) - 1.0))
    return cas / _KT


def _compass(vx: float, vy: float) -> float:
    return math.degrees(math.atan2(vx, vy)) % 360.0


def paper_case_scn(name: str) -> str:
    """Scenario text of Case ``name``."""
    e = paper_case(name).encounter
    own_lat, own_lon = _latlon(*e.ownship_position)
    obs_lat, obs_lon = _latlon(*e.obstacle_position)
    goal_lat, goal_lon = _latlon(*e.goal)
    alt = 20000.0
    lines = [
        f"# pncag: paper Case {name} (Han & Bang 2004, Tables 2-3) on a plane around {LAT0} N {LON0} E",
        "# B744s at FL200; CRE speeds are the CAS that give the paper's true airspeeds",
        f"00:00:00.00>CRE OWN B744 {own_lat:.6f} {own_lon:.6f} {_compass(*e.ownship_velocity):.3f} FL200 "
        f"{_cas_kt(math.hypot(*e.ownship_velocity), alt):.2f}",
        f"00:00:00.00>CRE OBS B744 {obs_lat:.6f} {obs_lon:.6f} {_compass(*e.obstacle_velocity):.3f} FL200 "
        f"{_cas_kt(math.hypot(*e.obstacle_velocity), alt):.2f}",
        f"00:00:00.00>ADDWPT OWN {goal_lat:.6f} {goal_lon:.6f} FL200",
        "00:00:00.00>LNAV OWN ON",
        "00:00:00.00>RESOOFF OBS",
        "00:00:00.00>ZONER 0.53996",
        "00:00:00.00>DTLOOK 120",
        "00:05:00.00>QUIT",
    ]
    return "\n".join(lines) + "\n"


def head_on_scn() -> str:
    """Scenario text of the head-on encounter."""
    lat2 = LAT0 + 40.0 / 60.0
    return "\n".join([
        "# pncag: head-on, two A320s at FL200 and 280 kt CAS, 40 NM apart; both resolve",
        f"00:00:00.00>CRE AC1 A320 {LAT0:.6f} {LON0:.6f} 0 FL200 280",
        f"00:00:00.00>CRE AC2 A320 {lat2:.6f} {LON0:.6f} 180 FL200 280",
        "00:00:00.00>ZONER 3",
        "00:00:00.00>DTLOOK 300",
        "00:06:00.00>QUIT",
    ]) + "\n"


def vertical_head_on_scn() -> str:
    """Scenario text of the head-on where a vertical resolution is the better one."""
    lat2 = LAT0 + 40.0 / 60.0
    return "\n".join([
        "# pncag: head-on, two A320s 300 ft apart at FL200 and 280 kt CAS, 40 NM apart; both resolve.",
        "# The zone is 5 NM wide and 1,000 ft high: a climb or descent of about 1,100 ft clears it, a turn",
        "# must move 5 NM sideways",
        f"00:00:00.00>CRE AC1 A320 {LAT0:.6f} {LON0:.6f} 0 FL200 280",
        f"00:00:00.00>CRE AC2 A320 {lat2:.6f} {LON0:.6f} 180 20300 280",
        "00:00:00.00>ZONER 5",
        "00:00:00.00>ZONEDH 1000",
        "00:00:00.00>DTLOOK 300",
        "00:06:00.00>QUIT",
    ]) + "\n"


def traffic_scn(n: int = 200, seed: int = 200, minutes: int = 10) -> str:
    """Scenario text of ``n`` random aircraft at one flight level.

    The square grows with ``sqrt(n)`` (400 km for 200 aircraft), so the
    traffic density is the same for every ``n``.
    """
    rng = np.random.default_rng(seed)
    half = 200_000.0 * math.sqrt(n / 200.0)
    lines = [f"# pncag: {n} aircraft at FL200, random positions in a {2 * half / 1000:.0f} km square, "
             f"headings and 230-300 kt CAS (seed {seed})"]
    for k in range(n):
        x, y = rng.uniform(-half, half, 2)
        hdg = rng.uniform(0.0, 360.0)
        cas = rng.uniform(230.0, 300.0)
        typ = "A320" if rng.random() < 0.5 else "B744"
        lat, lon = _latlon(x, y)
        wlat, wlon = _latlon(x + 150_000.0 * math.sin(math.radians(hdg)), y + 150_000.0 * math.cos(math.radians(hdg)))
        acid = f"T{k:03d}"
        lines.append(f"00:00:00.00>CRE {acid} {typ} {lat:.6f} {lon:.6f} {hdg:.2f} FL200 {cas:.1f}")
        lines.append(f"00:00:00.00>ADDWPT {acid} {wlat:.6f} {wlon:.6f} FL200")
        lines.append(f"00:00:00.00>LNAV {acid} ON")
    lines.append(f"00:{minutes:02d}:00.00>QUIT")
    return "\n".join(lines) + "\n"


def write_all(folder: Path = SCENARIO_DIR) -> list[Path]:
    """Write every shipped scenario into ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    texts = {f"case_{n}": paper_case_scn(n) for n in CASE_NAMES}
    texts["head_on"] = head_on_scn()
    texts["vertical_head_on"] = vertical_head_on_scn()
    texts["traffic_200"] = traffic_scn()
    paths = []
    for name, text in texts.items():
        path = folder / f"{name}.scn"
        path.write_text(text)
        paths.append(path)
    return paths


if __name__ == "__main__":  # pragma: no cover
    for p in write_all():
        print(p)
