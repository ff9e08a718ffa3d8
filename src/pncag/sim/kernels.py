"""numba kernels of the batched engine (see :mod:`pncag.sim.batch`).

Each function mirrors, operation for operation, the NumPy reference in
:mod:`pncag.core` and :mod:`pncag.sim.encounter`, on scalars, so that the
engine and the reference agree to rounding.

Layout: structure of arrays. Each float and integer variable of the
encounters (the ``F_*`` and ``I_*`` constants give their order) is a
separate contiguous array over the encounters. :func:`run_tiles` splits the
encounters into tiles of about a thousand, small enough for a core's L2
cache, and runs the tiles in parallel (``prange``), each from the start to
the end of the run. Inside a tile the time loop is outside, and each step
makes these passes over the tile's encounters:

B. three loops, branch free, so that they vectorise. B1: the mode logic
   (Table 1, sec. 2.2) and the end-of-run test; it counts the encounters
   in each mode. B2: the RK4 step with the command at every stage, into
   scratch columns. Where every active encounter of the tile is in one
   mode (most steps), B2 evaluates only that law; otherwise it evaluates
   both and selects one per encounter. The stages use the fast command
   (:func:`_fast_command`: one division and two square roots, which set the
   engine's speed); it assumes the ownship outside the safety circle and
   the command below its limit. B3: the streamed metrics and the commit. A
   step where the fast command does not hold, where the range rate to the
   obstacle or to the goal changes sign inside the step, where an avoidance
   episode starts, or of a recorded encounter, is not committed but
   flagged;
C. for the few encounters pass B flagged, serially (:func:`_pass_c`): the
   start of the episode (tangent, N, possibly from (33)-(34)), the step on
   the exact path (:func:`_exact_step`, with :func:`_command`, the
   reference's arithmetic), the recorded sample, and the in-step closest
   approach by Newton's method on the cubic Hermite path. Pass B3 handles
   the end points of every step (squared distances, no square root).

Every 32 steps a tile moves its finished encounters behind the active ones
(:func:`_partition`), so that they leave the loops. Every kernel is
compiled with ``cache=True``.

Three numba details keep pass B vectorised; each one, when broken, silently
costs a factor of 4 (README, "Benchmark"): the lane index is unsigned (a signed
index gets negative-index wraparound code); the prange body has no alias
(numba drops the parfor's ``noalias`` attributes if its alias analysis finds
any: a bool unpacked from a tuple, a local constant, and the tile's count
assigned straight from :func:`_partition` all did, hence the int flags, the
module constants and ``min(n, _partition(...))``); and no array is passed
in a tuple.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ..core.constants import DMOD, HMD_STAR, TAU_MOD_STAR

__all__ = ["run_tiles", "paper_gain", "F_COLUMNS", "I_COLUMNS"]

TIE_TOLERANCE = 1e-9  # pncag.core.geometry.TIE_TOLERANCE
LENGTH_GUARD = 1e-9  # pncag.core.guidance.LENGTH_GUARD
ROOT_GRID_POINTS = 4000  # pncag.core.gains.ROOT_GRID_POINTS

# float variables: state, bookkeeping, parameters, scratch
(F_PX, F_PY, F_VX, F_VY, F_TX, F_TY, F_TVX, F_TVY,
 F_SIDE, F_N, F_FIRST_N, F_XI0, F_MIN_SEP, F_T_MIN, F_AVOID_T, F_A_INT, F_THETA_TRAVEL,
 F_MAX_A, F_MAX_A_AVOID, F_MAX_XT, F_ARRIVAL,
 F_RP, F_N_FIXED, F_K, F_ALIM, F_GX, F_GY, F_SX, F_SY, F_A_SAMPLE, F_INV_CLEN,
 F_S_PX, F_S_PY, F_S_VX, F_S_VY, F_S_A, F_S_A_INT, F_S_TRAVEL) = range(38)
F_COLUMNS = 38
# integer variables
(I_MODE, I_ACTIVE, I_ENTRIES, I_EXITS, I_HWC, I_STEPS, I_REC, I_FLAG, I_ORIG, I_S_X, I_FALLBACKS) = range(11)
I_COLUMNS = 11
# the F_S_* and I_S_X columns are scratch: the RK4 step of pass B2, read by pass B3
#: I_FLAG bits, set by pass B for pass C: the range rate to the obstacle (1) or to the goal (2) changes
#: sign within the step; the step needs the exact path (4); an avoidance episode starts (8); the sample
#: is recorded (16)
FLAG_OBSTACLE, FLAG_GOAL, FLAG_EXACT, FLAG_ENTRY, FLAG_RECORD = 1, 2, 4, 8, 16
# I_FLAG bits from pass B1 to pass B3 only: the encounter is sampled (32), and steps (64)
_SAMPLED, _STEPPING = 32, 64
# which cross-track arithmetic _sample_metrics uses in pass B3 (fast) and pass C (exact); module
# constants, so that numba folds them
# (a local variable would become a Literal argument of the parfor and cost it the noalias attributes)
_FAST_PATH = True
_EXACT_PATH = False
#: time steps between two partitions of a tile into active and finished encounters
PARTITION_EVERY = 32


@njit(cache=True, inline="always", error_model="numpy")
def _wrap(x):
    w = (x + math.pi) % (2.0 * math.pi) - math.pi
    return math.pi if w == -math.pi else w


@njit(cache=True, error_model="numpy")
def _rhs33(N, K, theta_0, xi_0, w, vT, psiT):
    theta_f = theta_0 + xi_0 / (N - 1.0)
    mu = vT * math.cos(theta_f - psiT) / w
    return 1.0 - mu + math.sqrt(K / (1.0 - K) + (1.0 - mu) ** 2)


@njit(cache=True, error_model="numpy")
def paper_gain(K, theta_0, psi_rel_0, w, vT, psiT):
    """Root of (33)-(34) of least cost, as :func:`pncag.core.gains.paper_optimal_nav_constant`.

    Returns NaN when there is no root; :func:`_start_episode` then flies the direct optimum.
    """
    xi_0 = _wrap(theta_0 - psi_rel_0)
    mu_max = abs(vT) / w
    n_hi = 2.0 + 2.0 * (1.0 + mu_max) + math.sqrt(K / (1.0 - K))
    grid = 1.0 + np.exp(np.linspace(math.log(1e-4), math.log(n_hi - 1.0), ROOT_GRID_POINTS))
    best_n = math.nan
    best_j = math.inf
    f_prev = grid[0] - _rhs33(grid[0], K, theta_0, xi_0, w, vT, psiT)
    for i in range(ROOT_GRID_POINTS - 1):
        a = grid[i]
        b = grid[i + 1]
        f_b = b - _rhs33(b, K, theta_0, xi_0, w, vT, psiT)
        f_a = f_prev
        f_prev = f_b
        if np.sign(f_a) * np.sign(f_b) > 0:
            continue
        if f_a == 0.0:
            root = a
        elif f_b == 0.0:
            continue
        else:
            lo, hi, f_lo = a, b, f_a
            for _ in range(200):
                mid = 0.5 * (lo + hi)
                if hi - lo <= 4e-16 * hi:
                    break
                f_mid = mid - _rhs33(mid, K, theta_0, xi_0, w, vT, psiT)
                if f_mid == 0.0:
                    lo = hi = mid
                    break
                if (f_mid > 0.0) == (f_lo > 0.0):
                    lo, f_lo = mid, f_mid
                else:
                    hi = mid
            root = 0.5 * (lo + hi)
        cost = abs(xi_0) * (K + (1.0 - K) * root * root) / (root - 1.0)
        if cost < best_j:
            best_j = cost
            best_n = root
    return best_n


@njit(cache=True, inline="always", error_model="numpy")
def _command(px, py, vx, vy, tx, ty, tvx, tvy, mode, side, N, R_P, a_lim, gx, gy, law_pn, nav_gain, omega, dt):
    """(ax, ay, signed a, |theta_dot|) as ``command`` in :mod:`pncag.sim.encounter`.

    Both laws are evaluated and one is selected by ``mode``, without branches.
    The algebra is arranged to spend few divisions, which bound the engine's
    speed: with ``a = N |v_rel| theta_dot`` along ``perp(v_rel)/|v_rel|``
    the vector is ``N theta_dot perp(v_rel)``, and the navigation command
    ``|v| turn`` along ``perp(v)/|v|`` is ``turn perp(v)``; the saturation
    at ``a_lim`` is one common scale factor. Equal to the reference to
    rounding.
    """
    # avoidance (1), pncag.core.guidance.pncag_command
    rx = tx - px
    ry = ty - py
    wx = vx - tvx
    wy = vy - tvy
    w = math.sqrt(wx * wx + wy * wy)
    R_T = math.sqrt(rx * rx + ry * ry)
    inv_R = 1.0 / (R_T if R_T > 0.0 else 1.0)
    L = math.sqrt(max((R_T - R_P) * (R_T + R_P), 0.0))
    cos_g = L * inv_R
    sin_g = R_P * inv_R if R_T > R_P else 1.0
    rhx = rx * inv_R
    rhy = ry * inv_R
    s_sin = side * sin_g
    ux = cos_g * rhx + s_sin * (-rhy)
    uy = cos_g * rhy + s_sin * rhx
    Lf = max(max(L, N * w * dt), LENGTH_GUARD * R_P)
    td = (wx * uy - wy * ux) / Lf
    ahead = rx * wx + ry * wy > 0.0
    k_av = N * td if ahead else 0.0  # a / |v_rel|
    a_av = k_av * w
    # navigation, pncag.core.navigation.navigation_command
    dx = gx - px
    dy = gy - py
    speed = math.sqrt(vx * vx + vy * vy)
    c = vx * dy - vy * dx
    dlen = math.sqrt(dx * dx + dy * dy)
    dv = speed * dlen
    # one division gives both c / (|v| |d|) and c / |d|^2
    inv = 1.0 / (dv * dlen if dv > 0.0 else 1.0)
    turn_pn = nav_gain * (c * speed * inv if dlen > 0.0 else c)
    sin_err = c * dlen * inv if dv > 0.0 else c
    behind = -omega if c < 0.0 else omega
    turn_pursuit = nav_gain * sin_err if vx * dx + vy * dy >= 0.0 else behind
    turn = turn_pn if law_pn else turn_pursuit
    turn = min(max(turn, -omega), omega)
    a_nv = speed * turn
    avoid = mode == 1
    a = a_av if avoid else a_nv
    ex = k_av * -wy if avoid else turn * -vy
    ey = k_av * wx if avoid else turn * vx
    # saturation at a_lim, both laws
    mag = abs(a)
    scale = min(1.0, a_lim / mag) if mag > 0.0 else 1.0
    q = (abs(td) if ahead else 0.0) if avoid else 0.0
    return ex * scale, ey * scale, a * scale, q


#: which law :func:`_fast_command` evaluates: both, selected by the mode per encounter, or one for all
BOTH_LAWS, AVOIDANCE_ONLY, NAVIGATION_ONLY = 0, 1, 2


def _fast_command(laws):
    """:func:`_command_fast` for ``laws``: both laws, or, for a tile whose encounters are all in one mode, one.

    ``laws`` is a constant of the compiled function, so with one law the
    selections fold and the other law's arithmetic is not compiled in.
    """

    @njit(inline="always", error_model="numpy")
    def command(px, py, vx, vy, tx, ty, tvx, tvy, mode, side, N, R_P, a_lim, gx, gy, law_pn, nav_gain, omega, dt):
        """:func:`_command` for the common case, with one division and two square roots, and a flag where it does not apply.

        It assumes, in avoidance, the ownship outside the safety circle with
        ``L > N |v_rel| dt`` (so that ``L_f = L`` in (40)), and the command below
        ``a_lim``. Then, expanding ``u = cos(gamma) r_hat + s sin(gamma)
        perp(r_hat)`` with ``cos(gamma) = L / R_T`` and ``sin(gamma) = R_P / R_T``
        (40), ``theta_dot = (v_rel x u) / L = (L (w_x r_y - w_y r_x) + s R_P
        (w . r)) / (R_T^2 L)``, and the command vector ``N theta_dot
        perp(v_rel)`` (1) needs neither ``R_T`` nor ``|v_rel|``. The navigation
        turn needs ``|v| |d|`` (pursuit) or ``|d|^2`` (PN) and the vector is
        ``turn perp(v)``. So one square root (``L`` or ``|v| |d|``, chosen by
        the mode before it is taken) and one division serve the law in force,
        and ``|a|`` is the norm of the vector (the second square root). Returns
        ``(ax, ay, signed a, |theta_dot|, exact_needed)``; where
        ``exact_needed`` is 1 (inside the circle, ``L <= N |v_rel| dt``,
        saturated, or at the goal) the caller redoes the step with
        :func:`_command`.
        """
        avoid = (mode == 1) if laws == BOTH_LAWS else (laws == AVOIDANCE_ONLY)
        rx = tx - px
        ry = ty - py
        wx = vx - tvx
        wy = vy - tvy
        R2 = rx * rx + ry * ry
        L2 = R2 - R_P * R_P
        dx = gx - px
        dy = gy - py
        v2 = vx * vx + vy * vy
        d2 = dx * dx + dy * dy
        S = math.sqrt(max(L2 if avoid else v2 * d2, 0.0))  # L, or |v| |d|
        inv = 1.0 / ((R2 * S if avoid else (d2 if law_pn else S)))
        # avoidance (1), (40)
        dot = rx * wx + ry * wy
        td = (S * (wx * ry - wy * rx) + side * R_P * dot) * inv
        ahead = dot > 0.0
        k_av = N * td if ahead else 0.0
        # navigation, pncag.core.navigation.navigation_command
        c = vx * dy - vy * dx
        behind = -omega if c < 0.0 else omega
        turn_pursuit = nav_gain * (c * inv) if vx * dx + vy * dy >= 0.0 else behind
        turn = nav_gain * (c * inv) if law_pn else turn_pursuit
        turn = min(max(turn, -omega), omega)
        kk = k_av if avoid else turn
        ex = kk * -(wy if avoid else vy)
        ey = kk * (wx if avoid else vx)
        a2 = ex * ex + ey * ey
        mag = math.sqrt(a2)
        a = -mag if kk < 0.0 else mag
        q = (abs(td) if ahead else 0.0) if avoid else 0.0
        w2 = wx * wx + wy * wy
        guard = max(N * N * w2 * dt * dt, LENGTH_GUARD * LENGTH_GUARD * R_P * R_P)
        exact = 1 if ((a2 > a_lim * a_lim) | (avoid & (L2 <= guard)) | ((avoid == False) & (v2 * d2 <= 0.0))) else 0
        return ex, ey, a, q, exact

    return command


_command_fast = _fast_command(BOTH_LAWS)


@njit(cache=True, inline="always", error_model="numpy")
def _interior_min(x0x, x0y, d0x, d0y, x1x, x1y, d1x, d1y, h):
    """Interior minimum of ``|x|`` on the cubic Hermite path over a step where ``x . x_dot`` changes sign
    from negative to positive: ``(distance, fraction of the step)``, as in
    :func:`pncag.core.geometry.segment_min_distance` (Newton's method from the secant guess)."""
    m0x = h * d0x
    m0y = h * d0y
    m1x = h * d1x
    m1y = h * d1y
    g0 = x0x * m0x + x0y * m0y
    g1 = x1x * m1x + x1y * m1y
    s = min(max(g0 / (g0 - g1), 0.0), 1.0)
    c2x = 3.0 * (x1x - x0x) - 2.0 * m0x - m1x
    c2y = 3.0 * (x1y - x0y) - 2.0 * m0y - m1y
    c3x = 2.0 * (x0x - x1x) + m0x + m1x
    c3y = 2.0 * (x0y - x1y) + m0y + m1y
    for _ in range(6):
        xx = x0x + s * (m0x + s * (c2x + s * c3x))
        xy = x0y + s * (m0y + s * (c2y + s * c3y))
        dxx = m0x + s * (2.0 * c2x + 3.0 * s * c3x)
        dxy = m0y + s * (2.0 * c2y + 3.0 * s * c3y)
        ddxx = 2.0 * c2x + 6.0 * s * c3x
        ddxy = 2.0 * c2y + 6.0 * s * c3y
        g = xx * dxx + xy * dxy
        dg = (dxx * dxx + dxy * dxy) + (xx * ddxx + xy * ddxy)
        step = g / dg if dg > 0.0 else 0.0
        s = min(max(s - step, 0.0), 1.0)
    xx = x0x + s * (m0x + s * (c2x + s * c3x))
    xy = x0y + s * (m0y + s * (c2y + s * c3y))
    return math.sqrt(xx * xx + xy * xy), s


@njit(cache=True, inline="always", error_model="numpy")
def _command_exact(px, py, vx, vy, tx, ty, tvx, tvy, mode, side, N, R_P, a_lim, gx, gy, law_pn, nav_gain, omega, dt):
    """:func:`_command` with the flag of :func:`_command_fast`, always 0."""
    ax, ay, a, q = _command(px, py, vx, vy, tx, ty, tvx, tvy, mode, side, N, R_P, a_lim, gx, gy, law_pn,
                            nav_gain, omega, dt)
    return ax, ay, a, q, 0


@njit(cache=True, inline="always", error_model="numpy")
def _rk4_intruder(t0, w, h):
    """One RK4 step of a constant-velocity coordinate, with the reference's arithmetic."""
    return t0 + (h / 6.0) * (w + 2.0 * w + 2.0 * w + w)


def _rk4_with(stage):
    """:func:`_rk4_fast` or :func:`_rk4_exact`: the RK4 step with ``stage`` as the command at each stage.

    Two functions made from one source, rather than one with a branch on a
    constant: numba inlines both arms of such a branch before it prunes the
    dead one, which doubled the compile time of the kernels.
    """

    @njit(inline="always", error_model="numpy")
    def rk4(p0x, p0y, v0x, v0y, t0x, t0y, wtx, wty, mode, side, N, R_P, a_lim, gx, gy, law_pn, nav_gain, omega, dt, h):
        """One RK4 step of one encounter from ``(p0, v0, t0)``; the command held in ``mode`` (pure, scalars only).

        Returns the new state, the command at the sample, ``integral |a| dt``
        and ``integral |theta_dot| dt`` over the step with the RK4 weights,
        and whether the command reported that it does not apply at the first
        stage and at any later stage (ints, not bools: numba's alias analysis
        counts bools unpacked from tuples as aliases, which costs the parfor
        its noalias attributes and pass B its vectorisation).
        """
        hh = 0.5 * h
        k1x, k1y, a1, q1, x1 = stage(p0x, p0y, v0x, v0y, t0x, t0y, wtx, wty, mode, side, N, R_P, a_lim, gx, gy,
                                      law_pn, nav_gain, omega, dt)
        p2x = p0x + hh * v0x
        p2y = p0y + hh * v0y
        v2x = v0x + hh * k1x
        v2y = v0y + hh * k1y
        t2x = t0x + hh * wtx
        t2y = t0y + hh * wty
        k2x, k2y, a2, q2, x2 = stage(p2x, p2y, v2x, v2y, t2x, t2y, wtx, wty, mode, side, N, R_P, a_lim, gx, gy,
                                      law_pn, nav_gain, omega, dt)
        p3x = p0x + hh * v2x
        p3y = p0y + hh * v2y
        v3x = v0x + hh * k2x
        v3y = v0y + hh * k2y
        k3x, k3y, a3, q3, x3 = stage(p3x, p3y, v3x, v3y, t2x, t2y, wtx, wty, mode, side, N, R_P, a_lim, gx, gy,
                                      law_pn, nav_gain, omega, dt)
        p4x = p0x + h * v3x
        p4y = p0y + h * v3y
        v4x = v0x + h * k3x
        v4y = v0y + h * k3y
        t4x = t0x + h * wtx
        t4y = t0y + h * wty
        k4x, k4y, a4, q4, x4 = stage(p4x, p4y, v4x, v4y, t4x, t4y, wtx, wty, mode, side, N, R_P, a_lim, gx, gy,
                                      law_pn, nav_gain, omega, dt)
        wgt = h / 6.0
        npx = p0x + wgt * (v0x + 2.0 * v2x + 2.0 * v3x + v4x)
        npy = p0y + wgt * (v0y + 2.0 * v2y + 2.0 * v3y + v4y)
        nvx = v0x + wgt * (k1x + 2.0 * k2x + 2.0 * k3x + k4x)
        nvy = v0y + wgt * (k1y + 2.0 * k2y + 2.0 * k3y + k4y)
        ntx = _rk4_intruder(t0x, wtx, h)
        nty = _rk4_intruder(t0y, wty, h)
        a_int = wgt * (abs(a1) + 2.0 * abs(a2) + 2.0 * abs(a3) + abs(a4))
        travel = wgt * (q1 + 2.0 * q2 + 2.0 * q3 + q4)
        return npx, npy, nvx, nvy, ntx, nty, a1, a_int, travel, x1, x2 | x3 | x4

    return rk4


#: the RK4 step on the fast path (:func:`_command_fast`; one law only in the last two) and on the exact
#: path (:func:`_command`)
_rk4_fast = _rk4_with(_command_fast)
_rk4_fast_avoidance = _rk4_with(_fast_command(AVOIDANCE_ONLY))
_rk4_fast_navigation = _rk4_with(_fast_command(NAVIGATION_ONLY))
_rk4_exact = _rk4_with(_command_exact)


def _rk4_lane_with(rk4):
    """Pass B2 for one encounter with ``rk4``: the RK4 step from the arrays into the scratch columns."""

    @njit(inline="always", error_model="numpy")
    def lane(i, px, py, vx, vy, tx, ty, tvx, tvy, i_mode, f_side, f_n, f_rp, f_alim, f_gx, f_gy, s_px, s_py, s_vx,
             s_vy, s_a, s_a_int, s_travel, i_s_x, law_pn, nav_gain, omega, dt, h):
        mode = i_mode[i]
        npx, npy, nvx, nvy, ntx, nty, a1, a_int, travel, x1, x_rest = rk4(
            px[i], py[i], vx[i], vy[i], tx[i], ty[i], tvx[i], tvy[i], mode, f_side[i], f_n[i] if mode == 1 else 2.0,
            f_rp[i], f_alim[i], f_gx[i], f_gy[i], law_pn, nav_gain, omega, dt, h)
        s_px[i] = npx
        s_py[i] = npy
        s_vx[i] = nvx
        s_vy[i] = nvy
        s_a[i] = a1
        s_a_int[i] = a_int
        s_travel[i] = travel
        i_s_x[i] = x1 + 2 * x_rest

    return lane


#: pass B2 for one encounter: both laws, or the one law of a tile whose encounters are all in one mode
_rk4_lane = _rk4_lane_with(_rk4_fast)
_rk4_lane_avoidance = _rk4_lane_with(_rk4_fast_avoidance)
_rk4_lane_navigation = _rk4_lane_with(_rk4_fast_navigation)


@njit(cache=True, inline="always", error_model="numpy")
def _sample_metrics(fast, p0x, p0y, v0x, v0y, t0x, t0y, wtx, wty, gx, gy, sx, sy, inv_clen):
    """Cross-track distance and the DO-365 horizontal well-clear test at a sample."""
    cx = gx - sx
    cy = gy - sy
    ox = p0x - sx
    oy = p0y - sy
    if fast:
        xt = abs(cx * oy - cy * ox) * inv_clen
    else:
        clen = math.sqrt(cx * cx + cy * cy)
        xt = abs(cx * oy - cy * ox) / clen if clen > 0.0 else math.sqrt(ox * ox + oy * oy)
    rx = t0x - p0x
    ry = t0y - p0y
    wx = v0x - wtx
    wy = v0y - wty
    dot = rx * wx + ry * wy
    R_T2 = rx * rx + ry * ry
    w2 = wx * wx + wy * wy
    cr = rx * wy - ry * wx
    near = R_T2 <= DMOD * DMOD
    closing = (dot > 0.0) & ((R_T2 - DMOD * DMOD) <= TAU_MOD_STAR * dot) & (cr * cr <= HMD_STAR * HMD_STAR * w2)
    return xt, 1 if (near | closing) else 0


@njit(cache=True, inline="always", error_model="numpy")
def _end_points(p0x, p0y, v0x, v0y, t0x, t0y, wtx, wty, npx, npy, nvx, nvy, ntx, nty, gx, gy, h):
    """End-point part of the in-step closest approach (:func:`pncag.core.geometry.segment_min_distance`).

    Returns the squared range at the end of the step, whether the range rate
    to the obstacle changes sign from closing to opening within the step,
    the squared distances to the goal at both ends, and the same sign test
    for the goal. The minimum separation is kept squared (sqrt is monotone
    and correctly rounded, so its square root is the reference's to the bit).
    """
    rx = t0x - p0x
    ry = t0y - p0y
    r1x = ntx - npx
    r1y = nty - npy
    g0 = rx * (h * (wtx - v0x)) + ry * (h * (wty - v0y))
    g1 = r1x * (h * (wtx - nvx)) + r1y * (h * (wty - nvy))
    e0x = p0x - gx
    e0y = p0y - gy
    e1x = npx - gx
    e1y = npy - gy
    gg0 = e0x * (h * v0x) + e0y * (h * v0y)
    gg1 = e1x * (h * nvx) + e1y * (h * nvy)
    return (r1x * r1x + r1y * r1y, 1 if (g0 < 0.0) & (g1 > 0.0) else 0, e0x * e0x + e0y * e0y,
            e1x * e1x + e1y * e1y, 1 if (gg0 < 0.0) & (gg1 > 0.0) else 0)


@njit(cache=True, inline="always", error_model="numpy")
def _commit_metrics(i, sample, step, mode, aa, xt, hwc, a_int, travel, R1sq, G0sq, G1sq, interior_g, t, h, tol,
                    f_max_a, f_max_a_avoid, f_max_xt, i_hwc, f_a_int, f_theta_travel, f_avoid_t, f_min_sep, f_t_min,
                    f_arrival):
    """Fold one step of encounter ``i`` into its streamed metrics: the sample's (``sample``), the step's (``step``).

    Branch free, for pass B3 and :func:`_exact_step`; ``R1sq``, ``G0sq``,
    ``G1sq`` and ``interior_g`` are from :func:`_end_points`.
    """
    f_max_a[i] = max(f_max_a[i], aa) if sample else f_max_a[i]
    f_max_a_avoid[i] = max(f_max_a_avoid[i], aa) if (sample & (mode == 1)) else f_max_a_avoid[i]
    f_max_xt[i] = max(f_max_xt[i], xt) if sample else f_max_xt[i]
    i_hwc[i] = 1 if (sample & (hwc == 1)) else i_hwc[i]
    f_a_int[i] = f_a_int[i] + a_int if step else f_a_int[i]
    f_theta_travel[i] = f_theta_travel[i] + travel if step else f_theta_travel[i]
    f_avoid_t[i] = f_avoid_t[i] + h if (step & (mode == 1)) else f_avoid_t[i]
    better = step & (R1sq < f_min_sep[i])
    f_min_sep[i] = R1sq if better else f_min_sep[i]
    f_t_min[i] = t + h if better else f_t_min[i]
    arrive = step & (interior_g == 0) & math.isnan(f_arrival[i]) & (min(G0sq, G1sq) <= tol * tol)
    f_arrival[i] = (t + h if G1sq < G0sq else t) if arrive else f_arrival[i]


@njit(cache=True, inline="always", error_model="numpy")
def _commit_state(i, step, npx, npy, nvx, nvy, ntx, nty, px, py, vx, vy, tx, ty, i_steps):
    """Take the step of encounter ``i`` where ``step`` holds (branch free): the new state and the step count."""
    px[i] = npx if step else px[i]
    py[i] = npy if step else py[i]
    vx[i] = nvx if step else vx[i]
    vy[i] = nvy if step else vy[i]
    tx[i] = ntx if step else tx[i]
    ty[i] = nty if step else ty[i]
    i_steps[i] = i_steps[i] + (1 if step else 0)


@njit(cache=True, error_model="numpy")
def _exact_step(i, px, py, vx, vy, tx, ty, tvx, tvy, f_side, f_n, f_min_sep, f_t_min, f_avoid_t, f_a_int, f_theta_travel, f_max_a, f_max_a_avoid, f_max_xt, f_arrival, f_rp, f_alim, f_gx, f_gy, f_sx, f_sy, f_a_sample, f_inv_clen, i_mode, i_hwc, i_steps, i_active, i_flag, dt, law_pn, nav_gain, omega, tol, t, h):
    """Step ``k`` of encounter ``i`` on the exact path (:func:`_command`), for one lane.

    Pass B flags only encounters it sampled, and has already ended the run
    of those whose last sample this is (``i_active[i] == 0``).
    """
    sample = True
    step = i_active[i] == 1
    mode = i_mode[i]
    gx = f_gx[i]
    gy = f_gy[i]
    p0x, p0y, v0x, v0y, t0x, t0y = px[i], py[i], vx[i], vy[i], tx[i], ty[i]
    wtx, wty = tvx[i], tvy[i]
    npx, npy, nvx, nvy, ntx, nty, a1, a_int, travel, x1, x_rest = _rk4_exact(
        p0x, p0y, v0x, v0y, t0x, t0y, wtx, wty, mode, f_side[i], f_n[i] if mode == 1 else 2.0, f_rp[i],
        f_alim[i], gx, gy, law_pn, nav_gain, omega, dt, h)
    xt, hwc = _sample_metrics(_EXACT_PATH, p0x, p0y, v0x, v0y, t0x, t0y, wtx, wty, gx, gy, f_sx[i], f_sy[i],
                              f_inv_clen[i])
    R1sq, interior_o, G0sq, G1sq, interior_g = _end_points(p0x, p0y, v0x, v0y, t0x, t0y, wtx, wty,
                                                           npx, npy, nvx, nvy, ntx, nty, gx, gy, h)
    f_a_sample[i] = a1
    _commit_metrics(i, sample, step, mode, abs(a1), xt, hwc, a_int, travel, R1sq, G0sq, G1sq, interior_g, t, h,
                    tol, f_max_a, f_max_a_avoid, f_max_xt, i_hwc, f_a_int, f_theta_travel, f_avoid_t, f_min_sep,
                    f_t_min, f_arrival)
    i_flag[i] = (FLAG_OBSTACLE * interior_o + FLAG_GOAL * interior_g) if step else 0
    _commit_state(i, step, npx, npy, nvx, nvy, ntx, nty, px, py, vx, vy, tx, ty, i_steps)


@njit(cache=True, error_model="numpy")
def _start_episode(i, px, py, vx, vy, tx, ty, tvx, tvy, f_side, f_n, f_first_n, f_xi0, f_rp, f_n_fixed, f_k, i_entries, i_fallbacks):
    """Start of an avoidance episode of encounter ``i`` (sec. 2.2): the side, the tangent (40) and N."""
    R_P = f_rp[i]
    rx = tx[i] - px[i]
    ry = ty[i] - py[i]
    wx = vx[i] - tvx[i]
    wy = vy[i] - tvy[i]
    cr = rx * wy - ry * wx
    w = math.sqrt(wx * wx + wy * wy)
    R_T = math.sqrt(rx * rx + ry * ry)
    tie = abs(cr) <= TIE_TOLERANCE * R_T * w
    side = -1.0 if (tie or cr < 0.0) else 1.0
    f_side[i] = side
    safe_R = R_T if R_T > 0.0 else 1.0
    gamma = math.asin(min(R_P / safe_R, 1.0)) if R_T > R_P else 0.5 * math.pi
    theta0 = _wrap(math.atan2(ry, rx) + side * gamma)
    if math.isnan(f_k[i]):
        N_ep = f_n_fixed[i]
    else:
        N_ep = paper_gain(f_k[i], theta0, math.atan2(wy, wx), w, math.sqrt(tvx[i] * tvx[i] + tvy[i] * tvy[i]),
                          math.atan2(tvy[i], tvx[i]))
        if math.isnan(N_ep):
            # no root of (33)-(34): the direct optimum of (19), as pncag.core.supervisor.episode_gain
            N_ep = 1.0 + 1.0 / math.sqrt(1.0 - f_k[i])
            i_fallbacks[i] += 1
    f_n[i] = N_ep
    if math.isnan(f_first_n[i]):
        f_first_n[i] = N_ep
        f_xi0[i] = (theta0 - math.atan2(wy, wx) + math.pi) % (2.0 * math.pi) - math.pi
    i_entries[i] += 1


@njit(cache=True, error_model="numpy")
def _pass_c(i, px, py, vx, vy, tx, ty, tvx, tvy, f_side, f_n, f_min_sep, f_t_min, f_avoid_t, f_a_int, f_theta_travel, f_max_a, f_max_a_avoid, f_max_xt, f_arrival, f_rp, f_alim, f_gx, f_gy, f_sx, f_sy, f_a_sample, f_inv_clen, i_mode, i_hwc, i_steps, i_active, i_flag, dt, law_pn, nav_gain, omega, tol, t, h, f_first_n, f_xi0, f_n_fixed, f_k, i_entries, i_fallbacks, i_rec, rec_Y, rec_mode, rec_a, k):
    """Pass C of step ``k`` for encounter ``i``, which pass B flagged.

    In order: the start of an avoidance episode (:data:`FLAG_ENTRY`); the
    step redone exactly where the fast path could not take it
    (:data:`FLAG_EXACT`, always set with :data:`FLAG_ENTRY`); the recorded
    sample (:data:`FLAG_RECORD`); and the interior minima where the range
    rate to the obstacle or the goal changed sign within the step.
    """
    flag0 = i_flag[i]
    # the state at the sample: pass B commits no step it flags
    p0x, p0y, v0x, v0y, t0x, t0y = px[i], py[i], vx[i], vy[i], tx[i], ty[i]
    if flag0 & FLAG_ENTRY:
        _start_episode(i, px, py, vx, vy, tx, ty, tvx, tvy, f_side, f_n, f_first_n, f_xi0, f_rp, f_n_fixed, f_k,
                       i_entries, i_fallbacks)
    if flag0 & FLAG_EXACT:
        _exact_step(i, px, py, vx, vy, tx, ty, tvx, tvy, f_side, f_n, f_min_sep, f_t_min, f_avoid_t, f_a_int, f_theta_travel, f_max_a, f_max_a_avoid, f_max_xt, f_arrival, f_rp, f_alim, f_gx, f_gy, f_sx, f_sy, f_a_sample, f_inv_clen, i_mode, i_hwc, i_steps, i_active, i_flag, dt, law_pn, nav_gain, omega, tol, t, h)
    flag = i_flag[i]
    if flag0 & FLAG_RECORD:
        r = i_rec[i]
        rec_Y[r, k, 0] = p0x
        rec_Y[r, k, 1] = p0y
        rec_Y[r, k, 2] = v0x
        rec_Y[r, k, 3] = v0y
        rec_Y[r, k, 4] = t0x
        rec_Y[r, k, 5] = t0y
        rec_Y[r, k, 6] = tvx[i]
        rec_Y[r, k, 7] = tvy[i]
        rec_mode[r, k] = i_mode[i]
        rec_a[r, k] = f_a_sample[i]
    if flag & FLAG_OBSTACLE:
        d, frac = _interior_min(t0x - p0x, t0y - p0y, tvx[i] - v0x, tvy[i] - v0y,
                                tx[i] - px[i], ty[i] - py[i], tvx[i] - vx[i], tvy[i] - vy[i], h)
        if d * d < f_min_sep[i]:
            f_min_sep[i] = d * d
            f_t_min[i] = t + frac * h
    if flag & FLAG_GOAL:
        gx = f_gx[i]
        gy = f_gy[i]
        x0x, x0y, x1x, x1y = p0x - gx, p0y - gy, px[i] - gx, py[i] - gy
        dist0 = math.sqrt(x0x * x0x + x0y * x0y)
        dist1 = math.sqrt(x1x * x1x + x1y * x1y)
        dg, frac_g = _interior_min(x0x, x0y, v0x, v0y, x1x, x1y, vx[i], vy[i], h)
        if dg > min(dist0, dist1):
            dg, frac_g = min(dist0, dist1), (1.0 if dist1 < dist0 else 0.0)
        if math.isnan(f_arrival[i]) and dg <= tol:
            f_arrival[i] = t + frac_g * h


@njit(cache=True, inline="always", error_model="numpy")
def _swap(x, a, b):
    tmp = x[a]
    x[a] = x[b]
    x[b] = tmp


@njit(cache=True, error_model="numpy")
def _swap_lanes(a, b, px, py, vx, vy, tx, ty, tvx, tvy, f_side, f_n, f_first_n, f_xi0, f_min_sep, f_t_min, f_avoid_t, f_a_int, f_theta_travel, f_max_a, f_max_a_avoid, f_max_xt, f_arrival, f_rp, f_n_fixed, f_k, f_alim, f_gx, f_gy, f_sx, f_sy, f_a_sample, f_inv_clen, i_mode, i_active, i_entries, i_exits, i_hwc, i_steps, i_rec, i_flag, i_orig, i_fallbacks):
    """Exchange encounters ``a`` and ``b`` in every array."""
    _swap(px, a, b)
    _swap(py, a, b)
    _swap(vx, a, b)
    _swap(vy, a, b)
    _swap(tx, a, b)
    _swap(ty, a, b)
    _swap(tvx, a, b)
    _swap(tvy, a, b)
    _swap(f_side, a, b)
    _swap(f_n, a, b)
    _swap(f_first_n, a, b)
    _swap(f_xi0, a, b)
    _swap(f_min_sep, a, b)
    _swap(f_t_min, a, b)
    _swap(f_avoid_t, a, b)
    _swap(f_a_int, a, b)
    _swap(f_theta_travel, a, b)
    _swap(f_max_a, a, b)
    _swap(f_max_a_avoid, a, b)
    _swap(f_max_xt, a, b)
    _swap(f_arrival, a, b)
    _swap(f_rp, a, b)
    _swap(f_n_fixed, a, b)
    _swap(f_k, a, b)
    _swap(f_alim, a, b)
    _swap(f_gx, a, b)
    _swap(f_gy, a, b)
    _swap(f_sx, a, b)
    _swap(f_sy, a, b)
    _swap(f_a_sample, a, b)
    _swap(f_inv_clen, a, b)
    _swap(i_mode, a, b)
    _swap(i_active, a, b)
    _swap(i_entries, a, b)
    _swap(i_fallbacks, a, b)
    _swap(i_exits, a, b)
    _swap(i_hwc, a, b)
    _swap(i_steps, a, b)
    _swap(i_rec, a, b)
    _swap(i_flag, a, b)
    _swap(i_orig, a, b)


@njit(cache=True, error_model="numpy")
def _partition(lo, n, px, py, vx, vy, tx, ty, tvx, tvy, f_side, f_n, f_first_n, f_xi0, f_min_sep, f_t_min, f_avoid_t, f_a_int, f_theta_travel, f_max_a, f_max_a_avoid, f_max_xt, f_arrival, f_rp, f_n_fixed, f_k, f_alim, f_gx, f_gy, f_sx, f_sy, f_a_sample, f_inv_clen, i_mode, i_active, i_entries, i_exits, i_hwc, i_steps, i_rec, i_flag, i_orig, i_fallbacks):
    """Move the finished encounters of lanes ``lo .. lo + n - 1`` behind the active ones; returns how many are active.

    ``i_orig`` moves with them, so that the caller can put every encounter
    back in its place.
    """
    a = lo
    b = lo + n - 1
    while a <= b:
        if i_active[a] == 1:
            a += 1
        elif i_active[b] == 0:
            b -= 1
        else:
            _swap_lanes(a, b, px, py, vx, vy, tx, ty, tvx, tvy, f_side, f_n, f_first_n, f_xi0, f_min_sep, f_t_min, f_avoid_t, f_a_int, f_theta_travel, f_max_a, f_max_a_avoid, f_max_xt, f_arrival, f_rp, f_n_fixed, f_k, f_alim, f_gx, f_gy, f_sx, f_sy, f_a_sample, f_inv_clen, i_mode, i_active, i_entries, i_exits, i_hwc, i_steps, i_rec, i_flag, i_orig, i_fallbacks)
            a += 1
            b -= 1
    return a - lo


@njit(cache=True, parallel=True, error_model="numpy")
def run_tiles(tile_lo, tile_hi, px, py, vx, vy, tx, ty, tvx, tvy, f_side, f_n, f_first_n, f_xi0, f_min_sep, f_t_min, f_avoid_t, f_a_int, f_theta_travel, f_max_a, f_max_a_avoid, f_max_xt, f_arrival, f_rp, f_n_fixed, f_k, f_alim, f_gx, f_gy, f_sx, f_sy, f_a_sample, f_inv_clen, s_px, s_py, s_vx, s_vy, s_a, s_a_int, s_travel, i_mode, i_active, i_entries, i_exits, i_hwc, i_steps, i_rec, i_flag, i_orig, i_s_x, i_fallbacks,
              n_steps, dt, t_max, law_pn, nav_gain, omega, tol, avoidance, detection2, look_ahead, rec_Y, rec_mode, rec_a):
    """Run the encounters of tiles ``tile_lo[b] .. tile_hi[b] - 1`` from the start to the end of the run.

    The tiles run in parallel; inside a tile, the time loop is outside and
    passes B1-B3 and C (see the module docstring) are loops over the tile's
    encounters, so that the tile stays in the core's cache and pass B
    vectorises. Every ``PARTITION_EVERY`` steps the finished encounters are
    moved behind the active ones (:func:`_partition`) and leave the loops.
    Mirrors the loop of :func:`pncag.sim.encounter.simulate_encounters`;
    every encounter's arithmetic is independent of the tiling, so results
    are the same bit for bit whatever the tile size. ``i_rec[i]`` is the row
    of ``rec_Y`` (shape (S, n_steps + 1, 8)) where encounter ``i``'s
    samples are recorded, or -1. ``detection2`` is the detection range squared [m^2] and ``look_ahead``
    the look-ahead time [s] (inf for any).
    """
    for b in prange(tile_lo.shape[0]):
        lo = tile_lo[b]
        n = tile_hi[b] - lo
        t = 0.0
        k = 0
        while (n > 0) & (k <= n_steps):
            h = min(dt, t_max - t)
            # unsigned lane indices: numba then emits no negative-index wraparound, which would stop the
            # vectoriser
            ulo = np.uint64(lo)
            uhi = np.uint64(lo + n)
            # pass B1: mode logic (Table 1, sec. 2.2) and end of run, branch free
            n_avoid = 0
            n_nav = 0
            for i in range(ulo, uhi):
                act = i_active[i] == 1
                mode0 = i_mode[i]
                R_P = f_rp[i]
                rx = tx[i] - px[i]
                ry = ty[i] - py[i]
                wx = vx[i] - tvx[i]
                wy = vy[i] - tvy[i]
                dot = rx * wx + ry * wy
                cr = rx * wy - ry * wx
                # in the collision cone: |cr| < R_P |v_rel| (squared); out of it and opening, outside R_P
                w2 = wx * wx + wy * wy
                in_cone = (dot > 0.0) & (cr * cr < R_P * R_P * w2)
                # pncag.core.supervisor.conflict_gate: the intruder within the detection range (squared) and
                # the closest approach within the look-ahead time (inf * w2 is inf, as w2 > 0 in the cone), or
                # the circle entered within it
                c_in = rx * rx + ry * ry - R_P * R_P
                disc = dot * dot - w2 * c_in
                t_in = (dot - math.sqrt(max(disc, 0.0))) / (w2 if w2 > 0.0 else 1.0)
                soon = (dot <= look_ahead * w2) | (c_in <= 0.0) | ((w2 > 0.0) & (dot > 0.0) & (disc >= 0.0)
                                                                  & (t_in <= look_ahead))
                seen = (rx * rx + ry * ry <= detection2) & soon
                leave = (rx * rx + ry * ry >= R_P * R_P) & (in_cone == False) & (dot < 0.0)  # noqa: E712
                mode = (0 if leave else 1) if mode0 == 1 else (1 if (in_cone & avoidance & seen) else 0)
                mode = mode if act else mode0
                entering = (mode == 1) & (mode0 == 0)
                i_exits[i] = i_exits[i] + (1 if ((mode == 0) & (mode0 == 1)) else 0)
                i_mode[i] = mode
                finish = act & ((k == n_steps) | (math.isnan(f_arrival[i]) == False))  # noqa: E712
                i_active[i] = 0 if finish else i_active[i]
                step = act & (finish == False)  # noqa: E712
                i_flag[i] = ((_SAMPLED if act else 0) + (_STEPPING if step else 0)
                             + (FLAG_ENTRY if entering else 0))
                n_avoid += 1 if (act & (mode == 1)) else 0
                n_nav += 1 if (act & (mode == 0)) else 0
            # pass B2: the RK4 step, with one law where every encounter of the tile is in one mode
            if n_nav == 0:
                for i in range(ulo, uhi):
                    _rk4_lane_avoidance(i, px, py, vx, vy, tx, ty, tvx, tvy, i_mode, f_side, f_n, f_rp, f_alim, f_gx, f_gy, s_px, s_py, s_vx, s_vy, s_a, s_a_int, s_travel, i_s_x, law_pn, nav_gain, omega, dt, h)
            elif n_avoid == 0:
                for i in range(ulo, uhi):
                    _rk4_lane_navigation(i, px, py, vx, vy, tx, ty, tvx, tvy, i_mode, f_side, f_n, f_rp, f_alim, f_gx, f_gy, s_px, s_py, s_vx, s_vy, s_a, s_a_int, s_travel, i_s_x, law_pn, nav_gain, omega, dt, h)
            else:
                for i in range(ulo, uhi):
                    _rk4_lane(i, px, py, vx, vy, tx, ty, tvx, tvy, i_mode, f_side, f_n, f_rp, f_alim, f_gx, f_gy, s_px, s_py, s_vx, s_vy, s_a, s_a_int, s_travel, i_s_x, law_pn, nav_gain, omega, dt, h)
            # pass B3: the streamed metrics and the commit, branch free
            for i in range(ulo, uhi):
                status = i_flag[i]
                sample = (status & _SAMPLED) != 0
                step = (status & _STEPPING) != 0
                entering = (status & FLAG_ENTRY) != 0
                mode = i_mode[i]
                gx = f_gx[i]
                gy = f_gy[i]
                p0x, p0y, v0x, v0y, t0x, t0y = px[i], py[i], vx[i], vy[i], tx[i], ty[i]
                wtx, wty = tvx[i], tvy[i]
                npx, npy, nvx, nvy = s_px[i], s_py[i], s_vx[i], s_vy[i]
                ntx, nty = _rk4_intruder(t0x, wtx, h), _rk4_intruder(t0y, wty, h)
                a1, a_int, travel = s_a[i], s_a_int[i], s_travel[i]
                x1 = i_s_x[i] & 1
                x_rest = i_s_x[i] >> 1
                inv_clen = f_inv_clen[i]
                R1sq, interior_o, G0sq, G1sq, interior_g = _end_points(p0x, p0y, v0x, v0y, t0x, t0y, wtx, wty,
                                                                       npx, npy, nvx, nvy, ntx, nty, gx, gy, h)
                # the exact path takes: a stage the fast command does not cover, a closest approach inside
                # the step, the start of an episode, and every step of a recorded encounter
                need_exact = (((x1 + ((x_rest + interior_o + interior_g) if step else 0)) > 0) | (inv_clen == 0.0)
                              | entering | (i_rec[i] >= 0))
                keep = need_exact == False  # noqa: E712 (a branch-free not)
                xt, hwc = _sample_metrics(_FAST_PATH, p0x, p0y, v0x, v0y, t0x, t0y, wtx, wty, gx, gy, f_sx[i], f_sy[i], inv_clen)
                _commit_metrics(i, sample & keep, step & keep, mode, abs(a1), xt, hwc, a_int, travel, R1sq, G0sq, G1sq,
                                interior_g, t, h, tol, f_max_a, f_max_a_avoid, f_max_xt, i_hwc, f_a_int,
                                f_theta_travel, f_avoid_t, f_min_sep, f_t_min, f_arrival)
                i_flag[i] = ((FLAG_EXACT if (sample & need_exact) else 0) + (FLAG_ENTRY if entering else 0)
                             + (FLAG_RECORD if (sample & (i_rec[i] >= 0)) else 0))
                _commit_state(i, step & keep, npx, npy, nvx, nvy, ntx, nty, px, py, vx, vy, tx, ty, i_steps)
            # pass C: the encounters pass B flagged
            for i in range(ulo, uhi):
                if i_flag[i] != 0:
                    _pass_c(i, px, py, vx, vy, tx, ty, tvx, tvy, f_side, f_n, f_min_sep, f_t_min, f_avoid_t, f_a_int, f_theta_travel, f_max_a, f_max_a_avoid, f_max_xt, f_arrival, f_rp, f_alim, f_gx, f_gy, f_sx, f_sy, f_a_sample, f_inv_clen, i_mode, i_hwc, i_steps, i_active, i_flag, dt, law_pn, nav_gain, omega, tol, t, h, f_first_n, f_xi0, f_n_fixed, f_k, i_entries, i_fallbacks, i_rec, rec_Y, rec_mode, rec_a, np.int64(k))
            t = t + h
            k += 1
            if k % PARTITION_EVERY == 0:
                # min(): a plain assignment from the call would count as an alias and cost pass B its
                # vectorisation (see the module docstring); the count never exceeds n
                n = min(n, _partition(lo, n, px, py, vx, vy, tx, ty, tvx, tvy, f_side, f_n, f_first_n, f_xi0, f_min_sep, f_t_min, f_avoid_t, f_a_int, f_theta_travel, f_max_a, f_max_a_avoid, f_max_xt, f_arrival, f_rp, f_n_fixed, f_k, f_alim, f_gx, f_gy, f_sx, f_sy, f_a_sample, f_inv_clen, i_mode, i_active, i_entries, i_exits, i_hwc, i_steps, i_rec, i_flag, i_orig, i_fallbacks))

