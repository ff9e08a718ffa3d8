"""The paper's simulation Cases I-III (Tables 2-3 of Han & Bang 2004).

Positions are given in km in the paper and here in m; speeds are taken as
m/s (the paper gives no unit). Headings are counter-clockwise from the x
(east) axis, so the ownship's pi/2 is north. Table 3 prints the obstacle
heading of Case I as pi/2, but its start and target positions,
(-10, 10) km to (10, 10) km, mean heading 0 (east); heading 0 is used
(docs/paper-notes.md, note 4). In all three cases the aircraft are on collision courses
that meet at (0, 10) km. The paper gives no safety distance, so the
default R_P = 1000 m applies (:mod:`pncag.model.options`).

**3-D variants** (:func:`paper_cases_3d`, not in the paper): the same encounters at 1,000 m, the ownship
level and the obstacle climbing at 5 m/s through the ownship's level at the time they would meet, with a
protection cylinder of R_P = 1000 m and H_P = 150 m (the law steers around the ellipsoid that contains it,
docs/theory-3d.md).
"""

from __future__ import annotations

import math

from ..core.errors import InputError
from ..model import Encounter, GuidanceConfig
from .model import Scenario

__all__ = ["CASE_NAMES", "CASE_NAMES_3D", "paper_case", "paper_case_3d", "paper_cases", "paper_cases_3d"]

CASE_NAMES = ("I", "II", "III")
CASE_NAMES_3D = tuple(f"{n}_climbing" for n in CASE_NAMES)
#: The 3-D variants: level of the ownship [m], the obstacle's climb rate [m/s], H_P [m]
LEVEL, CLIMB_RATE, HALF_HEIGHT = 1000.0, 5.0, 150.0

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


def paper_case_3d(name: str) -> Scenario:
    """The 3-D variant ``"I_climbing"``, ``"II_climbing"`` or ``"III_climbing"`` (see the module docs)."""
    if name not in CASE_NAMES_3D:
        raise InputError(f"case: expected one of {', '.join(CASE_NAMES_3D)}, found {name!r}")
    flat = paper_case(name.removesuffix("_climbing")).encounter
    # the time they would meet: the straight-line closest approach
    r = [b - a for a, b in zip(flat.ownship_position, flat.obstacle_position)]
    w = [a - b for a, b in zip(flat.ownship_velocity, flat.obstacle_velocity)]
    t_meet = (r[0] * w[0] + r[1] * w[1]) / (w[0] ** 2 + w[1] ** 2)
    encounter = Encounter(
        ownship_position=(*flat.ownship_position, LEVEL),
        ownship_velocity=(*flat.ownship_velocity, 0.0),
        goal=(*flat.goal, LEVEL),
        obstacle_position=(*flat.obstacle_position, LEVEL - CLIMB_RATE * t_meet),
        obstacle_velocity=(*flat.obstacle_velocity, CLIMB_RATE),
    )
    return Scenario(name=name, encounter=encounter, guidance=GuidanceConfig(half_height=HALF_HEIGHT))


def paper_cases_3d() -> list[Scenario]:
    """The 3-D variants of Cases I, II and III."""
    return [paper_case_3d(name) for name in CASE_NAMES_3D]
