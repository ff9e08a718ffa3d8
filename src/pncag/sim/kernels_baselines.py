"""Compiled kernels of the baseline methods, shared by the compiled engines: MVP's velocity change
(:mod:`pncag.policies.mvp`), the speed clip of a velocity command (:func:`pncag.policies.base.clip_speed`),
the velocity obstacle's choice in 3-D (:mod:`pncag.policies.velocity_obstacle`) and the potential field's
repulsion (:mod:`pncag.policies.potential_field`).

Every function mirrors the NumPy function named in its docstring, and ``tests/sim/test_kernels_baselines.py``
compares them with hypothesis. The traffic engine (:mod:`pncag.sim.kernels_traffic`) sums MVP's change over
an aircraft's neighbours; the engine on sampled trajectories (:mod:`pncag.sim.kernels_sampled`) flies all
three against its one intruder.
"""

from __future__ import annotations

import math

from numba import njit

from .kernels3d import _cross, _norm, avoidance_normal

__all__ = ["VO_SLACK", "apf_repulsion", "clip_speed3", "mvp_change", "vo_choice3", "vo_in_cone3"]

#: :data:`pncag.policies.velocity_obstacle._SLACK`: the relative slack of the cone edge and the speed band
VO_SLACK = 1e-9


@njit(cache=True)
def mvp_change(dx, dy, dz, ux, uy, uz, R, H, look_ahead):
    """:func:`pncag.policies.mvp.mvp_velocity_change_3d` of one pair (``d = p_T - p``, ``u = v_T - v``)."""
    dist = math.sqrt(dx * dx + dy * dy)
    w2 = ux * ux + uy * uy
    t_cpa = -(dx * ux + dy * uy) / (w2 if w2 > 0.0 else 1.0)
    cx, cy = dx + ux * t_cpa, dy + uy * t_cpa
    d_abs = math.sqrt(cx * cx + cy * cy)
    intrusion = R - d_abs
    safe_dist = dist if dist > 0.0 else 1.0
    if d_abs <= 10.0:
        cx, cy = dy / safe_dist * 10.0, -dx / safe_dist * 10.0
        d_abs = 10.0
    if (R < dist) and (d_abs < dist):
        erratum = math.cos(math.asin(min(R / safe_dist, 1.0)) - math.asin(min(d_abs / safe_dist, 1.0)))
        push = R / erratum - d_abs
    else:
        push = intrusion
    scale = push / (max(abs(t_cpa), 1e-9) * d_abs)
    ax, ay = cx * scale, cy * scale
    # the vertical (BlueSky's, halved): _entry_time, then the vertical intrusion and its time
    a = ux * ux + uy * uy
    b = dx * ux + dy * uy
    c = dx * dx + dy * dy - R * R
    root = math.sqrt(max(b * b - a * c, 0.0))
    t_h = (-b - root) / a if a > 0.0 else 0.0
    if uz != 0.0:
        t1, t2 = (-H - dz) / uz, (H - dz) / uz
        t_v0 = min(t1, t2)
    else:
        t_v0 = 0.0
    t_los = max(max(t_h, t_v0), 0.0)
    closing = abs(uz) > 0.0
    i_v = H if closing else H - abs(dz)
    t_v = abs(dz / uz) if closing else t_los
    if t_v > look_ahead:
        t_v = t_los
        i_v = H
    t_v = max(t_v, 1e-9)
    if closing:
        sgn = 1.0 if uz > 0.0 else (-1.0 if uz < 0.0 else 0.0)
        az = 0.5 * ((i_v / t_v) * (-sgn))
    else:
        az = 0.5 * (i_v / t_v)
    return ax, ay, az


@njit(cache=True, inline="always")
def clip_speed3(x, y, z, v_min, v_max, fx, fy, fz):
    """:func:`pncag.policies.base.clip_speed` of one vector."""
    s = _norm(x, y, z)
    if not s > 0.0:
        x, y, z = fx, fy, fz
    ds = _norm(x, y, z)
    target = min(max(s, v_min), v_max)
    k = target / (ds if ds > 0.0 else 1.0)
    return x * k, y * k, z * k


# --- the velocity obstacle: pncag.policies.velocity_obstacle ----------------------------------------------

@njit(cache=True, inline="always", error_model="numpy")
def _vo_inside(rx, ry, rz, vTx, vTy, vTz, cx, cy, cz, scale, R):
    """Whether the candidate ``c`` lies strictly inside the velocity obstacle (the cone of the sphere of
    ``R``, in the sphere's frame: ``r`` and ``v_T`` already scaled, ``c`` real), as ``_edges_3d``'s test."""
    ex, ey, ez = cx - vTx, cy - vTy, cz * scale - vTz
    qx, qy, qz = _cross(rx, ry, rz, ex, ey, ez)
    return (rx * ex + ry * ey + rz * ez > 0.0) and (_norm(qx, qy, qz) < R * (1.0 - VO_SLACK) * _norm(ex, ey, ez))


@njit(cache=True, inline="always", error_model="numpy")
def _vo_distance(cx, cy, cz, px_, py_, pz_, sx, sy, sz, tx, ty, tz, scale, R, v_min, v_max):
    """How far the candidate ``c`` is from the preferred velocity, or inf where it is not feasible: not
    finite, outside the speed band, or strictly inside the velocity obstacle (:func:`_vo_inside`)."""
    if not (math.isfinite(cx) and math.isfinite(cy) and math.isfinite(cz)):
        return math.inf
    sp = _norm(cx, cy, cz)
    if not (sp >= v_min * (1.0 - VO_SLACK) and sp <= v_max * (1.0 + VO_SLACK)):
        return math.inf
    if _vo_inside(sx, sy, sz, tx, ty, tz, cx, cy, cz, scale, R):
        return math.inf
    return _norm(cx - px_, cy - py_, cz - pz_)


@njit(cache=True, error_model="numpy")
def vo_choice3(rx, ry, rz, vTx, vTy, vTz, px_, py_, pz_, R_P, H, k, v_min, v_max):
    """:func:`pncag.policies.velocity_obstacle.velocity_obstacle_choice_3d` against one intruder
    (``r = p_T - p`` [m], its velocity ``v_T`` and the preferred velocity ``v_pref = (px_, py_, pz_)``
    [m/s]), around the ellipsoid of semi-axes ``k R_P`` and ``k H`` (``k = 1``, ``H = R_P``: the sphere).

    The candidates in the policy's order (``v_pref``; on each of the two generators, the normal's first:
    the projection, the apex and the speed band's four crossings; ``v_pref``'s direction at the band's two
    speeds), the first nearest feasible one kept; where none is, the nearer edge projection (the first on
    a tie); inside the volume, ``v_pref``'s speed straight away. Returns ``(in_cone, v_cmd)``."""
    scale = R_P / H
    R = k * R_P
    sx, sy, sz = rx, ry, rz * scale
    tx, ty, tz = vTx, vTy, vTz * scale
    wx, wy, wz = px_ - tx, py_ - ty, pz_ * scale - tz
    nx, ny, nz = avoidance_normal(sx, sy, sz, wx, wy, wz, 0.0, 0.0, 0.0, False)
    R_T = _norm(sx, sy, sz)
    safe_R = R_T if R_T > 0.0 else 1.0
    cos_g = math.sqrt(max((R_T - R) * (R_T + R), 0.0)) / safe_R
    sin_g = R / safe_R if R_T > R else 1.0
    hx, hy, hz = sx / safe_R, sy / safe_R, sz / safe_R
    bx, by, bz = px_, py_, pz_
    best = _vo_distance(px_, py_, pz_, px_, py_, pz_, sx, sy, sz, tx, ty, tz, scale, R, v_min, v_max)
    p0x = p0y = p0z = p1x = p1y = p1z = 0.0  # the two edge projections
    for e in range(2):
        sign = 1.0 if e == 0 else -1.0
        qx, qy, qz = _cross(sign * nx, sign * ny, sign * nz, hx, hy, hz)
        ux, uy, uz = cos_g * hx + sin_g * qx, cos_g * hy + sin_g * qy, cos_g * hz + sin_g * qz
        ax, ay, az = ux, uy, uz / scale  # the generator's direction in the real frame
        aa = ax * ax + ay * ay + az * az
        ab = ax * vTx + ay * vTy + az * vTz
        bb = vTx * vTx + vTy * vTy + vTz * vTz
        for c in range(6):
            if c == 0:
                s = max(wx * ux + wy * uy + wz * uz, 0.0)
            elif c == 1:
                s = 0.0
            else:
                speed = v_min if c < 4 else v_max
                disc = ab * ab - aa * (bb - speed * speed)
                root = math.sqrt(max(disc, 0.0))
                sv = (-ab - root) / aa if c % 2 == 0 else (-ab + root) / aa
                s = sv if (disc >= 0.0 and sv >= 0.0) else math.nan
            cx, cy, cz = vTx + s * ax, vTy + s * ay, vTz + s * az
            if c == 0 and e == 0:
                p0x, p0y, p0z = cx, cy, cz
            elif c == 0:
                p1x, p1y, p1z = cx, cy, cz
            d = _vo_distance(cx, cy, cz, px_, py_, pz_, sx, sy, sz, tx, ty, tz, scale, R, v_min, v_max)
            if d < best:
                best, bx, by, bz = d, cx, cy, cz
    sp_pref = _norm(px_, py_, pz_)
    up = sp_pref if sp_pref > 0.0 else 1.0
    for c in range(2):
        speed = v_min if c == 0 else v_max
        cx, cy, cz = px_ / up * speed, py_ / up * speed, pz_ / up * speed
        d = _vo_distance(cx, cy, cz, px_, py_, pz_, sx, sy, sz, tx, ty, tz, scale, R, v_min, v_max)
        if d < best:
            best, bx, by, bz = d, cx, cy, cz
    if not best < math.inf:  # the nearer edge projection
        d0 = _norm(p0x - px_, p0y - py_, p0z - pz_)
        d1 = _norm(p1x - px_, p1y - py_, p1z - pz_)
        bx, by, bz = (p1x, p1y, p1z) if d1 < d0 else (p0x, p0y, p0z)
    in_cone = _vo_in_cone(sx, sy, sz, wx, wy, wz, R, R_T)
    if R_T <= R:  # inside the volume: straight away
        d = _norm(rx, ry, rz)
        sd = d if d > 0.0 else 1.0
        bx, by, bz = -rx / sd * sp_pref, -ry / sd * sp_pref, -rz / sd * sp_pref
    return in_cone, bx, by, bz


@njit(cache=True, inline="always", error_model="numpy")
def _vo_in_cone(sx, sy, sz, wx, wy, wz, R, R_T):
    """Whether the preferred relative velocity ``w`` is in the collision cone of ``s`` (both in the frame where
    the ellipsoid is the sphere of radius ``R``; ``R_T = |s|``), or the ownship inside the volume."""
    qx, qy, qz = _cross(sx, sy, sz, wx, wy, wz)
    return ((sx * wx + sy * wy + sz * wz > 0.0) and (_norm(qx, qy, qz) < R * _norm(wx, wy, wz))) or R_T <= R


@njit(cache=True, error_model="numpy")
def vo_in_cone3(rx, ry, rz, vTx, vTy, vTz, px_, py_, pz_, R_P, H, k):
    """``in_cone`` of :func:`vo_choice3` (the same arguments, the speed band aside) without the choice: whether
    the velocity obstacle acts."""
    scale = R_P / H
    sx, sy, sz = rx, ry, rz * scale
    tx, ty, tz = vTx, vTy, vTz * scale
    return _vo_in_cone(sx, sy, sz, px_ - tx, py_ - ty, pz_ * scale - tz, k * R_P, _norm(sx, sy, sz))


# --- the potential field: pncag.policies.potential_field --------------------------------------------------

@njit(cache=True, error_model="numpy")
def apf_repulsion(rx, ry, rz, R_P, H, k, rho_0, eta, a_lim):
    """:meth:`pncag.policies.potential_field.PotentialField.repulsion` of one intruder at ``r = p_T - p``
    around the ellipsoid of semi-axes ``k R_P`` and ``k H`` (``k = 1``, ``H = R_P``: the sphere), [m/s^2]."""
    scale = R_P / H
    sx, sy, sz = rx, ry, rz * scale
    R_T = _norm(sx, sy, sz)
    rho = R_T - k * R_P
    if rho <= 0.0:
        mag = a_lim
    elif rho < rho_0:
        mag = eta * (1.0 / rho - 1.0 / rho_0) / (rho * rho)
    else:
        mag = 0.0
    d = R_T if R_T > 0.0 else 1.0
    return -sx / d * mag, -sy / d * mag, -sz * scale / d * mag
