"""What an encounter is: the initial states of one ownship, its goal and one intruder.

Positions in metres and velocities in metres per second, as 2-vectors in an east-north (x, y) frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.errors import InputError
from .validate import check_vector

__all__ = ["Encounter"]


@dataclass(frozen=True)
class Encounter:
    """Initial states of one ownship, its goal, and one constant-velocity obstacle.

    Positions in metres, velocities in metres per second, as 2-vectors in
    an east-north (x, y) frame.
    """

    ownship_position: tuple[float, float]
    ownship_velocity: tuple[float, float]
    goal: tuple[float, float]
    obstacle_position: tuple[float, float]
    obstacle_velocity: tuple[float, float]

    def __post_init__(self) -> None:
        for name in ("ownship_position", "ownship_velocity", "goal", "obstacle_position", "obstacle_velocity"):
            object.__setattr__(self, name, check_vector(name, getattr(self, name)))
        if math.hypot(*self.ownship_velocity) == 0.0:
            raise InputError("ownship_velocity: expected a non-zero ownship speed, found 0")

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
