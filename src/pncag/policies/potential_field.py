"""Artificial potential field (Khatib, 1986).

The goal attracts and the intruder's safety disc repels. The repulsive
potential is Khatib's FIRAS function of the distance to the disc,
``rho = |r| - R_P``, with influence distance ``rho_0``:

``U = eta / 2 (1 / rho - 1 / rho_0)^2`` for ``rho < rho_0``, else 0,

whose force ``-grad U = eta (1/rho - 1/rho_0) / rho^2 * (-r_hat)`` pushes the
ownship straight away from the intruder. The attraction is the shared
navigation law's acceleration (the same goal-seeking as every method), so
the command is ``a = a_nav + a_rep``, saturated at the acceleration limit.
The policy is resolving wherever ``rho < rho_0``.

The gain ``eta`` is set so that the repulsion alone reaches the
acceleration limit at ``rho = rho_0 / 10``. Inside the disc (``rho <= 0``)
the repulsion is the full acceleration limit, straight away.

Reference: O. Khatib, "Real-time obstacle avoidance for manipulators and
mobile robots", Int. J. Robotics Research 5(1), 1986.
"""

from __future__ import annotations

import numpy as np

from ..core.errors import InputError
from ..core.geometry import norm2
from .base import CommandKind, Decision, Policy

__all__ = ["PotentialField"]


class PotentialField(Policy):
    """Khatib's potential field with the navigation law as the attraction.

    Parameters
    ----------
    influence : float
        ``rho_0`` as a multiple of ``R_P``: the repulsion acts within
        ``rho_0 = influence R_P`` of the safety disc. Default 5.
    """

    name = "apf"
    commands = CommandKind.ACCELERATION

    def __init__(self, influence: float = 5.0):
        if not influence > 0:
            raise InputError(f"influence: expected a multiple of R_P > 0, found {influence!r}")
        self.influence = float(influence)

    def reset(self, context) -> None:
        super().reset(context)
        self.rho_0 = self.influence * context.safety_radius
        rho_s = self.rho_0 / 10.0
        self.eta = context.accel_limit * rho_s * rho_s / (1.0 / rho_s - 1.0 / self.rho_0)

    def decide(self, t, p, v, p_T, v_T, active) -> Decision:
        rho = norm2(p_T - p) - self.context.safety_radius
        return Decision(resolving=(rho < self.rho_0) & active)

    def repulsion(self, p: np.ndarray, p_T: np.ndarray) -> np.ndarray:
        """``-grad U`` (M, 2) [m/s^2]."""
        r = p_T - p
        R_T = norm2(r)
        rho = R_T - self.context.safety_radius
        safe_rho = np.where(rho > 0.0, rho, 1.0)
        mag = np.where(
            rho <= 0.0,
            self.context.accel_limit,
            np.where(rho < self.rho_0, self.eta * (1.0 / safe_rho - 1.0 / self.rho_0) / (safe_rho * safe_rho), 0.0),
        )
        return -r / np.where(R_T > 0.0, R_T, 1.0)[:, None] * mag[:, None]

    def acceleration(self, p, v, p_T, v_T, a_nav) -> np.ndarray:
        return a_nav + self.repulsion(p, p_T)
