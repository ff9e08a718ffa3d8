"""numba kernels of the batched engine (see :mod:`pncag.sim.batch`).

Each function mirrors, operation for operation, the NumPy reference in
:mod:`pncag.core` and :mod:`pncag.sim.encounter`, on scalars, so that the
engine and the reference agree to rounding.

Layout: structure of arrays. Each float and integer variable of the
encounters (the ``F_*`` and ``I_*`` constants give their order) is a
separate contiguous array over the encounters, so the inner loops
vectorise. :func:`advance` runs a chunk of
time steps; the time loop is outside and each step makes three passes over
the encounters, spread over threads with ``prange``:

A. mode logic (Table 1, sec. 2.2), start of avoidance episodes (tangent,
   N, possibly from (33)-(34)) and the end-of-run test; branchy but cheap;
B. the RK4 step, the command at every stage (both laws are computed and
   one selected, so the body has no branches) and the streamed metrics;
   this is the hot loop and it vectorises. Its speed is set by the
   divisions and square roots, so the stages use :func:`_command_fast`
   (two divisions and four square roots), which assumes the ownship
   outside the safety circle and the command below its limit; a step where
   that does not hold is not committed but flagged;
C. for the few encounters pass B flagged, serially: the flagged steps
   redone exactly (:func:`_exact_step`, with :func:`_command`, the
   reference's arithmetic), then the in-step closest approach where the
   range rate to the obstacle or to the goal changes sign within the step
   (Newton's method on the cubic Hermite path). Pass B handles the end
   points of every step (squared distances, no square root).

Finished encounters take part in pass B with their results masked, until
:mod:`pncag.sim.batch` compacts them out between chunks. Every kernel is
compiled with ``cache=True``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

__all__ = ["advance", "paper_gain", "F_COLUMNS", "I_COLUMNS"]

TIE_TOLERANCE = 1e-9  # pncag.core.geometry.TIE_TOLERANCE
LENGTH_GUARD = 1e-9  # pncag.core.guidance._LENGTH_GUARD
ROOT_GRID_POINTS = 4000  # pncag.core.gains.ROOT_GRID_POINTS
DMOD = 1219.2  # DO-365: 4000 ft
HMD_STAR = 1219.2  # DO-365: 4000 ft
TAU_MOD_STAR = 35.0  # DO-365: 35 s

# float variables: state, bookkeeping, parameters, scratch
(F_PX, F_PY, F_VX, F_VY, F_TX, F_TY, F_TVX, F_TVY,
 F_SIDE, F_N, F_FIRST_N, F_XI0, F_MIN_SEP, F_T_MIN, F_AVOID_T, F_A_INT, F_THETA_TRAVEL,
 F_MAX_A, F_MAX_A_AVOID, F_MAX_XT, F_ARRIVAL, F_END_T,
 F_RP, F_N_FIXED, F_K, F_ALIM, F_GX, F_GY, F_SX, F_SY,
 F_OPX, F_OPY, F_OVX, F_OVY, F_OTX, F_OTY, F_A_SAMPLE, F_INV_CLEN) = range(38)
F_COLUMNS = 38
# integer variables
(I_MODE, I_ACTIVE, I_ENTRIES, I_EXITS, I_HWC, I_STEPS, I_END, I_SAMPLE, I_STEP, I_REC, I_FLAG) = range(11)
I_COLUMNS = 11
#: I_FLAG bits: the range rate to the obstacle (1) or to the goal (2) changes sign within the step;
#: the step needs the exact path (4): see pass B
FLAG_OBSTACLE, FLAG_GOAL, FLAG_EXACT = 1, 2, 4
# which command pass B (fast) and pass C (exact) compile; module constants, so that numba folds them
# (a local variable would become a Literal argument of the parfor and cost it the noalias attributes)
_FAST_PATH = True
_EXACT_PATH = False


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

    Returns NaN when there is no root (the caller reports it).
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


@njit(cache=True, inline="always", error_model="numpy")
def _command_fast(px, py, vx, vy, tx, ty, tvx, tvy, mode, side, N, R_P, a_lim, gx, gy, law_pn, nav_gain, omega, dt):
    """:func:`_command` for the common case, with 3 divisions fewer, and a flag where it does not apply.

    It assumes the ownship outside the safety circle (``R_T > R_P``) and the
    command below ``a_lim``. Then, with ``m = R_P``, the numerator of
    theta_dot is ``(L (v_rel x r)_z... ) / R_T^2``: expanding
    ``u = cos(gamma) r_hat + s sin(gamma) perp(r_hat)`` with
    ``cos(gamma) = L / R_T`` and ``sin(gamma) = R_P / R_T`` (40),
    ``v_rel x u = (L (w_x r_y - w_y r_x) + s R_P (w . r)) / R_T^2``, so that
    neither ``R_T`` nor ``1 / R_T`` is needed. Returns
    ``(ax, ay, signed a, |theta_dot|, exact_needed)``; where ``exact_needed``
    is true (inside the circle, or saturated) the caller redoes the step
    with :func:`_command`.
    """
    rx = tx - px
    ry = ty - py
    wx = vx - tvx
    wy = vy - tvy
    w = math.sqrt(wx * wx + wy * wy)
    R2 = rx * rx + ry * ry
    L = math.sqrt(max(R2 - R_P * R_P, 0.0))
    Lf = max(max(L, N * w * dt), LENGTH_GUARD * R_P)
    dot = rx * wx + ry * wy
    X = L * (wx * ry - wy * rx) + side * R_P * dot
    td = X / (R2 * Lf)
    ahead = dot > 0.0
    k_av = N * td if ahead else 0.0
    a_av = k_av * w
    dx = gx - px
    dy = gy - py
    speed = math.sqrt(vx * vx + vy * vy)
    c = vx * dy - vy * dx
    dlen = math.sqrt(dx * dx + dy * dy)
    dv = speed * dlen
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
    q = (abs(td) if ahead else 0.0) if avoid else 0.0
    exact = 1 if ((abs(a) > a_lim) | (avoid & (R2 <= R_P * R_P))) else 0
    return ex, ey, a, q, exact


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


@njit(cache=True, parallel=True, error_model="numpy")
def _pass_a(px, py, vx, vy, tx, ty, tvx, tvy, f_side, f_n, f_first_n, f_xi0, f_min_sep, f_t_min, f_avoid_t, f_a_int, f_theta_travel, f_max_a, f_max_a_avoid, f_max_xt, f_arrival, f_end_t, f_rp, f_n_fixed, f_k, f_alim, f_gx, f_gy, f_sx, f_sy, f_opx, f_opy, f_ovx, f_ovy, f_otx, f_oty, f_a_sample, f_inv_clen, i_mode, i_active, i_entries, i_exits, i_hwc, i_steps, i_end, i_sample, i_step, i_rec, i_flag, n_steps, dt, t_max, law_pn, nav_gain, omega, tol, avoidance, rec_Y, rec_mode, rec_a, k, t, h):
    """Pass A of step ``k``: mode logic, start of episodes, end of run, recording."""
    M = px.shape[0]
    for i in prange(M):
        if i_active[i] == 0:
            i_sample[i] = 0
            i_step[i] = 0
            continue
        R_P = f_rp[i]
        rx = tx[i] - px[i]
        ry = ty[i] - py[i]
        wx = vx[i] - tvx[i]
        wy = vy[i] - tvy[i]
        dot = rx * wx + ry * wy
        cr = rx * wy - ry * wx
        w = math.sqrt(wx * wx + wy * wy)
        R_T = math.sqrt(rx * rx + ry * ry)
        in_cone = (dot > 0.0) and (abs(cr) < R_P * w)
        mode = i_mode[i]
        if mode == 1:
            new_mode = 0 if ((R_T >= R_P) and (not in_cone) and (dot < 0.0)) else 1
        else:
            new_mode = 1 if (in_cone and avoidance) else 0
        if new_mode == 1 and mode == 0:
            tie = abs(cr) <= TIE_TOLERANCE * R_T * w
            side = -1.0 if (tie or cr < 0.0) else 1.0
            f_side[i] = side
            safe_R = R_T if R_T > 0.0 else 1.0
            gamma = math.asin(min(R_P / safe_R, 1.0)) if R_T > R_P else 0.5 * math.pi
            theta0 = _wrap(math.atan2(ry, rx) + side * gamma)
            if math.isnan(f_k[i]):
                N_ep = f_n_fixed[i]
            else:
                N_ep = paper_gain(f_k[i], theta0, math.atan2(wy, wx), math.sqrt(wx * wx + wy * wy),
                                  math.sqrt(tvx[i] * tvx[i] + tvy[i] * tvy[i]), math.atan2(tvy[i], tvx[i]))
            f_n[i] = N_ep
            if math.isnan(f_first_n[i]):
                f_first_n[i] = N_ep
                f_xi0[i] = (theta0 - math.atan2(wy, wx) + math.pi) % (2.0 * math.pi) - math.pi
            i_entries[i] += 1
        elif new_mode == 0 and mode == 1:
            i_exits[i] += 1
        i_mode[i] = new_mode
        r_row = i_rec[i]
        if r_row >= 0:
            rec_Y[r_row, k, 0] = px[i]
            rec_Y[r_row, k, 1] = py[i]
            rec_Y[r_row, k, 2] = vx[i]
            rec_Y[r_row, k, 3] = vy[i]
            rec_Y[r_row, k, 4] = tx[i]
            rec_Y[r_row, k, 5] = ty[i]
            rec_Y[r_row, k, 6] = tvx[i]
            rec_Y[r_row, k, 7] = tvy[i]
            rec_mode[r_row, k] = new_mode
        i_end[i] = k
        f_end_t[i] = t
        i_sample[i] = 1
        if k == n_steps or not math.isnan(f_arrival[i]):
            i_active[i] = 0
            i_step[i] = 0
        else:
            i_step[i] = 1


@njit(cache=True, inline="always", error_model="numpy")
def _stage(fast, px, py, vx, vy, tx, ty, tvx, tvy, mode, side, N, R_P, a_lim, gx, gy, law_pn, nav_gain, omega, dt):
    """The command at one RK4 stage: :func:`_command_fast` or :func:`_command` (then never flagged).

    The flag is an int, not a bool: numba's alias analysis counts bools
    unpacked from tuples as aliases, which costs the parfor its noalias
    attributes and pass B its vectorisation.
    """
    if fast:
        return _command_fast(px, py, vx, vy, tx, ty, tvx, tvy, mode, side, N, R_P, a_lim, gx, gy, law_pn,
                             nav_gain, omega, dt)
    ax, ay, a, q = _command(px, py, vx, vy, tx, ty, tvx, tvy, mode, side, N, R_P, a_lim, gx, gy, law_pn,
                            nav_gain, omega, dt)
    return ax, ay, a, q, 0


@njit(cache=True, inline="always", error_model="numpy")
def _rk4(fast, p0x, p0y, v0x, v0y, t0x, t0y, wtx, wty, mode, side, N, R_P, a_lim, gx, gy, law_pn, nav_gain, omega,
         dt, h):
    """One RK4 step of one encounter from ``(p0, v0, t0)``; the command held in ``mode`` (pure, scalars only).

    Returns the new state, the command at the sample, ``integral |a| dt`` and
    ``integral |theta_dot| dt`` over the step with the RK4 weights, and
    whether the fast command reported that it does not apply at the first
    stage and at any later stage.
    """
    hh = 0.5 * h
    k1x, k1y, a1, q1, x1 = _stage(fast, p0x, p0y, v0x, v0y, t0x, t0y, wtx, wty, mode, side, N, R_P, a_lim, gx, gy,
                                  law_pn, nav_gain, omega, dt)
    p2x = p0x + hh * v0x
    p2y = p0y + hh * v0y
    v2x = v0x + hh * k1x
    v2y = v0y + hh * k1y
    t2x = t0x + hh * wtx
    t2y = t0y + hh * wty
    k2x, k2y, a2, q2, x2 = _stage(fast, p2x, p2y, v2x, v2y, t2x, t2y, wtx, wty, mode, side, N, R_P, a_lim, gx, gy,
                                  law_pn, nav_gain, omega, dt)
    p3x = p0x + hh * v2x
    p3y = p0y + hh * v2y
    v3x = v0x + hh * k2x
    v3y = v0y + hh * k2y
    k3x, k3y, a3, q3, x3 = _stage(fast, p3x, p3y, v3x, v3y, t2x, t2y, wtx, wty, mode, side, N, R_P, a_lim, gx, gy,
                                  law_pn, nav_gain, omega, dt)
    p4x = p0x + h * v3x
    p4y = p0y + h * v3y
    v4x = v0x + h * k3x
    v4y = v0y + h * k3y
    t4x = t0x + h * wtx
    t4y = t0y + h * wty
    k4x, k4y, a4, q4, x4 = _stage(fast, p4x, p4y, v4x, v4y, t4x, t4y, wtx, wty, mode, side, N, R_P, a_lim, gx, gy,
                                  law_pn, nav_gain, omega, dt)
    wgt = h / 6.0
    npx = p0x + wgt * (v0x + 2.0 * v2x + 2.0 * v3x + v4x)
    npy = p0y + wgt * (v0y + 2.0 * v2y + 2.0 * v3y + v4y)
    nvx = v0x + wgt * (k1x + 2.0 * k2x + 2.0 * k3x + k4x)
    nvy = v0y + wgt * (k1y + 2.0 * k2y + 2.0 * k3y + k4y)
    ntx = t0x + wgt * (wtx + 2.0 * wtx + 2.0 * wtx + wtx)
    nty = t0y + wgt * (wty + 2.0 * wty + 2.0 * wty + wty)
    a_int = wgt * (abs(a1) + 2.0 * abs(a2) + 2.0 * abs(a3) + abs(a4))
    travel = wgt * (q1 + 2.0 * q2 + 2.0 * q3 + q4)
    return npx, npy, nvx, nvy, ntx, nty, a1, a_int, travel, x1, x2 | x3 | x4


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


@njit(cache=True, error_model="numpy")
def _exact_step(i, px, py, vx, vy, tx, ty, tvx, tvy, f_side, f_n, f_min_sep, f_t_min, f_avoid_t, f_a_int, f_theta_travel, f_max_a, f_max_a_avoid, f_max_xt, f_arrival, f_rp, f_alim, f_gx, f_gy, f_sx, f_sy, f_opx, f_opy, f_ovx, f_ovy, f_otx, f_oty, f_a_sample, f_inv_clen, i_mode, i_hwc, i_steps, i_sample, i_step, i_flag, dt, law_pn, nav_gain, omega, tol, t, h):
    """Step ``k`` of encounter ``i`` on the exact path (:func:`_command`): pass B's statements, for one lane."""
    if True:
        sample = i_sample[i] == 1
        step = i_step[i] == 1
        mode = i_mode[i]
        gx = f_gx[i]
        gy = f_gy[i]
        p0x, p0y, v0x, v0y, t0x, t0y = px[i], py[i], vx[i], vy[i], tx[i], ty[i]
        wtx, wty = tvx[i], tvy[i]
        npx, npy, nvx, nvy, ntx, nty, a1, a_int, travel, x1, x_rest = _rk4(
            _EXACT_PATH, p0x, p0y, v0x, v0y, t0x, t0y, wtx, wty, mode, f_side[i], f_n[i] if mode == 1 else 2.0, f_rp[i],
            f_alim[i], gx, gy, law_pn, nav_gain, omega, dt, h)
        inv_clen = f_inv_clen[i]
        need_exact = ((x1 + (x_rest if step else 0) > 0) | (inv_clen == 0.0)) & _EXACT_PATH
        live = sample | step
        keep = need_exact == False  # noqa: E712 (a branch-free not)
        sample = sample & keep
        step = step & keep
        xt, hwc = _sample_metrics(_EXACT_PATH, p0x, p0y, v0x, v0y, t0x, t0y, wtx, wty, gx, gy, f_sx[i], f_sy[i], inv_clen)
        R1sq, interior_o, G0sq, G1sq, interior_g = _end_points(p0x, p0y, v0x, v0y, t0x, t0y, wtx, wty,
                                                               npx, npy, nvx, nvy, ntx, nty, gx, gy, h)
        aa = abs(a1)
        f_a_sample[i] = a1 if sample else f_a_sample[i]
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
        flags = (FLAG_OBSTACLE * interior_o + FLAG_GOAL * interior_g) if step else 0
        i_flag[i] = flags + (FLAG_EXACT if (live & need_exact) else 0)
        f_opx[i] = p0x
        f_opy[i] = p0y
        f_ovx[i] = v0x
        f_ovy[i] = v0y
        f_otx[i] = t0x
        f_oty[i] = t0y
        px[i] = npx if step else p0x
        py[i] = npy if step else p0y
        vx[i] = nvx if step else v0x
        vy[i] = nvy if step else v0y
        tx[i] = ntx if step else t0x
        ty[i] = nty if step else t0y
        i_steps[i] = i_steps[i] + (1 if step else 0)


@njit(cache=True, parallel=True, error_model="numpy")
def _pass_b(px, py, vx, vy, tx, ty, tvx, tvy, f_side, f_n, f_first_n, f_xi0, f_min_sep, f_t_min, f_avoid_t, f_a_int, f_theta_travel, f_max_a, f_max_a_avoid, f_max_xt, f_arrival, f_end_t, f_rp, f_n_fixed, f_k, f_alim, f_gx, f_gy, f_sx, f_sy, f_opx, f_opy, f_ovx, f_ovy, f_otx, f_oty, f_a_sample, f_inv_clen, i_mode, i_active, i_entries, i_exits, i_hwc, i_steps, i_end, i_sample, i_step, i_rec, i_flag, n_steps, dt, t_max, law_pn, nav_gain, omega, tol, avoidance, rec_Y, rec_mode, rec_a, k, t, h):
    """Pass B of step ``k``: RK4 step and streamed metrics on the fast path, branch free.

    The stages use :func:`_command_fast`; where any of them reports that it
    does not apply, nothing of the step is committed and it is flagged
    :data:`FLAG_EXACT`: pass C redoes it with :func:`_exact_step`. The same
    statements as :func:`_exact_step`, which cannot be shared through an
    inlined function (numba cannot inline a call with more than 30
    arguments, nor keep writes to arrays passed in a tuple into one).
    """
    M = px.shape[0]
    for i in prange(M):
        sample = i_sample[i] == 1
        step = i_step[i] == 1
        mode = i_mode[i]
        gx = f_gx[i]
        gy = f_gy[i]
        p0x, p0y, v0x, v0y, t0x, t0y = px[i], py[i], vx[i], vy[i], tx[i], ty[i]
        wtx, wty = tvx[i], tvy[i]
        npx, npy, nvx, nvy, ntx, nty, a1, a_int, travel, x1, x_rest = _rk4(
            _FAST_PATH, p0x, p0y, v0x, v0y, t0x, t0y, wtx, wty, mode, f_side[i], f_n[i] if mode == 1 else 2.0, f_rp[i],
            f_alim[i], gx, gy, law_pn, nav_gain, omega, dt, h)
        inv_clen = f_inv_clen[i]
        need_exact = ((x1 + (x_rest if step else 0) > 0) | (inv_clen == 0.0)) & _FAST_PATH
        live = sample | step
        keep = need_exact == False  # noqa: E712 (a branch-free not)
        sample = sample & keep
        step = step & keep
        xt, hwc = _sample_metrics(_FAST_PATH, p0x, p0y, v0x, v0y, t0x, t0y, wtx, wty, gx, gy, f_sx[i], f_sy[i], inv_clen)
        R1sq, interior_o, G0sq, G1sq, interior_g = _end_points(p0x, p0y, v0x, v0y, t0x, t0y, wtx, wty,
                                                               npx, npy, nvx, nvy, ntx, nty, gx, gy, h)
        aa = abs(a1)
        f_a_sample[i] = a1 if sample else f_a_sample[i]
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
        flags = (FLAG_OBSTACLE * interior_o + FLAG_GOAL * interior_g) if step else 0
        i_flag[i] = flags + (FLAG_EXACT if (live & need_exact) else 0)
        f_opx[i] = p0x
        f_opy[i] = p0y
        f_ovx[i] = v0x
        f_ovy[i] = v0y
        f_otx[i] = t0x
        f_oty[i] = t0y
        px[i] = npx if step else p0x
        py[i] = npy if step else p0y
        vx[i] = nvx if step else v0x
        vy[i] = nvy if step else v0y
        tx[i] = ntx if step else t0x
        ty[i] = nty if step else t0y
        i_steps[i] = i_steps[i] + (1 if step else 0)


@njit(cache=True, error_model="numpy")
def _pass_c(flagged, px, py, vx, vy, tx, ty, tvx, tvy, f_side, f_n, f_first_n, f_xi0, f_min_sep, f_t_min, f_avoid_t, f_a_int, f_theta_travel, f_max_a, f_max_a_avoid, f_max_xt, f_arrival, f_end_t, f_rp, f_n_fixed, f_k, f_alim, f_gx, f_gy, f_sx, f_sy, f_opx, f_opy, f_ovx, f_ovy, f_otx, f_oty, f_a_sample, f_inv_clen, i_mode, i_active, i_entries, i_exits, i_hwc, i_steps, i_end, i_sample, i_step, i_rec, i_flag, n_steps, dt, t_max, law_pn, nav_gain, omega, tol, avoidance, rec_Y, rec_mode, rec_a, k, t, h):
    """Pass C of step ``k``, for the few encounters pass B flagged, serially.

    First the steps the fast path could not take are redone exactly
    (:data:`FLAG_EXACT`); then the interior minima are added where the
    range rate to the obstacle or the goal changed sign within the step.
    """
    for j in range(flagged.shape[0]):
        i = flagged[j]
        if i_flag[i] & FLAG_EXACT:
            _exact_step(i, px, py, vx, vy, tx, ty, tvx, tvy, f_side, f_n, f_min_sep, f_t_min, f_avoid_t, f_a_int, f_theta_travel, f_max_a, f_max_a_avoid, f_max_xt, f_arrival, f_rp, f_alim, f_gx, f_gy, f_sx, f_sy, f_opx, f_opy, f_ovx, f_ovy, f_otx, f_oty, f_a_sample, f_inv_clen, i_mode, i_hwc, i_steps, i_sample, i_step, i_flag, dt, law_pn, nav_gain, omega, tol, t, h)
        flag = i_flag[i]
        if flag == 0:
            continue
        p0x, p0y, v0x, v0y, t0x, t0y = f_opx[i], f_opy[i], f_ovx[i], f_ovy[i], f_otx[i], f_oty[i]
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


@njit(cache=True, error_model="numpy")
def advance(px, py, vx, vy, tx, ty, tvx, tvy, f_side, f_n, f_first_n, f_xi0, f_min_sep, f_t_min, f_avoid_t, f_a_int, f_theta_travel, f_max_a, f_max_a_avoid, f_max_xt, f_arrival, f_end_t, f_rp, f_n_fixed, f_k, f_alim, f_gx, f_gy, f_sx, f_sy, f_opx, f_opy, f_ovx, f_ovy, f_otx, f_oty, f_a_sample, f_inv_clen,
            i_mode, i_active, i_entries, i_exits, i_hwc, i_steps, i_end, i_sample, i_step, i_rec, i_flag,
            k_start, k_stop, n_steps, t0, dt, t_max, law_pn, nav_gain, omega, tol, avoidance, rec_Y, rec_mode, rec_a):
    """Advance every active encounter from step ``k_start`` to ``k_stop`` (exclusive).

    Mirrors the loop of :func:`pncag.sim.encounter.simulate_encounters`.
    ``i_rec[i]`` is the row of ``rec_Y`` (shape (S, n_steps + 1, 8))
    where encounter ``i``'s samples are recorded, or -1. Returns the time
    after the last step.
    """
    t = t0
    recorded = np.nonzero(i_rec >= 0)[0]
    for k in range(k_start, k_stop):
        h = min(dt, t_max - t)
        _pass_a(px, py, vx, vy, tx, ty, tvx, tvy, f_side, f_n, f_first_n, f_xi0, f_min_sep, f_t_min, f_avoid_t, f_a_int, f_theta_travel, f_max_a, f_max_a_avoid, f_max_xt, f_arrival, f_end_t, f_rp, f_n_fixed, f_k, f_alim, f_gx, f_gy, f_sx, f_sy, f_opx, f_opy, f_ovx, f_ovy, f_otx, f_oty, f_a_sample, f_inv_clen, i_mode, i_active, i_entries, i_exits, i_hwc, i_steps, i_end, i_sample, i_step, i_rec, i_flag, n_steps, dt, t_max, law_pn, nav_gain, omega, tol, avoidance, rec_Y, rec_mode, rec_a, k, t, h)
        _pass_b(px, py, vx, vy, tx, ty, tvx, tvy, f_side, f_n, f_first_n, f_xi0, f_min_sep, f_t_min, f_avoid_t, f_a_int, f_theta_travel, f_max_a, f_max_a_avoid, f_max_xt, f_arrival, f_end_t, f_rp, f_n_fixed, f_k, f_alim, f_gx, f_gy, f_sx, f_sy, f_opx, f_opy, f_ovx, f_ovy, f_otx, f_oty, f_a_sample, f_inv_clen, i_mode, i_active, i_entries, i_exits, i_hwc, i_steps, i_end, i_sample, i_step, i_rec, i_flag, n_steps, dt, t_max, law_pn, nav_gain, omega, tol, avoidance, rec_Y, rec_mode, rec_a, k, t, h)
        _pass_c(np.nonzero(i_flag)[0], px, py, vx, vy, tx, ty, tvx, tvy, f_side, f_n, f_first_n, f_xi0, f_min_sep, f_t_min, f_avoid_t, f_a_int, f_theta_travel, f_max_a, f_max_a_avoid, f_max_xt, f_arrival, f_end_t, f_rp, f_n_fixed, f_k, f_alim, f_gx, f_gy, f_sx, f_sy, f_opx, f_opy, f_ovx, f_ovy, f_otx, f_oty, f_a_sample, f_inv_clen, i_mode, i_active, i_entries, i_exits, i_hwc, i_steps, i_end, i_sample, i_step, i_rec, i_flag, n_steps, dt, t_max, law_pn, nav_gain, omega, tol, avoidance, rec_Y, rec_mode, rec_a, k, t, h)
        for j in range(recorded.shape[0]):
            i = recorded[j]
            if i_sample[i] == 1:
                rec_a[i_rec[i], k] = f_a_sample[i]
        t = t + h
    return t
