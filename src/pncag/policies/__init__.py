"""Avoidance methods behind one interface (:mod:`pncag.policies.base`), and the one table of them
(:mod:`pncag.policies.registry`; ``pncag methods`` prints it).

=====================  ======================================================
name                   method
=====================  ======================================================
``none``               no avoidance (:mod:`~pncag.policies.nominal`)
``pncag``              PNCAG, fixed N (:mod:`~pncag.policies.pncag_law`)
``pncag-optimal``      PNCAG, N from the paper's (33)-(34)
``pncag-direct``       PNCAG, N minimising the closed-loop cost (19)
``pncag-margin``       PNCAG around the cylinder inflated by the surveillance's robust margin
``pncag-horizontal``   PNCAG resolving in the horizontal plane only (3-D)
``pncag-nearer``       PNCAG taking the nearer side against several intruders
``pncag-3d``           BlueSky's 3-D PNCAG against the most urgent intruder
``vo``                 Velocity Obstacle (:mod:`~pncag.policies.velocity_obstacle`)
``orca``               ORCA, RVO2 library (:mod:`~pncag.policies.orca`)
``mvp``                Modified Voltage Potential (:mod:`~pncag.policies.mvp`)
``apf``                artificial potential field (:mod:`~pncag.policies.potential_field`)
=====================  ======================================================

Users' methods: a :class:`~pncag.policies.base.Policy` subclass can be named as ``module:Class``, or
registered by its package in the entry-point group ``pncag.policies``::

    [project.entry-points."pncag.policies"]
    my-method = "my_package.avoid:MyMethod"

and a TOML method file gives it parameters (:mod:`pncag.policies.registry`).
:func:`make_policy` and every command's ``--methods`` accept any of these names.
"""

from __future__ import annotations

from ..core.gains import FixedGain
from ..model.options import GuidanceConfig
from .base import AircraftLimits, CommandKind, Decision, Policy, PolicyContext
from .mvp import ModifiedVoltagePotential
from .nominal import NoAvoidance
from .orca import ORCA
from .pncag_law import PNCAGPolicy
from .potential_field import PotentialField
from .registry import DEFAULTS, ENTRY_POINT_GROUP, REGISTRY, MethodSpec, resolve
from .velocity_obstacle import VelocityObstacle

__all__ = [
    "ENTRY_POINT_GROUP",
    "METHOD_NAMES",
    "REGISTRY",
    "MethodSpec",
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
    "resolve",
]

#: The methods ``pncag compare`` flies by default (:func:`pncag.policies.registry.default_methods`)
METHOD_NAMES = tuple(m for m in DEFAULTS["compare"] if not REGISTRY[m].several_only)


def make_policy(name: str, nav_constant: float = 3.0, weight: float = 0.75) -> Policy:
    """A fresh policy by name (:func:`pncag.policies.registry.resolve`), built from the guidance options
    with ``N = nav_constant`` and ``K = weight`` (the PNCAG variants take them)."""
    return resolve(name).policy(GuidanceConfig(gain=FixedGain(nav_constant), weight=weight))
