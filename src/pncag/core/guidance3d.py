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
    "inflated_margin",
    "in_obstacle_cone3",
    "norm3",
    "pncag_command3",
    "to_sphere",
    "avoidance_complete3",
    "cylinder_conflict",
    "horizontal_window",
    "next_mode3",
    "VerticalCommand",
    "vertical_command",
    "vertical_complete",
    "vertical_conflict",
    "vertical_deficit",
    "vertical_sense",
]

#: Where a 3-D resolution may act: in any direction, in the horizontal plane only, or in the vertical only
#: (a change of vertical speed, with heading and ground speed held).
AVOIDANCE_PLANES = ("any", "horizontal", "vertical")

#: Margin ``k`` of the ellipsoid that contains the protection cylinder: its semi-axes are ``sqrt(2) R_P``
#: and ``sqrt(2) H_P``, and the cylinder's corner ``(R_P, H_P)`` lies on it.
CYLINDER_MARGIN = math.sqrt(2.0)



def inflated_margin(radius: float, half_height: float, delta_h: float, delta_v: float) -> float:
    """The margin ``k`` of the smallest ellipsoid of the law's shape (semi-axes ``k R_P``, ``k H_P``) that
    contains the cylinder inflated by ``delta_h`` horizontally and ``delta_v`` vertically [m]:
    ``k = sqrt((1 + delta_h / R_P)^2 + (1 + delta_v / H_P)^2)``, its corner on the ellipsoid.
    Zero inflation gives :data:`CYLINDER_MARGIN`."""
    if not (radius > 0 and half_height > 0 and delta_h >= 0 and delta_v >= 0):
        raise ValueError(f"expected R_P, H_P > 0 and inflations >= 0, found {radius}, {half_height}, {delta_h}, "
                         f"{delta_v}")
    return math.hypot(1.0 + delta_h / radius, 1.0 + delta_v / half_height)


#: Floor [s] of the times of a vertical resolution, against the exact 0/0 on the circle.
TIME_GUARD = 1e-9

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


class VerticalCommand(NamedTuple):
    """The vertical-only command (batched).

    Attributes
    ----------
    accel_z : ndarray
        Vertical acceleration [m/s^2], after saturation; the horizontal command is zero.
    rate_deficit : ndarray
        The change of relative vertical speed still needed [m/s] (0 where the path is safe).
    t_go : ndarray
        Time to the window's entry [s] (floored at ``N dt``), inf where there is no horizontal conflict
        ahead.
    """

    accel_z: np.ndarray
    rate_deficit: np.ndarray
    t_go: np.ndarray


def horizontal_window(r: np.ndarray, v_rel: np.ndarray, radius) -> tuple[np.ndarray, np.ndarray]:
    """Times ``(t_in, t_out)`` [s] at which the straight horizontal relative path enters and leaves the circle
    of ``radius`` around the intruder (``t_in > t_out`` where it does not cross it)."""
    r = np.asarray(r, dtype=float)
    v_rel = np.asarray(v_rel, dtype=float)
    a = v_rel[..., 0] ** 2 + v_rel[..., 1] ** 2
    b = r[..., 0] * v_rel[..., 0] + r[..., 1] * v_rel[..., 1]
    c = r[..., 0] ** 2 + r[..., 1] ** 2 - np.asarray(radius, dtype=float) ** 2
    disc = b * b - a * c
    root = np.sqrt(np.maximum(disc, 0.0))
    crossing = (a > 0.0) & (disc > 0.0)
    safe_a = np.where(a > 0.0, a, 1.0)
    return np.where(crossing, (b - root) / safe_a, np.inf), np.where(crossing, (b + root) / safe_a, -np.inf)


def vertical_deficit(r: np.ndarray, v_rel: np.ndarray, radius, half_height, sense, t_floor=0.0):
    """The change of vertical speed a vertical resolution still needs, and the time left for it:
    ``(deficit, t_go)``.

    With both aircraft's horizontal velocities held, the horizontal relative path is straight and inside the
    circle of ``radius`` between ``t_in`` and ``t_out`` (:func:`horizontal_window`, both floored at
    ``t_floor``, and at :data:`TIME_GUARD` against the exact 0/0 on the circle). Passing above (``sense = +1``) needs the relative altitude ``z = r_z - v_rel,z t`` at
    most ``-half_height`` over that window, below (``-1``) at least ``+half_height``. ``z`` is linear in
    ``t``, so the window is safe when both its ends are: end ``j`` needs ``v_rel,z`` to change by
    ``(z(t_j) - target) / t_j``, and ``deficit`` is the larger need (signed as the change, 0 where both are
    met or the window is behind). ``t_go`` is the time to the window's entry, by which the change must be
    made (inf where there is no window ahead).
    """
    r = np.asarray(r, dtype=float)
    v_rel = np.asarray(v_rel, dtype=float)
    sense = np.asarray(sense, dtype=float)
    t_in, t_out = horizontal_window(r, v_rel, radius)
    t_floor = max(float(np.max(t_floor)), TIME_GUARD) if np.ndim(t_floor) == 0 else np.maximum(t_floor, TIME_GUARD)
    ahead = (t_out > t_floor) & (t_in <= t_out)
    t1 = np.where(ahead, np.maximum(t_in, t_floor), 1.0)
    t2 = np.where(ahead, np.maximum(t_out, t_floor), 1.0)
    target = -sense * np.asarray(half_height, dtype=float)
    # a positive change of v_rel,z lowers z: the need at each end, as a change of v_rel,z
    d1 = (r[..., 2] - v_rel[..., 2] * t1 - target) / t1
    d2 = (r[..., 2] - v_rel[..., 2] * t2 - target) / t2
    need = np.where(sense * d2 > sense * d1, d2, d1)
    unsafe = ahead & (sense * need > 0.0)
    return np.where(unsafe, need, 0.0), np.where(ahead, t1, np.inf)


def vertical_sense(r: np.ndarray, v_rel: np.ndarray, radius, half_height, t_floor=0.0) -> np.ndarray:
    """The sense of a vertical resolution: +1 to pass above the intruder, -1 below; the one that needs the
    smaller change of vertical speed (:func:`vertical_deficit`), a tie to the climb."""
    up, _ = vertical_deficit(r, v_rel, radius, half_height, 1.0, t_floor)
    down, _ = vertical_deficit(r, v_rel, radius, half_height, -1.0, t_floor)
    return np.where(np.abs(down) < np.abs(up), -1.0, 1.0)


def vertical_command(r: np.ndarray, v_rel: np.ndarray, radius, half_height, N, sense, dt: float = 0.0,
                     accel_limit=None) -> VerticalCommand:
    """PN confined to the vertical: ``a_z = N deficit / t_go`` toward the top (``sense = +1``) or the
    bottom (``-1``) of the cylinder of ``radius`` and ``half_height`` around the intruder.

    This is proportional navigation in its zero-effort-miss form, ``a = N ZEM / t_go^2``, with the miss
    ``ZEM = deficit * t_go`` at the entry into the horizontal circle (:func:`vertical_deficit`). For
    ``N > 1`` the deficit decays as ``t_go^(N - 1)`` and is null at the entry, from where the relative path
    clears the top or the bottom of the cylinder over the whole window, grazing it at its binding end, as
    the planar law grazes the circle. ``t_go`` is floored at ``N dt``, so that one step of the discrete law
    removes at most the whole deficit (the planar law's floor of the tangent length); the command is zero
    once the deficit is met, so that the vertical speed reached is held.
    """
    N = np.asarray(N, dtype=float)
    deficit, t_go = vertical_deficit(r, v_rel, radius, half_height, sense, N * dt)
    t = np.where(np.isfinite(t_go), t_go, 1.0)
    a_z = saturate(N * deficit / t, accel_limit)
    return VerticalCommand(accel_z=a_z, rate_deficit=deficit, t_go=t_go)


def vertical_conflict(r: np.ndarray, v_rel: np.ndarray, radius, half_height) -> np.ndarray:
    """Where a vertical resolution starts: the straight paths enter the cylinder (:func:`cylinder_conflict`)."""
    return cylinder_conflict(r, v_rel, radius, half_height)


def vertical_complete(r: np.ndarray, v_rel: np.ndarray, radius) -> np.ndarray:
    """Where a vertical resolution ends: the horizontal closest approach has passed (``r_h . v_rel,h < 0``)
    outside the circle of ``radius``: the sufficient conditions of sec. 2.2 on the horizontal plane, where
    the paths are straight."""
    r = np.asarray(r, dtype=float)
    v_rel = np.asarray(v_rel, dtype=float)
    behind = r[..., 0] * v_rel[..., 0] + r[..., 1] * v_rel[..., 1] < 0.0
    return behind & (r[..., 0] ** 2 + r[..., 1] ** 2 >= np.asarray(radius, dtype=float) ** 2)
