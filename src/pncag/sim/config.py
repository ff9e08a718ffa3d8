"""Options of an encounter simulation, as frozen dataclasses.

Defaults that the paper does not give (PAPER_NOTES 5), each documented here
and each a parameter:

* safety distance ``R_P = 1000 m``;
* navigation constant ``N = 3``, the classic PN value: it satisfies (10),
  is the optimum of (19) for ``K = 0.75`` (``N* = 1 + 1/sqrt(1-K)``), and
  being above 2 it lets the command fall to zero as the relative path grazes
  the safety circle (see :func:`pncag.core.guidance.pncag_command`);
* no acceleration limit (the paper has none);
* heading pursuit (sine form) in navigation mode with gain 0.2 1/s and a turn-rate
  limit of 3 deg/s (the standard-rate turn); goal tolerance 50 m;
* RK4 step ``dt = 0.1 s`` and ``t_max = 600 s``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..core.gains import check_nav_constant, check_weight
from ..core.navigation import NavigationLaw

__all__ = [
    "check_positive",
    "check_vectors",
    "DEFAULT_SAFETY_RADIUS",
    "DEFAULT_NAV_CONSTANT",
    "FixedGain",
    "PaperOptimalGain",
    "GuidanceConfig",
    "NavigationConfig",
    "SimulationConfig",
    "Encounter",
]

DEFAULT_SAFETY_RADIUS = 1000.0
DEFAULT_NAV_CONSTANT = 3.0


def check_positive(name: str, value: float) -> float:
    """``value`` as a float, or a ValueError naming ``name`` unless it is finite and > 0."""
    value = float(value)
    if not math.isfinite(value) or value <= 0.0:
        raise ValueError(f"{name}: expected a finite number > 0, found {value!r}")
    return value


def check_vectors(name: str, value, M: int | None = None) -> np.ndarray:
    """``value`` as a contiguous float array of shape (M, 2) (any M if None), or a ValueError naming
    ``name``, the shape expected and found, or the first row that is not finite."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != 2 or (M is not None and arr.shape[0] != M):
        want = f"({M}, 2)" if M is not None else "(M, 2)"
        raise ValueError(f"{name}: expected an array of shape {want}, found shape {arr.shape}")
    bad = ~np.isfinite(arr).all(axis=1)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(f"{name}: expected finite numbers, found {arr[i].tolist()} at row {i} ({int(bad.sum())} rows)")
    return np.ascontiguousarray(arr)


def _vector(name: str, value) -> tuple[float, float]:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (2,):
        raise ValueError(f"{name}: expected a vector of 2 numbers, found shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: expected finite numbers, found {arr.tolist()}")
    return (float(arr[0]), float(arr[1]))


@dataclass(frozen=True)
class FixedGain:
    """A constant navigation constant ``N > 1`` (10)."""

    nav_constant: float = DEFAULT_NAV_CONSTANT

    def __post_init__(self) -> None:
        object.__setattr__(self, "nav_constant", check_nav_constant(self.nav_constant))


@dataclass(frozen=True)
class PaperOptimalGain:
    """N from the paper's optimality conditions (33)-(34) for weight ``K``.

    It is computed afresh at the start of each avoidance episode from the
    geometry at that moment, as sec. 4 of the paper intends.
    """

    weight: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "weight", check_weight(self.weight))


@dataclass(frozen=True)
class GuidanceConfig:
    """PNCAG parameters.

    Attributes
    ----------
    safety_radius : float
        ``R_P`` [m].
    gain : FixedGain or PaperOptimalGain
    accel_limit : float or None
        Saturation of the commanded ``|a|`` [m/s^2], in both modes.
    """

    safety_radius: float = DEFAULT_SAFETY_RADIUS
    gain: FixedGain | PaperOptimalGain = field(default_factory=FixedGain)
    accel_limit: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "safety_radius", check_positive("safety_radius", self.safety_radius))
        if self.accel_limit is not None:
            object.__setattr__(self, "accel_limit", check_positive("accel_limit", self.accel_limit))
        if not isinstance(self.gain, (FixedGain, PaperOptimalGain)):
            raise TypeError(f"gain: expected FixedGain or PaperOptimalGain, found {type(self.gain).__name__}")


@dataclass(frozen=True)
class NavigationConfig:
    """Navigation-mode parameters (see :mod:`pncag.core.navigation`).

    Attributes
    ----------
    law : NavigationLaw
    gain : float or None
        Pursuit gain [1/s] (default 0.2) or PN constant (default 3).
    max_turn_rate : float
        [rad/s], default 3 deg/s.
    goal_tolerance : float
        The run ends when the ownship passes within this distance of its
        goal [m].
    """

    law: NavigationLaw = NavigationLaw.PURSUIT
    gain: float | None = None
    max_turn_rate: float = math.radians(3.0)
    goal_tolerance: float = 50.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "law", NavigationLaw(self.law))
        if self.gain is None:
            object.__setattr__(self, "gain", 0.2 if self.law is NavigationLaw.PURSUIT else 3.0)
        object.__setattr__(self, "gain", check_positive("gain", self.gain))
        object.__setattr__(self, "max_turn_rate", check_positive("max_turn_rate", self.max_turn_rate))
        object.__setattr__(self, "goal_tolerance", check_positive("goal_tolerance", self.goal_tolerance))


@dataclass(frozen=True)
class SimulationConfig:
    """Integration step ``dt`` [s] (fixed-step RK4) and end time ``t_max`` [s]."""

    dt: float = 0.1
    t_max: float = 600.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "dt", check_positive("dt", self.dt))
        object.__setattr__(self, "t_max", check_positive("t_max", self.t_max))
        if self.dt >= self.t_max:
            raise ValueError(f"dt: expected dt < t_max = {self.t_max}, found {self.dt}")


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
            object.__setattr__(self, name, _vector(name, getattr(self, name)))
        if math.hypot(*self.ownship_velocity) == 0.0:
            raise ValueError("ownship_velocity: expected a non-zero ownship speed, found 0")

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
