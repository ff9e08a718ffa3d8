"""numba kernels of the batched engine in 3-D (see :mod:`pncag.sim.batch`).

The compiled copy of the 3-D closed loop: :func:`pncag.sim.loop.simulate` flying
:class:`~pncag.policies.pncag_law.PNCAGPolicy` against one constant-velocity intruder, on the paper's
aircraft (:meth:`~pncag.policies.base.AircraftLimits.none`) with an acceleration limit and the vertical
limits. The functions without a leading underscore mirror, on scalars, the NumPy function each names,
operation for operation where the order of floating-point operations matters, so that the engine and
the loop agree to rounding; ``tests/sim/test_engine_3d.py`` compares them function by function, and
whole runs.

Layout and passes (as the planar kernels, :mod:`pncag.sim.kernels`): the state of the encounters is a
structure of arrays (``f_*``, ``i_*``; the ``S_*`` and ``SI_*`` constants give their order), their
inputs too (``g_*``). :func:`run_3d` splits the encounters into tiles that run in parallel, each from
the start to the end of the run; inside a tile the time loop is outside and each step makes two passes
over the tile's active encounters:

B. the decision (the mode of Table 1 in the frame where the protection ellipsoid is a sphere, the sensor
   range and the look-ahead), the RK4 step with the fast command (:func:`_fast_accel_for`: three square
   roots and one division per stage, against nine square roots and a dozen divisions on the exact path),
   the metrics on the end points of the step, and the commit; branch free, so that it vectorises. The
   lanes are kept sorted, the encounters in avoidance first, then those in navigation, then the finished
   ones, so that pass B runs one law per loop. A step where an episode starts or ends, where the fast
   command does not hold (the tangent-length floor, a tie, inside the sphere, the acceleration limit),
   where a closest approach (to the intruder in 3-D or horizontally, or to the goal) lies inside the
   step, of a recorded encounter or the run's last, is not committed but flagged;
C. for the flagged encounters, serially, the step with the reference's arithmetic (:func:`exact_step`, on
   a row of the array-of-structures copy ``S``, ``Si``); then the lanes are sorted again
   (:func:`_partition`), as only this pass changes a mode or ends a run.

As in the planar kernels, numba drops the parallel loop's ``noalias`` attributes (and pass B loses its
vectorisation, a factor of about 4) when its alias analysis finds an alias: a boolean-valued conditional
expression (``a if c else b`` with ``a``, ``b`` booleans) counts as one, hence the explicit ``&`` and
``|`` in :func:`_fast_accel_for`. And no ``fastmath`` on the loop: its flags reach the functions it calls,
and the fused multiply-adds then move the mirror (:func:`exact_step`) off the reference by more than
rounding at a tie. The lane body of pass B is written out once per law by
``tools/generate_kernels3d.py``, as numba inlines no call of more than 30 arguments.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ..core.constants import DMOD, HMD_STAR, NMAC_DISTANCE, NMAC_HEIGHT, TAU_MOD_STAR, ZTHR
from .kernels import LENGTH_GUARD, TIE_TOLERANCE, paper_gain

__all__ = ["run_3d", "IN_COLUMNS", "S_COLUMNS", "SI_COLUMNS"]

LOS_TOLERANCE = 1e-4  # pncag.metrics.LOS_TOLERANCE
TIME_GUARD = 1e-9  # pncag.core.guidance3d.TIME_GUARD

# inputs of an encounter: states, goal, protection volume (R_P; the law's half-height and margin; the
# metrics' half-height), N (or K for (33)-(34), NaN for none), the acceleration limit
(IN_PX, IN_PY, IN_PZ, IN_VX, IN_VY, IN_VZ, IN_GX, IN_GY, IN_GZ, IN_TX, IN_TY, IN_TZ, IN_TVX, IN_TVY, IN_TVZ,
 IN_RP, IN_HP, IN_MARGIN, IN_N, IN_K, IN_ALIM) = range(21)
IN_COLUMNS = 21
#: the avoidance plane (pncag.core.guidance3d.AVOIDANCE_PLANES), as the kernels take it
PLANE_ANY, PLANE_HORIZONTAL, PLANE_VERTICAL = 0, 1, 2  # their index in AVOIDANCE_PLANES
# float state of an encounter: ownship, intruder, the latched episode (side, normal, N), the streamed
# metrics (the minimum separations squared)
(S_PX, S_PY, S_PZ, S_VX, S_VY, S_VZ, S_TX, S_TY, S_TZ, S_SIDE, S_LX, S_LY, S_LZ, S_N, S_FIRST_N, S_XI0,
 S_MIN_SEP2, S_T_MIN, S_AVOID_T, S_A_INT, S_TRAVEL, S_MAX_A, S_MAX_A_AVOID, S_MAX_XT, S_ARRIVAL, S_MIN_H2,
 S_Z_AT_MIN, S_END_T) = range(28)
S_COLUMNS = 28
# integer state
(SI_MODE, SI_ENTRIES, SI_EXITS, SI_HWC, SI_STEPS, SI_FALLBACKS, SI_CYL_LOS, SI_CYL_NMAC, SI_ACTIVE) = range(9)
SI_COLUMNS = 9


@njit(cache=True, inline="always", error_model="numpy")
def _wrap(x):
    """:func:`pncag.core.geometry.wrap_angle`."""
    w = (x + math.pi) % (2.0 * math.pi) - math.pi
    return math.pi if w == -math.pi else w


@njit(cache=True, inline="always", error_model="numpy")
def _cross(ax, ay, az, bx, by, bz):
    """:func:`pncag.core.guidance3d.cross3`."""
    return ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx


@njit(cache=True, inline="always", error_model="numpy")
def _norm(x, y, z):
    """:func:`pncag.core.guidance3d.norm3` (and :func:`pncag.core.geometry.norm` of a 3-vector)."""
    return math.sqrt(x * x + y * y + z * z)


@njit(cache=True, error_model="numpy")
def navigation3(px, py, pz, vx, vy, vz, gx, gy, gz, law_pn, gain, omega, a_lim):
    """The acceleration of :func:`pncag.core.navigation.navigation_command` in 3-D, saturated at ``a_lim``."""
    dx, dy, dz = gx - px, gy - py, gz - pz
    speed = _norm(vx, vy, vz)
    cx, cy, cz = _cross(vx, vy, vz, dx, dy, dz)
    c_size = _norm(cx, cy, cz)
    if law_pn:
        d2 = dx * dx + dy * dy + dz * dz
        demand = gain * c_size / (d2 if d2 > 0.0 else 1.0)
    else:
        dv = speed * _norm(dx, dy, dz)
        sin_err = c_size / (dv if dv > 0.0 else 1.0)
        demand = gain * sin_err if vx * dx + vy * dy + vz * dz >= 0.0 else omega
    turn = min(demand, omega)
    if c_size > 0.0:
        nx, ny, nz = cx / c_size, cy / c_size, cz / c_size
    else:
        # the goal on the line of v: the left turn, z made normal to v
        k = vz / (speed * speed if speed > 0.0 else 1.0)
        lx, ly, lz = 0.0 - k * vx, 0.0 - k * vy, 1.0 - k * vz
        size = _norm(lx, ly, lz)
        if size > 0.0:
            nx, ny, nz = lx / size, ly / size, lz / size
        else:
            nx, ny, nz = 1.0, 0.0, 0.0
    accel = min(max(speed * turn, -a_lim), a_lim)
    qx, qy, qz = _cross(nx, ny, nz, vx, vy, vz)
    sp = speed if speed > 0.0 else 1.0
    return accel * qx / sp, accel * qy / sp, accel * qz / sp


@njit(cache=True, error_model="numpy")
def avoidance_normal(rx, ry, rz, wx, wy, wz, lx, ly, lz, latched):
    """:func:`pncag.core.guidance3d.avoidance_normal`; ``latched`` says whether ``(lx, ly, lz)`` is one."""
    cx, cy, cz = _cross(rx, ry, rz, wx, wy, wz)
    size = _norm(cx, cy, cz)
    tie = size <= TIE_TOLERANCE * _norm(rx, ry, rz) * _norm(wx, wy, wz)
    d = 1.0 if tie else size
    nx, ny, nz = cx / d, cy / d, cz / d
    if latched and nx * lx + ny * ly + nz * lz < 0.0:
        nx, ny, nz = -nx, -ny, -nz
    if not tie:
        return nx, ny, nz
    R = _norm(rx, ry, rz)
    sR = R if R > 0.0 else 1.0
    hx, hy, hz = rx / sR, ry / sR, rz / sR
    fx, fy, fz = (lx, ly, lz) if latched else (-0.0, -0.0, -1.0)
    k = fx * hx + fy * hy + fz * hz
    qx, qy, qz = fx - k * hx, fy - k * hy, fz - k * hz
    q = _norm(qx, qy, qz)
    if q <= TIE_TOLERANCE:
        k = 0.0 * hx + -1.0 * hy + 0.0 * hz
        qx, qy, qz = 0.0 - k * hx, -1.0 - k * hy, 0.0 - k * hz
        q = _norm(qx, qy, qz)
    return qx / q, qy / q, qz / q


@njit(cache=True, inline="always", error_model="numpy")
def released_normal(rx, ry, rz, wx, wy, wz, lx, ly, lz, release):
    """:func:`pncag.core.robust.released_normal`, (R3): the latched normal, or the unit ``r x v_rel`` where
    that lies on its other side with a miss above ``release``."""
    cx, cy, cz = _cross(rx, ry, rz, wx, wy, wz)
    size = _norm(cx, cy, cz)
    if cx * lx + cy * ly + cz * lz < 0.0 and size > release * _norm(wx, wy, wz):
        d = size if size > 0.0 else 1.0
        return cx / d, cy / d, cz / d
    return lx, ly, lz


@njit(cache=True, inline="always", error_model="numpy")
def released_side(rx, ry, wx, wy, side, release):
    """:func:`pncag.core.robust.released_side`, (R3) in the plane."""
    c = rx * wy - ry * wx
    if side * c < 0.0 and abs(c) > release * math.sqrt(wx * wx + wy * wy):
        return -side
    return side


@njit(cache=True, inline="always", error_model="numpy")
def _in_cone(rx, ry, rz, wx, wy, wz, R):
    """:func:`pncag.core.guidance3d.in_obstacle_cone3` (with z = 0, the planar test)."""
    cx, cy, cz = _cross(rx, ry, rz, wx, wy, wz)
    return (rx * wx + ry * wy + rz * wz > 0.0) and (_norm(cx, cy, cz) < R * _norm(wx, wy, wz))


@njit(cache=True, inline="always", error_model="numpy")
def robust_gain(N, tangent_length, w, tau):
    """:func:`pncag.core.robust.effective_nav_constant`, (R1): ``max(N, 1 + L / (w tau))``; N for an
    infinite ``tau`` or ``w = 0``."""
    if not (tau < math.inf) or not (w > 0.0):
        return N
    return max(N, 1.0 + tangent_length / (w * tau))


@njit(cache=True, error_model="numpy")
def pncag3(rx, ry, rz, wx, wy, wz, R, N, lx, ly, lz, dt, a_lim, tau, one_sided):
    """:func:`pncag.core.guidance3d.pncag_command3` with a latched normal: ``(ax, ay, az, theta_dot)``.

    ``a_lim`` saturates the magnitude (inf for none). ``tau`` and ``one_sided`` are the robust PNCAG's
    (R1) and (R2) (:meth:`pncag.policies.pncag_law.PNCAGPolicy.command`, :mod:`pncag.core.robust`)."""
    nx, ny, nz = avoidance_normal(rx, ry, rz, wx, wy, wz, lx, ly, lz, True)
    R_T = _norm(rx, ry, rz)
    safe_R = R_T if R_T > 0.0 else 1.0
    tl = math.sqrt(max((R_T - R) * (R_T + R), 0.0))
    cos_g = tl / safe_R
    sin_g = R / safe_R if R_T > R else 1.0
    hx, hy, hz = rx / safe_R, ry / safe_R, rz / safe_R
    qx, qy, qz = _cross(nx, ny, nz, hx, hy, hz)
    ux, uy, uz = cos_g * hx + sin_g * qx, cos_g * hy + sin_g * qy, cos_g * hz + sin_g * qz
    w = _norm(wx, wy, wz)
    N = robust_gain(N, tl, w, tau)
    L = max(max(tl, N * w * dt), LENGTH_GUARD * R)
    ox, oy, oz = _cross(wx, wy, wz, ux, uy, uz)
    td = (ox * nx + oy * ny + oz * nz) / L
    if not (rx * wx + ry * wy + rz * wz > 0.0):
        td = 0.0
    if one_sided and not _in_cone(rx, ry, rz, wx, wy, wz, R):
        td = 0.0
    a = min(max(N * w * td, -a_lim), a_lim)
    sw = w if w > 0.0 else 1.0
    ex, ey, ez = _cross(nx, ny, nz, wx, wy, wz)
    return a * (ex / sw), a * (ey / sw), a * (ez / sw), td


@njit(cache=True, error_model="numpy")
def pncag2(rx, ry, wx, wy, R, N, side, dt, a_lim, tau, one_sided):
    """:func:`pncag.core.guidance.pncag_command` (planar): ``(ax, ay, theta_dot)``; ``tau`` and ``one_sided``
    as for :func:`pncag3`."""
    w = math.sqrt(wx * wx + wy * wy)
    R_T = math.sqrt(rx * rx + ry * ry)
    safe_R = R_T if R_T > 0.0 else 1.0
    tl = math.sqrt(max((R_T - R) * (R_T + R), 0.0))
    cos_g = tl / safe_R
    sin_g = R / safe_R if R_T > R else 1.0
    hx, hy = rx / safe_R, ry / safe_R
    s_sin = side * sin_g
    ux, uy = cos_g * hx + s_sin * -hy, cos_g * hy + s_sin * hx
    N = robust_gain(N, tl, w, tau)
    L = max(max(tl, N * w * dt), LENGTH_GUARD * R)
    td = (wx * uy - wy * ux) / L
    if not (rx * wx + ry * wy > 0.0):
        td = 0.0
    if one_sided and not _in_cone(rx, ry, 0.0, wx, wy, 0.0, R):
        td = 0.0
    a = min(max(N * w * td, -a_lim), a_lim)
    sw = w if w > 0.0 else 1.0
    return a * (-wy / sw), a * (wx / sw), td


@njit(cache=True, error_model="numpy")
def next_mode(mode, rx, ry, rz, wx, wy, wz, R, may_enter):
    """:func:`pncag.core.guidance3d.next_mode3` (with z = 0, :func:`pncag.core.guidance.next_mode`)."""
    cone = _in_cone(rx, ry, rz, wx, wy, wz, R)
    if mode == 1:
        leave = (_norm(rx, ry, rz) >= R) and not cone and (rx * wx + ry * wy + rz * wz < 0.0)
        return 0 if leave else 1
    return 1 if (cone and may_enter) else 0


@njit(cache=True, error_model="numpy")
def gate(rx, ry, rz, wx, wy, wz, range_x, range_y, range_z, detection_range, look_ahead, radius):
    """:func:`pncag.core.supervisor.conflict_gate`, with the real line of sight ``range_*``; ``radius`` <= 0
    for none."""
    ok = True
    if detection_range < math.inf:
        ok = math.sqrt(range_x * range_x + range_y * range_y + range_z * range_z) <= detection_range
    if look_ahead < math.inf:
        w2 = wx * wx + wy * wy + wz * wz
        b = rx * wx + ry * wy + rz * wz
        soon = b <= look_ahead * w2
        if radius > 0.0 and not soon:
            c = rx * rx + ry * ry + rz * rz - radius * radius
            disc = b * b - w2 * c
            t_in = (b - math.sqrt(max(disc, 0.0))) / (w2 if w2 > 0.0 else 1.0)
            soon = c <= 0.0 or (w2 > 0.0 and b > 0.0 and disc >= 0.0 and t_in <= look_ahead)
        ok = ok and soon
    return ok


@njit(cache=True, inline="always", error_model="numpy")
def cylinder_conflict_within(rx, ry, rz, wx, wy, wz, R, H, look_ahead):
    """:func:`pncag.core.guidance3d.cylinder_conflict` with its look-ahead bound."""
    a = wx * wx + wy * wy
    b = rx * wx + ry * wy
    c = rx * rx + ry * ry - R * R
    disc = b * b - a * c
    root = math.sqrt(max(disc, 0.0))
    if a > 0.0:
        t_in = (b - root) / a if disc > 0.0 else math.inf
        t_out = (b + root) / a if disc > 0.0 else -math.inf
    else:
        t_in = -math.inf if c < 0.0 else math.inf
        t_out = math.inf if c < 0.0 else -math.inf
    inside = abs(rz) < H
    if wz != 0.0:
        t1, t2 = (rz - H) / wz, (rz + H) / wz
        tv_in, tv_out = min(t1, t2), max(t1, t2)
    else:
        tv_in = -math.inf if inside else math.inf
        tv_out = math.inf if inside else -math.inf
    return max(max(t_in, tv_in), 0.0) < min(min(t_out, tv_out), look_ahead)


@njit(cache=True, error_model="numpy")
def cylinder_conflict(rx, ry, rz, wx, wy, wz, R, H):
    """:func:`pncag.core.guidance3d.cylinder_conflict` with no look-ahead bound."""
    return cylinder_conflict_within(rx, ry, rz, wx, wy, wz, R, H, math.inf)


@njit(cache=True, error_model="numpy")
def segment_min(x0x, x0y, x0z, d0x, d0y, d0z, x1x, x1y, x1z, d1x, d1y, d1z, h):
    """:func:`pncag.core.geometry.segment_min_distance` for one 3-vector (z = 0: a planar one):
    ``(distance, fraction)``."""
    m0x, m0y, m0z = h * d0x, h * d0y, h * d0z
    m1x, m1y, m1z = h * d1x, h * d1y, h * d1z
    g0 = x0x * m0x + x0y * m0y + x0z * m0z
    g1 = x1x * m1x + x1y * m1y + x1z * m1z
    dist0 = _norm(x0x, x0y, x0z)
    dist1 = _norm(x1x, x1y, x1z)
    end_d, end_f = min(dist0, dist1), (1.0 if dist1 < dist0 else 0.0)
    if not ((g0 < 0.0) and (g1 > 0.0)):
        return end_d, end_f
    s = min(max(g0 / (g0 - g1), 0.0), 1.0)
    c2x = 3.0 * (x1x - x0x) - 2.0 * m0x - m1x
    c2y = 3.0 * (x1y - x0y) - 2.0 * m0y - m1y
    c2z = 3.0 * (x1z - x0z) - 2.0 * m0z - m1z
    c3x = 2.0 * (x0x - x1x) + m0x + m1x
    c3y = 2.0 * (x0y - x1y) + m0y + m1y
    c3z = 2.0 * (x0z - x1z) + m0z + m1z
    for _ in range(6):
        xx = x0x + s * (m0x + s * (c2x + s * c3x))
        xy = x0y + s * (m0y + s * (c2y + s * c3y))
        xz = x0z + s * (m0z + s * (c2z + s * c3z))
        dxx = m0x + s * (2.0 * c2x + 3.0 * s * c3x)
        dxy = m0y + s * (2.0 * c2y + 3.0 * s * c3y)
        dxz = m0z + s * (2.0 * c2z + 3.0 * s * c3z)
        ddxx = 2.0 * c2x + 6.0 * s * c3x
        ddxy = 2.0 * c2y + 6.0 * s * c3y
        ddxz = 2.0 * c2z + 6.0 * s * c3z
        g = xx * dxx + xy * dxy + xz * dxz
        dg = (dxx * dxx + dxy * dxy + dxz * dxz) + (xx * ddxx + xy * ddxy + xz * ddxz)
        step = g / dg if dg > 0.0 else 0.0
        s = min(max(s - step, 0.0), 1.0)
    xx = x0x + s * (m0x + s * (c2x + s * c3x))
    xy = x0y + s * (m0y + s * (c2y + s * c3y))
    xz = x0z + s * (m0z + s * (c2z + s * c3z))
    d_mid = _norm(xx, xy, xz)
    if d_mid <= end_d:
        return d_mid, s
    return end_d, end_f


@njit(cache=True, error_model="numpy")
def well_clear(rx, ry, rz, wx, wy, wz):
    """:func:`pncag.metrics.well_clear_violation` for one 3-D sample."""
    R2 = rx * rx + ry * ry
    dot = rx * wx + ry * wy
    w2 = wx * wx + wy * wy
    cross = rx * wy - ry * wx
    near = R2 <= DMOD * DMOD
    closing = (dot > 0.0) and (R2 - DMOD * DMOD <= TAU_MOD_STAR * dot) and (cross * cross <= HMD_STAR**2 * w2)
    return (near or closing) and abs(rz) <= ZTHR


@njit(cache=True, inline="always", error_model="numpy")
def _entered(hor, ver, radius, half_height):
    """:func:`pncag.metrics.cylinder_entered`."""
    return (hor < radius * (1.0 - LOS_TOLERANCE)) and (abs(ver) < half_height * (1.0 - LOS_TOLERANCE))


@njit(cache=True, error_model="numpy")
def plane_gain(K, rx, ry, rz, wx, wy, wz, tx, ty, tz, nx, ny, nz, R):
    """N of (33)-(34) in the plane of normal ``n`` (:func:`pncag.core.supervisor.start_episode` in 3-D):
    ``(N, xi_0)``, N NaN where there is no root. ``r``, ``w`` and the obstacle's velocity ``t`` are in the
    sphere's frame."""
    up = nz >= 0.0
    ux, uy, uz = (nx, ny, nz) if up else (-nx, -ny, -nz)
    e1x, e1y, e1z = 1.0 - ux * ux, 0.0 - ux * uy, 0.0 - ux * uz
    size = _norm(e1x, e1y, e1z)
    if size < 1e-6:
        e1x, e1y, e1z = 0.0 - uy * ux, 1.0 - uy * uy, 0.0 - uy * uz
        size = _norm(e1x, e1y, e1z)
    e1x, e1y, e1z = e1x / size, e1y / size, e1z / size
    e2x, e2y, e2z = _cross(ux, uy, uz, e1x, e1y, e1z)
    side = 1.0 if up else -1.0
    return planar_gain(K, rx * e1x + ry * e1y + rz * e1z, rx * e2x + ry * e2y + rz * e2z,
                       wx * e1x + wy * e1y + wz * e1z, wx * e2x + wy * e2y + wz * e2z,
                       tx * e1x + ty * e1y + tz * e1z, tx * e2x + ty * e2y + tz * e2z, R, side)


@njit(cache=True, error_model="numpy")
def planar_gain(K, rx, ry, wx, wy, tx, ty, R, side):
    """theta_0 (40), xi_0 (7) and N of (33)-(34) (NaN for no root, or K NaN) of a planar episode:
    ``(N, xi_0)``."""
    R_T = math.sqrt(rx * rx + ry * ry)
    safe_R = R_T if R_T > 0.0 else 1.0
    gamma = math.asin(min(R / safe_R, 1.0)) if R_T > R else 0.5 * math.pi
    theta0 = _wrap(math.atan2(ry, rx) + side * gamma)
    psi = math.atan2(wy, wx)
    xi0 = _wrap(theta0 - psi)
    if math.isnan(K):
        return math.nan, xi0
    return paper_gain(K, theta0, psi, math.hypot(wx, wy), math.hypot(tx, ty), math.atan2(ty, tx)), xi0


@njit(cache=True, error_model="numpy")
def horizontal_window(rx, ry, wx, wy, R):
    """:func:`pncag.core.guidance3d.horizontal_window`: ``(t_in, t_out)``."""
    a = wx * wx + wy * wy
    b = rx * wx + ry * wy
    c = rx * rx + ry * ry - R * R
    disc = b * b - a * c
    root = math.sqrt(max(disc, 0.0))
    if a > 0.0 and disc > 0.0:
        return (b - root) / a, (b + root) / a
    return math.inf, -math.inf


@njit(cache=True, error_model="numpy")
def vertical_deficit(rx, ry, rz, wx, wy, wz, R, H, sense, t_floor):
    """:func:`pncag.core.guidance3d.vertical_deficit`: ``(deficit, t_go)``."""
    t_in, t_out = horizontal_window(rx, ry, wx, wy, R)
    t_floor = max(t_floor, TIME_GUARD)
    if not ((t_out > t_floor) and (t_in <= t_out)):
        return 0.0, math.inf
    t1 = max(t_in, t_floor)
    t2 = max(t_out, t_floor)
    target = -sense * H
    d1 = (rz - wz * t1 - target) / t1
    d2 = (rz - wz * t2 - target) / t2
    need = d2 if sense * d2 > sense * d1 else d1
    return (need if sense * need > 0.0 else 0.0), t1


@njit(cache=True, error_model="numpy")
def vertical_sense(rx, ry, rz, wx, wy, wz, R, H, t_floor):
    """:func:`pncag.core.guidance3d.vertical_sense`."""
    up, _ = vertical_deficit(rx, ry, rz, wx, wy, wz, R, H, 1.0, t_floor)
    down, _ = vertical_deficit(rx, ry, rz, wx, wy, wz, R, H, -1.0, t_floor)
    return -1.0 if abs(down) < abs(up) else 1.0


@njit(cache=True, error_model="numpy")
def reachable_sense(rx, ry, rz, wx, wy, wz, R, H, t_floor, vz, vz_lim, N):
    """:func:`pncag.core.robust.reachable_sense` ((R8)): the sense whose end speed ``vz + N deficit / (N - 1)``
    exceeds ``vz_lim`` by less; on a tie, :func:`vertical_sense`'s."""
    up, _ = vertical_deficit(rx, ry, rz, wx, wy, wz, R, H, 1.0, t_floor)
    down, _ = vertical_deficit(rx, ry, rz, wx, wy, wz, R, H, -1.0, t_floor)
    factor = N / (N - 1.0) if N > 1.0 else 1.0
    over_up = max(abs(vz + factor * up) - vz_lim, 0.0)
    over_down = max(abs(vz + factor * down) - vz_lim, 0.0)
    if over_down < over_up:
        return -1.0
    if over_up < over_down:
        return 1.0
    return -1.0 if abs(down) < abs(up) else 1.0


@njit(cache=True, error_model="numpy")
def vertical_accel(rx, ry, rz, wx, wy, wz, R, H, N, sense, dt, a_lim):
    """:func:`pncag.core.guidance3d.vertical_command` and the policy's rate: ``(a_z, rate)``."""
    deficit, t_go = vertical_deficit(rx, ry, rz, wx, wy, wz, R, H, sense, N * dt)
    t = t_go if t_go < math.inf else 1.0
    a_z = min(max(N * deficit / t, -a_lim), a_lim)
    w = _norm(wx, wy, wz)
    return a_z, abs(a_z) / (N * (w if w > 0.0 else 1.0))


@njit(cache=True, error_model="numpy")
def accel3(px, py, pz, vx, vy, vz, tx, ty, tz, tvx, tvy, tvz, gx, gy, gz, resolving, plane, sphere, R_P,
           R_law, scale, N, side, lx, ly, lz, a_lim, law_pn, nav_gain, omega, dt, vz_lim, az_lim, H_vert,
           tau, one_sided):
    """The acceleration flown at one RK4 stage and the rate integrated into ``theta_travel``: the loop's
    ``accel`` (:func:`pncag.sim.loop.simulate`) with PNCAG's command
    (:meth:`~pncag.policies.pncag_law.PNCAGPolicy.command`), the navigation law, the saturation and
    :func:`~pncag.policies.base.vertical_limits`. ``H_vert`` is the half-height the vertical law aims at;
    ``tau`` and ``one_sided`` the robust PNCAG's (R1) and (R2) (:func:`pncag3`), not in the vertical plane."""
    rate = 0.0
    if resolving:
        rx, ry, rz = tx - px, ty - py, tz - pz
        wx, wy, wz = vx - tvx, vy - tvy, vz - tvz
        if plane == PLANE_HORIZONTAL:
            ax, ay, td = pncag2(rx, ry, wx, wy, R_P, N, side, dt, a_lim, tau, one_sided)
            az = 0.0
        elif plane == PLANE_VERTICAL:
            az, td = vertical_accel(rx, ry, rz, wx, wy, wz, R_P, H_vert, N, side, dt, a_lim)
            ax, ay = 0.0, 0.0
        elif sphere:
            ax, ay, az, td = pncag3(rx, ry, rz * scale, wx, wy, wz * scale, R_law, N, lx, ly, lz, dt, a_lim, tau,
                                    one_sided)
        else:
            ax, ay, az, td = pncag3(rx, ry, rz * scale, wx, wy, wz * scale, R_law, N, lx, ly, lz, dt, math.inf,
                                    tau, one_sided)
            az = az / scale
            # the policy clips the command mapped back from the sphere's frame, then the loop clips again
            n = _norm(ax, ay, az)
            if n > a_lim:
                c = a_lim / n
                ax, ay, az = ax * c, ay * c, az * c
        rate = abs(td)
    else:
        ax, ay, az = navigation3(px, py, pz, vx, vy, vz, gx, gy, gz, law_pn, nav_gain, omega, a_lim)
    n = _norm(ax, ay, az)
    if n > a_lim:
        c = a_lim / n
        ax, ay, az = ax * c, ay * c, az * c
    if vz_lim < math.inf or az_lim < math.inf:
        az = min(max(az, -az_lim), az_lim)
        if (vz >= vz_lim and az > 0.0) or (vz <= -vz_lim and az < 0.0):
            az = 0.0
    return ax, ay, az, rate


@njit(cache=True, inline="always", error_model="numpy")
def _decide(mode, rx, ry, rz, wx, wy, wz, R_P, H_law, R_law, scale, avoidance, detection_range, look_ahead,
            plane, H_vert):
    """The new mode (:meth:`~pncag.policies.pncag_law.PNCAGPolicy.decide`, the supervisor's transition)."""
    if plane == PLANE_VERTICAL:
        if mode == 1:
            leave = (rx * wx + ry * wy < 0.0) and (rx * rx + ry * ry >= R_P * R_P)
            return 0 if leave else 1
        may = avoidance and cylinder_conflict(rx, ry, rz, wx, wy, wz, R_P, H_vert)
        may = may and gate(rx, ry, rz, wx, wy, wz, rx, ry, rz, detection_range, look_ahead, 0.0)
        return 1 if may else 0
    if plane == PLANE_HORIZONTAL:
        may = avoidance and cylinder_conflict(rx, ry, rz, wx, wy, wz, R_P, H_law)
        may = may and gate(rx, ry, 0.0, wx, wy, 0.0, rx, ry, 0.0, detection_range, look_ahead, R_P)
        return next_mode(mode, rx, ry, 0.0, wx, wy, 0.0, R_P, may)
    may = avoidance and gate(rx, ry, rz * scale, wx, wy, wz * scale, rx, ry, rz, detection_range, look_ahead, R_law)
    return next_mode(mode, rx, ry, rz * scale, wx, wy, wz * scale, R_law, may)


@njit(cache=True, inline="always", error_model="numpy")
def _episode_start(plane, K, N_fixed, rx, ry, rz, wx, wy, wz, tvx, tvy, tvz, R_P, H_vert, R_law, scale, dt, side,
                   lx, ly, lz, vz=0.0, reach_lim=math.inf):
    """The start of an episode (:meth:`~pncag.policies.pncag_law.PNCAGPolicy.decide` with
    :func:`pncag.core.supervisor.start_episode`): the side or sense, the plane's normal, N (the fixed one,
    or (33)-(34) at K, the direct optimum where they have no root) and xi_0. Returns ``(side, lx, ly, lz,
    N, xi_0, fallback)``; what a plane does not set is returned as given. ``vz`` and ``reach_lim`` are the
    ownship's vertical speed and the vertical-speed limit of (R8)'s sense (inf: the sense without (R8))."""
    if plane == PLANE_VERTICAL and reach_lim < math.inf:  # (R8), at the ownship's vertical speed vz
        side = reachable_sense(rx, ry, rz, wx, wy, wz, R_P, H_vert, dt * N_fixed, vz, reach_lim, N_fixed)
        N_paper, xi_ep = math.nan, math.nan
    elif plane == PLANE_VERTICAL:
        side = vertical_sense(rx, ry, rz, wx, wy, wz, R_P, H_vert, dt * N_fixed)
        N_paper, xi_ep = math.nan, math.nan
    elif plane == PLANE_HORIZONTAL:
        c = rx * wy - ry * wx
        tie = abs(c) <= TIE_TOLERANCE * math.sqrt(rx * rx + ry * ry) * math.sqrt(wx * wx + wy * wy)
        side = -1.0 if (tie or c < 0.0) else 1.0
        N_paper, xi_ep = planar_gain(K, rx, ry, wx, wy, tvx, tvy, R_P, side)
    else:
        lx, ly, lz = avoidance_normal(rx, ry, rz * scale, wx, wy, wz * scale, 0.0, 0.0, 0.0, False)
        N_paper, xi_ep = plane_gain(K, rx, ry, rz * scale, wx, wy, wz * scale, tvx, tvy, tvz * scale, lx, ly, lz,
                                    R_law)
    fallback = 0
    if math.isnan(K):
        N_ep = N_fixed
    elif math.isnan(N_paper):
        # no root of (33)-(34): the direct optimum (pncag.core.supervisor.episode_gain)
        N_ep = 1.0 + 1.0 / math.sqrt(1.0 - K)
        fallback = 1
    else:
        N_ep = N_paper
    return side, lx, ly, lz, N_ep, xi_ep, fallback


@njit(cache=True, inline="always", error_model="numpy")
def _separations(r0x, r0y, r0z, u0x, u0y, u0z, r1x, r1y, r1z, u1x, u1y, u1z, h):
    """The separations of one step from the intruder's relative position ``r`` and its rate ``u`` at both
    ends (:func:`pncag.sim.loop.step_closest_approach` and the loop's 3-D bookkeeping): the least range and
    its fraction of the step, the least horizontal range, the vertical separation then, and the horizontal
    range at the end."""
    d, frac = segment_min(r0x, r0y, r0z, u0x, u0y, u0z, r1x, r1y, r1z, u1x, u1y, u1z, h)
    m0x, m0y, m0z = h * u0x, h * u0y, h * u0z
    m1x, m1y, m1z = h * u1x, h * u1y, h * u1z
    d_h, frac_h = segment_min(r0x, r0y, 0.0, m0x / h, m0y / h, 0.0, r1x, r1y, 0.0, m1x / h, m1y / h, 0.0, h)
    c2 = 3.0 * (r1z - r0z) - 2.0 * m0z - m1z
    c3 = 2.0 * (r0z - r1z) + m0z + m1z
    dz = r0z + frac_h * (m0z + frac_h * (c2 + frac_h * c3))
    return d, frac, d_h, dz, math.sqrt(r1x * r1x + r1y * r1y)


@njit(cache=True, error_model="numpy")
def exact_step(i, k, t, h, inp, S, Si, n_steps, dt, law_pn, nav_gain, omega, tol, avoidance, detection_range,
               look_ahead, plane, cylinder, vz_lim, az_lim, rec_row, rec_Y, rec_mode, rec_a):
    """Step ``k`` of encounter ``i`` (row ``i`` of the state ``S``, ``Si``) with the reference's arithmetic:
    one pass of the loop of :func:`pncag.sim.loop.simulate` (the decision, the sample, the RK4 step and its
    metrics)."""
    px, py, pz = S[i, S_PX], S[i, S_PY], S[i, S_PZ]
    vx, vy, vz = S[i, S_VX], S[i, S_VY], S[i, S_VZ]
    tx, ty, tz = S[i, S_TX], S[i, S_TY], S[i, S_TZ]
    tvx, tvy, tvz = inp[i, IN_TVX], inp[i, IN_TVY], inp[i, IN_TVZ]
    gx, gy, gz = inp[i, IN_GX], inp[i, IN_GY], inp[i, IN_GZ]
    R_P, H_law, margin = inp[i, IN_RP], inp[i, IN_HP], inp[i, IN_MARGIN]
    K, a_lim = inp[i, IN_K], inp[i, IN_ALIM]
    # the law's volume (pncag.core.guidance3d.ProtectionVolume): the sphere of radius margin * R_P once
    # the vertical axis is scaled by R_P / H
    scale = R_P / H_law
    R_law = margin * R_P
    sphere = H_law == R_P
    H_vert = margin * H_law
    side = S[i, S_SIDE]
    lx, ly, lz = S[i, S_LX], S[i, S_LY], S[i, S_LZ]
    mode = Si[i, SI_MODE]

    # the decision (PNCAGPolicy.decide, the supervisor)
    rx, ry, rz = tx - px, ty - py, tz - pz
    wx, wy, wz = vx - tvx, vy - tvy, vz - tvz
    new_mode = _decide(mode, rx, ry, rz, wx, wy, wz, R_P, H_law, R_law, scale, avoidance, detection_range,
                       look_ahead, plane, H_vert)
    if new_mode == 1 and mode == 0:
        Si[i, SI_ENTRIES] += 1
        side, lx, ly, lz, N_ep, xi_ep, fallback = _episode_start(plane, K, inp[i, IN_N], rx, ry, rz, wx, wy, wz, tvx,
                                                                 tvy, tvz, R_P, H_vert, R_law, scale, dt, side, lx,
                                                                 ly, lz, vz, math.inf)
        Si[i, SI_FALLBACKS] += fallback
        S[i, S_N] = N_ep
        S[i, S_SIDE] = side
        S[i, S_LX], S[i, S_LY], S[i, S_LZ] = lx, ly, lz
        if math.isnan(S[i, S_FIRST_N]):
            S[i, S_FIRST_N] = N_ep
            S[i, S_XI0] = xi_ep
    elif new_mode == 0 and mode == 1:
        Si[i, SI_EXITS] += 1
    elif new_mode == 1 and plane != PLANE_VERTICAL and plane != PLANE_HORIZONTAL:
        # a running episode's plane follows the geometry, on the side of the last step's normal
        lx, ly, lz = avoidance_normal(rx, ry, rz * scale, wx, wy, wz * scale, lx, ly, lz, True)
        S[i, S_LX], S[i, S_LY], S[i, S_LZ] = lx, ly, lz
    mode = new_mode
    Si[i, SI_MODE] = mode
    resolving = mode == 1
    N = S[i, S_N] if resolving else 2.0

    # the sample: the command at the start of the step is the first RK4 stage
    a1x, a1y, a1z, q1 = accel3(px, py, pz, vx, vy, vz, tx, ty, tz, tvx, tvy, tvz, gx, gy, gz, resolving,
                               plane, sphere, R_P, R_law, scale, N, side, lx, ly, lz, a_lim, law_pn,
                               nav_gain, omega, dt, vz_lim, az_lim, H_vert, math.inf, False)
    sx, sy, sz = inp[i, IN_PX], inp[i, IN_PY], inp[i, IN_PZ]
    cx, cy, cz = gx - sx, gy - sy, gz - sz
    course_len = _norm(cx, cy, cz)
    ox, oy, oz = px - sx, py - sy, pz - sz
    if course_len > 0.0:
        qx, qy, qz = _cross(cx, cy, cz, ox, oy, oz)
        cross = _norm(qx, qy, qz) / course_len
    else:
        cross = _norm(ox, oy, oz)
    mag1 = _norm(a1x, a1y, a1z)
    S[i, S_MAX_XT] = max(S[i, S_MAX_XT], cross)
    S[i, S_MAX_A] = max(S[i, S_MAX_A], mag1)
    if resolving:
        S[i, S_MAX_A_AVOID] = max(S[i, S_MAX_A_AVOID], mag1)
    if well_clear(rx, ry, rz, wx, wy, wz):
        Si[i, SI_HWC] = 1
    S[i, S_END_T] = t
    r = rec_row[i]
    if r >= 0:
        ax_, ay_, az_ = (wx, wy, wz) if resolving else (vx, vy, vz)
        qx, qy, qz = _cross(ax_, ay_, az_, a1x, a1y, a1z)
        along = _norm(ax_, ay_, az_)
        rec_Y[r, k, 0], rec_Y[r, k, 1], rec_Y[r, k, 2] = px, py, pz
        rec_Y[r, k, 3], rec_Y[r, k, 4], rec_Y[r, k, 5] = vx, vy, vz
        rec_Y[r, k, 6], rec_Y[r, k, 7], rec_Y[r, k, 8] = tx, ty, tz
        rec_Y[r, k, 9], rec_Y[r, k, 10], rec_Y[r, k, 11] = tvx, tvy, tvz
        rec_mode[r, k] = mode
        rec_a[r, k] = _norm(qx, qy, qz) / (along if along > 0.0 else 1.0)
    if k == n_steps or not math.isnan(S[i, S_ARRIVAL]):
        Si[i, SI_ACTIVE] = 0
        return

    # the intruder in the RK4 state (pncag.model.intruders.ConstantVelocityIntruders.step)
    hx, hy, hz = tx + 0.5 * h * tvx, ty + 0.5 * h * tvy, tz + 0.5 * h * tvz
    ex, ey, ez = tx + h * tvx, ty + h * tvy, tz + h * tvz
    # RK4 on (p, v): (35)-(38) in Cartesian form
    p2x, p2y, p2z = px + 0.5 * h * vx, py + 0.5 * h * vy, pz + 0.5 * h * vz
    v2x, v2y, v2z = vx + 0.5 * h * a1x, vy + 0.5 * h * a1y, vz + 0.5 * h * a1z
    a2x, a2y, a2z, q2 = accel3(p2x, p2y, p2z, v2x, v2y, v2z, hx, hy, hz, tvx, tvy, tvz, gx, gy, gz, resolving,
                               plane, sphere, R_P, R_law, scale, N, side, lx, ly, lz, a_lim, law_pn,
                               nav_gain, omega, dt, vz_lim, az_lim, H_vert, math.inf, False)
    p3x, p3y, p3z = px + 0.5 * h * v2x, py + 0.5 * h * v2y, pz + 0.5 * h * v2z
    v3x, v3y, v3z = vx + 0.5 * h * a2x, vy + 0.5 * h * a2y, vz + 0.5 * h * a2z
    a3x, a3y, a3z, q3 = accel3(p3x, p3y, p3z, v3x, v3y, v3z, hx, hy, hz, tvx, tvy, tvz, gx, gy, gz, resolving,
                               plane, sphere, R_P, R_law, scale, N, side, lx, ly, lz, a_lim, law_pn,
                               nav_gain, omega, dt, vz_lim, az_lim, H_vert, math.inf, False)
    p4x, p4y, p4z = px + h * v3x, py + h * v3y, pz + h * v3z
    v4x, v4y, v4z = vx + h * a3x, vy + h * a3y, vz + h * a3z
    a4x, a4y, a4z, q4 = accel3(p4x, p4y, p4z, v4x, v4y, v4z, ex, ey, ez, tvx, tvy, tvz, gx, gy, gz, resolving,
                               plane, sphere, R_P, R_law, scale, N, side, lx, ly, lz, a_lim, law_pn,
                               nav_gain, omega, dt, vz_lim, az_lim, H_vert, math.inf, False)
    w6 = h / 6.0
    npx = px + w6 * (vx + 2.0 * v2x + 2.0 * v3x + v4x)
    npy = py + w6 * (vy + 2.0 * v2y + 2.0 * v3y + v4y)
    npz = pz + w6 * (vz + 2.0 * v2z + 2.0 * v3z + v4z)
    nvx = vx + w6 * (a1x + 2.0 * a2x + 2.0 * a3x + a4x)
    nvy = vy + w6 * (a1y + 2.0 * a2y + 2.0 * a3y + a4y)
    nvz = vz + w6 * (a1z + 2.0 * a2z + 2.0 * a3z + a4z)
    ntx = tx + w6 * (tvx + 2.0 * tvx + 2.0 * tvx + tvx)
    nty = ty + w6 * (tvy + 2.0 * tvy + 2.0 * tvy + tvy)
    ntz = tz + w6 * (tvz + 2.0 * tvz + 2.0 * tvz + tvz)
    S[i, S_A_INT] += w6 * (mag1 + 2.0 * _norm(a2x, a2y, a2z) + 2.0 * _norm(a3x, a3y, a3z) + _norm(a4x, a4y, a4z))
    S[i, S_TRAVEL] += w6 * (q1 + 2.0 * q2 + 2.0 * q3 + q4)
    if resolving:
        S[i, S_AVOID_T] += h
    Si[i, SI_STEPS] += 1
    # pncag.sim.loop.step_closest_approach: the separation and the arrival on the Hermite path
    r1x, r1y, r1z = ntx - npx, nty - npy, ntz - npz
    d, frac, d_h, dz, h_end = _separations(rx, ry, rz, tvx - vx, tvy - vy, tvz - vz, r1x, r1y, r1z, tvx - nvx,
                                           tvy - nvy, tvz - nvz, h)
    if d * d < S[i, S_MIN_SEP2]:
        S[i, S_MIN_SEP2] = d * d
        S[i, S_T_MIN] = t + frac * h
    dg, frac_g = segment_min(px - gx, py - gy, pz - gz, vx, vy, vz, npx - gx, npy - gy, npz - gz, nvx, nvy, nvz, h)
    if math.isnan(S[i, S_ARRIVAL]) and dg <= tol:
        S[i, S_ARRIVAL] = t + frac_g * h
    # the horizontal closest point of the step, the vertical separation then, and the cylinders
    if d_h * d_h < S[i, S_MIN_H2]:
        S[i, S_MIN_H2] = d_h * d_h
        S[i, S_Z_AT_MIN] = abs(dz)
    if cylinder and (_entered(d_h, dz, R_P, H_law) or _entered(h_end, r1z, R_P, H_law)):
        Si[i, SI_CYL_LOS] = 1
    if _entered(d_h, dz, NMAC_DISTANCE, NMAC_HEIGHT) or _entered(h_end, r1z, NMAC_DISTANCE, NMAC_HEIGHT):
        Si[i, SI_CYL_NMAC] = 1
    S[i, S_PX], S[i, S_PY], S[i, S_PZ] = npx, npy, npz
    S[i, S_VX], S[i, S_VY], S[i, S_VZ] = nvx, nvy, nvz
    S[i, S_TX], S[i, S_TY], S[i, S_TZ] = ntx, nty, ntz


#: time steps between two partitions of a tile into active and finished encounters
PARTITION_EVERY = 32
#: time steps between two partitions of a tile into active and finished encounters
PARTITION_EVERY = 32
#: time steps between two partitions of a tile into active and finished encounters
PARTITION_EVERY = 32
#: time steps between two partitions of a tile into active and finished encounters
PARTITION_EVERY = 32
# ---- generated by tools/generate_kernels3d.py from here on: edit that file, not this one ----
#: which law :func:`_fast_accel` evaluates: both, selected by the mode per encounter, or one for all
BOTH_LAWS, AVOIDANCE_ONLY, NAVIGATION_ONLY = 0, 1, 2


def _fast_accel_for(laws):
    """:func:`_fast_accel` for ``laws`` (a constant of the compiled function: with one law the other's
    arithmetic is not compiled in)."""

    @njit(inline="always", error_model="numpy")
    def fast_accel(px, py, pz, vx, vy, vz, tx, ty, tz, tvx, tvy, tvz, gx, gy, gz, mode, R_law, inv_scale, scale, N,
                   lx, ly, lz, a_lim, law_pn, gain, omega, dt, vz_lim, az_lim):
        """:func:`accel3` for the common case, branch free, with three square roots and one division, and
        a flag where it does not apply.

        Avoidance (sphere's frame, ``c = r x v_rel``, ``L = sqrt(R_T^2 - R^2)``, ``C = |c|``, ``sigma`` the
        side of the latched normal): expanding ``u`` and ``n = sigma c / C`` in
        :func:`pncag3`, ``theta_dot = (-sigma L C + R r . v_rel) / (R_T^2 L)`` and the command is
        ``N (-L C + sigma R r . v_rel) (c x v_rel) / (R_T^2 L C)``. Navigation (``c = v x d``): pursuit is
        ``k (c x v) / sqrt(|v|^2 |d|^2)`` below the turn-rate limit and ``omega (c x v) / |c|`` at it; PN
        is ``k (c x v) / |d|^2`` below it. Returns ``(ax, ay, az, |a|, |theta_dot|, exact_needed)``;
        ``exact_needed`` is 1 where the tangent-length floor or a tie would act, inside the sphere, at
        the acceleration limit, or where the navigation law has no turn axis.
        """
        avoid = (mode == 1) if laws == BOTH_LAWS else (laws == AVOIDANCE_ONLY)
        rx = tx - px
        ry = ty - py
        rz = (tz - pz) * scale
        wx = vx - tvx
        wy = vy - tvy
        wz = (vz - tvz) * scale
        cx = ry * wz - rz * wy
        cy = rz * wx - rx * wz
        cz = rx * wy - ry * wx
        c2 = cx * cx + cy * cy + cz * cz
        R2 = rx * rx + ry * ry + rz * rz
        L2 = R2 - R_law * R_law
        dot = rx * wx + ry * wy + rz * wz
        w2 = wx * wx + wy * wy + wz * wz
        sigma = -1.0 if cx * lx + cy * ly + cz * lz < 0.0 else 1.0
        dx = gx - px
        dy = gy - py
        dz = gz - pz
        ncx = vy * dz - vz * dy
        ncy = vz * dx - vx * dz
        ncz = vx * dy - vy * dx
        nc2 = ncx * ncx + ncy * ncy + ncz * ncz
        v2 = vx * vx + vy * vy + vz * vz
        d2 = dx * dx + dy * dy + dz * dz
        vd = vx * dx + vy * dy + vz * dz
        g2c = gain * gain * nc2
        # at the turn-rate limit (PN, or pursuit); written without a conditional expression, which numba's
        # alias analysis would count as an alias and so cost the loop its vectorisation
        sat = ((law_pn & (g2c > omega * omega * d2 * d2))
               | ((law_pn == False) & ((vd < 0.0) | (g2c > omega * omega * v2 * d2))))  # noqa: E712
        nav_sq = nc2 if sat else (d2 * d2 if law_pn else v2 * d2)
        s1 = math.sqrt(L2 if avoid else nav_sq)
        s2 = math.sqrt(c2) if avoid else 1.0
        inv = 1.0 / (R2 * s1 * s2 if avoid else s1)
        num = sigma * R_law * dot - s1 * s2
        ahead = dot > 0.0
        kk = ((N * num * inv) if ahead else 0.0) if avoid else ((omega if sat else gain) * inv)
        rate = ((abs(num) * s2 * inv) if ahead else 0.0) if avoid else 0.0
        ex = (cy * wz - cz * wy) if avoid else (ncy * vz - ncz * vy)
        ey = (cz * wx - cx * wz) if avoid else (ncz * vx - ncx * vz)
        ez = (cx * wy - cy * wx) if avoid else (ncx * vy - ncy * vx)
        ax = kk * ex
        ay = kk * ey
        az = kk * ez * (inv_scale if avoid else 1.0)
        a2 = ax * ax + ay * ay + az * az
        # vertical limits (pncag.policies.base.vertical_limits)
        az = min(max(az, -az_lim), az_lim)
        az = 0.0 if (((vz >= vz_lim) & (az > 0.0)) | ((vz <= -vz_lim) & (az < 0.0))) else az
        mag = math.sqrt(ax * ax + ay * ay + az * az)
        floor2 = max(N * N * w2 * dt * dt, LENGTH_GUARD * LENGTH_GUARD * R_law * R_law)
        bad_avoid = (L2 <= floor2) | (c2 <= TIE_TOLERANCE * TIE_TOLERANCE * R2 * w2)
        bad_nav = (v2 * d2 <= 0.0) | (sat & (nc2 <= 0.0))
        exact = 1 if ((a2 > a_lim * a_lim) | (avoid & bad_avoid) | ((avoid == False) & bad_nav)) else 0  # noqa: E712
        return ax, ay, az, mag, rate, exact

    return fast_accel


_accel_both = _fast_accel_for(BOTH_LAWS)
_accel_avoidance = _fast_accel_for(AVOIDANCE_ONLY)
_accel_navigation = _fast_accel_for(NAVIGATION_ONLY)

@njit(cache=True, error_model="numpy")
def _to_row(i, S, Si, f_px, f_py, f_pz, f_vx, f_vy, f_vz, f_tx, f_ty, f_tz, f_side, f_lx, f_ly, f_lz, f_n, f_first_n,
            f_xi0, f_min_sep2, f_t_min, f_avoid_t, f_a_int, f_travel, f_max_a, f_max_a_avoid, f_max_xt,
            f_arrival, f_min_h2, f_z_at_min, f_end_t, i_mode, i_entries, i_exits, i_hwc, i_steps,
            i_fallbacks, i_cyl_los, i_cyl_nmac, i_active):
    """Lane ``i`` of the structure of arrays into row ``i`` of ``S``, ``Si`` (for :func:`exact_step`)."""
    S[i, 0] = f_px[i]
    S[i, 1] = f_py[i]
    S[i, 2] = f_pz[i]
    S[i, 3] = f_vx[i]
    S[i, 4] = f_vy[i]
    S[i, 5] = f_vz[i]
    S[i, 6] = f_tx[i]
    S[i, 7] = f_ty[i]
    S[i, 8] = f_tz[i]
    S[i, 9] = f_side[i]
    S[i, 10] = f_lx[i]
    S[i, 11] = f_ly[i]
    S[i, 12] = f_lz[i]
    S[i, 13] = f_n[i]
    S[i, 14] = f_first_n[i]
    S[i, 15] = f_xi0[i]
    S[i, 16] = f_min_sep2[i]
    S[i, 17] = f_t_min[i]
    S[i, 18] = f_avoid_t[i]
    S[i, 19] = f_a_int[i]
    S[i, 20] = f_travel[i]
    S[i, 21] = f_max_a[i]
    S[i, 22] = f_max_a_avoid[i]
    S[i, 23] = f_max_xt[i]
    S[i, 24] = f_arrival[i]
    S[i, 25] = f_min_h2[i]
    S[i, 26] = f_z_at_min[i]
    S[i, 27] = f_end_t[i]
    Si[i, 0] = i_mode[i]
    Si[i, 1] = i_entries[i]
    Si[i, 2] = i_exits[i]
    Si[i, 3] = i_hwc[i]
    Si[i, 4] = i_steps[i]
    Si[i, 5] = i_fallbacks[i]
    Si[i, 6] = i_cyl_los[i]
    Si[i, 7] = i_cyl_nmac[i]
    Si[i, 8] = i_active[i]


@njit(cache=True, error_model="numpy")
def _from_row(i, S, Si, f_px, f_py, f_pz, f_vx, f_vy, f_vz, f_tx, f_ty, f_tz, f_side, f_lx, f_ly, f_lz, f_n, f_first_n,
              f_xi0, f_min_sep2, f_t_min, f_avoid_t, f_a_int, f_travel, f_max_a, f_max_a_avoid, f_max_xt,
              f_arrival, f_min_h2, f_z_at_min, f_end_t, i_mode, i_entries, i_exits, i_hwc, i_steps,
              i_fallbacks, i_cyl_los, i_cyl_nmac, i_active):
    """Row ``i`` of ``S``, ``Si`` back into lane ``i``."""
    f_px[i] = S[i, 0]
    f_py[i] = S[i, 1]
    f_pz[i] = S[i, 2]
    f_vx[i] = S[i, 3]
    f_vy[i] = S[i, 4]
    f_vz[i] = S[i, 5]
    f_tx[i] = S[i, 6]
    f_ty[i] = S[i, 7]
    f_tz[i] = S[i, 8]
    f_side[i] = S[i, 9]
    f_lx[i] = S[i, 10]
    f_ly[i] = S[i, 11]
    f_lz[i] = S[i, 12]
    f_n[i] = S[i, 13]
    f_first_n[i] = S[i, 14]
    f_xi0[i] = S[i, 15]
    f_min_sep2[i] = S[i, 16]
    f_t_min[i] = S[i, 17]
    f_avoid_t[i] = S[i, 18]
    f_a_int[i] = S[i, 19]
    f_travel[i] = S[i, 20]
    f_max_a[i] = S[i, 21]
    f_max_a_avoid[i] = S[i, 22]
    f_max_xt[i] = S[i, 23]
    f_arrival[i] = S[i, 24]
    f_min_h2[i] = S[i, 25]
    f_z_at_min[i] = S[i, 26]
    f_end_t[i] = S[i, 27]
    i_mode[i] = Si[i, 0]
    i_entries[i] = Si[i, 1]
    i_exits[i] = Si[i, 2]
    i_hwc[i] = Si[i, 3]
    i_steps[i] = Si[i, 4]
    i_fallbacks[i] = Si[i, 5]
    i_cyl_los[i] = Si[i, 6]
    i_cyl_nmac[i] = Si[i, 7]
    i_active[i] = Si[i, 8]


@njit(cache=True, inline="always", error_model="numpy")
def _swap(a, b, x):
    tmp = x[a]
    x[a] = x[b]
    x[b] = tmp


@njit(cache=True, error_model="numpy")
def _swap_lanes(a, b, inp, f_px, f_py, f_pz, f_vx, f_vy, f_vz, f_tx, f_ty, f_tz, f_side, f_lx, f_ly, f_lz, f_n,
                f_first_n, f_xi0, f_min_sep2, f_t_min, f_avoid_t, f_a_int, f_travel, f_max_a, f_max_a_avoid,
                f_max_xt, f_arrival, f_min_h2, f_z_at_min, f_end_t, i_mode, i_entries, i_exits, i_hwc,
                i_steps, i_fallbacks, i_cyl_los, i_cyl_nmac, i_active, g_gx, g_gy, g_gz, g_tvx, g_tvy, g_tvz,
                g_rp, g_hp, g_rl, g_scale, g_inv_scale, g_alim, g_inv_clen, g_sx, g_sy, g_sz, i_flag, i_rec,
                i_orig):
    """Exchange encounters ``a`` and ``b`` in every array (and their rows of ``inp``)."""
    for c in range(inp.shape[1]):
        tmp = inp[a, c]
        inp[a, c] = inp[b, c]
        inp[b, c] = tmp
    _swap(a, b, f_px)
    _swap(a, b, f_py)
    _swap(a, b, f_pz)
    _swap(a, b, f_vx)
    _swap(a, b, f_vy)
    _swap(a, b, f_vz)
    _swap(a, b, f_tx)
    _swap(a, b, f_ty)
    _swap(a, b, f_tz)
    _swap(a, b, f_side)
    _swap(a, b, f_lx)
    _swap(a, b, f_ly)
    _swap(a, b, f_lz)
    _swap(a, b, f_n)
    _swap(a, b, f_first_n)
    _swap(a, b, f_xi0)
    _swap(a, b, f_min_sep2)
    _swap(a, b, f_t_min)
    _swap(a, b, f_avoid_t)
    _swap(a, b, f_a_int)
    _swap(a, b, f_travel)
    _swap(a, b, f_max_a)
    _swap(a, b, f_max_a_avoid)
    _swap(a, b, f_max_xt)
    _swap(a, b, f_arrival)
    _swap(a, b, f_min_h2)
    _swap(a, b, f_z_at_min)
    _swap(a, b, f_end_t)
    _swap(a, b, i_mode)
    _swap(a, b, i_entries)
    _swap(a, b, i_exits)
    _swap(a, b, i_hwc)
    _swap(a, b, i_steps)
    _swap(a, b, i_fallbacks)
    _swap(a, b, i_cyl_los)
    _swap(a, b, i_cyl_nmac)
    _swap(a, b, i_active)
    _swap(a, b, g_gx)
    _swap(a, b, g_gy)
    _swap(a, b, g_gz)
    _swap(a, b, g_tvx)
    _swap(a, b, g_tvy)
    _swap(a, b, g_tvz)
    _swap(a, b, g_rp)
    _swap(a, b, g_hp)
    _swap(a, b, g_rl)
    _swap(a, b, g_scale)
    _swap(a, b, g_inv_scale)
    _swap(a, b, g_alim)
    _swap(a, b, g_inv_clen)
    _swap(a, b, g_sx)
    _swap(a, b, g_sy)
    _swap(a, b, g_sz)
    _swap(a, b, i_flag)
    _swap(a, b, i_rec)
    _swap(a, b, i_orig)


@njit(cache=True, error_model="numpy")
def _partition(lo, n, counts, b, inp, f_px, f_py, f_pz, f_vx, f_vy, f_vz, f_tx, f_ty, f_tz, f_side, f_lx, f_ly, f_lz, f_n,
               f_first_n, f_xi0, f_min_sep2, f_t_min, f_avoid_t, f_a_int, f_travel, f_max_a, f_max_a_avoid,
               f_max_xt, f_arrival, f_min_h2, f_z_at_min, f_end_t, i_mode, i_entries, i_exits, i_hwc,
               i_steps, i_fallbacks, i_cyl_los, i_cyl_nmac, i_active, g_gx, g_gy, g_gz, g_tvx, g_tvy, g_tvz,
               g_rp, g_hp, g_rl, g_scale, g_inv_scale, g_alim, g_inv_clen, g_sx, g_sy, g_sz, i_flag, i_rec,
               i_orig):
    """Sort lanes ``lo .. lo + n - 1``: the active encounters in avoidance first, then the active ones in
    navigation, then the finished ones; returns how many are active, and writes how many are in avoidance
    to ``counts[b]``. ``i_orig`` moves with them, so that the caller can put every encounter back in its
    place."""
    first = lo
    mid = lo
    last = lo + n - 1
    while mid <= last:
        if i_active[mid] == 1 and i_mode[mid] == 1:
            if mid != first:
                _swap_lanes(first, mid, inp, f_px, f_py, f_pz, f_vx, f_vy, f_vz, f_tx, f_ty, f_tz, f_side,
                                                f_lx, f_ly, f_lz, f_n, f_first_n, f_xi0, f_min_sep2, f_t_min,
                                                f_avoid_t, f_a_int, f_travel, f_max_a, f_max_a_avoid,
                                                f_max_xt, f_arrival, f_min_h2, f_z_at_min, f_end_t, i_mode,
                                                i_entries, i_exits, i_hwc, i_steps, i_fallbacks, i_cyl_los,
                                                i_cyl_nmac, i_active, g_gx, g_gy, g_gz, g_tvx, g_tvy, g_tvz,
                                                g_rp, g_hp, g_rl, g_scale, g_inv_scale, g_alim, g_inv_clen,
                                                g_sx, g_sy, g_sz, i_flag, i_rec, i_orig)
            first += 1
            mid += 1
        elif i_active[mid] == 1:
            mid += 1
        else:
            if mid != last:
                _swap_lanes(mid, last, inp, f_px, f_py, f_pz, f_vx, f_vy, f_vz, f_tx, f_ty, f_tz, f_side,
                                               f_lx, f_ly, f_lz, f_n, f_first_n, f_xi0, f_min_sep2, f_t_min,
                                               f_avoid_t, f_a_int, f_travel, f_max_a, f_max_a_avoid,
                                               f_max_xt, f_arrival, f_min_h2, f_z_at_min, f_end_t, i_mode,
                                               i_entries, i_exits, i_hwc, i_steps, i_fallbacks, i_cyl_los,
                                               i_cyl_nmac, i_active, g_gx, g_gy, g_gz, g_tvx, g_tvy, g_tvz,
                                               g_rp, g_hp, g_rl, g_scale, g_inv_scale, g_alim, g_inv_clen,
                                               g_sx, g_sy, g_sz, i_flag, i_rec, i_orig)
            last -= 1
    counts[b] = first - lo
    return mid - lo


@njit(cache=True, parallel=True, error_model="numpy")
def run_3d(tile_lo, tile_hi, counts, inp, S, Si, f_px, f_py, f_pz, f_vx, f_vy, f_vz, f_tx, f_ty, f_tz, f_side, f_lx, f_ly, f_lz, f_n, f_first_n,
           f_xi0, f_min_sep2, f_t_min, f_avoid_t, f_a_int, f_travel, f_max_a, f_max_a_avoid, f_max_xt,
           f_arrival, f_min_h2, f_z_at_min, f_end_t, i_mode, i_entries, i_exits, i_hwc, i_steps, i_fallbacks,
           i_cyl_los, i_cyl_nmac, i_active, g_gx, g_gy, g_gz, g_tvx, g_tvy, g_tvz, g_rp, g_hp, g_rl, g_scale,
           g_inv_scale, g_alim, g_inv_clen, g_sx, g_sy, g_sz, i_flag, i_rec, i_orig,
           t_max, exact_only, detection2, n_steps, dt, law_pn, nav_gain, omega, tol, avoidance,
           detection_range, look_ahead, plane, cylinder, vz_lim, az_lim, rec_Y, rec_mode, rec_a):
    """Run the encounters of tiles ``tile_lo[b] .. tile_hi[b] - 1`` from the start to the end of the run.

    The tiles run in parallel; inside a tile the time loop is outside, and each step makes two passes
    over the tile's active encounters: B, the step on the fast path (the decision, the RK4 step with
    :func:`_fast_accel_for`, its metrics and the commit, or the flag for pass C where the fast path does
    not hold), branch free so that it vectorises, in one loop per law; and C, for the encounters B
    flagged, the step with the reference's arithmetic (:func:`exact_step`). The lanes are kept sorted (:func:`_partition`): the active
    encounters in avoidance, then those in navigation, then the finished ones, so that pass B runs one
    law per loop and the finished encounters leave the loops; only pass C changes a mode or ends a run,
    and the lanes are sorted again after it. ``counts`` is scratch, one per tile. ``exact_only`` sends every
    step to pass C; ``detection2`` is the detection range squared; ``i_rec[i]`` is the row of ``rec_Y``
    where encounter ``i`` is recorded, or -1. Every encounter's arithmetic is independent of the tiling.
    """
    for b in prange(tile_lo.shape[0]):
        lo = tile_lo[b]
        n = tile_hi[b] - lo
        t = 0.0
        k = 0
        n_avoid = 0
        while (n > 0) & (k <= n_steps):
            h = min(dt, t_max - t)
            # unsigned lane indices: no negative-index wraparound code, which would stop the vectoriser
            ulo = np.uint64(lo)
            uhi = np.uint64(lo + n)
            umid = np.uint64(lo + min(n_avoid, n))
            if exact_only:
                for i in range(ulo, uhi):
                    i_flag[i] = i_active[i]
            else:
                for i in range(ulo, umid):
                    act = i_active[i] == 1
                    mode = 1
                    resolving = mode == 1
                    N = f_n[i] if resolving else 2.0
                    px, py, pz, vx, vy, vz = f_px[i], f_py[i], f_pz[i], f_vx[i], f_vy[i], f_vz[i]
                    tx, ty, tz = f_tx[i], f_ty[i], f_tz[i]
                    tvx, tvy, tvz = g_tvx[i], g_tvy[i], g_tvz[i]
                    gx, gy, gz = g_gx[i], g_gy[i], g_gz[i]
                    R_law, inv_scale, scale, a_lim = g_rl[i], g_inv_scale[i], g_scale[i], g_alim[i]
                    lx, ly, lz = f_lx[i], f_ly[i], f_lz[i]
                    # the decision (_decide, branch free, on squares; in the frame where the ellipsoid is a sphere): an
                    # episode that starts or ends goes to pass C, which decides again and starts it
                    rx, ry, rz = tx - px, ty - py, tz - pz
                    wx, wy, wz = vx - tvx, vy - tvy, vz - tvz
                    R0sq = rx * rx + ry * ry + rz * rz
                    rzs, wzs = rz * scale, wz * scale
                    ddot = rx * wx + ry * wy + rzs * wzs
                    dw2 = wx * wx + wy * wy + wzs * wzs
                    dcx = ry * wzs - rzs * wy
                    dcy = rzs * wx - rx * wzs
                    dcz = rx * wy - ry * wx
                    cone = (ddot > 0.0) & (dcx * dcx + dcy * dcy + dcz * dcz < R_law * R_law * dw2)
                    seen = (R0sq <= detection2) & (ddot <= look_ahead * dw2)
                    leave = ((rx * rx + ry * ry + rzs * rzs >= R_law * R_law) & (cone == False)  # noqa: E712
                             & (ddot < 0.0))
                    new_mode = (0 if leave else 1) if 1 == 1 else (1 if (cone & avoidance & seen) else 0)
                    if 1 == 1:
                        # the plane follows the geometry (avoidance_normal off a tie, which pass C takes)
                        dsz = math.sqrt(dcx * dcx + dcy * dcy + dcz * dcz)
                        dd = dsz if dsz > 0.0 else 1.0
                        nlx, nly, nlz = dcx / dd, dcy / dd, dcz / dd
                        flip = nlx * lx + nly * ly + nlz * lz < 0.0
                        lx = -nlx if flip else nlx
                        ly = -nly if flip else nly
                        lz = -nlz if flip else nlz
                    hh = 0.5 * h
                    a1x, a1y, a1z, m1, q1, x1 = _accel_avoidance(px, py, pz, vx, vy, vz, tx, ty, tz, tvx, tvy, tvz, gx, gy, gz, mode, R_law,
                                                      inv_scale, scale, N, lx, ly, lz, a_lim, law_pn, nav_gain, omega, dt,
                                                      vz_lim, az_lim)
                    t2x, t2y, t2z = tx + hh * tvx, ty + hh * tvy, tz + hh * tvz
                    p2x, p2y, p2z = px + hh * vx, py + hh * vy, pz + hh * vz
                    v2x, v2y, v2z = vx + hh * a1x, vy + hh * a1y, vz + hh * a1z
                    a2x, a2y, a2z, m2, q2, x2 = _accel_avoidance(p2x, p2y, p2z, v2x, v2y, v2z, t2x, t2y, t2z, tvx, tvy, tvz, gx, gy, gz, mode,
                                                      R_law, inv_scale, scale, N, lx, ly, lz, a_lim, law_pn, nav_gain, omega,
                                                      dt, vz_lim, az_lim)
                    p3x, p3y, p3z = px + hh * v2x, py + hh * v2y, pz + hh * v2z
                    v3x, v3y, v3z = vx + hh * a2x, vy + hh * a2y, vz + hh * a2z
                    a3x, a3y, a3z, m3, q3, x3 = _accel_avoidance(p3x, p3y, p3z, v3x, v3y, v3z, t2x, t2y, t2z, tvx, tvy, tvz, gx, gy, gz, mode,
                                                      R_law, inv_scale, scale, N, lx, ly, lz, a_lim, law_pn, nav_gain, omega,
                                                      dt, vz_lim, az_lim)
                    t4x, t4y, t4z = tx + h * tvx, ty + h * tvy, tz + h * tvz
                    p4x, p4y, p4z = px + h * v3x, py + h * v3y, pz + h * v3z
                    v4x, v4y, v4z = vx + h * a3x, vy + h * a3y, vz + h * a3z
                    a4x, a4y, a4z, m4, q4, x4 = _accel_avoidance(p4x, p4y, p4z, v4x, v4y, v4z, t4x, t4y, t4z, tvx, tvy, tvz, gx, gy, gz, mode,
                                                      R_law, inv_scale, scale, N, lx, ly, lz, a_lim, law_pn, nav_gain, omega,
                                                      dt, vz_lim, az_lim)
                    w6 = h / 6.0
                    npx = px + w6 * (vx + 2.0 * v2x + 2.0 * v3x + v4x)
                    npy = py + w6 * (vy + 2.0 * v2y + 2.0 * v3y + v4y)
                    npz = pz + w6 * (vz + 2.0 * v2z + 2.0 * v3z + v4z)
                    nvx = vx + w6 * (a1x + 2.0 * a2x + 2.0 * a3x + a4x)
                    nvy = vy + w6 * (a1y + 2.0 * a2y + 2.0 * a3y + a4y)
                    nvz = vz + w6 * (a1z + 2.0 * a2z + 2.0 * a3z + a4z)
                    ntx = tx + w6 * (tvx + 2.0 * tvx + 2.0 * tvx + tvx)
                    nty = ty + w6 * (tvy + 2.0 * tvy + 2.0 * tvy + tvy)
                    ntz = tz + w6 * (tvz + 2.0 * tvz + 2.0 * tvz + tvz)
                    # the sample's metrics
                    sx, sy, sz = g_sx[i], g_sy[i], g_sz[i]
                    ccx, ccy, ccz = gx - sx, gy - sy, gz - sz
                    ox, oy, oz = px - sx, py - sy, pz - sz
                    qx = ccy * oz - ccz * oy
                    qy = ccz * ox - ccx * oz
                    qz = ccx * oy - ccy * ox
                    # the cross-track distance, squared: its square root is taken only where it is the largest yet
                    xt2 = (qx * qx + qy * qy + qz * qz) * (g_inv_clen[i] * g_inv_clen[i])
                    R2h = rx * rx + ry * ry
                    hdot = rx * wx + ry * wy
                    hcr = rx * wy - ry * wx
                    near = R2h <= DMOD * DMOD
                    closing = (hdot > 0.0) & (R2h - DMOD * DMOD <= TAU_MOD_STAR * hdot) & (hcr * hcr <= HMD_STAR**2 * (wx * wx + wy * wy))
                    hwc = (near | closing) & (abs(rz) <= ZTHR)
                    # the step's end points (pncag.core.geometry.segment_min_distance without an interior minimum)
                    r1x, r1y, r1z = ntx - npx, nty - npy, ntz - npz
                    m0x, m0y, m0z = h * (tvx - vx), h * (tvy - vy), h * (tvz - vz)
                    m1x, m1y, m1z = h * (tvx - nvx), h * (tvy - nvy), h * (tvz - nvz)
                    g0 = rx * m0x + ry * m0y + rz * m0z
                    g1 = r1x * m1x + r1y * m1y + r1z * m1z
                    gh0 = rx * m0x + ry * m0y
                    gh1 = r1x * m1x + r1y * m1y
                    e0x, e0y, e0z = px - gx, py - gy, pz - gz
                    e1x, e1y, e1z = npx - gx, npy - gy, npz - gz
                    gg0 = e0x * (h * vx) + e0y * (h * vy) + e0z * (h * vz)
                    gg1 = e1x * (h * nvx) + e1y * (h * nvy) + e1z * (h * nvz)
                    G0 = e0x * e0x + e0y * e0y + e0z * e0z
                    G1 = e1x * e1x + e1y * e1y + e1z * e1z
                    interior = ((g0 < 0.0) & (g1 > 0.0)) | ((gh0 < 0.0) & (gh1 > 0.0)) | ((gg0 < 0.0) & (gg1 > 0.0))
                    arriving = min(G0, G1) <= tol * tol
                    last = (k == n_steps) | (math.isnan(f_arrival[i]) == False)  # noqa: E712
                    # an episode starts or ends: pass C takes it (the loops of this law hold the encounters in its mode)
                    switching = new_mode != 1
                    need = (((x1 + x2 + x3 + x4) > 0) | interior | arriving | last | switching | (i_rec[i] >= 0)
                            | (g_inv_clen[i] == 0.0))
                    ok = act & (need == False)  # noqa: E712
                    i_flag[i] = 1 if (act & need) else 0
                    # the commit: the sample, then the step
                    xt_old = f_max_xt[i]
                    f_max_xt[i] = math.sqrt(xt2) if (ok & (xt2 > xt_old * xt_old)) else xt_old
                    f_max_a[i] = max(f_max_a[i], m1) if ok else f_max_a[i]
                    f_max_a_avoid[i] = max(f_max_a_avoid[i], m1) if (ok & resolving) else f_max_a_avoid[i]
                    i_hwc[i] = 1 if (ok & hwc) else i_hwc[i]
                    f_end_t[i] = t if ok else f_end_t[i]
                    f_a_int[i] = f_a_int[i] + w6 * (m1 + 2.0 * m2 + 2.0 * m3 + m4) if ok else f_a_int[i]
                    f_travel[i] = f_travel[i] + w6 * (q1 + 2.0 * q2 + 2.0 * q3 + q4) if ok else f_travel[i]
                    f_avoid_t[i] = f_avoid_t[i] + h if (ok & resolving) else f_avoid_t[i]
                    i_steps[i] = i_steps[i] + (1 if ok else 0)
                    R1sq = r1x * r1x + r1y * r1y + r1z * r1z
                    dmin = min(R0sq, R1sq)
                    better = ok & (dmin < f_min_sep2[i])
                    f_t_min[i] = t + (1.0 if R1sq < R0sq else 0.0) * h if better else f_t_min[i]
                    f_min_sep2[i] = dmin if better else f_min_sep2[i]
                    H0 = R2h
                    H1 = r1x * r1x + r1y * r1y
                    frac_h = 1.0 if H1 < H0 else 0.0
                    dh2 = min(H0, H1)
                    c2z = 3.0 * (r1z - rz) - 2.0 * m0z - m1z
                    c3z = 2.0 * (rz - r1z) + m0z + m1z
                    zmin = rz + frac_h * (m0z + frac_h * (c2z + frac_h * c3z))
                    better_h = ok & (dh2 < f_min_h2[i])
                    f_z_at_min[i] = abs(zmin) if better_h else f_z_at_min[i]
                    f_min_h2[i] = dh2 if better_h else f_min_h2[i]
                    R_P = g_rp[i]
                    H_P = g_hp[i]
                    rl = R_P * (1.0 - LOS_TOLERANCE)
                    hl = H_P * (1.0 - LOS_TOLERANCE)
                    nl = NMAC_DISTANCE * (1.0 - LOS_TOLERANCE)
                    zl = NMAC_HEIGHT * (1.0 - LOS_TOLERANCE)
                    los = ((dh2 < rl * rl) & (abs(zmin) < hl)) | ((H1 < rl * rl) & (abs(r1z) < hl))
                    nmac = ((dh2 < nl * nl) & (abs(zmin) < zl)) | ((H1 < nl * nl) & (abs(r1z) < zl))
                    i_cyl_los[i] = 1 if (ok & cylinder & los) else i_cyl_los[i]
                    i_cyl_nmac[i] = 1 if (ok & nmac) else i_cyl_nmac[i]
                    f_px[i] = npx if ok else px
                    f_py[i] = npy if ok else py
                    f_pz[i] = npz if ok else pz
                    f_vx[i] = nvx if ok else vx
                    f_vy[i] = nvy if ok else vy
                    f_vz[i] = nvz if ok else vz
                    f_tx[i] = ntx if ok else tx
                    f_ty[i] = nty if ok else ty
                    f_tz[i] = ntz if ok else tz
                    f_lx[i] = lx if ok else f_lx[i]
                    f_ly[i] = ly if ok else f_ly[i]
                    f_lz[i] = lz if ok else f_lz[i]


                for i in range(umid, uhi):
                    act = i_active[i] == 1
                    mode = 0
                    resolving = mode == 1
                    N = f_n[i] if resolving else 2.0
                    px, py, pz, vx, vy, vz = f_px[i], f_py[i], f_pz[i], f_vx[i], f_vy[i], f_vz[i]
                    tx, ty, tz = f_tx[i], f_ty[i], f_tz[i]
                    tvx, tvy, tvz = g_tvx[i], g_tvy[i], g_tvz[i]
                    gx, gy, gz = g_gx[i], g_gy[i], g_gz[i]
                    R_law, inv_scale, scale, a_lim = g_rl[i], g_inv_scale[i], g_scale[i], g_alim[i]
                    lx, ly, lz = f_lx[i], f_ly[i], f_lz[i]
                    # the decision (_decide, branch free, on squares; in the frame where the ellipsoid is a sphere): an
                    # episode that starts or ends goes to pass C, which decides again and starts it
                    rx, ry, rz = tx - px, ty - py, tz - pz
                    wx, wy, wz = vx - tvx, vy - tvy, vz - tvz
                    R0sq = rx * rx + ry * ry + rz * rz
                    rzs, wzs = rz * scale, wz * scale
                    ddot = rx * wx + ry * wy + rzs * wzs
                    dw2 = wx * wx + wy * wy + wzs * wzs
                    dcx = ry * wzs - rzs * wy
                    dcy = rzs * wx - rx * wzs
                    dcz = rx * wy - ry * wx
                    cone = (ddot > 0.0) & (dcx * dcx + dcy * dcy + dcz * dcz < R_law * R_law * dw2)
                    seen = (R0sq <= detection2) & (ddot <= look_ahead * dw2)
                    leave = ((rx * rx + ry * ry + rzs * rzs >= R_law * R_law) & (cone == False)  # noqa: E712
                             & (ddot < 0.0))
                    new_mode = (0 if leave else 1) if 0 == 1 else (1 if (cone & avoidance & seen) else 0)
                    if 0 == 1:
                        # the plane follows the geometry (avoidance_normal off a tie, which pass C takes)
                        dsz = math.sqrt(dcx * dcx + dcy * dcy + dcz * dcz)
                        dd = dsz if dsz > 0.0 else 1.0
                        nlx, nly, nlz = dcx / dd, dcy / dd, dcz / dd
                        flip = nlx * lx + nly * ly + nlz * lz < 0.0
                        lx = -nlx if flip else nlx
                        ly = -nly if flip else nly
                        lz = -nlz if flip else nlz
                    hh = 0.5 * h
                    a1x, a1y, a1z, m1, q1, x1 = _accel_navigation(px, py, pz, vx, vy, vz, tx, ty, tz, tvx, tvy, tvz, gx, gy, gz, mode, R_law,
                                                      inv_scale, scale, N, lx, ly, lz, a_lim, law_pn, nav_gain, omega, dt,
                                                      vz_lim, az_lim)
                    t2x, t2y, t2z = tx + hh * tvx, ty + hh * tvy, tz + hh * tvz
                    p2x, p2y, p2z = px + hh * vx, py + hh * vy, pz + hh * vz
                    v2x, v2y, v2z = vx + hh * a1x, vy + hh * a1y, vz + hh * a1z
                    a2x, a2y, a2z, m2, q2, x2 = _accel_navigation(p2x, p2y, p2z, v2x, v2y, v2z, t2x, t2y, t2z, tvx, tvy, tvz, gx, gy, gz, mode,
                                                      R_law, inv_scale, scale, N, lx, ly, lz, a_lim, law_pn, nav_gain, omega,
                                                      dt, vz_lim, az_lim)
                    p3x, p3y, p3z = px + hh * v2x, py + hh * v2y, pz + hh * v2z
                    v3x, v3y, v3z = vx + hh * a2x, vy + hh * a2y, vz + hh * a2z
                    a3x, a3y, a3z, m3, q3, x3 = _accel_navigation(p3x, p3y, p3z, v3x, v3y, v3z, t2x, t2y, t2z, tvx, tvy, tvz, gx, gy, gz, mode,
                                                      R_law, inv_scale, scale, N, lx, ly, lz, a_lim, law_pn, nav_gain, omega,
                                                      dt, vz_lim, az_lim)
                    t4x, t4y, t4z = tx + h * tvx, ty + h * tvy, tz + h * tvz
                    p4x, p4y, p4z = px + h * v3x, py + h * v3y, pz + h * v3z
                    v4x, v4y, v4z = vx + h * a3x, vy + h * a3y, vz + h * a3z
                    a4x, a4y, a4z, m4, q4, x4 = _accel_navigation(p4x, p4y, p4z, v4x, v4y, v4z, t4x, t4y, t4z, tvx, tvy, tvz, gx, gy, gz, mode,
                                                      R_law, inv_scale, scale, N, lx, ly, lz, a_lim, law_pn, nav_gain, omega,
                                                      dt, vz_lim, az_lim)
                    w6 = h / 6.0
                    npx = px + w6 * (vx + 2.0 * v2x + 2.0 * v3x + v4x)
                    npy = py + w6 * (vy + 2.0 * v2y + 2.0 * v3y + v4y)
                    npz = pz + w6 * (vz + 2.0 * v2z + 2.0 * v3z + v4z)
                    nvx = vx + w6 * (a1x + 2.0 * a2x + 2.0 * a3x + a4x)
                    nvy = vy + w6 * (a1y + 2.0 * a2y + 2.0 * a3y + a4y)
                    nvz = vz + w6 * (a1z + 2.0 * a2z + 2.0 * a3z + a4z)
                    ntx = tx + w6 * (tvx + 2.0 * tvx + 2.0 * tvx + tvx)
                    nty = ty + w6 * (tvy + 2.0 * tvy + 2.0 * tvy + tvy)
                    ntz = tz + w6 * (tvz + 2.0 * tvz + 2.0 * tvz + tvz)
                    # the sample's metrics
                    sx, sy, sz = g_sx[i], g_sy[i], g_sz[i]
                    ccx, ccy, ccz = gx - sx, gy - sy, gz - sz
                    ox, oy, oz = px - sx, py - sy, pz - sz
                    qx = ccy * oz - ccz * oy
                    qy = ccz * ox - ccx * oz
                    qz = ccx * oy - ccy * ox
                    # the cross-track distance, squared: its square root is taken only where it is the largest yet
                    xt2 = (qx * qx + qy * qy + qz * qz) * (g_inv_clen[i] * g_inv_clen[i])
                    R2h = rx * rx + ry * ry
                    hdot = rx * wx + ry * wy
                    hcr = rx * wy - ry * wx
                    near = R2h <= DMOD * DMOD
                    closing = (hdot > 0.0) & (R2h - DMOD * DMOD <= TAU_MOD_STAR * hdot) & (hcr * hcr <= HMD_STAR**2 * (wx * wx + wy * wy))
                    hwc = (near | closing) & (abs(rz) <= ZTHR)
                    # the step's end points (pncag.core.geometry.segment_min_distance without an interior minimum)
                    r1x, r1y, r1z = ntx - npx, nty - npy, ntz - npz
                    m0x, m0y, m0z = h * (tvx - vx), h * (tvy - vy), h * (tvz - vz)
                    m1x, m1y, m1z = h * (tvx - nvx), h * (tvy - nvy), h * (tvz - nvz)
                    g0 = rx * m0x + ry * m0y + rz * m0z
                    g1 = r1x * m1x + r1y * m1y + r1z * m1z
                    gh0 = rx * m0x + ry * m0y
                    gh1 = r1x * m1x + r1y * m1y
                    e0x, e0y, e0z = px - gx, py - gy, pz - gz
                    e1x, e1y, e1z = npx - gx, npy - gy, npz - gz
                    gg0 = e0x * (h * vx) + e0y * (h * vy) + e0z * (h * vz)
                    gg1 = e1x * (h * nvx) + e1y * (h * nvy) + e1z * (h * nvz)
                    G0 = e0x * e0x + e0y * e0y + e0z * e0z
                    G1 = e1x * e1x + e1y * e1y + e1z * e1z
                    interior = ((g0 < 0.0) & (g1 > 0.0)) | ((gh0 < 0.0) & (gh1 > 0.0)) | ((gg0 < 0.0) & (gg1 > 0.0))
                    arriving = min(G0, G1) <= tol * tol
                    last = (k == n_steps) | (math.isnan(f_arrival[i]) == False)  # noqa: E712
                    # an episode starts or ends: pass C takes it (the loops of this law hold the encounters in its mode)
                    switching = new_mode != 0
                    need = (((x1 + x2 + x3 + x4) > 0) | interior | arriving | last | switching | (i_rec[i] >= 0)
                            | (g_inv_clen[i] == 0.0))
                    ok = act & (need == False)  # noqa: E712
                    i_flag[i] = 1 if (act & need) else 0
                    # the commit: the sample, then the step
                    xt_old = f_max_xt[i]
                    f_max_xt[i] = math.sqrt(xt2) if (ok & (xt2 > xt_old * xt_old)) else xt_old
                    f_max_a[i] = max(f_max_a[i], m1) if ok else f_max_a[i]
                    f_max_a_avoid[i] = max(f_max_a_avoid[i], m1) if (ok & resolving) else f_max_a_avoid[i]
                    i_hwc[i] = 1 if (ok & hwc) else i_hwc[i]
                    f_end_t[i] = t if ok else f_end_t[i]
                    f_a_int[i] = f_a_int[i] + w6 * (m1 + 2.0 * m2 + 2.0 * m3 + m4) if ok else f_a_int[i]
                    f_travel[i] = f_travel[i] + w6 * (q1 + 2.0 * q2 + 2.0 * q3 + q4) if ok else f_travel[i]
                    f_avoid_t[i] = f_avoid_t[i] + h if (ok & resolving) else f_avoid_t[i]
                    i_steps[i] = i_steps[i] + (1 if ok else 0)
                    R1sq = r1x * r1x + r1y * r1y + r1z * r1z
                    dmin = min(R0sq, R1sq)
                    better = ok & (dmin < f_min_sep2[i])
                    f_t_min[i] = t + (1.0 if R1sq < R0sq else 0.0) * h if better else f_t_min[i]
                    f_min_sep2[i] = dmin if better else f_min_sep2[i]
                    H0 = R2h
                    H1 = r1x * r1x + r1y * r1y
                    frac_h = 1.0 if H1 < H0 else 0.0
                    dh2 = min(H0, H1)
                    c2z = 3.0 * (r1z - rz) - 2.0 * m0z - m1z
                    c3z = 2.0 * (rz - r1z) + m0z + m1z
                    zmin = rz + frac_h * (m0z + frac_h * (c2z + frac_h * c3z))
                    better_h = ok & (dh2 < f_min_h2[i])
                    f_z_at_min[i] = abs(zmin) if better_h else f_z_at_min[i]
                    f_min_h2[i] = dh2 if better_h else f_min_h2[i]
                    R_P = g_rp[i]
                    H_P = g_hp[i]
                    rl = R_P * (1.0 - LOS_TOLERANCE)
                    hl = H_P * (1.0 - LOS_TOLERANCE)
                    nl = NMAC_DISTANCE * (1.0 - LOS_TOLERANCE)
                    zl = NMAC_HEIGHT * (1.0 - LOS_TOLERANCE)
                    los = ((dh2 < rl * rl) & (abs(zmin) < hl)) | ((H1 < rl * rl) & (abs(r1z) < hl))
                    nmac = ((dh2 < nl * nl) & (abs(zmin) < zl)) | ((H1 < nl * nl) & (abs(r1z) < zl))
                    i_cyl_los[i] = 1 if (ok & cylinder & los) else i_cyl_los[i]
                    i_cyl_nmac[i] = 1 if (ok & nmac) else i_cyl_nmac[i]
                    f_px[i] = npx if ok else px
                    f_py[i] = npy if ok else py
                    f_pz[i] = npz if ok else pz
                    f_vx[i] = nvx if ok else vx
                    f_vy[i] = nvy if ok else vy
                    f_vz[i] = nvz if ok else vz
                    f_tx[i] = ntx if ok else tx
                    f_ty[i] = nty if ok else ty
                    f_tz[i] = ntz if ok else tz
                    f_lx[i] = lx if ok else f_lx[i]
                    f_ly[i] = ly if ok else f_ly[i]
                    f_lz[i] = lz if ok else f_lz[i]


            flagged = 0
            for i in range(ulo, uhi):
                if i_flag[i] == 1:
                    flagged += 1
                    _to_row(i, S, Si, f_px, f_py, f_pz, f_vx, f_vy, f_vz, f_tx, f_ty, f_tz, f_side, f_lx, f_ly, f_lz,
                           f_n, f_first_n, f_xi0, f_min_sep2, f_t_min, f_avoid_t, f_a_int, f_travel, f_max_a,
                           f_max_a_avoid, f_max_xt, f_arrival, f_min_h2, f_z_at_min, f_end_t, i_mode,
                           i_entries, i_exits, i_hwc, i_steps, i_fallbacks, i_cyl_los, i_cyl_nmac, i_active)
                    exact_step(i, np.int64(k), t, h, inp, S, Si, n_steps, dt, law_pn, nav_gain, omega, tol, avoidance,
                               detection_range, look_ahead, plane, cylinder, vz_lim, az_lim, i_rec, rec_Y,
                               rec_mode, rec_a)
                    _from_row(i, S, Si, f_px, f_py, f_pz, f_vx, f_vy, f_vz, f_tx, f_ty, f_tz, f_side, f_lx, f_ly, f_lz,
                              f_n, f_first_n, f_xi0, f_min_sep2, f_t_min, f_avoid_t, f_a_int, f_travel,
                              f_max_a, f_max_a_avoid, f_max_xt, f_arrival, f_min_h2, f_z_at_min, f_end_t,
                              i_mode, i_entries, i_exits, i_hwc, i_steps, i_fallbacks, i_cyl_los, i_cyl_nmac,
                              i_active)
            if flagged > 0:
                # only pass C changes a mode or ends an encounter: sort the lanes again, active ones in
                # avoidance, then in navigation, then the finished ones (min(): a plain assignment from the
                # call would count as an alias and cost pass B its vectorisation)
                n = min(n, _partition(lo, n, counts, np.int64(b), inp, f_px, f_py, f_pz, f_vx, f_vy, f_vz, f_tx, f_ty, f_tz,
                                                        f_side, f_lx, f_ly, f_lz, f_n, f_first_n, f_xi0,
                                                        f_min_sep2, f_t_min, f_avoid_t, f_a_int, f_travel,
                                                        f_max_a, f_max_a_avoid, f_max_xt, f_arrival,
                                                        f_min_h2, f_z_at_min, f_end_t, i_mode, i_entries,
                                                        i_exits, i_hwc, i_steps, i_fallbacks, i_cyl_los,
                                                        i_cyl_nmac, i_active, g_gx, g_gy, g_gz, g_tvx, g_tvy,
                                                        g_tvz, g_rp, g_hp, g_rl, g_scale, g_inv_scale,
                                                        g_alim, g_inv_clen, g_sx, g_sy, g_sz, i_flag, i_rec,
                                                        i_orig))
                n_avoid = counts[b]
            t = t + h
            k += 1
