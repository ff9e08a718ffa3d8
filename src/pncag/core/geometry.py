"""Relative kinematics and the obstacle cone of the PNCAG law.

Notation follows Han & Bang (2004) [1]_: the ownship is at ``p`` with velocity
``v``, the obstacle at ``p_T`` with velocity ``v_T``; ``r = p_T - p`` is the line
of sight (LOS), ``R_T = |r|`` the range, ``phi`` the LOS angle,
``v_rel = v - v_T`` the relative velocity with direction ``psi_rel``, ``R_P``
the safety distance and ``gamma = asin(R_P / R_T)`` the half angle of the
obstacle cone.

Every function takes NumPy arrays with any number of leading batch axes and a
trailing spatial axis of length 2, in SI units; angles are radians,
counter-clockwise from the x axis. Nothing here mutates its inputs.

References
----------
.. [1] S.-C. Han and H. Bang, "Proportional navigation-based optimal collision
   avoidance for UAVs", Proc. 2nd Int. Conf. on Autonomous Robots and
   Agents, 2004.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = [
    "TIE_TOLERANCE",
    "RelativeKinematics",
    "cross2",
    "dot2",
    "perp",
    "norm2",
    "wrap_angle",
    "relative_kinematics",
    "cone_half_angle",
    "tangent_length",
    "in_obstacle_cone",
    "closest_approach",
    "avoidance_side",
    "dot",
    "norm",
    "avoidance_direction",
    "avoidance_angle",
    "segment_min_distance",
]

#: Relative size of ``|r x v_rel| / (R_T |v_rel|)`` (the sine of the angle
#: between v_rel and the LOS) below which the two tangents count as equally
#: near (docs/paper-notes.md, note 10). Scale free, so a rotated scene breaks the tie alike.
TIE_TOLERANCE = 1e-9


def cross2(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """z component of the cross product of two planar vectors, shape (...)."""
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def dot2(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Dot product of two planar vectors, shape (...)."""
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]


_PERP_SIGN = np.array([-1.0, 1.0])


def perp(a: np.ndarray) -> np.ndarray:
    """``a`` rotated 90 degrees counter-clockwise, shape (..., 2)."""
    return a[..., ::-1] * _PERP_SIGN


def norm2(a: np.ndarray) -> np.ndarray:
    """Euclidean norm of planar vectors, shape (...), as ``sqrt(x^2 + y^2)``."""
    return np.sqrt(a[..., 0] * a[..., 0] + a[..., 1] * a[..., 1])


def norm(a: np.ndarray) -> np.ndarray:
    """Euclidean norm over the last axis, any dimension; for planar vectors the same numbers as :func:`norm2`."""
    a = np.asarray(a, dtype=float)
    return np.sqrt(np.sum(a * a, axis=-1))


def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Dot product over the last axis, any dimension; for planar vectors the same numbers as :func:`dot2`."""
    return np.sum(np.asarray(a, dtype=float) * np.asarray(b, dtype=float), axis=-1)


def wrap_angle(angle: np.ndarray) -> np.ndarray:
    """Wrap angles to the interval (-pi, pi]."""
    wrapped = np.remainder(np.asarray(angle, dtype=float) + np.pi, 2.0 * np.pi) - np.pi
    return np.where(wrapped == -np.pi, np.pi, wrapped)


class RelativeKinematics(NamedTuple):
    """Relative state of an ownship and one obstacle (all arrays, batched).

    Attributes
    ----------
    r : ndarray, shape (..., 2)
        Line of sight ``p_T - p`` [m].
    range : ndarray, shape (...)
        ``R_T = |r|`` [m].
    los_angle : ndarray, shape (...)
        ``phi = atan2(r_y, r_x)`` [rad].
    v_rel : ndarray, shape (..., 2)
        ``v - v_T`` [m/s].
    rel_speed : ndarray, shape (...)
        ``|v_rel|`` [m/s].
    psi_rel : ndarray, shape (...)
        Direction of ``v_rel`` [rad].
    range_rate : ndarray, shape (...)
        ``dR_T/dt = -r . v_rel / R_T`` [m/s] (0 where ``R_T = 0``).
    closing : ndarray of bool, shape (...)
        ``r . v_rel > 0``: the range is decreasing.
    """

    r: np.ndarray
    range: np.ndarray
    los_angle: np.ndarray
    v_rel: np.ndarray
    rel_speed: np.ndarray
    psi_rel: np.ndarray
    range_rate: np.ndarray
    closing: np.ndarray


def relative_kinematics(
    p: np.ndarray, v: np.ndarray, p_T: np.ndarray, v_T: np.ndarray
) -> RelativeKinematics:
    """Relative kinematics of ownship (``p``, ``v``) and obstacle (``p_T``, ``v_T``).

    Parameters
    ----------
    p, v, p_T, v_T : ndarray, shape (..., 2)
        Positions [m] and velocities [m/s]; they broadcast together.
    """
    p, v, p_T, v_T = (np.asarray(x, dtype=float) for x in (p, v, p_T, v_T))
    r = p_T - p
    v_rel = v - v_T
    R_T = norm2(r)
    closing_dot = dot2(r, v_rel)
    range_rate = np.where(R_T > 0.0, -closing_dot / np.where(R_T > 0.0, R_T, 1.0), 0.0)
    return RelativeKinematics(
        r=r,
        range=R_T,
        los_angle=np.arctan2(r[..., 1], r[..., 0]),
        v_rel=v_rel,
        rel_speed=norm2(v_rel),
        psi_rel=np.arctan2(v_rel[..., 1], v_rel[..., 0]),
        range_rate=range_rate,
        closing=closing_dot > 0.0,
    )


def cone_half_angle(R_T: np.ndarray, R_P: np.ndarray) -> np.ndarray:
    """Half angle of the obstacle cone, ``gamma = asin(R_P / R_T)`` [rad].

    Inside the safety circle (``R_T <= R_P``) the cone has opened to a half
    plane and ``pi/2`` is returned instead of NaN.
    """
    R_T = np.asarray(R_T, dtype=float)
    ratio = np.asarray(R_P, dtype=float) / np.where(R_T > 0.0, R_T, 1.0)
    return np.where(R_T > R_P, np.arcsin(np.minimum(ratio, 1.0)), 0.5 * np.pi)


def tangent_length(R_T: np.ndarray, R_P: np.ndarray) -> np.ndarray:
    """Distance from the ownship to the tangent points, ``sqrt(R_T^2 - R_P^2)``.

    Zero on and inside the safety circle.
    """
    R_T = np.asarray(R_T, dtype=float)
    R_P = np.asarray(R_P, dtype=float)
    return np.sqrt(np.maximum((R_T - R_P) * (R_T + R_P), 0.0))


def in_obstacle_cone(r: np.ndarray, v_rel: np.ndarray, R_P: np.ndarray) -> np.ndarray:
    """Whether ``v_rel`` points into the obstacle cone (Table 1 of [1]_).

    The cone is entered when the range is closing and the straight-line miss
    distance ``|r x v_rel| / |v_rel|`` is below ``R_P``; that is
    ``|psi_rel - phi| < gamma`` written without angles, so it needs no frame.
    Inside the safety circle a closing ``v_rel`` always counts as inside.
    Zero relative velocity is never inside (no conflict).
    """
    r = np.asarray(r, dtype=float)
    v_rel = np.asarray(v_rel, dtype=float)
    R_P = np.asarray(R_P, dtype=float)
    closing = dot2(r, v_rel) > 0.0
    return closing & (np.abs(cross2(r, v_rel)) < R_P * norm2(v_rel))


def closest_approach(r: np.ndarray, v_rel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Straight-line closest approach if neither aircraft manoeuvres.

    Returns
    -------
    t_cpa : ndarray, shape (...)
        Time of closest approach [s], ``r . v_rel / |v_rel|^2``; may be
        negative (the closest point is in the past). 0 where ``v_rel = 0``.
    d_cpa : ndarray, shape (...)
        Miss distance of the infinite straight line [m],
        ``|r x v_rel| / |v_rel|``; ``R_T`` where ``v_rel = 0``.
    """
    r = np.asarray(r, dtype=float)
    v_rel = np.asarray(v_rel, dtype=float)
    w2 = dot2(v_rel, v_rel)
    moving = w2 > 0.0
    safe_w2 = np.where(moving, w2, 1.0)
    t_cpa = np.where(moving, dot2(r, v_rel) / safe_w2, 0.0)
    d_cpa = np.where(moving, np.abs(cross2(r, v_rel)) / np.sqrt(safe_w2), norm2(r))
    return t_cpa, d_cpa


def avoidance_side(r: np.ndarray, v_rel: np.ndarray) -> np.ndarray:
    """Which tangent of the safety circle is nearer to ``v_rel``.

    Returns ``s = +1`` for ``theta = phi + gamma`` (the relative velocity turns
    counter-clockwise, to the left) and ``s = -1`` for ``theta = phi - gamma``
    (clockwise, to the right).

    Ties (docs/paper-notes.md, note 10): when ``v_rel`` lies on the line of sight to within
    :data:`TIE_TOLERANCE` (relative), both tangents are equally near and
    ``s = -1`` is chosen: the relative velocity turns clockwise, so in a
    head-on encounter the ownship turns right, as the rules of the air
    require. The test is on a scale-free ratio of cross and dot products, so
    a rotated or translated scene breaks the tie the same way.
    """
    r = np.asarray(r, dtype=float)
    v_rel = np.asarray(v_rel, dtype=float)
    c = cross2(r, v_rel)
    tie = np.abs(c) <= TIE_TOLERANCE * norm2(r) * norm2(v_rel)
    return np.where(tie | (c < 0.0), -1.0, 1.0)


def avoidance_direction(r: np.ndarray, R_P: np.ndarray, side: np.ndarray) -> np.ndarray:
    """Unit collision avoidance vector XA: the direction to a tangent point.

    ``u_theta = cos(gamma) r_hat + s sin(gamma) perp(r_hat)``, shape (..., 2),
    the unit vector of ``theta = phi + s gamma``. Inside the safety circle
    gamma is pi/2, so ``u_theta`` is normal to the LOS.
    """
    r = np.asarray(r, dtype=float)
    R_T = norm2(r)
    safe_R = np.where(R_T > 0.0, R_T, 1.0)
    # cos(gamma) = sqrt(R_T^2 - R_P^2) / R_T, sin(gamma) = R_P / R_T (40)
    cos_g = tangent_length(R_T, R_P) / safe_R
    sin_g = np.where(R_T > R_P, np.asarray(R_P, dtype=float) / safe_R, 1.0)
    r_hat = r / safe_R[..., None]
    return cos_g[..., None] * r_hat + (np.asarray(side, dtype=float) * sin_g)[..., None] * perp(r_hat)


def avoidance_angle(r: np.ndarray, R_P: np.ndarray, side: np.ndarray) -> np.ndarray:
    """Direction of the collision avoidance vector, ``theta = phi + s gamma`` [rad], in (-pi, pi]."""
    r = np.asarray(r, dtype=float)
    theta = np.arctan2(r[..., 1], r[..., 0]) + np.asarray(side, dtype=float) * cone_half_angle(norm2(r), R_P)
    return wrap_angle(theta)


def segment_min_distance(
    x0: np.ndarray, x0_dot: np.ndarray, x1: np.ndarray, x1_dot: np.ndarray, h: float
) -> tuple[np.ndarray, np.ndarray]:
    """Closest approach to the origin of a path over one integration step.

    The path over the step is the cubic Hermite interpolant of the end
    points ``x0``, ``x1`` and their derivatives ``x0_dot``, ``x1_dot``
    (fourth order, like the RK4 step that produced them). Where the range
    rate changes sign from negative to positive inside the step, the
    minimum of ``|x(s)|^2`` is found by Newton's method from the linear
    estimate; elsewhere the minimum is at an end point.

    Parameters
    ----------
    x0, x0_dot, x1, x1_dot : ndarray, shape (..., 2) or (..., 3)
        Position relative to the point of interest [m] and its rate [m/s]
        at the start and end of the step.
    h : float
        Step length [s].

    Returns
    -------
    distance : ndarray, shape (...)
        Minimum distance over the step [m].
    fraction : ndarray, shape (...)
        Where it occurs, as a fraction of the step in [0, 1].
    """
    x0, x0_dot, x1, x1_dot = (np.asarray(a, dtype=float) for a in (x0, x0_dot, x1, x1_dot))
    m0 = h * x0_dot
    m1 = h * x1_dot
    g0 = dot(x0, m0)
    g1 = dot(x1, m1)
    interior = (g0 < 0.0) & (g1 > 0.0)
    d0 = norm(x0)
    d1 = norm(x1)
    if not np.any(interior):
        return np.minimum(d0, d1), np.where(d1 < d0, 1.0, 0.0)
    denom = np.where(interior, g0 - g1, -1.0)
    s = np.clip(np.where(interior, g0 / denom, 0.0), 0.0, 1.0)
    # Hermite form x(s) = x0 + m0 s + c2 s^2 + c3 s^3
    c2 = 3.0 * (x1 - x0) - 2.0 * m0 - m1
    c3 = 2.0 * (x0 - x1) + m0 + m1
    for _ in range(6):
        sv = s[..., None]
        x = x0 + sv * (m0 + sv * (c2 + sv * c3))
        dx = m0 + sv * (2.0 * c2 + 3.0 * sv * c3)
        ddx = 2.0 * c2 + 6.0 * sv * c3
        g = dot(x, dx)
        dg = dot(dx, dx) + dot(x, ddx)
        step = np.where(dg > 0.0, g / np.where(dg > 0.0, dg, 1.0), 0.0)
        s = np.minimum(np.maximum(s - step, 0.0), 1.0)
    sv = s[..., None]
    x_mid = x0 + sv * (m0 + sv * (c2 + sv * c3))
    d_mid = np.where(interior, norm(x_mid), np.inf)
    distance = np.minimum(np.minimum(d0, d1), d_mid)
    fraction = np.where(d_mid <= np.minimum(d0, d1), s, np.where(d1 < d0, 1.0, 0.0))
    return distance, fraction
