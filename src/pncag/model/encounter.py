"""What an encounter is: the initial states of one ownship, its goal and one intruder.

Positions in metres and velocities in metres per second, as 2-vectors in an east-north (x, y) frame, or
3-vectors in an east-north-up (x, y, z) frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.errors import InputError
from .validate import check_vector

__all__ = ["MAX_DISTANCE", "MAX_SPEED", "Encounter", "geometry_problems"]

#: Largest speed of an aircraft or an obstacle [m/s], about Mach 3: anything faster is a unit error, and at
#: 1e300 m/s the arithmetic overflows to inf and NaN.
MAX_SPEED = 1000.0
#: Largest coordinate [m]: 10,000 km, a quarter of the earth's circumference; the local plane is no model
#: beyond that.
MAX_DISTANCE = 1.0e7


@dataclass(frozen=True)
class Encounter:
    """Initial states of one ownship, its goal, and one constant-velocity obstacle.

    Positions in metres, velocities in metres per second, as 2-vectors in
    an east-north (x, y) frame, or all as 3-vectors (x, y, z), z up.
    """

    ownship_position: tuple[float, float]
    ownship_velocity: tuple[float, float]
    goal: tuple[float, float]
    obstacle_position: tuple[float, float]
    obstacle_velocity: tuple[float, float]

    def __post_init__(self) -> None:
        names = ("ownship_position", "ownship_velocity", "goal", "obstacle_position", "obstacle_velocity")
        for name in names:
            object.__setattr__(self, name, check_vector(name, getattr(self, name), dims=(2, 3)))
        D = len(self.ownship_position)
        for name in names:
            if len(getattr(self, name)) != D:
                raise InputError(f"{name}: expected {D} numbers, as ownship_position has, found "
                                 f"{len(getattr(self, name))}")
        if math.hypot(*self.ownship_velocity) == 0.0:
            raise InputError("ownship_velocity: expected a non-zero ownship speed, found 0")
        for name in ("ownship_velocity", "obstacle_velocity"):
            speed = math.hypot(*getattr(self, name))
            if speed > MAX_SPEED:
                raise InputError(f"{name}: expected a speed of at most {MAX_SPEED:g} m/s, found {speed:g} m/s")
        for name in ("ownship_position", "goal", "obstacle_position"):
            far = max(abs(x) for x in getattr(self, name))
            if far > MAX_DISTANCE:
                raise InputError(f"{name}: expected coordinates within {MAX_DISTANCE:g} m of the origin, found {far:g} m")

    @property
    def dimensions(self) -> int:
        """2 (planar) or 3."""
        return len(self.ownship_position)

    @classmethod
    def from_polar(
        cls,
        ownship_position,
        ownship_speed: float,
        ownship_heading: float,
        goal,
        obstacle_position,
        obstacle_speed: float,
        obstacle_heading: float,
    ) -> "Encounter":
        """Build from speeds [m/s] and headings [rad, counter-clockwise from x]."""
        return cls(
            ownship_position=ownship_position,
            ownship_velocity=(ownship_speed * math.cos(ownship_heading), ownship_speed * math.sin(ownship_heading)),
            goal=goal,
            obstacle_position=obstacle_position,
            obstacle_velocity=(obstacle_speed * math.cos(obstacle_heading), obstacle_speed * math.sin(obstacle_heading)),
        )

    def transformed(self, rotation: float = 0.0, shift=(0.0, 0.0), mirror: bool = False) -> "Encounter":
        """The same encounter mirrored (y -> -y, first), rotated and translated."""
        c, s = math.cos(rotation), math.sin(rotation)
        m = np.diag([1.0, -1.0]) if mirror else np.eye(2)
        R = np.array([[c, -s], [s, c]]) @ m
        shift = np.asarray(shift, dtype=float)

        def pos(x):
            return R @ np.asarray(x) + shift

        def vel(x):
            return R @ np.asarray(x)

        return Encounter(
            pos(self.ownship_position),
            vel(self.ownship_velocity),
            pos(self.goal),
            pos(self.obstacle_position),
            vel(self.obstacle_velocity),
        )


def geometry_problems(encounter: Encounter, safety_radius: float, goal_tolerance: float,
                      half_height: float | None = None) -> list[tuple[str, str, str]]:
    """What makes an encounter impossible to fly as a scenario: ``(field, expected, found)`` for each.

    * the ownship starts inside the safety circle (3-D: the sphere of ``safety_radius``, or the cylinder
      of ``safety_radius`` and ``half_height``): PNCAG's cone is undefined there and the law would orbit
      the obstacle at the acceleration limit;
    * the goal lies within ``goal_tolerance`` of the start: the run would end at once.

    The library's simulators survive both (and the tests check that); scenarios, from files or from the
    command line, are refused.
    """
    out = []
    rng = math.dist(encounter.ownship_position, encounter.obstacle_position)
    if half_height is not None and encounter.dimensions == 3:
        dh = math.dist(encounter.ownship_position[:2], encounter.obstacle_position[:2])
        dz = abs(encounter.ownship_position[2] - encounter.obstacle_position[2])
        if dh <= safety_radius and dz <= half_height:
            out.append(("ownship.position",
                        f"a start outside the protection cylinder of the obstacle (horizontal range > safety_radius "
                        f"= {safety_radius:g} m or vertical separation > vertical_half_height = {half_height:g} m)",
                        f"{dh:g} m horizontally and {dz:g} m vertically"))
    elif rng <= safety_radius:
        circle = "circle" if encounter.dimensions == 2 else "sphere"
        out.append(("ownship.position",
                    f"a start outside the safety {circle} of the obstacle (range > safety_radius = {safety_radius:g} m)",
                    f"range {rng:g} m"))
    to_goal = math.dist(encounter.ownship_position, encounter.goal)
    if to_goal <= goal_tolerance:
        out.append(("ownship.goal", f"a goal more than goal_tolerance = {goal_tolerance:g} m from the start",
                    f"{to_goal:g} m"))
    return out
