"""Input files for the bad-input table: a valid one of each kind, and edits of it."""

from __future__ import annotations

#: A valid scenario (``pncag simulate``), by table: TOML literals.
SCENARIO = {
    "": {"name": '"bad"'},
    "ownship": {"position": "[0.0, 0.0]", "speed": "150.0", "heading_deg": "90.0", "goal": "[0.0, 20000.0]"},
    "obstacles": {"position": "[-4700.0, 14700.0]", "speed": "100.0", "heading_deg": "-45.0"},
}


def scenario(top=None, ownship=None, obstacle=None, drop=(), obstacles=1, extra="", **tables) -> str:
    """The valid scenario with keys replaced or added (``top``, ``ownship``, ``obstacle``, other ``tables``),
    keys dropped (``"ownship.speed"``; ``"ownship"`` drops the table), ``obstacles`` copies of the obstacle
    and ``extra`` text at the end."""
    def block(d, prefix):
        return "".join(f"{k} = {v}\n" for k, v in d.items() if f"{prefix}{k}" not in drop)

    parts = [block({**SCENARIO[""], **(top or {})}, "")]
    if "ownship" not in drop:
        parts.append("[ownship]\n" + block({**SCENARIO["ownship"], **(ownship or {})}, "ownship."))
    for _ in range(obstacles):
        parts.append("[[obstacles]]\n" + block({**SCENARIO["obstacles"], **(obstacle or {})}, "obstacles."))
    for name, d in tables.items():
        parts.append(f"[{name}]\n" + block(d, f"{name}."))
    return "\n".join(parts) + extra


TRACK_HEADER = "timestamp,icao24,latitude,longitude"
#: Two aircraft, a report every 10 s for 10 minutes, about 14 m/s diagonally.
TRACK_ROWS = [
    f"2020-09-09 22:{k // 6:02d}:{(k % 6) * 10:02d},a{a}0000,{lat0 + 0.001 * k:.4f},{lon0 + 0.001 * k:.4f}"
    for a, (lat0, lon0) in enumerate([(37.0, -119.5), (37.2, -119.2)])
    for k in range(60)
]


def tracks(rows=None, header=TRACK_HEADER) -> str:
    """A track file (CSV) of ``rows`` (default the valid ones) under ``header``."""
    return header + "\n" + "\n".join(TRACK_ROWS if rows is None else rows) + "\n"


def track_cell(row: int, column: int, value: str) -> str:
    """The valid track file with one cell replaced (row and column from 0, data rows only)."""
    rows = list(TRACK_ROWS)
    cells = rows[row].split(",")
    cells[column] = value
    rows[row] = ",".join(cells)
    return tracks(rows)


def one_aircraft(stamp) -> str:
    """One aircraft's 60 reports, 10 s apart, with the timestamps ``stamp(k)``."""
    return tracks([f"{stamp(k)},a00000,{37 + 0.001 * k:.4f},{-119.5 + 0.001 * k:.4f}" for k in range(60)])


AC1 = "00:00:00.00>CRE AC1 A320 52.0 4.0 0 FL200 280"
AC2 = "00:00:00.00>CRE AC2 A320 52.666667 4.0 180 FL200 280"
QUIT = "00:06:00.00>QUIT"


def scn(*lines) -> str:
    """A BlueSky scenario of ``lines``."""
    return "\n".join(lines) + "\n"


def second_aircraft(old: str, new: str) -> str:
    """The valid two-aircraft scenario with ``old`` replaced by ``new`` in the second ``CRE``."""
    assert old in AC2
    return scn(AC1, AC2.replace(old, new), QUIT)


#: A valid DAIDALUS file: a head-on at 10,000 ft, 250 kt each, 6 NM apart, two states each.
DAA = """# head-on
NAME, lat, lon, alt, trk, gs, vs, time
[none], [deg], [deg], [ft], [deg], [knot], [fpm], [s]
own, 37.0, -76.0, 10000, 90, 250, 0, 0
intr, 37.0, -75.875, 10200, 270, 250, -500, 0
own, 37.0, -75.9566, 10000, 90, 250, 0, 30
intr, 37.0, -75.9184, 9950, 270, 250, -500, 30
"""
