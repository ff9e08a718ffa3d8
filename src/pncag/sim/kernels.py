"""numba kernels of the batched engine (see :mod:`pncag.sim.batch`).

Each function mirrors, operation for operation, the NumPy reference in
:mod:`pncag.core` and :mod:`pncag.sim.encounter`, on scalars, so that the
engine and the reference agree to rounding. The time loop runs in Python
chunks around :func:`advance`; inside a chunk the time loop is outside and
the encounters are spread over threads with ``prange`` inside it. Finished
encounters are frozen (skipped). Every kernel is compiled with
``cache=True``.

State of encounter ``i`` (columns of ``Y``): ownship x, y, vx, vy,
obstacle x, y, vx, vy. Integer and float bookkeeping columns are named by
the ``I_*`` and ``F_*`` constants.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

__all__ = ["advance", "paper_gain", "F_COLUMNS", "I_COLUMNS", "P_COLUMNS"]

TIE_TOLERANCE = 1e-9  # pncag.core.geometry.TIE_TOLERANCE
LENGTH_GUARD = 1e-9  # pncag.core.guidance._LENGTH_GUARD
ROOT_GRID_POINTS = 4000  # pncag.core.gains.ROOT_GRID_POINTS
DMOD = 1219.2  # DO-365: 4000 ft
HMD_STAR = 1219.2  # DO-365: 4000 ft
TAU_MOD_STAR = 35.0  # DO-365: 35 s

# float bookkeeping columns
F_SIDE, F_N, F_FIRST_N, F_XI0, F_MIN_SEP, F_T_MIN, F_AVOID_T, F_A_INT, F_THETA_TRAVEL = range(9)
F_MAX_A, F_MAX_A_AVOID, F_MAX_XT, F_ARRIVAL, F_END_T = range(9, 14)
F_COLUMNS = 14
# integer bookkeeping columns
I_MODE, I_ACTIVE, I_ENTRIES, I_EXITS, I_HWC, I_STEPS, I_END = range(7)
I_COLUMNS = 7
# per-encounter parameters
P_RP, P_N, P_K, P_ALIM, P_GX, P_GY, P_SX, P_SY = range(8)
P_COLUMNS = 8


@njit(cache=True, inline="always")
def _norm(x, y):
    # pncag.core.geometry.norm2
    return math.sqrt(x * x + y * y)


@njit(cache=True, inline="always")
def _wrap(x):
    w = (x + math.pi) % (2.0 * math.pi) - math.pi
    return math.pi if w == -math.pi else w


@njit(cache=True)
def _rhs33(N, K, theta_0, xi_0, w, vT, psiT):
    theta_f = theta_0 + xi_0 / (N - 1.0)
    mu = vT * math.cos(theta_f - psiT) / w
    return 1.0 - mu + math.sqrt(K / (1.0 - K) + (1.0 - mu) ** 2)


@njit(cache=True)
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


@njit(cache=True, inline="always")
def _command(px, py, vx, vy, tx, ty, tvx, tvy, mode, side, N, R_P, a_lim, gx, gy, law_pn, nav_gain, omega, dt):
    """(ax, ay, signed a, |theta_dot|) as :func:`pncag.sim.encounter` ``command``."""
    if mode == 1:
        rx = tx - px
        ry = ty - py
        wx = vx - tvx
        wy = vy - tvy
        w = math.sqrt(wx * wx + wy * wy)
        R_T = math.sqrt(rx * rx + ry * ry)
        safe_R = R_T if R_T > 0.0 else 1.0
        L = math.sqrt(max((R_T - R_P) * (R_T + R_P), 0.0))
        cos_g = L / safe_R
        sin_g = R_P / safe_R if R_T > R_P else 1.0
        rhx = rx / safe_R
        rhy = ry / safe_R
        s_sin = side * sin_g
        ux = cos_g * rhx + s_sin * (-rhy)
        uy = cos_g * rhy + s_sin * rhx
        Lf = max(max(L, N * w * dt), LENGTH_GUARD * R_P)
        td = (wx * uy - wy * ux) / Lf
        ahead = rx * wx + ry * wy > 0.0
        a = N * w * td if ahead else 0.0
        a = min(max(a, -a_lim), a_lim)
        sw = w if w > 0.0 else 1.0
        return a * (-wy / sw), a * (wx / sw), a, (abs(td) if ahead else 0.0)
    dx = gx - px
    dy = gy - py
    speed = math.sqrt(vx * vx + vy * vy)
    c = vx * dy - vy * dx
    if law_pn:
        d2 = dx * dx + dy * dy
        turn = nav_gain * (c / (d2 if d2 > 0.0 else 1.0))
    else:
        dv = speed * math.sqrt(dx * dx + dy * dy)
        sin_err = c / (dv if dv > 0.0 else 1.0)
        if vx * dx + vy * dy >= 0.0:
            turn = nav_gain * sin_err
        else:
            turn = -omega if c < 0.0 else omega
    turn = min(max(turn, -omega), omega)
    a = speed * turn
    a = min(max(a, -a_lim), a_lim)
    ss = speed if speed > 0.0 else 1.0
    return (a * -vy) / ss, (a * vx) / ss, a, 0.0


@njit(cache=True, inline="always")
def _segment(x0x, x0y, d0x, d0y, x1x, x1y, d1x, d1y, h):
    """Closest approach over a step, as :func:`pncag.core.geometry.segment_min_distance`."""
    m0x = h * d0x
    m0y = h * d0y
    m1x = h * d1x
    m1y = h * d1y
    g0 = x0x * m0x + x0y * m0y
    g1 = x1x * m1x + x1y * m1y
    dist0 = math.sqrt(x0x * x0x + x0y * x0y)
    dist1 = math.sqrt(x1x * x1x + x1y * x1y)
    end_d = min(dist0, dist1)
    end_f = 1.0 if dist1 < dist0 else 0.0
    if not (g0 < 0.0 and g1 > 0.0):
        return end_d, end_f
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
    d_mid = math.sqrt(xx * xx + xy * xy)
    if d_mid <= end_d:
        return d_mid, s
    return end_d, end_f


@njit(cache=True, parallel=True)
def advance(Y, F, I, P, k_start, k_stop, n_steps, t0, dt, t_max, law_pn, nav_gain, omega, tol, avoidance,
            rec_index, rec_Y, rec_mode, rec_a):
    """Advance every active encounter from step ``k_start`` to ``k_stop`` (exclusive).

    Mirrors the loop of :func:`pncag.sim.encounter.simulate_encounters`.
    ``rec_index[i]`` is the row of ``rec_Y`` (shape (S, n_steps + 1, 8))
    where encounter ``i``'s samples are recorded, or -1. Returns the time
    after the last step.
    """
    M = Y.shape[0]
    t = t0
    for k in range(k_start, k_stop):
        h = min(dt, t_max - t)
        for i in prange(M):
            if I[i, I_ACTIVE] == 0:
                continue
            R_P = P[i, P_RP]
            a_lim = P[i, P_ALIM]
            gx = P[i, P_GX]
            gy = P[i, P_GY]
            px, py, vx, vy, tx, ty, tvx, tvy = Y[i, 0], Y[i, 1], Y[i, 2], Y[i, 3], Y[i, 4], Y[i, 5], Y[i, 6], Y[i, 7]
            rx = tx - px
            ry = ty - py
            wx = vx - tvx
            wy = vy - tvy
            # mode logic (Table 1, sec. 2.2)
            dot = rx * wx + ry * wy
            cr = rx * wy - ry * wx
            w = math.sqrt(wx * wx + wy * wy)
            R_T = math.sqrt(rx * rx + ry * ry)
            in_cone = (dot > 0.0) and (abs(cr) < R_P * w)
            mode = I[i, I_MODE]
            if mode == 1:
                leave = (R_T >= R_P) and (not in_cone) and (dot < 0.0)
                new_mode = 0 if leave else 1
            else:
                new_mode = 1 if (in_cone and avoidance) else 0
            if new_mode == 1 and mode == 0:
                tie = abs(cr) <= TIE_TOLERANCE * R_T * w
                side = -1.0 if (tie or cr < 0.0) else 1.0
                F[i, F_SIDE] = side
                safe_R = R_T if R_T > 0.0 else 1.0
                gamma = math.asin(min(R_P / safe_R, 1.0)) if R_T > R_P else 0.5 * math.pi
                theta0 = _wrap(math.atan2(ry, rx) + side * gamma)
                if math.isnan(P[i, P_K]):
                    N_ep = P[i, P_N]
                else:
                    N_ep = paper_gain(P[i, P_K], theta0, math.atan2(wy, wx), math.sqrt(wx * wx + wy * wy),
                                      math.sqrt(tvx * tvx + tvy * tvy), math.atan2(tvy, tvx))
                F[i, F_N] = N_ep
                if math.isnan(F[i, F_FIRST_N]):
                    F[i, F_FIRST_N] = N_ep
                    F[i, F_XI0] = (theta0 - math.atan2(wy, wx) + math.pi) % (2.0 * math.pi) - math.pi
                I[i, I_ENTRIES] += 1
            elif new_mode == 0 and mode == 1:
                I[i, I_EXITS] += 1
            mode = new_mode
            I[i, I_MODE] = mode
            side = F[i, F_SIDE]
            N = F[i, F_N] if mode == 1 else 2.0

            # sample: command (also RK4 stage 1), cross-track, DO-365 well clear
            k1x, k1y, a_s, q1 = _command(px, py, vx, vy, tx, ty, tvx, tvy, mode, side, N, R_P, a_lim, gx, gy,
                                    law_pn, nav_gain, omega, dt)
            if abs(a_s) > F[i, F_MAX_A]:
                F[i, F_MAX_A] = abs(a_s)
            if mode == 1 and abs(a_s) > F[i, F_MAX_A_AVOID]:
                F[i, F_MAX_A_AVOID] = abs(a_s)
            cx = gx - P[i, P_SX]
            cy = gy - P[i, P_SY]
            clen = math.sqrt(cx * cx + cy * cy)
            ox = px - P[i, P_SX]
            oy = py - P[i, P_SY]
            xt = abs(cx * oy - cy * ox) / clen if clen > 0.0 else math.sqrt(ox * ox + oy * oy)
            if xt > F[i, F_MAX_XT]:
                F[i, F_MAX_XT] = xt
            if R_T <= DMOD:
                I[i, I_HWC] = 1
            elif dot > 0.0 and (R_T * R_T - DMOD * DMOD) / dot <= TAU_MOD_STAR and abs(cr) / w <= HMD_STAR:
                I[i, I_HWC] = 1
            r_row = rec_index[i]
            if r_row >= 0:
                for j in range(8):
                    rec_Y[r_row, k, j] = Y[i, j]
                rec_mode[r_row, k] = mode
                rec_a[r_row, k] = a_s
            I[i, I_END] = k
            F[i, F_END_T] = t
            if k == n_steps or not math.isnan(F[i, F_ARRIVAL]):
                I[i, I_ACTIVE] = 0
                continue

            # RK4 step, mode held (dynamics.rk4_step)
            hh = 0.5 * h
            a1 = a_s
            p2x = px + hh * vx
            p2y = py + hh * vy
            v2x = vx + hh * k1x
            v2y = vy + hh * k1y
            t2x = tx + hh * tvx
            t2y = ty + hh * tvy
            k2x, k2y, a2, q2 = _command(p2x, p2y, v2x, v2y, t2x, t2y, tvx, tvy, mode, side, N, R_P, a_lim, gx, gy,
                                        law_pn, nav_gain, omega, dt)
            p3x = px + hh * v2x
            p3y = py + hh * v2y
            v3x = vx + hh * k2x
            v3y = vy + hh * k2y
            k3x, k3y, a3, q3 = _command(p3x, p3y, v3x, v3y, t2x, t2y, tvx, tvy, mode, side, N, R_P, a_lim, gx, gy,
                                        law_pn, nav_gain, omega, dt)
            p4x = px + h * v3x
            p4y = py + h * v3y
            v4x = vx + h * k3x
            v4y = vy + h * k3y
            t4x = tx + h * tvx
            t4y = ty + h * tvy
            k4x, k4y, a4, q4 = _command(p4x, p4y, v4x, v4y, t4x, t4y, tvx, tvy, mode, side, N, R_P, a_lim, gx, gy,
                                        law_pn, nav_gain, omega, dt)
            wgt = h / 6.0
            npx = px + wgt * (vx + 2.0 * v2x + 2.0 * v3x + v4x)
            npy = py + wgt * (vy + 2.0 * v2y + 2.0 * v3y + v4y)
            nvx = vx + wgt * (k1x + 2.0 * k2x + 2.0 * k3x + k4x)
            nvy = vy + wgt * (k1y + 2.0 * k2y + 2.0 * k3y + k4y)
            ntx = tx + wgt * (tvx + 2.0 * tvx + 2.0 * tvx + tvx)
            nty = ty + wgt * (tvy + 2.0 * tvy + 2.0 * tvy + tvy)
            F[i, F_A_INT] += wgt * (abs(a1) + 2.0 * abs(a2) + 2.0 * abs(a3) + abs(a4))
            F[i, F_THETA_TRAVEL] += wgt * (q1 + 2.0 * q2 + 2.0 * q3 + q4)
            if mode == 1:
                F[i, F_AVOID_T] += h
            d, frac = _segment(rx, ry, tvx - vx, tvy - vy, ntx - npx, nty - npy, tvx - nvx, tvy - nvy, h)
            if d < F[i, F_MIN_SEP]:
                F[i, F_MIN_SEP] = d
                F[i, F_T_MIN] = t + frac * h
            dg, frac_g = _segment(px - gx, py - gy, vx, vy, npx - gx, npy - gy, nvx, nvy, h)
            if math.isnan(F[i, F_ARRIVAL]) and dg <= tol:
                F[i, F_ARRIVAL] = t + frac_g * h
            Y[i, 0] = npx
            Y[i, 1] = npy
            Y[i, 2] = nvx
            Y[i, 3] = nvy
            Y[i, 4] = ntx
            Y[i, 5] = nty
            I[i, I_STEPS] += 1
        t = t + h
    return t
