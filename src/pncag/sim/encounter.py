"""PNCAG on :class:`~pncag.model.Encounter` objects: the closed loop of :mod:`pncag.sim.loop` with
:class:`~pncag.policies.pncag_law.PNCAGPolicy`, configured by :class:`~pncag.model.GuidanceConfig`.

Each encounter is one ownship, its goal and one constant-velocity obstacle, integrated with fixed-step RK4
on the Cartesian point-mass model (:mod:`pncag.core.dynamics`). At the start of every step the supervisor
(:mod:`pncag.core.supervisor`) decides the mode of Table 1 and sec. 2.2, which is then held over the step;
the command itself is evaluated at every RK4 stage. When avoidance starts, the tangent (left or right)
and the navigation constant are latched for the episode; with
:class:`~pncag.core.gains.PaperOptimalGain` N is computed from (33)-(34) at that moment.

The aircraft is the paper's: no speed envelope, and an acceleration limit only where the guidance sets
one (``GuidanceConfig.accel_limit``, in both modes). The time series of every encounter are recorded
by default, for the figures.
"""

from __future__ import annotations

import numpy as np

from ..core.errors import InputError
from ..model import Encounter, GuidanceConfig, NavigationConfig, SimulationConfig
from ..model.intruders import ConstantVelocityIntruders, IntruderModel
from ..model.options import ROBUST_TERMS
from ..policies.base import AircraftLimits
from ..policies.pncag_law import PNCAGPolicy
from .loop import simulate
from .result import SimulationResult

__all__ = ["simulate_encounter", "simulate_encounters", "simulate_guided"]


def _as_sequence(value, n: int, kind: type, name: str) -> list:
    if isinstance(value, kind):
        return [value] * n
    items = list(value)
    if len(items) != n:
        raise InputError(f"{name}: expected one {kind.__name__} or {n} of them, found {len(items)}")
    for i, item in enumerate(items):
        if not isinstance(item, kind):
            raise TypeError(f"{name}[{i}]: expected {kind.__name__}, found {type(item).__name__}")
    return items


def simulate_encounter(
    encounter: Encounter,
    guidance: GuidanceConfig | None = None,
    navigation: NavigationConfig | None = None,
    simulation: SimulationConfig | None = None,
    *,
    record: bool = True,
) -> SimulationResult:
    """Simulate one encounter under PNCAG: a :class:`~pncag.sim.result.SimulationResult` of one row."""
    return simulate_encounters([encounter], guidance, navigation, simulation, record=record)


def simulate_encounters(
    encounters,
    guidance: GuidanceConfig | list[GuidanceConfig] | None = None,
    navigation: NavigationConfig | None = None,
    simulation: SimulationConfig | None = None,
    *,
    record: bool = True,
) -> SimulationResult:
    """Simulate independent encounters side by side under PNCAG.

    Parameters
    ----------
    encounters : Encounter or sequence of Encounter
    guidance : GuidanceConfig or sequence of GuidanceConfig, optional
        One for all encounters, or one each (``R_P``, the gain and the acceleration limit may differ
        between encounters).
    navigation, simulation : optional
        Shared by all encounters (``simulation.stop_after_avoidance`` ends each run when its first avoidance
        episode ends).
    record : bool
        Keep the time series of every encounter (``result.trajectories``).

    Returns
    -------
    SimulationResult
        Row ``i`` equals ``simulate_encounter(encounters[i], guidance[i])``.
    """
    encounters = [encounters] if isinstance(encounters, Encounter) else list(encounters)
    M = len(encounters)
    if M == 0:
        raise InputError("encounters: expected at least one Encounter, found none")
    encounters = _as_sequence(encounters, M, Encounter, "encounters")
    intruders = ConstantVelocityIntruders(np.array([e.obstacle_position for e in encounters]),
                                          np.array([e.obstacle_velocity for e in encounters]))
    return simulate_guided([e.ownship_position for e in encounters], [e.ownship_velocity for e in encounters],
                           [e.goal for e in encounters], intruders, guidance, navigation, simulation,
                           record=record)


def simulate_guided(
    ownship_position,
    ownship_velocity,
    goal,
    intruders: IntruderModel,
    guidance: GuidanceConfig | list[GuidanceConfig] | None = None,
    navigation: NavigationConfig | None = None,
    simulation: SimulationConfig | None = None,
    *,
    record: bool = True,
) -> SimulationResult:
    """PNCAG configured by ``guidance`` (one, or one per encounter) in the closed loop, against any intruder
    model: the paper's aircraft, with the guidance's acceleration limit, protection volume, sensor range,
    look-ahead, avoidance plane and the robust PNCAG's terms. :func:`simulate_encounters` is this for
    constant-velocity obstacles."""
    M = len(ownship_position)
    guidances = _as_sequence(guidance or GuidanceConfig(), M, GuidanceConfig, "guidance")
    a_lim = tuple(np.inf if g.accel_limit is None else g.accel_limit for g in guidances)
    shared = {(g.detection_range, g.look_ahead, g.avoidance_plane, g.margin, g.half_height is None,
               g.vertical_speed_limit, g.vertical_accel_limit) + tuple(getattr(g, t) for t in ROBUST_TERMS)
              for g in guidances}
    if len(shared) > 1:
        raise InputError("guidance: expected the same detection_range, look_ahead, avoidance_plane, margin, "
                         "vertical limits, the robust terms and a half_height in all or none of the "
                         "encounters, found them differing")
    g0 = guidances[0]
    volume = {"safety_radius": np.array([g.safety_radius for g in guidances])}
    if g0.half_height is not None:
        volume["half_height"] = np.array([g.half_height for g in guidances])
    return simulate(
        PNCAGPolicy([g.gain for g in guidances], detection_range=g0.detection_range, look_ahead=g0.look_ahead,
                    margin=g0.margin, plane=g0.avoidance_plane, **{t: getattr(g0, t) for t in ROBUST_TERMS}),
        ownship_position,
        ownship_velocity,
        goal,
        intruders,
        per_encounter=volume,
        limits=AircraftLimits.none(a_lim, g0.vertical_speed_limit, g0.vertical_accel_limit),
        navigation=navigation,
        simulation=simulation,
        record=True if record else None,
    )
