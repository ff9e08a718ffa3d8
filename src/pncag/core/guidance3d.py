"""PNCAG in three dimensions: the collision cone of a protection volume, its nearest generator and the PN
command that turns the relative velocity onto it (the derivation is in docs/theory-3d.md).

Frame: x east, y north, z up [m]; every function is batched over leading axes, vectors of shape (..., 3).
``r = p_T - p`` is the line of sight to the intruder and ``v_rel = v - v_T``, so ``dr/dt = -v_rel``, as in
the planar law (:mod:`pncag.core.guidance`).

**Protection volume.** A cylinder of horizontal radius ``R_P`` and half-height ``H_P`` (DO-365 well
clear, NMAC). The law steers around an ellipsoid with semi-axes ``k R_P`` (horizontal) and ``k H_P``
(vertical): scaling the vertical axis by ``R_P / H_P`` makes it the sphere of radius ``k R_P``, whose cone
the law follows (:func:`to_sphere`). With ``k = sqrt(2)`` (:data:`CYLINDER_MARGIN`) the ellipsoid contains
the cylinder (its corner ``(R_P, H_P)`` lies on the ellipsoid), so a path that stays out of the ellipsoid
stays out of the cylinder; with ``k = 1`` it is the ellipsoid inscribed in the cylinder, and a sphere
(``H_P = R_P``) is the paper's circle in every plane through the intruder.

**The law** (in the sphere's frame, radius ``R``):

* cone half-angle ``gamma = asin(R / R_T)`` (the planar (40));
* avoidance plane: the plane of ``r`` and ``v_rel``, with unit normal ``n = (r x v_rel) / |r x v_rel|``
  (:func:`avoidance_normal`);
* avoidance direction: the cone generator nearest ``v_rel``, ``u = cos(gamma) r_hat + sin(gamma) (n x r_hat)``;
* its angular velocity, frame-free: ``omega = (v_rel x u) / sqrt(R_T^2 - R^2) = theta_dot n``;
* the PN command ``a = N omega x v_rel``: normal to ``v_rel``, in the avoidance plane, so that the
  direction of ``v_rel`` turns at ``N omega`` (the planar (1) and (15)).

**Ties.** Where ``v_rel`` lies along ``r`` (the plane is undefined), the episode's latched normal is kept;
at the start of an episode the tie goes to a horizontal turn to the right: ``n = -z_perp``, the
downward vertical made normal to ``r``, so that ``u`` turns ``v_rel`` to the right in the horizontal plane
as the rules of the air require, and, in a horizontal scene, ``n = -z`` is the planar ``side = -1``. If the
line of sight itself is vertical (an intruder straight above or below), the right turn is undefined too,
and the plane of ``r`` and east is taken (:func:`avoidance_normal`).

**Planar reduction.** With every vector horizontal, ``n = s z`` for the planar side ``s``, and each
function below evaluates the same floating-point operations as its planar counterpart (sign flips and
additions of zero are exact), so the 3-D law gives the planar law's numbers bit for bit
(``tests/core/test_guidance3d.py``).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .geometry import TIE_TOLERANCE, tangent_length
from .guidance import LENGTH_GUARD, saturate

__all__ = [
    "AVOIDANCE_PLANES",
    "CYLINDER_MARGIN",
    "PNCommand3D",
    "ProtectionVolume",
    "avoidance_direction3",
    "avoidance_normal",
    "cross3",
    "dot3",
    "from_sphere",
    "in_obstacle_cone3",
    "norm3",
    "pncag_command3",
    "to_sphere",
    "avoidance_complete3",
    "cylinder_conflict",
    "next_mode3",
]

#: Where a 3-D resolution may act: in any direction, or in the horizontal plane only.
AVOIDANCE_PLANES = ("any", "horizontal")

#: Margin ``k`` of the ellipsoid that contains the protection cylinder: its semi-axes are ``sqrt(2) R_P``
#: and ``sqrt(2) H_P``, and the cylinder's corner ``(R_P, H_P)`` lies on it.
CYLINDER_MARGIN = math.sqrt(2.0)

_Z = np.array([0.0, 0.0, 1.0])


def dot3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Dot product of 3-vectors, shape (...)."""
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1] + a[..., 2] * b[..., 2]


def cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product of 3-vectors, shape (..., 3); its z component is the planar ``cross2``."""
    return np.stack(
        [
            a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
            a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
            a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0],
        ],
        axis=-1,
    )


def norm3(a: np.ndarray) -> np.ndarray:
    """Euclidean norm of 3-vectors, shape (...), as ``sqrt(x^2 + y^2 + z^2)``."""
    return np.sqrt(a[..., 0] * a[..., 0] + a[..., 1] * a[..., 1] + a[..., 2] * a[..., 2])


class ProtectionVolume(NamedTuple):
    """A protection cylinder and the ellipsoid the law steers around.

    Attributes
    ----------
    radius : float or ndarray
        Horizontal radius ``R_P`` [m].
    half_height : float or ndarray
        Vertical half-height ``H_P`` [m]; ``H_P = R_P`` with ``margin = 1`` is a sphere.
    margin : float or ndarray
        ``k``: the ellipsoid's semi-axes are ``k R_P`` and ``k H_P`` (:data:`CYLINDER_MARGIN` contains the
        cylinder; 1 is inscribed in it).
    """

    radius: float | np.ndarray
    half_height: float | np.ndarray
    margin: float | np.ndarray = CYLINDER_MARGIN

    @classmethod
    def sphere(cls, radius) -> "ProtectionVolume":
        """The sphere of ``radius``: the paper's circle in every plane through the intruder."""
        return cls(radius, radius, 1.0)

    @property
    def sphere_radius(self):
        """Radius ``k R_P`` of the sphere the ellipsoid becomes under :func:`to_sphere`."""
        return np.asarray(self.margin, dtype=float) * np.asarray(self.radius, dtype=float)

    def vertical_scale(self):
        """``R_P / H_P``: the factor of the vertical axis that makes the ellipsoid a sphere."""
        return np.asarray(self.radius, dtype=float) / np.asarray(self.half_height, dtype=float)


def to_sphere(x: np.ndarray, volume: ProtectionVolume) -> np.ndarray:
    """``x`` (positions, velocities or accelerations, (..., 3)) with its vertical axis scaled by R_P / H_P."""
    x = np.asarray(x, dtype=float)
    return np.concatenate([x[..., :2], (x[..., 2] * volume.vertical_scale())[..., None]], axis=-1)


def from_sphere(x: np.ndarray, volume: ProtectionVolume) -> np.ndarray:
    """The inverse of :func:`to_sphere`."""
    x = np.asarray(x, dtype=float)
    return np.concatenate([x[..., :2], (x[..., 2] / volume.vertical_scale())[..., None]], axis=-1)


def avoidance_normal(r: np.ndarray, v_rel: np.ndarray, latched: np.ndarray | None = None) -> np.ndarray:
    """Unit normal ``n`` of the avoidance plane, the plane of ``r`` and ``v_rel``, shape (..., 3).

    ``n`` is ``r x v_rel`` normalised, turned (if need be) to the side of ``latched`` (the normal of the
    running episode), so that an episode never swaps its side. Where ``v_rel`` lies along ``r`` (to within
    :data:`~pncag.core.geometry.TIE_TOLERANCE`, relative, as the planar tie), the plane is undefined: ``n``
    is ``latched`` made normal to ``r``, or with no latched normal the right turn: ``-z`` made normal to
    ``r`` (for a horizontal ``r``, ``-z`` itself: the planar ``side = -1``). If ``r`` is vertical too, the
    plane of ``r`` and east is taken (``n = -y`` made normal to ``r``).
    """
    r = np.asarray(r, dtype=float)
    v_rel = np.asarray(v_rel, dtype=float)
    c = cross3(r, v_rel)
    size = norm3(c)
    tie = size <= TIE_TOLERANCE * norm3(r) * norm3(v_rel)
    n = c / np.where(tie, 1.0, size)[..., None]
    if latched is not None:
        latched = np.broadcast_to(np.asarray(latched, dtype=float), n.shape)
        n = np.where((dot3(n, latched) < 0.0)[..., None], -n, n)
    if np.any(tie):
        R = norm3(r)
        r_hat = r / np.where(R > 0.0, R, 1.0)[..., None]
        if latched is not None:
            fallback = latched
        else:
            fallback = np.broadcast_to(-_Z, r.shape)
        w = fallback - dot3(fallback, r_hat)[..., None] * r_hat
        w_size = norm3(w)
        vertical = w_size <= TIE_TOLERANCE
        east_plane = np.broadcast_to(np.array([0.0, -1.0, 0.0]), r.shape)
        w = np.where(vertical[..., None], east_plane - dot3(east_plane, r_hat)[..., None] * r_hat, w)
        w = w / np.where(vertical, norm3(w), w_size)[..., None]
        n = np.where(tie[..., None], w, n)
    return n


def avoidance_direction3(r: np.ndarray, radius, n: np.ndarray) -> np.ndarray:
    """Unit avoidance direction ``u = cos(gamma) r_hat + sin(gamma) (n x r_hat)``, the cone generator in
    the plane of normal ``n`` (the planar ``avoidance_direction`` with ``side * perp`` -> ``n x``).
    Inside the sphere gamma is pi/2."""
    r = np.asarray(r, dtype=float)
    R_T = norm3(r)
    safe_R = np.where(R_T > 0.0, R_T, 1.0)
    cos_g = tangent_length(R_T, radius) / safe_R
    sin_g = np.where(R_T > radius, np.asarray(radius, dtype=float) / safe_R, 1.0)
    r_hat = r / safe_R[..., None]
    return cos_g[..., None] * r_hat + sin_g[..., None] * cross3(n, r_hat)


class PNCommand3D(NamedTuple):
    """The 3-D PNCAG command (batched).

    Attributes
    ----------
    accel_vec : ndarray, shape (..., 3)
        The acceleration [m/s^2], after saturation.
    theta_dot : ndarray, shape (...)
        Rate of the avoidance direction about ``n`` [rad/s] (0 once the intruder is no longer ahead).
    omega : ndarray, shape (..., 3)
        Angular velocity of the avoidance direction, ``theta_dot n`` [rad/s].
    normal : ndarray, shape (..., 3)
        The avoidance plane's unit normal ``n``.
    """

    accel_vec: np.ndarray
    theta_dot: np.ndarray
    omega: np.ndarray
    normal: np.ndarray


def pncag_command3(
    r: np.ndarray,
    v_rel: np.ndarray,
    radius,
    N,
    normal: np.ndarray | None = None,
    dt: float = 0.0,
    accel_limit=None,
) -> PNCommand3D:
    """The PN command ``a = N omega x v_rel`` toward the sphere of ``radius`` (the planar (1) in 3-D).

    ``r`` and ``v_rel`` are in the sphere's frame (:func:`to_sphere`; the acceleration returned is in the
    same frame, :func:`from_sphere` maps it back). ``normal`` is the episode's latched plane normal
    (:func:`avoidance_normal`). The departures from the printed law are the planar law's
    (:func:`pncag.core.guidance.pncag_command`): the tangent length floored at ``N |v_rel| dt`` (and at
    ``1e-9 R``), and no command once the intruder is behind (``r . v_rel <= 0``).
    """
    r = np.asarray(r, dtype=float)
    v_rel = np.asarray(v_rel, dtype=float)
    N = np.asarray(N, dtype=float)
    n = avoidance_normal(r, v_rel, normal)
    u = avoidance_direction3(r, radius, n)
    w = norm3(v_rel)
    L = np.maximum(np.maximum(tangent_length(norm3(r), radius), N * w * dt), LENGTH_GUARD * np.asarray(radius, dtype=float))
    # omega = (v_rel x u) / L, along n: theta_dot = omega . n (the planar cross2(v_rel, u) / L, times s)
    td = dot3(cross3(v_rel, u), n) / L
    ahead = dot3(r, v_rel) > 0.0
    td = np.where(ahead, td, 0.0)
    # (1): |a| = N |v_rel| theta_dot, along n x v_rel (the planar counter-clockwise normal of v_rel, times s)
    a = saturate(N * w * td, accel_limit)
    n_rel = cross3(n, v_rel) / np.where(w > 0.0, w, 1.0)[..., None]
    return PNCommand3D(accel_vec=a[..., None] * n_rel, theta_dot=td, omega=td[..., None] * n, normal=n)


def in_obstacle_cone3(r: np.ndarray, v_rel: np.ndarray, radius) -> np.ndarray:
    """Whether ``v_rel`` points into the cone of the sphere of ``radius``: closing, and the straight-line
    miss distance ``|r x v_rel| / |v_rel|`` below the radius (the planar test, frame-free)."""
    r = np.asarray(r, dtype=float)
    v_rel = np.asarray(v_rel, dtype=float)
    closing = dot3(r, v_rel) > 0.0
    return closing & (norm3(cross3(r, v_rel)) < np.asarray(radius, dtype=float) * norm3(v_rel))


def avoidance_complete3(r: np.ndarray, v_rel: np.ndarray, radius) -> np.ndarray:
    """The three sufficient conditions of sec. 2.2, in 3-D: outside the sphere, ``v_rel`` outside the cone,
    and the intruder behind (``r . v_rel < 0``)."""
    r = np.asarray(r, dtype=float)
    v_rel = np.asarray(v_rel, dtype=float)
    return (norm3(r) >= radius) & ~in_obstacle_cone3(r, v_rel, radius) & (dot3(r, v_rel) < 0.0)


def next_mode3(mode: np.ndarray, r: np.ndarray, v_rel: np.ndarray, radius, may_enter=True) -> np.ndarray:
    """The mode transition of Table 1 in the sphere's frame: :func:`pncag.core.guidance.next_mode` with
    the cone and the sufficient conditions of the sphere of ``radius``."""
    from .guidance import Mode

    avoid = int(Mode.AVOIDANCE)
    enter = in_obstacle_cone3(r, v_rel, radius) & may_enter
    leave = avoidance_complete3(r, v_rel, radius)
    return np.where(np.asarray(mode) == avoid, ~leave, enter).astype(np.int8)


def cylinder_conflict(r: np.ndarray, v_rel: np.ndarray, radius, half_height, look_ahead=math.inf) -> np.ndarray:
    """Whether the straight paths enter the cylinder of ``radius`` and ``half_height`` around the intruder
    within ``look_ahead`` seconds: the times at which the horizontal separation is below the radius and
    those at which the vertical one is below the half-height overlap after now (state-based conflict
    detection, as BlueSky's). ``r = p_T - p`` and ``v_rel = v - v_T``, real frame, shape (..., 3)."""
    r = np.asarray(r, dtype=float)
    v_rel = np.asarray(v_rel, dtype=float)
    R = np.asarray(radius, dtype=float)
    H = np.asarray(half_height, dtype=float)
    # horizontal: |r_h - v_h t|^2 < R^2, i.e. a t^2 - 2 b t + c < 0
    a = v_rel[..., 0] ** 2 + v_rel[..., 1] ** 2
    b = r[..., 0] * v_rel[..., 0] + r[..., 1] * v_rel[..., 1]
    c = r[..., 0] ** 2 + r[..., 1] ** 2 - R * R
    disc = b * b - a * c
    root = np.sqrt(np.maximum(disc, 0.0))
    moving = a > 0.0
    safe_a = np.where(moving, a, 1.0)
    t_in = np.where(moving, np.where(disc > 0.0, (b - root) / safe_a, np.inf), np.where(c < 0.0, -np.inf, np.inf))
    t_out = np.where(moving, np.where(disc > 0.0, (b + root) / safe_a, -np.inf), np.where(c < 0.0, np.inf, -np.inf))
    # vertical: |r_z - v_z t| < H
    vz = v_rel[..., 2]
    climbing = vz != 0.0
    safe_vz = np.where(climbing, vz, 1.0)
    t1, t2 = (r[..., 2] - H) / safe_vz, (r[..., 2] + H) / safe_vz
    inside = np.abs(r[..., 2]) < H
    tv_in = np.where(climbing, np.minimum(t1, t2), np.where(inside, -np.inf, np.inf))
    tv_out = np.where(climbing, np.maximum(t1, t2), np.where(inside, np.inf, -np.inf))
    start = np.maximum(np.maximum(t_in, tv_in), 0.0)
    end = np.minimum(np.minimum(t_out, tv_out), look_ahead)
    return start < end
