"""PNCAG as a policy: the law (1) with the mode logic of Table 1, as the reference simulator flies it.

The decision at the start of each step is the mode transition of
:func:`pncag.core.guidance.next_mode`; on entering avoidance the tangent is
chosen and latched (:func:`pncag.core.geometry.avoidance_side`) and the
navigation constant fixed for the episode. The command
(:func:`pncag.core.guidance.pncag_command`) is evaluated at every
Runge-Kutta stage. With a constant-velocity intruder the policy simulator
therefore reproduces :func:`pncag.sim.encounter.simulate_encounters`
(tested to 1e-9).

Three gain choices:

* ``PNCAGPolicy(nav_constant=N)``: a fixed N (default 3);
* ``PNCAGPolicy(weight=K, gain="paper")``: N from (33)-(34) as printed,
  solved at each entry into avoidance from the geometry then;
* ``PNCAGPolicy(weight=K, gain="direct")``: the minimiser of the closed-loop
  cost (19), ``N* = 1 + 1/sqrt(1 - K)`` (:func:`pncag.core.gains.closed_form_optimum`,
  which the closed-loop optimiser :func:`pncag.sim.tuning.direct_optimal_nav_constant`
  reproduces numerically).

Equations (33)-(34) have no root with ``N > 1`` for some geometries (for
instance a re-entry into avoidance with ``xi_0`` near 0 and an intruder
several times faster than the relative speed). The batch engine refuses
such a run; this policy, meant for comparisons over many encounters, falls
back to the direct optimum for that episode and counts it in
:attr:`PNCAGPolicy.fallbacks`.
"""

from __future__ import annotations

import numpy as np

from ..core.gains import (
    NoOptimalGainError,
    check_nav_constant,
    check_weight,
    closed_form_optimum,
    paper_gain_at_entry,
)
from ..core.geometry import avoidance_side
from ..core.guidance import Mode, next_mode, pncag_command
from ..sim.config import DEFAULT_NAV_CONSTANT
from .base import CommandKind, Decision, Policy

__all__ = ["PNCAGPolicy"]

_AVOID = int(Mode.AVOIDANCE)
_GAINS = ("fixed", "paper", "direct")


class PNCAGPolicy(Policy):
    """PNCAG with a fixed, paper-optimal or directly optimal navigation constant.

    Parameters
    ----------
    nav_constant : float
        N for ``gain="fixed"`` (> 1, eq. (10)).
    weight : float or None
        K in [0, 1) of the cost (19), for ``gain="paper"`` or ``"direct"``.
    gain : {"fixed", "paper", "direct"}

    Attributes
    ----------
    fallbacks : int
        Episodes of the last run in which (33)-(34) had no root and the
        direct optimum was used (``gain="paper"`` only).
    """

    commands = CommandKind.ACCELERATION

    def __init__(self, nav_constant: float = DEFAULT_NAV_CONSTANT, weight: float | None = None, gain: str = "fixed"):
        if gain not in _GAINS:
            raise ValueError(f"gain: expected one of {', '.join(_GAINS)}, found {gain!r}")
        self.gain = gain
        if gain == "fixed":
            self.nav_constant = check_nav_constant(nav_constant)
            self.weight = None
        else:
            if weight is None:
                raise ValueError(f"weight: expected K in [0, 1) for gain={gain!r}, found None")
            self.weight = check_weight(weight)
            self.nav_constant = closed_form_optimum(self.weight) if gain == "direct" else None
        self.name = {"fixed": "pncag", "paper": "pncag-optimal", "direct": "pncag-direct"}[gain]

    def __repr__(self) -> str:
        if self.gain == "fixed":
            return f"PNCAGPolicy(nav_constant={self.nav_constant})"
        return f"PNCAGPolicy(weight={self.weight}, gain={self.gain!r})"

    def reset(self, context) -> None:
        super().reset(context)
        M = len(context)
        self.mode = np.zeros(M, dtype=np.int8)
        self.side = -np.ones(M)
        self.N = np.full(M, np.nan)
        self.fallbacks = 0

    def decide(self, t, p, v, p_T, v_T, active) -> Decision:
        r = p_T - p
        v_rel = v - v_T
        R_P = self.context.safety_radius
        new_mode = np.where(active, next_mode(self.mode, r, v_rel, R_P), self.mode).astype(np.int8)
        entering = (new_mode == _AVOID) & (self.mode != _AVOID)
        if entering.any():
            self.side = np.where(entering, avoidance_side(r, v_rel), self.side)
            if self.nav_constant is not None:
                self.N = np.where(entering, self.nav_constant, self.N)
            else:
                for i in np.flatnonzero(entering):
                    try:
                        self.N[i] = paper_gain_at_entry(self.weight, r[i], v_rel[i], v_T[i], R_P[i], self.side[i])
                    except NoOptimalGainError:
                        self.N[i] = closed_form_optimum(self.weight)
                        self.fallbacks += 1
        self.mode = new_mode
        return Decision(resolving=new_mode == _AVOID)

    def acceleration(self, p, v, p_T, v_T, a_nav) -> np.ndarray:
        N = np.where(self.mode == _AVOID, self.N, 2.0)
        return pncag_command(
            p_T - p, v - v_T, self.context.safety_radius, N, self.side, self.context.dt,
            self.context.limits.accel_limit,
        ).accel_vec
