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

Users' methods: a :class:`~pncag.policies.base.Policy` subclass that takes no
arguments can be named as ``module:Class``, or registered by its package in
the entry-point group ``pncag.policies``::

    [project.entry-points."pncag.policies"]
    my-method = "my_package.avoid:MyMethod"

:func:`make_policy` and ``pncag compare --methods`` accept either name.
"""

from __future__ import annotations

import importlib
from importlib.metadata import entry_points
from typing import Callable

from ..core.errors import InputError
from ..core.gains import DirectOptimalGain, FixedGain, PaperOptimalGain
from .base import AircraftLimits, CommandKind, Decision, Policy, PolicyContext
from .mvp import ModifiedVoltagePotential
from .nominal import NoAvoidance
from .orca import ORCA
from .pncag_law import PNCAGPolicy
from .potential_field import PotentialField
from .velocity_obstacle import VelocityObstacle

__all__ = [
    "ENTRY_POINT_GROUP",
    "EXTRA_METHODS",
    "METHODS",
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

#: The built-in methods: name -> factory of (N, K).
METHODS: dict[str, Callable[[float, float], Policy]] = {
    "none": lambda N, K: NoAvoidance(),
    "pncag": lambda N, K: PNCAGPolicy(FixedGain(N)),
    "pncag-optimal": lambda N, K: PNCAGPolicy(PaperOptimalGain(K)),
    "pncag-direct": lambda N, K: PNCAGPolicy(DirectOptimalGain(K)),
    "vo": lambda N, K: VelocityObstacle(),
    "orca": lambda N, K: ORCA(),
    "mvp": lambda N, K: ModifiedVoltagePotential(),
    "apf": lambda N, K: PotentialField(),
}
METHOD_NAMES = tuple(METHODS)
#: Further built-in methods, by name only (not in the default lists): PNCAG with the nearer side against
#: several intruders (:class:`PNCAGPolicy` ``side_rule="nearer"``)
EXTRA_METHODS: dict[str, Callable[[float, float], Policy]] = {
    "pncag-nearer": lambda N, K: PNCAGPolicy(FixedGain(N), side_rule="nearer"),
}
ENTRY_POINT_GROUP = "pncag.policies"


def _user_class(name: str) -> type:
    """The Policy subclass that ``name`` names, as ``module:Class`` or an entry point."""
    registered = {ep.name: ep for ep in entry_points(group=ENTRY_POINT_GROUP)}
    if name in registered:
        cls = registered[name].load()
    elif ":" in name:
        module, _, attr = name.partition(":")
        try:
            cls = getattr(importlib.import_module(module), attr)
        except (ImportError, AttributeError) as exc:
            raise InputError(f"method: cannot load {name!r} as module:Class ({exc})") from None
    else:
        known = ", ".join(METHOD_NAMES + tuple(EXTRA_METHODS) + tuple(sorted(registered)))
        raise InputError(f"method: expected one of {known}, or module:Class, found {name!r}")
    if not (isinstance(cls, type) and issubclass(cls, Policy)):
        raise InputError(f"method: expected {name!r} to name a subclass of pncag.policies.Policy, found {cls!r}")
    return cls


def make_policy(name: str, nav_constant: float = 3.0, weight: float = 0.75) -> Policy:
    """A fresh policy by name: a built-in (see the table above; N and K apply to the PNCAG
    variants), an entry point of the group ``pncag.policies``, or ``module:Class``."""
    if name in METHODS:
        return METHODS[name](nav_constant, weight)
    if name in EXTRA_METHODS:
        policy = EXTRA_METHODS[name](nav_constant, weight)
        policy.name = name
        return policy
    policy = _user_class(name)()
    if not getattr(policy, "name", None):
        policy.name = name
    return policy
