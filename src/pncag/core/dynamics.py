"""Point-mass dynamics (35)-(38) of [1]_ and the RK4 step.

The state of one encounter is the vector ``y = [p, v, p_T, v_T]`` of shape
(..., 8): ownship position and velocity, obstacle position and velocity, in
metres and metres per second. The ownship obeys

.. math::

    \\dot x = v\\cos\\psi \\;(35), \\quad \\dot y = v\\sin\\psi \\;(36), \\quad
    \\dot v = -a \\sin(\\psi_{rel} - \\psi) \\;(37), \\quad
    \\dot\\psi = a \\cos(\\psi_{rel} - \\psi) / v \\;(38)

with ``a`` along the counter-clockwise normal of ``v_rel``. In Cartesian form
this is just ``dv/dt = a n_rel`` (docs/paper-notes.md, note 3), which is what is
integrated: it has no singularity at any heading. The printed (38) lacks the
division by ``v`` and has the opposite sign for this choice of normal;
:func:`polar_rates` gives the corrected polar form and is tested against the
Cartesian one. The obstacle flies at constant velocity.

References
----------
.. [1] S.-C. Han and H. Bang, "Proportional navigation-based optimal collision
   avoidance for UAVs", 2004.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

__all__ = ["STATE_SIZE", "pack_state", "unpack_state", "point_mass_derivative", "polar_rates", "rk4_step"]

STATE_SIZE = 8


def pack_state(p: np.ndarray, v: np.ndarray, p_T: np.ndarray, v_T: np.ndarray) -> np.ndarray:
    """Stack ownship and obstacle states into ``y`` of shape (..., 8)."""
    return np.concatenate(np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (p, v, p_T, v_T))), axis=-1)


def unpack_state(y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Views ``(p, v, p_T, v_T)`` of a state of shape (..., 8)."""
    return y[..., 0:2], y[..., 2:4], y[..., 4:6], y[..., 6:8]


def point_mass_derivative(y: np.ndarray, accel_vec: np.ndarray) -> np.ndarray:
    """``dy/dt`` for the point-mass model: ``[v, a, v_T, 0]``.

    Parameters
    ----------
    y : ndarray, shape (..., 8)
    accel_vec : ndarray, shape (..., 2)
        Ownship acceleration [m/s^2].
    """
    _, v, _, v_T = unpack_state(y)
    return np.concatenate([v, accel_vec, v_T, np.zeros_like(v_T)], axis=-1)


def polar_rates(speed: np.ndarray, psi: np.ndarray, accel: np.ndarray, psi_rel: np.ndarray):
    """Speed and heading rates (37)-(38), with the correction of docs/paper-notes.md, note 3.

    Returns ``(v_dot, psi_dot)`` with ``v_dot = -a sin(psi_rel - psi)`` (37)
    and ``psi_dot = a cos(psi_rel - psi) / v`` (38, corrected).
    """
    # (37)
    v_dot = -accel * np.sin(psi_rel - psi)
    # (38), divided by v and with the sign of the counter-clockwise normal
    psi_dot = accel * np.cos(psi_rel - psi) / speed
    return v_dot, psi_dot


def rk4_step(f: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]], y: np.ndarray, h: float):
    """One classical Runge-Kutta step of ``dy/dt = f(y)`` (autonomous).

    ``f`` returns ``(dy, q)``: the state derivative and the rates of side
    quantities (such as ``|a|``) to be integrated with the same weights
    ``(1, 2, 2, 1) / 6``. Returns ``(y_next, q_increment)``.
    """
    k1, q1 = f(y)
    k2, q2 = f(y + 0.5 * h * k1)
    k3, q3 = f(y + 0.5 * h * k2)
    k4, q4 = f(y + h * k3)
    w = h / 6.0
    return y + w * (k1 + 2.0 * k2 + 2.0 * k3 + k4), w * (q1 + 2.0 * q2 + 2.0 * q3 + q4)
