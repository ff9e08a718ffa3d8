"""The PNCAG guidance law and its mode logic (Han & Bang 2004, sec. 2).

Notation follows the paper (see :mod:`pncag.core.geometry`). All functions
are pure, batched over leading axes, SI units and radians.

The law steers the relative velocity ``v_rel`` onto the collision avoidance
vector (the tangent from the ownship to the safety circle of radius ``R_P``
around the obstacle) by proportional navigation:

.. math::

    a = N |v_{rel}| \\dot\\theta \\qquad (1)

applied normal to ``v_rel``, so that ``dpsi_rel/dt = N theta_dot`` (15).

References
----------
.. [1] S.-C. Han and H. Bang, "Proportional navigation-based optimal collision
   avoidance for UAVs", 2004.
"""

from __future__ import annotations

from enum import IntEnum
from typing import NamedTuple

import numpy as np

from .geometry import (
    avoidance_direction,
    cone_half_angle,
    cross2,
    dot2,
    in_obstacle_cone,
    norm2,
    perp,
    tangent_length,
)

__all__ = [
    "Mode",
    "PNCommand",
    "theta_dot",
    "theta_dot_paper",
    "xi_dot",
    "pncag_command",
    "avoidance_complete",
    "next_mode",
    "saturate",
]

#: Relative floor on the tangent length (times R_P) that only guards 0/0.
LENGTH_GUARD = 1e-9


class Mode(IntEnum):
    """Guidance mode of Table 1 in [1]_."""

    NAVIGATION = 0
    AVOIDANCE = 1


class PNCommand(NamedTuple):
    """PNCAG command for one evaluation (all arrays, batched).

    Attributes
    ----------
    accel : ndarray, shape (...)
        Signed magnitude along the counter-clockwise normal of ``v_rel``
        [m/s^2], after saturation.
    accel_vec : ndarray, shape (..., 2)
        The acceleration vector [m/s^2].
    theta_dot : ndarray, shape (...)
        Rate of the avoidance direction as used by the law [rad/s] (with
        the tangent-length floor; 0 once the obstacle is no longer ahead).
    """

    accel: np.ndarray
    accel_vec: np.ndarray
    theta_dot: np.ndarray


def theta_dot(
    r: np.ndarray, v_rel: np.ndarray, R_P: np.ndarray, side: np.ndarray, min_length: np.ndarray = 0.0
) -> np.ndarray:
    """Rate of the collision avoidance direction, in a frame-free form.

    .. math::

        \\dot\\theta = \\frac{|v_{rel}| \\sin(\\theta - \\psi_{rel})}
                            {\\sqrt{R_T^2 - R_P^2}}

    This equals ``phi_dot + s gamma_dot`` with
    ``phi_dot = (r x r_dot) / R_T^2``, ``r_dot = -v_rel`` and
    ``gamma_dot = -R_P R_T_dot / (R_T sqrt(R_T^2 - R_P^2))`` for either
    tangent ``s`` (docs/paper-notes.md, note 1): the tangent line turns with the component
    of ``v_rel`` normal to it, over the tangent length. It is the paper's
    eq. (2)/(43) without the division by ``R_T cos(phi)``, which is singular
    whenever the LOS lies along the frame's y axis.

    Parameters
    ----------
    r, v_rel : ndarray, shape (..., 2)
    R_P : array_like
        Safety distance [m].
    side : array_like
        +1 or -1, the tangent (see :func:`~pncag.core.geometry.avoidance_side`).
    min_length : array_like, optional
        Floor on the tangent length [m], see :func:`pncag_command`. The
        tangent length is always floored at ``1e-9 R_P`` so that the
        grazing point (0/0) returns a finite number, never NaN.
    """
    r = np.asarray(r, dtype=float)
    v_rel = np.asarray(v_rel, dtype=float)
    R_P = np.asarray(R_P, dtype=float)
    u = avoidance_direction(r, R_P, side)
    L = np.maximum(np.maximum(tangent_length(norm2(r), R_P), min_length), LENGTH_GUARD * R_P)
    # |v_rel| sin(theta - psi_rel) = v_rel x u_theta
    return cross2(v_rel, u) / L


def theta_dot_paper(r: np.ndarray, v_rel: np.ndarray, R_P: np.ndarray, side: np.ndarray) -> np.ndarray:
    """Eq. (2)/(43) of [1]_ as printed, generalised to either tangent.

    .. math::

        \\dot\\theta = -\\left(\\frac{v_{rel}\\sin\\psi_{rel}}{R_T\\cos\\phi}
                       + \\frac{\\dot R_T}{R_T}(\\tan\\phi + s\\tan\\gamma)\\right)

    Here ``(x, y) = r`` is the obstacle's position relative to the ownship
    (39)-(41). It is undefined where ``cos(phi) = 0`` (NaN is returned
    there) and outside the safety circle only; it exists to test
    :func:`theta_dot` against the printed equation.
    """
    r = np.asarray(r, dtype=float)
    v_rel = np.asarray(v_rel, dtype=float)
    R_T = norm2(r)
    phi = np.arctan2(r[..., 1], r[..., 0])
    psi_rel = np.arctan2(v_rel[..., 1], v_rel[..., 0])
    gamma = cone_half_angle(R_T, R_P)
    R_T_dot = -dot2(r, v_rel) / R_T
    cos_phi = np.cos(phi)
    with np.errstate(divide="ignore", invalid="ignore"):
        value = -(
            norm2(v_rel) * np.sin(psi_rel) / (R_T * cos_phi)
            + R_T_dot / R_T * (np.tan(phi) + np.asarray(side) * np.tan(gamma))
        )
    return np.where(np.abs(cos_phi) > 1e-12, value, np.nan)


def xi_dot(r: np.ndarray, v_rel: np.ndarray, R_P: np.ndarray, side: np.ndarray, N: float) -> np.ndarray:
    """Rate of the heading error ``xi = theta - psi_rel`` under the law, exact form.

    From (9), ``xi_dot = (1 - N) theta_dot``; with :func:`theta_dot` this is

    .. math:: \\dot\\xi = (1 - N) |v_{rel}| \\sin\\xi / \\sqrt{R_T^2 - R_P^2}

    so ``N > 1`` (10) drives ``xi`` to 0 (docs/paper-notes.md, note 1). The paper's
    approximate (5), ``theta_dot = -(R_dot/R) tan(xi)``, agrees to first
    order in ``xi``.
    """
    return (1.0 - N) * theta_dot(r, v_rel, R_P, side)


def saturate(accel: np.ndarray, limit: float | np.ndarray | None) -> np.ndarray:
    """Clip a signed acceleration magnitude to ``[-limit, limit]`` (None: no limit)."""
    if limit is None:
        return np.asarray(accel, dtype=float)
    lim = np.asarray(limit, dtype=float)
    return np.minimum(np.maximum(accel, -lim), lim)


def pncag_command(
    r: np.ndarray,
    v_rel: np.ndarray,
    R_P: float | np.ndarray,
    N: float | np.ndarray,
    side: np.ndarray,
    dt: float = 0.0,
    accel_limit: float | np.ndarray | None = None,
) -> PNCommand:
    """PN collision avoidance command (1): ``a = N |v_rel| theta_dot``.

    The command is applied along the counter-clockwise normal of ``v_rel``,
    so ``psi_rel_dot = a / |v_rel| = N theta_dot`` (15) and ``|v_rel|`` is
    constant while the obstacle's velocity is.

    Departures from the printed law, each deliberate (docs/paper-notes.md, note 2):

    * **Grazing (0/0).** After convergence ``v_rel`` lies along the tangent
      and ``sqrt(R_T^2 - R_P^2) -> 0`` as the relative path touches the
      circle. The tangent length is floored at ``N |v_rel| dt``. With that
      floor one guidance step rotates ``v_rel`` by at most
      ``sin(theta - psi_rel)``, i.e. never past the tangent, so the discrete
      law cannot overshoot into the circle; the floor vanishes as
      ``dt -> 0`` and then the law is the paper's. In continuous time the
      heading error decays as ``xi ~ L^(N-1)`` and the command as
      ``L^(N-2)``, so for ``N > 2`` the floor only acts where the command
      is already near zero. A further floor of ``1e-9 R_P`` guards the
      exact 0/0; no NaN is produced anywhere.
    * **Opening range.** When the obstacle is no longer ahead
      (``r . v_rel <= 0``) there is no collision course to steer off and
      the command is zero. Outside the circle the mode logic ends avoidance
      at that point anyway; inside it (the path dipped a hair below ``R_P``
      in discrete time) this lets the ownship leave in a straight relative
      line until ``R_T >= R_P``, instead of steering the relative velocity
      normal to the LOS (gamma = pi/2) and orbiting the obstacle for ever,
      never meeting condition 1.

    Parameters
    ----------
    r, v_rel : ndarray, shape (..., 2)
        Line of sight and relative velocity.
    R_P : float or ndarray
        Safety distance [m].
    N : float or ndarray
        Navigation constant, > 1 (10).
    side : ndarray
        Tangent (+1 left, -1 right), see
        :func:`~pncag.core.geometry.avoidance_side`.
    dt : float
        Guidance update step [s] for the tangent-length floor; 0 gives the
        printed law.
    accel_limit : float, ndarray or None
        Saturation of ``|a|`` [m/s^2].
    """
    r = np.asarray(r, dtype=float)
    v_rel = np.asarray(v_rel, dtype=float)
    w = norm2(v_rel)
    td = theta_dot(r, v_rel, R_P, side, min_length=np.asarray(N) * w * dt)
    ahead = dot2(r, v_rel) > 0.0
    # (1) a = N v_rel theta_dot
    a = saturate(np.where(ahead, N * w * td, 0.0), accel_limit)
    n_rel = perp(v_rel) / np.where(w > 0.0, w, 1.0)[..., None]
    return PNCommand(accel=a, accel_vec=a[..., None] * n_rel, theta_dot=np.where(ahead, td, 0.0))


def avoidance_complete(r: np.ndarray, v_rel: np.ndarray, R_P: np.ndarray) -> np.ndarray:
    """Sufficient condition for collision avoidance (sec. 2.2 of [1]_).

    True where all three conditions hold:

    1. ``R_T >= R_P``;
    2. ``v_rel`` is outside the obstacle cone;
    3. the obstacle is behind the relative velocity: ``r . v_rel < 0``
       (docs/paper-notes.md, note 6: the printed test with ``atan((y_T-y)/(x_T-x))`` is
       ambiguous by pi; this is the same statement without angles).

    Condition 3 implies condition 2; both are evaluated, as printed.
    """
    r = np.asarray(r, dtype=float)
    v_rel = np.asarray(v_rel, dtype=float)
    cond1 = norm2(r) >= R_P
    cond2 = ~in_obstacle_cone(r, v_rel, R_P)
    cond3 = dot2(r, v_rel) < 0.0
    return cond1 & cond2 & cond3


def next_mode(mode: np.ndarray, r: np.ndarray, v_rel: np.ndarray, R_P: np.ndarray, may_enter=True) -> np.ndarray:
    """Mode transition of Table 1 and sec. 2.2, with hysteresis.

    Navigation switches to avoidance when ``v_rel`` enters the obstacle
    cone (and ``may_enter``: the intruder is seen and the conflict is within
    the look-ahead time, see :func:`pncag.core.supervisor.transition`);
    avoidance switches back only when :func:`avoidance_complete` holds.
    Between the two (``v_rel`` on or just outside the cone edge, the
    obstacle still ahead) the mode is kept, so it never chatters.
    """
    mode = np.asarray(mode)
    avoid = int(Mode.AVOIDANCE)
    enter = in_obstacle_cone(r, v_rel, R_P) & may_enter
    leave = avoidance_complete(r, v_rel, R_P)
    return np.where(mode == avoid, ~leave, enter).astype(np.int8)
