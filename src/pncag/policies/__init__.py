"""Avoidance methods behind one interface (:mod:`pncag.policies.base`).

=================  ======================================================
name               method
=================  ======================================================
``none``           no avoidance (:mod:`~pncag.policies.nominal`)
``pncag``          PNCAG, fixed N (:mod:`~pncag.policies.pncag_law`)
``pncag-optimal``  PNCAG, N from the paper's (33)-(34)
``pncag-direct``   PNCAG, N minimising the closed-loop cost (19)
``vo``             Velocity Obstacle (:mod:`~pncag.policies.velocity_obstacle`)
``orca``           ORCA, RVO2 library (:mod:`~pncag.policies.orca`)
``mvp``            Modified Voltage Potential (:mod:`~pncag.policies.mvp`)
``apf``            artificial potential field (:mod:`~pncag.policies.potential_field`)
=================  ======================================================
"""

from __future__ import annotations

from .base import AircraftLimits, CommandKind, Decision, Policy, PolicyContext
from .mvp import ModifiedVoltagePotential
from .nominal import NoAvoidance
from .orca import ORCA
from .pncag_law import PNCAGPolicy
from .potential_field import PotentialField
from .velocity_obstacle import VelocityObstacle

__all__ = [
    "METHOD_NAMES",
    "AircraftLimits",
    "CommandKind",
    "Decision",
    "ModifiedVoltagePotential",
    "NoAvoidance",
    "ORCA",
    "PNCAGPolicy",
    "Policy",
    "PolicyContext",
    "PotentialField",
    "VelocityObstacle",
    "make_policy",
]

METHOD_NAMES = ("none", "pncag", "pncag-optimal", "pncag-direct", "vo", "orca", "mvp", "apf")


def make_policy(name: str, nav_constant: float = 3.0, weight: float = 0.75) -> Policy:
    """A fresh policy by name (see the table above); N and K apply to the PNCAG variants."""
    if name == "none":
        return NoAvoidance()
    if name == "pncag":
        return PNCAGPolicy(nav_constant=nav_constant)
    if name == "pncag-optimal":
        return PNCAGPolicy(weight=weight, gain="paper")
    if name == "pncag-direct":
        return PNCAGPolicy(weight=weight, gain="direct")
    if name == "vo":
        return VelocityObstacle()
    if name == "orca":
        return ORCA()
    if name == "mvp":
        return ModifiedVoltagePotential()
    if name == "apf":
        return PotentialField()
    raise ValueError(f"method: expected one of {', '.join(METHOD_NAMES)}, found {name!r}")
