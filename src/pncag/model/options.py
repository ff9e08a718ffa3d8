"""Options of a simulation (guidance, navigation, integration), as frozen dataclasses.

Defaults that the paper does not give (docs/paper-notes.md, note 5), each documented here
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

from ..core.constants import DMOD, ZTHR
from ..core.errors import InputError
from ..core.gains import (DEFAULT_NAV_CONSTANT, DirectOptimalGain, FixedGain, Gain, PaperOptimalGain,
                          check_weight)
from ..core.guidance3d import AVOIDANCE_PLANES
from ..core.navigation import NavigationLaw
from .validate import check_at_least_zero, check_graze_tolerance, check_length, check_positive, check_resolution_margin

__all__ = [
    "DEFAULT_NAV_CONSTANT",
    "DEFAULT_SAFETY_RADIUS",
    "DEFAULT_WEIGHT",
    "MAX_DT",
    "MAX_STEPS",
    "ROBUST_TERMS",
    "DirectOptimalGain",
    "FixedGain",
    "Gain",
    "GuidanceConfig",
    "NavigationConfig",
    "PAPER",
    "PaperOptimalGain",
    "SimulationConfig",
    "WELL_CLEAR",
]

DEFAULT_SAFETY_RADIUS = 1000.0
#: K of the cost (19) for the methods that choose N from it: the weight whose optimum is N = 3
DEFAULT_WEIGHT = 0.75

#: Largest RK4 step [s]. Mode changes are decided at the samples, and two aircraft closing at 400 m/s cross a
#: 1000 m safety radius in 2.5 s: a coarser step can miss the entry into the obstacle cone, and at tens of
#: seconds the step itself goes unstable (a 300 s step ends at 250 km/s).
MAX_DT = 1.0
#: Most RK4 steps of one run (``t_max / dt``): 10 minutes at 1 ms. From dt = 0.05 s to 0.01 s the Cases'
#: minimum separation already moves by less than 1e-8 relative (docs/results.md); far finer steps only run
#: for hours (dt = 1e-9 s never finished).
MAX_STEPS = 1_000_000


@dataclass(frozen=True)
class GuidanceConfig:
    """The guidance options: one object from the command line (:mod:`pncag.cli.options`) through the method
    registry (:mod:`pncag.policies.registry`) to the policies and the compiled engines, each option checked
    here, once.

    Attributes
    ----------
    safety_radius : float
        ``R_P`` [m], the protection radius (default 1000 m; :data:`WELL_CLEAR` is DO-365's cylinder).
    half_height : float or None
        In 3-D, ``H_P`` [m]: the protection volume is the cylinder of ``safety_radius`` and this
        half-height (the law steers around the ellipsoid that contains it, docs/theory-3d.md); None for
        the sphere of ``safety_radius``.
    margin : float or None
        In 3-D, ``k`` of the ellipsoid the law steers around (:class:`~pncag.core.guidance3d.ProtectionVolume`);
        None for the law's own (``sqrt(2)`` around a cylinder, 1 around the sphere).
    gain : FixedGain, PaperOptimalGain or DirectOptimalGain
        The navigation constant of PNCAG (:mod:`pncag.core.gains`); default N = 3.
    weight : float
        ``K`` in [0, 1) of the methods that choose N from the cost (19) (``pncag-optimal``, eqs. (33)-(34),
        and ``pncag-direct``); default 0.75, whose optimum is N = 3.
    detection_range, look_ahead : float
        The gate: avoidance starts only for an intruder within ``detection_range`` [m] whose conflict is at
        most ``look_ahead`` [s] ahead; ``inf`` (the default, the paper's) for any.
    avoidance_plane : {"any", "horizontal", "vertical"}
        In 3-D, where the resolution may act (:class:`~pncag.policies.pncag_law.PNCAGPolicy`).
    accel_limit : float or None
        Saturation of the commanded ``|a|`` [m/s^2], in both modes; None for none (the paper's).
    vertical_speed_limit, vertical_accel_limit : float
        In 3-D, bounds on ``|v_z|`` [m/s] and ``|a_z|`` [m/s^2] of the compiled engines
        (:class:`~pncag.policies.base.AircraftLimits` gives the loop's); inf for none.
    time_constant : float
        ``tau`` [s] of the robust PNCAG's (R1) (:mod:`pncag.core.robust`): the heading error's time constant
        at most ``tau``; inf (default) for the paper's law.
    one_sided : bool
        The robust PNCAG's (R2): command only while the relative velocity is inside the cone; default False.
    side_release : float
        ``rho`` of the robust PNCAG's (R3) (:func:`pncag.core.robust.released_side`): a running episode takes
        the other side once the relative velocity lies there with a miss of ``rho`` times the law's radius;
        inf (default) for the paper's law, whose side is latched for the episode.
    resolution_margin : float
        The law resolves against its volume scaled by this factor in [1, 2] (``R_P`` and ``H_P`` times it;
        the metrics keep the volume itself): the robust PNCAG's margin against grazing, which BlueSky calls
        ``resofach``. 1 (default) is the paper's law. The traffic engine and BlueSky resolve every method
        against their own factor (:attr:`pncag.sim.traffic.TrafficConfig.resolution_margin`, ``resofach``),
        and fly the larger of theirs and this.
    graze_tolerance : float
        ``epsilon`` in [0, 0.5] of the robust PNCAG's (R5) graze, against several intruders
        (:func:`pncag.core.multi.choose_avoidance`): an intruder whose straight-line miss falls short of the
        law's radius by at most ``epsilon`` times it is not the most urgent while another is deeper in
        conflict. 0 (default): the choice as it is without (R5).
    reachable_side : bool
        The robust PNCAG's (R5) reachable side, against several intruders: the far side of the target only
        where the turn onto it at the acceleration limit ends before the target's circle. Default False.
        Both (R5) terms act in the choice of a target among several intruders (the loop, the traffic engine,
        BlueSky); the engines of one intruder have no such choice, and fly the same with or without them.
    union_fallback : bool
        The robust PNCAG's (R6), against several intruders: where no side of the target clears the other known
        cones, fly the velocity nearest the ownship's own outside their union until a target is chosen
        without a fallback (:class:`pncag.policies.pncag_law.PNCAGPolicy`). Default False. Like (R5), it acts
        only where there are several intruders.
    yield_rate : float
        ``omega_y`` [rad/s] >= 0 of the robust PNCAG's (R7), against several intruders
        (:func:`pncag.core.robust.yielded_side`): an episode on its target's far side takes the other side
        once the target's own acceleration rotates the relative velocity against it faster than this; inf
        (default) for the paper's law. Like (R5), it acts only where there are several intruders, and only
        where a far side is taken (the side rule ``"clear"``).
    reachable_sense : bool
        The robust PNCAG's (R8), in the vertical plane (:func:`pncag.core.robust.reachable_sense`): the sense
        of a vertical resolution is the one the aircraft's vertical-speed limit lets it fly, where only one
        is. Default False: the sense that needs the smaller change. It acts only with
        ``avoidance_plane="vertical"`` and a finite vertical-speed limit.
    """

    safety_radius: float = DEFAULT_SAFETY_RADIUS
    half_height: float | None = None
    margin: float | None = None
    gain: Gain = field(default_factory=FixedGain)
    weight: float = DEFAULT_WEIGHT
    detection_range: float = math.inf
    look_ahead: float = math.inf
    avoidance_plane: str = "any"
    accel_limit: float | None = None
    vertical_speed_limit: float = math.inf
    vertical_accel_limit: float = math.inf
    time_constant: float = math.inf
    one_sided: bool = False
    side_release: float = math.inf
    resolution_margin: float = 1.0
    graze_tolerance: float = 0.0
    reachable_side: bool = False
    union_fallback: bool = False
    yield_rate: float = math.inf
    reachable_sense: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "safety_radius", check_length("safety_radius", self.safety_radius,
                                                               "a safety radius R_P > 0 m"))
        if self.half_height is not None:
            object.__setattr__(self, "half_height", check_length("half_height", self.half_height,
                                                                 "a half-height H_P > 0 m"))
        if self.margin is not None:
            object.__setattr__(self, "margin", check_positive("margin", self.margin, "a margin k > 0"))
        if not isinstance(self.gain, (FixedGain, PaperOptimalGain, DirectOptimalGain)):
            raise TypeError(
                f"gain: expected FixedGain, PaperOptimalGain or DirectOptimalGain, found {type(self.gain).__name__}"
            )
        object.__setattr__(self, "weight", check_weight(self.weight, "weight"))
        for name, expected in (("detection_range", "a range > 0 m (inf for any)"),
                               ("look_ahead", "a time > 0 s (inf for any)"),
                               ("vertical_speed_limit", "a speed > 0 m/s (inf for none)"),
                               ("vertical_accel_limit", "an acceleration > 0 m/s^2 (inf for none)"),
                               ("time_constant", "a time tau > 0 s (inf for the paper's law)")):
            value = float(getattr(self, name))
            if value != math.inf:
                value = check_positive(name, value, expected)
            object.__setattr__(self, name, value)
        if self.avoidance_plane not in AVOIDANCE_PLANES:
            raise InputError(f"avoidance_plane: expected one of {', '.join(AVOIDANCE_PLANES)}, found "
                             f"{self.avoidance_plane!r}")
        if not isinstance(self.one_sided, bool):
            raise InputError(f"one_sided: expected True or False, found {self.one_sided!r}")
        object.__setattr__(self, "side_release", check_at_least_zero(
            "side_release", self.side_release, "a fraction rho >= 0 of the law's radius (inf for the paper's law)"))
        object.__setattr__(self, "resolution_margin", check_resolution_margin(self.resolution_margin))
        object.__setattr__(self, "graze_tolerance", check_graze_tolerance(self.graze_tolerance))
        object.__setattr__(self, "yield_rate", check_at_least_zero(
            "yield_rate", self.yield_rate, "a rate omega_y >= 0 rad/s (inf for the paper's law)"))
        for name in ("reachable_side", "union_fallback", "reachable_sense"):
            if not isinstance(getattr(self, name), bool):
                raise InputError(f"{name}: expected True or False, found {getattr(self, name)!r}")
        if self.accel_limit is not None:
            object.__setattr__(self, "accel_limit", check_positive("accel_limit", self.accel_limit,
                                                                   "an acceleration > 0 m/s^2"))

    @property
    def nav_constant(self) -> float | None:
        """N of a fixed gain, else None."""
        return self.gain.nav_constant if isinstance(self.gain, FixedGain) else None


#: The robust PNCAG's terms among the options (docs/theory-robust.md); their defaults are the paper's law
ROBUST_TERMS = ("time_constant", "one_sided", "side_release", "resolution_margin", "graze_tolerance",
                "reachable_side", "union_fallback", "yield_rate", "reachable_sense")
#: The paper's options: R_P = 1000 m, N = 3, no limit (note 5 of docs/paper-notes.md)
PAPER = GuidanceConfig()
#: DO-365's well-clear cylinder, 4,000 ft by 450 ft (DMOD, ZTHR), as the protection volume
WELL_CLEAR = GuidanceConfig(safety_radius=DMOD, half_height=ZTHR)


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
    """Integration step ``dt`` [s] (fixed-step RK4) and the end of a run: ``t_max`` [s], and with
    ``stop_after_avoidance`` the end of the first avoidance episode (the closed-loop gain optimiser's runs,
    :mod:`pncag.sim.tuning`; the NumPy loop only, the compiled engines refuse it).

    ``command_hold``: the command is decided once per step, at its start, and held over the four RK4 stages
    (a zero-order hold at the decision rate, as a flight computer issues it and as a learning environment's
    action is, :mod:`pncag.envs`); the aircraft's limits still act at each stage. Default False: an
    acceleration-kind method (PNCAG) is evaluated at every stage, as the paper integrates it. The NumPy loop
    only; the compiled engines refuse it.

    ``dt`` is at most :data:`MAX_DT` and ``t_max / dt`` at most :data:`MAX_STEPS` (their comments say why).
    """

    dt: float = 0.1
    t_max: float = 600.0
    stop_after_avoidance: bool = False
    command_hold: bool = False

    def __post_init__(self) -> None:
        for name in ("stop_after_avoidance", "command_hold"):
            if not isinstance(getattr(self, name), bool):
                raise InputError(f"{name}: expected True or False, found {getattr(self, name)!r}")
        object.__setattr__(self, "dt", check_positive("dt", self.dt))
        object.__setattr__(self, "t_max", check_positive("t_max", self.t_max))
        if self.dt >= self.t_max:
            raise InputError(f"dt: expected dt < t_max = {self.t_max:g} s, found {self.dt:g}")
        if self.dt > MAX_DT:
            raise InputError(f"dt: expected a step of at most {MAX_DT:g} s (the sampled mode logic needs several "
                             f"samples across the safety circle), found {self.dt:g}")
        if self.t_max > MAX_STEPS * MAX_DT:
            raise InputError(f"t_max: expected at most {MAX_STEPS * MAX_DT:g} s ({MAX_STEPS} steps of the largest "
                             f"step, {MAX_DT:g} s), found {self.t_max:g} s")
        if self.t_max / self.dt > MAX_STEPS:
            raise InputError(f"dt: expected at most {MAX_STEPS} steps of t_max = {self.t_max:g} s (dt >= "
                             f"{self.t_max / MAX_STEPS:g} s), found {self.dt:g} s, {self.t_max / self.dt:.3g} steps")
