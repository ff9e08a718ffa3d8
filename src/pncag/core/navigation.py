"""Navigation-mode guidance: flying the ownship to its goal.

The paper [1]_ has a navigation mode (Table 1) but does not say how the
aircraft flies to its goal in it. Two standard laws are offered; both turn
the velocity (the command is normal to ``v``, so the speed is held) and
both are bounded by a turn-rate limit ``omega_max``:

* :attr:`NavigationLaw.PURSUIT` (default): heading pursuit,
  ``psi_dot = clip(k sin(lambda - psi), +-omega_max)`` while the goal is
  ahead (``cos(lambda - psi) >= 0``) and a full-rate turn towards it
  (``+-omega_max``, by the sign of ``sin(lambda - psi)``; left if the goal is
  exactly behind) otherwise, where ``lambda`` is the bearing of the goal
  and ``k`` the pursuit gain [1/s]. It flies to a fixed goal from any
  heading. The sine needs no arctangent, so the compiled engine vectorises.
* :attr:`NavigationLaw.PN`: proportional navigation on the line of sight to
  the goal, ``a = N_g |v| lambda_dot``; the classic missile law. From a
  heading error above 90 degrees it may circle, so pursuit is the default.

An aircraft that has a trajectory of its own (an encounter model's,
:mod:`pncag.scenarios.model_encounters`) follows it instead, by
:func:`track_command`: ``a = a_ref + 2 omega (v_ref - v) + omega^2 (p_ref - p)``,
the reference's acceleration and a critically damped feedback on its errors.
On the reference it flies the reference exactly; after an avoidance it
returns to it, with a time constant ``1 / omega``.

Pure, batched functions in SI units and radians.

References
----------
.. [1] S.-C. Han and H. Bang, "Proportional navigation-based optimal collision
   avoidance for UAVs", 2004.
"""

from __future__ import annotations

from enum import Enum

import numpy as np

from .errors import InputError
from .geometry import cross2, dot2, norm2, perp
from .guidance import saturate

__all__ = ["NavigationLaw", "TRACK_OMEGA", "navigation_command", "track_command"]

#: The return to the reference trajectory [rad/s]: a 10 s time constant.
TRACK_OMEGA = 0.1


class NavigationLaw(str, Enum):
    """Law used in navigation mode."""

    PURSUIT = "pursuit"
    PN = "pn"


def navigation_command(
    p: np.ndarray,
    v: np.ndarray,
    goal: np.ndarray,
    law: NavigationLaw,
    gain: float,
    max_turn_rate: float,
    accel_limit: float | np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Acceleration that steers the ownship towards ``goal``.

    Parameters
    ----------
    p, v, goal : ndarray, shape (..., 2)
        Ownship position [m], velocity [m/s] and goal [m].
    law : NavigationLaw
    gain : float
        Pursuit gain ``k`` [1/s], or the PN constant ``N_g`` [-].
    max_turn_rate : float
        ``omega_max`` [rad/s]; the lateral acceleration is at most
        ``|v| omega_max``.
    accel_limit : float, ndarray or None
        Saturation of ``|a|`` [m/s^2], as for the avoidance command.

    Returns
    -------
    accel : ndarray, shape (...)
        Signed magnitude along the counter-clockwise normal of ``v``.
    accel_vec : ndarray, shape (..., 2)
    """
    p, v, goal = (np.asarray(x, dtype=float) for x in (p, v, goal))
    if v.shape[-1] == 3:
        return _navigation_command3(p, v, goal, law, gain, max_turn_rate, accel_limit)
    d = goal - p
    speed = norm2(v)
    if law is NavigationLaw.PURSUIT:
        # sin and cos of the heading error lambda - psi, frame free
        c = cross2(v, d)
        dv = speed * norm2(d)
        sin_err = c / np.where(dv > 0.0, dv, 1.0)
        ahead = dot2(v, d) >= 0.0
        demand = np.where(ahead, gain * sin_err, np.where(c < 0.0, -max_turn_rate, max_turn_rate))
        turn = np.minimum(np.maximum(demand, -max_turn_rate), max_turn_rate)
    elif law is NavigationLaw.PN:
        d2 = dot2(d, d)
        lam_dot = cross2(v, d) / np.where(d2 > 0.0, d2, 1.0)
        turn = np.minimum(np.maximum(gain * lam_dot, -max_turn_rate), max_turn_rate)
    else:  # pragma: no cover - Enum is closed
        raise InputError(f"unknown navigation law {law!r}")
    accel = saturate(speed * turn, accel_limit)
    return accel, accel[..., None] * perp(v) / np.where(speed > 0.0, speed, 1.0)[..., None]


def _navigation_command3(p, v, goal, law, gain, max_turn_rate, accel_limit):
    """The same laws in 3-D: the velocity turns in the plane of ``v`` and the line to the goal, about
    ``n = (v x d) / |v x d|``, at the planar rate (``|v x d|`` in place of the planar signed cross product);
    the acceleration is along ``n x v``. With a goal exactly behind, the turn is the planar one, to the left
    in the horizontal plane (``n = z`` made normal to ``v``). In a horizontal scene ``n = sign(c) z`` and
    every number is the planar law's: the magnitude is the same up to the sign, which ``n`` carries.

    Returns the acceleration's magnitude (>= 0, along ``n x v``) and the vector, shape (..., 3).
    """
    from .guidance3d import cross3, dot3, norm3

    d = goal - p
    speed = norm3(v)
    c = cross3(v, d)
    c_size = norm3(c)
    if law is NavigationLaw.PURSUIT:
        dv = speed * norm3(d)
        sin_err = c_size / np.where(dv > 0.0, dv, 1.0)
        ahead = dot3(v, d) >= 0.0
        demand = np.where(ahead, gain * sin_err, max_turn_rate)
    elif law is NavigationLaw.PN:
        d2 = dot3(d, d)
        demand = gain * c_size / np.where(d2 > 0.0, d2, 1.0)
    else:  # pragma: no cover - Enum is closed
        raise InputError(f"unknown navigation law {law!r}")
    turn = np.minimum(demand, max_turn_rate)
    # the axis of the turn; a goal on the line of v (ahead: no turn; behind: a left turn)
    z = np.zeros_like(v)
    z[..., 2] = 1.0
    left = z - (dot3(z, v) / np.where(speed > 0.0, speed * speed, 1.0))[..., None] * v
    left_size = norm3(left)
    left = np.where((left_size > 0.0)[..., None], left / np.where(left_size > 0.0, left_size, 1.0)[..., None],
                    np.array([1.0, 0.0, 0.0]))
    n = np.where((c_size > 0.0)[..., None], c / np.where(c_size > 0.0, c_size, 1.0)[..., None], left)
    accel = saturate(speed * turn, accel_limit)
    return accel, accel[..., None] * cross3(n, v) / np.where(speed > 0.0, speed, 1.0)[..., None]


def track_command(p, v, p_ref, v_ref, a_ref, omega: float = TRACK_OMEGA) -> np.ndarray:
    """The acceleration that follows a reference trajectory (see the module docs), shape (..., D)."""
    return a_ref + (2.0 * omega) * (v_ref - v) + (omega * omega) * (p_ref - p)
