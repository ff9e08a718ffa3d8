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

In 3-D the disc is the protection volume: the ellipsoid that contains the cylinder of ``R_P`` and
``H_P``, of semi-axes ``k R_P`` and ``k H_P`` with ``k = sqrt(2)`` (the one PNCAG, VO and ORCA steer
around; the sphere of ``R_P`` without a cylinder), and ``rho = |S r| - k R_P`` with
``S = diag(1, 1, R_P / H_P)``, the distance in the frame where that ellipsoid is the sphere of ``k R_P``
(:func:`pncag.core.guidance3d.to_sphere`); ``rho_0`` is the planar one. The
force is the gradient of the same potential in real coordinates, ``-grad U = -(dU/drho) S^2 r / |S r|``: it
pushes along the ellipsoid's normal, so mostly vertically when the intruder is near in altitude.

Reference: O. Khatib, "Real-time obstacle avoidance for manipulators and
mobile robots", Int. J. Robotics Research 5(1), 1986.
"""

from __future__ import annotations

import numpy as np

from ..core.errors import InputError
from ..core.geometry import norm
from ..core.guidance3d import CYLINDER_MARGIN
from .base import CommandKind, Decision, Policy, fill_absent

__all__ = ["APF_INFLUENCE", "PotentialField"]

#: ``rho_0`` as a multiple of ``R_P``, the default influence distance
APF_INFLUENCE = 5.0


class PotentialField(Policy):
    """Khatib's potential field with the navigation law as the attraction.

    Parameters
    ----------
    influence : float
        ``rho_0`` as a multiple of ``R_P``: the repulsion acts within
        ``rho_0 = influence R_P`` of the safety disc. Default :data:`APF_INFLUENCE`, 5.
    """

    name = "apf"
    commands = CommandKind.ACCELERATION
    dimensions = (2, 3)
    multi = True

    def __init__(self, influence: float = APF_INFLUENCE):
        if not influence > 0:
            raise InputError(f"influence: expected a multiple of R_P > 0, found {influence!r}")
        self.influence = float(influence)

    def reset(self, context) -> None:
        super().reset(context)
        self.rho_0 = self.influence * context.safety_radius
        rho_s = self.rho_0 / 10.0
        self.eta = context.accel_limit * rho_s * rho_s / (1.0 / rho_s - 1.0 / self.rho_0)
        H = context.half_height
        self.scale = None if H is None else np.asarray(context.safety_radius, dtype=float) / np.asarray(H, dtype=float)
        k = 1.0 if H is None else CYLINDER_MARGIN
        self.radius = k * np.asarray(context.safety_radius, dtype=float)  # of the sphere in S's frame

    def _scaled(self, r: np.ndarray) -> np.ndarray:
        """``S r``: in 3-D the vertical axis scaled by R_P / H_P (unchanged in 2-D or for a sphere)."""
        if r.shape[-1] == 2 or self.scale is None:
            return r
        out = r.copy()
        scale = self.scale if r.ndim == 2 else np.asarray(self.scale)[..., None]
        out[..., 2] = r[..., 2] * scale
        return out

    def _pairs(self, p, v, p_T, v_T):
        """The intruders with the intruder axis (M, K, D), absent ones far away, and the radius per pair."""
        if p_T.ndim == 2:
            return p_T[:, None], np.asarray(self.radius)[..., None]
        p_T, _, _ = fill_absent(p, v, p_T, v_T)
        return p_T, np.asarray(self.radius)[..., None]

    def decide(self, t, p, v, p_T, v_T, active) -> Decision:
        p_T, radius = self._pairs(p, v, p_T, v_T)
        rho = norm(self._scaled(p_T - p[:, None])) - radius
        return Decision(resolving=np.any(rho < np.asarray(self.rho_0)[..., None], axis=1) & active)

    def repulsion(self, p: np.ndarray, p_T: np.ndarray) -> np.ndarray:
        """``-grad U`` (M, 2) or (M, 3) [m/s^2], summed over the intruders where ``p_T`` is (M, K, D)."""
        single = p_T.ndim == 2
        if not single:
            p_T, _, _ = fill_absent(p, np.zeros_like(p), p_T, np.zeros_like(p_T))
        r = p_T[:, None] - p[:, None] if single else p_T - p[:, None]
        sr = self._scaled(r)
        R_T = norm(sr)
        col = lambda x: np.asarray(x)[..., None] if np.ndim(x) else x  # noqa: E731 - per ownship -> per pair
        rho = R_T - col(self.radius)
        rho_0, eta = col(self.rho_0), col(self.eta)
        safe_rho = np.where(rho > 0.0, rho, 1.0)
        mag = np.where(
            rho <= 0.0,
            col(self.context.accel_limit),
            np.where(rho < rho_0, eta * (1.0 / safe_rho - 1.0 / rho_0) / (safe_rho * safe_rho), 0.0),
        )
        # along the gradient of rho: S^2 r / |S r| (r / |r| in 2-D), of length 1 in the sphere's frame
        direction = self._scaled(sr) / np.where(R_T > 0.0, R_T, 1.0)[..., None]
        push = -direction * mag[..., None]
        return push[:, 0] if single else push.sum(axis=1)

    def acceleration(self, p, v, p_T, v_T, a_nav) -> np.ndarray:
        return a_nav + self.repulsion(p, p_T)
