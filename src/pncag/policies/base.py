"""The policy interface: how an avoidance method plugs into the simulator.

A policy flies ``M`` encounters at once (arrays along the first axis). Each
integration step, :func:`pncag.sim.loop.simulate` calls

``decide(t, p, v, p_T, v_T, active) -> Decision``

with the ownship's and the intruder's positions and velocities (shape
(M, 2), SI units) and the mask of encounters still running. The decision
says which encounters the policy is *resolving* now; elsewhere the shared
navigation law (:mod:`pncag.core.navigation`) flies the ownship to its goal.
Where it is resolving, the command is one of two kinds
(:attr:`Policy.commands`):

* :attr:`CommandKind.VELOCITY`: ``Decision.velocity`` (M, 2), held over the
  step. The simulator clips its speed to the aircraft's speed band and
  tracks it with ``a = (v_cmd - v) / tau``, saturated at the acceleration
  limit (:class:`AircraftLimits`).
* :attr:`CommandKind.ACCELERATION`: the simulator calls
  ``acceleration(p, v, p_T, v_T, a_nav)`` at every Runge-Kutta stage, with the
  navigation law's acceleration ``a_nav`` for reference, and saturates the
  result at the acceleration limit.

With several intruders per ownship (``K`` of them, or a scene of aircraft that are each other's
intruders), a policy whose :attr:`Policy.multi` is True gets ``p_T`` and ``v_T`` of shape (M, K, D); an
absent intruder (padding, or an aircraft that has left the scene) is all NaN.

A policy keeps whatever state it needs between steps; :meth:`Policy.reset`
gives it the :class:`PolicyContext` of a new run. To add a method, subclass
:class:`Policy`, set ``name`` and ``commands`` and implement ``decide`` (and
``acceleration`` for the acceleration kind); see
:class:`pncag.policies.velocity_obstacle.VelocityObstacle` for a short example.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from enum import Enum
from typing import ClassVar

import numpy as np

from ..core.constants import G0
from ..core.errors import InputError
from ..core.geometry import norm
from ..model import NavigationConfig, check_positive

__all__ = [
    "STANDARD_GRAVITY",
    "AircraftLimits",
    "CommandKind",
    "Decision",
    "Policy",
    "PolicyContext",
    "clip_norm",
    "clip_speed",
    "fill_absent",
    "vertical_limits",
]

STANDARD_GRAVITY = G0


@dataclass(frozen=True)
class AircraftLimits:
    """Limits of the shared point-mass aircraft, the same for every method.

    Attributes
    ----------
    accel_limit : float or tuple of float
        Bound on ``|a|`` [m/s^2] for every command, in every mode, for all
        encounters or one per encounter; ``inf`` for none. Default 1 g (a 45
        degree banked turn).
    min_speed_ratio, max_speed_ratio : float
        Speed envelope, as fractions of the ownship's initial speed
        (default 0.7 to 1.3): commanded velocities are clipped to it, and
        at its edges the simulator removes any acceleration that would
        leave it, for every method. ``0`` and ``inf`` for none.
    tracking_time_constant : float
        ``tau`` [s] of the velocity tracker. Default 2 s.
    vertical_speed_limit, vertical_accel_limit : float
        In 3-D: bounds on ``|v_z|`` [m/s] and ``|a_z|`` [m/s^2]; ``inf`` (the default) for none. At the
        vertical-speed bound the part of ``a_z`` that would exceed it is removed, as the speed envelope does
        along the track; as that is decided at each RK4 stage, one step may pass the bound by at most
        ``vertical_accel_limit * dt``. :meth:`small_uav` and :meth:`transport` give documented values.
    """

    accel_limit: float = STANDARD_GRAVITY
    min_speed_ratio: float = 0.7
    max_speed_ratio: float = 1.3
    tracking_time_constant: float = 2.0
    vertical_speed_limit: float = math.inf
    vertical_accel_limit: float = math.inf

    def __post_init__(self) -> None:
        a = np.asarray(self.accel_limit, dtype=float)
        if a.ndim > 1 or a.size == 0 or np.any(np.isnan(a) | (a <= 0.0)):
            raise InputError(f"accel_limit: expected a number > 0 (inf for none) or one per encounter, found {self.accel_limit!r}")
        object.__setattr__(self, "accel_limit", float(a) if a.ndim == 0 else tuple(a.tolist()))
        object.__setattr__(self, "tracking_time_constant", check_positive("tracking_time_constant", self.tracking_time_constant))
        for name in ("min_speed_ratio", "max_speed_ratio"):
            value = float(getattr(self, name))
            if math.isnan(value) or value < 0.0:
                raise InputError(f"{name}: expected a number >= 0, found {value!r}")
            object.__setattr__(self, name, value)
        for name in ("vertical_speed_limit", "vertical_accel_limit"):
            value = float(getattr(self, name))
            if math.isnan(value) or value <= 0.0:
                raise InputError(f"{name}: expected a number > 0 (inf for none), found {value!r}")
            object.__setattr__(self, name, value)
        if not self.min_speed_ratio <= 1.0 <= self.max_speed_ratio:
            raise InputError(
                "min_speed_ratio, max_speed_ratio: expected min <= 1 <= max, found "
                f"{self.min_speed_ratio} and {self.max_speed_ratio}"
            )


    @classmethod
    def none(cls, accel_limit=math.inf, vertical_speed_limit: float = math.inf,
             vertical_accel_limit: float = math.inf) -> "AircraftLimits":
        """The paper's aircraft: no speed envelope, and no acceleration or vertical limit unless one is given."""
        return cls(accel_limit=accel_limit, min_speed_ratio=0.0, max_speed_ratio=math.inf,
                   vertical_speed_limit=vertical_speed_limit, vertical_accel_limit=vertical_accel_limit)

    @classmethod
    def small_uav(cls) -> "AircraftLimits":
        """A small multirotor or fixed-wing UAV: 0.5 g in total, climb and descent at most 5 m/s
        (about 1,000 fpm) with 2.5 m/s^2 (a quarter g) vertically."""
        return cls(accel_limit=0.5 * STANDARD_GRAVITY, vertical_speed_limit=5.0, vertical_accel_limit=2.5)

    @classmethod
    def transport(cls) -> "AircraftLimits":
        """A transport aircraft flying a resolution as TCAS II assumes its pilot does: 0.25 g vertically to
        1,500 fpm (7.62 m/s), and 1 g in total (a 45 degree banked turn)."""
        return cls(vertical_speed_limit=7.62, vertical_accel_limit=0.25 * STANDARD_GRAVITY)


class CommandKind(str, Enum):
    """What a policy commands."""

    ACCELERATION = "acceleration"
    VELOCITY = "velocity"


@dataclass(frozen=True)
class PolicyContext:
    """What a policy knows about a run before it starts.

    Attributes
    ----------
    goal : ndarray, shape (M, 2) or (M, 3)
    safety_radius : ndarray, shape (M,)
        ``R_P`` [m].
    nominal_speed : ndarray, shape (M,)
        The ownship's initial speed [m/s]; the preferred speed.
    limits : AircraftLimits
    navigation : NavigationConfig
    dt : float
        Decision (integration) step [s].
    half_height : ndarray, shape (M,), or None
        In 3-D, the half-height ``H_P`` [m] of the protection cylinder of radius ``safety_radius``; None
        for a sphere of that radius (and in 2-D).
    reference : SampledTrajectories or None
        The ownship's own trajectory, where it has one: its velocity is then the preferred velocity.
    """

    goal: np.ndarray
    safety_radius: np.ndarray
    nominal_speed: np.ndarray
    limits: AircraftLimits
    navigation: NavigationConfig
    dt: float
    half_height: np.ndarray | None = None
    reference: object | None = None

    def __len__(self) -> int:
        return len(self.goal)

    @property
    def accel_limit(self) -> np.ndarray:
        """``limits.accel_limit`` for each encounter, shape (M,) [m/s^2]."""
        return np.broadcast_to(np.asarray(self.limits.accel_limit, dtype=float), (len(self),))

    @property
    def min_speed(self) -> np.ndarray:
        return self.limits.min_speed_ratio * self.nominal_speed

    @property
    def max_speed(self) -> np.ndarray:
        return self.limits.max_speed_ratio * self.nominal_speed

    def preferred_velocity(self, p: np.ndarray, t: float | None = None) -> np.ndarray:
        """Nominal speed straight at the goal, shape (M, 2); zero at the goal itself. With a
        ``reference`` trajectory and a time ``t``: the reference's velocity then."""
        if self.reference is not None and t is not None:
            return self.reference.state(t)[1]
        d = self.goal - p
        dist = norm(d)
        return d * (self.nominal_speed / np.where(dist > 0.0, dist, np.inf))[:, None]


@dataclass(frozen=True)
class Decision:
    """One step's decision: where the policy resolves, and with what velocity (velocity kind)."""

    resolving: np.ndarray
    velocity: np.ndarray | None = None


class Policy(ABC):
    """Base class of an avoidance method (see the module docs).

    Attributes
    ----------
    name : str
        Short name, as on the command line (``pncag compare``).
    commands : CommandKind
    """

    name: ClassVar[str]
    commands: ClassVar[CommandKind]
    #: The dimensions the method flies: 2 (planar) and, where it has a 3-D form, 3.
    dimensions: ClassVar[tuple[int, ...]] = (2,)
    #: Whether it has a multi-intruder form: ``decide`` and ``command`` then take intruder arrays of shape
    #: (M, K, D) where a run has several intruders per ownship (an absent one all NaN).
    multi: ClassVar[bool] = False
    context: PolicyContext

    def reset(self, context: PolicyContext) -> None:
        """Start a new run of ``len(context)`` encounters."""
        self.context = context

    @abstractmethod
    def decide(
        self, t: float, p: np.ndarray, v: np.ndarray, p_T: np.ndarray, v_T: np.ndarray, active: np.ndarray
    ) -> Decision:
        """The decision at the start of a step (see the module docs)."""

    def acceleration(
        self, p: np.ndarray, v: np.ndarray, p_T: np.ndarray, v_T: np.ndarray, a_nav: np.ndarray
    ) -> np.ndarray:
        """Acceleration command (M, 2) at one Runge-Kutta stage (acceleration kind only)."""
        raise NotImplementedError(f"policy {self.name!r} commands velocities, not accelerations")

    def command(
        self, p: np.ndarray, v: np.ndarray, p_T: np.ndarray, v_T: np.ndarray, a_nav: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """:meth:`acceleration` and a rate (M,) that the simulator integrates with the RK4 weights into
        ``SimulationResult.theta_travel`` (None for none; PNCAG gives ``|theta_dot|``)."""
        return self.acceleration(p, v, p_T, v_T, a_nav), None

    def summary(self) -> dict[str, np.ndarray]:
        """Per-encounter values of the run that only the policy knows, by :class:`~pncag.sim.result.SimulationResult`
        field (PNCAG: ``nav_constant``, ``xi_0``, ``gain_fallbacks``). Called once at the end of a run."""
        return {}

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"


#: Where an absent intruder is put by :func:`fill_absent`: this far [m] east of the ownship, at its velocity
ABSENT_DISTANCE = 1e12


def fill_absent(p: np.ndarray, v: np.ndarray, p_T: np.ndarray, v_T: np.ndarray):
    """Intruders (M, K, D) with the absent slots (all NaN) replaced by a point :data:`ABSENT_DISTANCE` east
    of the ownship moving with it (never in conflict, no repulsion), and the mask of the present ones (M, K)."""
    present = np.all(np.isfinite(p_T), axis=2)
    far = np.zeros_like(p_T)
    far[..., 0] = ABSENT_DISTANCE
    p_T = np.where(present[..., None], p_T, far + p[:, None])
    v_T = np.where(present[..., None], v_T, v[:, None])
    return p_T, v_T, present


def clip_norm(a: np.ndarray, limit: float) -> np.ndarray:
    """Scale the vectors ``a`` (M, 2) or (M, 3) whose norm exceeds ``limit`` back onto it; others are untouched."""
    n = norm(a)
    scale = np.where(n > limit, limit / np.where(n > 0.0, n, 1.0), 1.0)
    return a * scale[:, None]


def clip_speed(v: np.ndarray, v_min: np.ndarray, v_max: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    """Clip the speed of ``v`` (M, 2) to ``[v_min, v_max]``; a zero ``v`` takes the direction of ``fallback``."""
    s = norm(v)
    direction = np.where((s > 0.0)[:, None], v, fallback)
    ds = norm(direction)
    target = np.clip(s, v_min, v_max)
    return direction * (target / np.where(ds > 0.0, ds, 1.0))[:, None]


def vertical_limits(v: np.ndarray, a: np.ndarray, limits: AircraftLimits) -> np.ndarray:
    """``a`` (M, 3) with ``|a_z|`` clipped to the vertical acceleration limit, and without the part of
    ``a_z`` that would take ``|v_z|`` beyond the vertical speed limit (unchanged in 2-D, or without limits)."""
    if a.shape[-1] != 3 or (math.isinf(limits.vertical_speed_limit) and math.isinf(limits.vertical_accel_limit)):
        return a
    az = np.clip(a[:, 2], -limits.vertical_accel_limit, limits.vertical_accel_limit)
    vz = v[:, 2]
    blocked = ((vz >= limits.vertical_speed_limit) & (az > 0.0)) | ((vz <= -limits.vertical_speed_limit) & (az < 0.0))
    out = a.copy()
    out[:, 2] = np.where(blocked, 0.0, az)
    return out
