"""The paper's simulation Cases I-III (Tables 2-3 of Han & Bang 2004).

Positions are given in km in the paper and here in m; speeds are taken as
m/s (the paper gives no unit). Headings are counter-clockwise from the x
(east) axis, so the ownship's pi/2 is north. Table 3 prints the obstacle
heading of Case I as pi/2, but its start and target positions,
(-10, 10) km to (10, 10) km, mean heading 0 (east); heading 0 is used
(docs/paper-notes.md, note 4). In all three cases the aircraft are on collision courses
that meet at (0, 10) km. The paper gives no safety distance, so the
default R_P = 1000 m applies (:mod:`pncag.model.options`).
"""

from __future__ import annotations

import math

from ..core.errors import InputError
from ..model import Encounter
from .model import Scenario

__all__ = ["CASE_NAMES", "paper_case", "paper_cases"]

CASE_NAMES = ("I", "II", "III")

#: (ownship speed, obstacle start [m], obstacle speed, obstacle heading [rad])
_TABLES = {
    "I": (100.0, (-10_000.0, 10_000.0), 100.0, 0.0),
    "II": (150.0, (-4_700.0, 14_700.0), 100.0, -math.pi / 4),
    "III": (200.0, (0.0, 15_000.0), 100.0, -math.pi / 2),
}


def paper_case(name: str) -> Scenario:
    """Scenario for Case ``"I"``, ``"II"`` or ``"III"`` with default options."""
    if name not in _TABLES:
        raise InputError(f"case: expected one of {', '.join(CASE_NAMES)}, found {name!r}")
    speed, obstacle_position, obstacle_speed, obstacle_heading = _TABLES[name]
    encounter = Encounter.from_polar(
        ownship_position=(0.0, 0.0),
        ownship_speed=speed,
        ownship_heading=math.pi / 2,
        goal=(0.0, 20_000.0),
        obstacle_position=obstacle_position,
        obstacle_speed=obstacle_speed,
        obstacle_heading=obstacle_heading,
    )
    return Scenario(name=name, encounter=encounter)


def paper_cases() -> list[Scenario]:
    """Cases I, II and III."""
    return [paper_case(name) for name in CASE_NAMES]
