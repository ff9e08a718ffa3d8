"""numba kernel of the engine on sampled trajectories (see :mod:`pncag.sim.sampled`).

The compiled copy of :func:`pncag.sim.loop.simulate` with PNCAG
(:class:`~pncag.policies.pncag_law.PNCAGPolicy`), MVP (:class:`~pncag.policies.mvp.ModifiedVoltagePotential`),
the velocity obstacle (:class:`~pncag.policies.velocity_obstacle.VelocityObstacle`) or the potential field
(:class:`~pncag.policies.potential_field.PotentialField`) (``method``: :data:`METHOD_PNCAG` ...) in 3-D where

* the intruder flies a trajectory given at whole steps (:class:`~pncag.model.SampledTrajectories`);
* the ownship follows its own trajectory out of avoidance (``reference``, by
  :func:`~pncag.core.navigation.track_command`);
* the law sees the intruder through a tracker's estimates (``perceived``,
  :class:`~pncag.model.TrackedIntruders`) or perfectly.

It is built from the mirror functions of :mod:`pncag.sim.kernels3d` (the decision, the avoidance normal,
the gains, the command, the separations), which ``tests/sim/test_engine_3d.py`` compares one by one with
the NumPy functions they mirror, and of :mod:`pncag.sim.kernels_baselines` (the baselines'). The functions
here mirror the intruder models, the tracking law and the loop's flight of a velocity command, and
``tests/sim/test_sampled_engine.py`` compares whole runs with the loop. Each encounter runs from start to
end on one thread (``prange`` over the encounters): the trajectories differ in every lane, so there is
no common step to vectorise across them.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .kernels3d import (
    NMAC_DISTANCE,
    NMAC_HEIGHT,
    PLANE_HORIZONTAL,
    PLANE_VERTICAL,
    _cross,
    _decide,
    _entered,
    _episode_start,
    _norm,
    _separations,
    accel3,
    avoidance_normal,
    cylinder_conflict_within,
    released_normal,
    released_side,
    segment_min,
    well_clear,
)
from .kernels_baselines import apf_repulsion, clip_speed3, mvp_change, vo_choice3, vo_in_cone3

__all__ = ["run_sampled", "F_COLUMNS", "I_COLUMNS", "PAR_COLUMNS", "METHOD_APF", "METHOD_MVP", "METHOD_PNCAG", "METHOD_VO",
           "apf_gain", "decide_mvp", "hermite", "tracked", "track_accel", "velocity_accel"]

#: the methods the engine flies (``method`` of :func:`run_sampled`), in the order of
#: :data:`pncag.sim.sampled.SAMPLED_METHODS`
METHOD_PNCAG, METHOD_MVP, METHOD_VO, METHOD_APF = 0, 1, 2, 3

# float results of an encounter
(F_MIN_SEP, F_T_MIN, F_AVOID_T, F_A_INT, F_MAX_A, F_MAX_A_AVOID, F_MAX_XT, F_ARRIVAL, F_SPEED, F_FIRST_N,
 F_XI0, F_TRAVEL, F_END_T, F_MIN_H, F_Z_AT_MIN, F_PX, F_PY, F_PZ, F_WCV_T) = range(19)
F_COLUMNS = 19
# integer results
(I_ENTRIES, I_EXITS, I_HWC, I_STEPS, I_FALLBACKS, I_CYL_LOS, I_CYL_NMAC) = range(7)
I_COLUMNS = 7
#: the numbers an encounter's flight carries from one step to the next before its method first acts (the
#: prefix that :func:`run_sampled` shares between methods): t, the ownship's state, the intruder's true state
#: and estimate, the reference at the end of the last step and its piece, and the metrics so far
S_COLUMNS = 42
#: the columns of ``par``, a row per encounter: R_P, the law's H, margin, N, K, acceleration limit, and the
#: robust PNCAG's tau (R1), one_sided (R2), side_release (R3) and reachable_sense (R8, 1 or 0)
PAR_COLUMNS = 10


@njit(cache=True, inline="always", error_model="numpy")
def hermite(P, V, i, t, step, within):
    """:meth:`pncag.model.SampledTrajectories.kinematics` of trajectory ``i`` at ``t`` (``t0 = 0``), its
    piece picked by ``within``: position, velocity and acceleration, 9 numbers."""
    K = P.shape[1]
    h = step
    x = (t - 0.0) / h
    if x < 0.0 or x > K - 1:
        j = 0 if x < 0.0 else K - 1
        ds = x if x < 0.0 else x - (K - 1)
        vx, vy, vz = V[i, j, 0], V[i, j, 1], V[i, j, 2]
        return (P[i, j, 0] + vx * (ds * h), P[i, j, 1] + vy * (ds * h), P[i, j, 2] + vz * (ds * h),
                vx, vy, vz, 0.0, 0.0, 0.0)
    k = _piece(within, h, K)
    s = x - k
    px, vx, ax = _cubic(P[i, k, 0], P[i, k + 1, 0], V[i, k, 0], V[i, k + 1, 0], s, h)
    py, vy, ay = _cubic(P[i, k, 1], P[i, k + 1, 1], V[i, k, 1], V[i, k + 1, 1], s, h)
    pz, vz, az = _cubic(P[i, k, 2], P[i, k + 1, 2], V[i, k, 2], V[i, k + 1, 2], s, h)
    return px, py, pz, vx, vy, vz, ax, ay, az


@njit(cache=True, inline="always", error_model="numpy")
def _piece(within, step, K):
    """The Hermite piece that ``within`` picks among the ``K - 1`` of a trajectory sampled every ``step``."""
    return int(min(max(math.floor((within - 0.0) / step + 1e-9), 0), K - 2))


@njit(cache=True, inline="always", error_model="numpy")
def _cubic(p0, p1, v0, v1, s, h):
    """One axis of the Hermite piece at fraction ``s``: position, velocity, acceleration."""
    m0, m1 = h * v0, h * v1
    c2 = 3.0 * (p1 - p0) - 2.0 * m0 - m1
    c3 = 2.0 * (p0 - p1) + m0 + m1
    return (p0 + s * (m0 + s * (c2 + s * c3)), (m0 + s * (2.0 * c2 + 3.0 * s * c3)) / h,
            (2.0 * c2 + 6.0 * s * c3) / (h * h))


@njit(cache=True, inline="always", error_model="numpy")
def tracked(P, V, i, t, period, latency):
    """:meth:`pncag.model.TrackedIntruders.state` of intruder ``i`` at ``t``: position and velocity."""
    K = P.shape[1]
    k = int(min(max(math.floor((t - latency) / period + 1e-9), 0), K - 1))
    dt = t - k * period
    return (P[i, k, 0] + V[i, k, 0] * dt, P[i, k, 1] + V[i, k, 1] * dt, P[i, k, 2] + V[i, k, 2] * dt,
            V[i, k, 0], V[i, k, 1], V[i, k, 2])


@njit(cache=True, inline="always", error_model="numpy")
def _limits(vz, ax, ay, az, a_lim, vz_lim, az_lim):
    """``a`` saturated at ``a_lim`` (:func:`~pncag.policies.base.clip_norm`) and the vertical limits
    (:func:`~pncag.policies.base.vertical_limits`)."""
    n = _norm(ax, ay, az)
    if n > a_lim:
        c = a_lim / n
        ax, ay, az = ax * c, ay * c, az * c
    if vz_lim < math.inf or az_lim < math.inf:
        az = min(max(az, -az_lim), az_lim)
        if (vz >= vz_lim and az > 0.0) or (vz <= -vz_lim and az < 0.0):
            az = 0.0
    return ax, ay, az


@njit(cache=True, inline="always", error_model="numpy")
def track_accel(px, py, pz, vx, vy, vz, rpx, rpy, rpz, rvx, rvy, rvz, rax, ray, raz, omega, a_lim, vz_lim, az_lim):
    """Out of avoidance: :func:`~pncag.core.navigation.track_command`, saturated at ``a_lim``
    (:func:`~pncag.policies.base.clip_norm`) and the vertical limits
    (:func:`~pncag.policies.base.vertical_limits`)."""
    ax, ay, az = _track_raw(px, py, pz, vx, vy, vz, rpx, rpy, rpz, rvx, rvy, rvz, rax, ray, raz, omega)
    return _limits(vz, ax, ay, az, a_lim, vz_lim, az_lim)


@njit(cache=True, inline="always", error_model="numpy")
def _track_raw(px, py, pz, vx, vy, vz, rpx, rpy, rpz, rvx, rvy, rvz, rax, ray, raz, omega):
    """:func:`~pncag.core.navigation.track_command`, unsaturated (the potential field's attraction)."""
    w2, w1 = omega * omega, 2.0 * omega
    return (rax + w1 * (rvx - vx) + w2 * (rpx - px), ray + w1 * (rvy - vy) + w2 * (rpy - py),
            raz + w1 * (rvz - vz) + w2 * (rpz - pz))


@njit(cache=True, error_model="numpy")
def apf_gain(R_P, a_lim, influence):
    """:meth:`pncag.policies.potential_field.PotentialField.reset`: ``(rho_0, eta)``, the influence distance
    and the gain that makes the repulsion alone reach ``a_lim`` at ``rho_0 / 10``."""
    rho_0 = influence * R_P
    rho_s = rho_0 / 10.0
    return rho_0, a_lim * rho_s * rho_s / (1.0 / rho_s - 1.0 / rho_0)


@njit(cache=True, inline="always", error_model="numpy")
def velocity_accel(vx, vy, vz, cx, cy, cz, track_tau, a_lim, vz_lim, az_lim):
    """A velocity command ``c`` flown as the loop flies it: ``a = (c - v) / tau`` (the aircraft's velocity
    tracker, :attr:`~pncag.policies.base.AircraftLimits.tracking_time_constant`), saturated and limited
    vertically as :func:`track_accel` is."""
    return _limits(vz, (cx - vx) / track_tau, (cy - vy) / track_tau, (cz - vz) / track_tau, a_lim, vz_lim, az_lim)


@njit(cache=True, error_model="numpy")
def decide_mvp(rx, ry, rz, wx, wy, wz, vx, vy, vz, R, H, look_ahead, pair, cx, cy, cz):
    """:meth:`pncag.policies.mvp.ModifiedVoltagePotential.decide` against one intruder (``r = p_T - p``,
    ``w = v - v_T``, as the law's): a conflict of the cylinder within ``look_ahead`` sets the command
    ``c = v - dv``; the pair is resolved (``pair`` True) from a conflict until the range opens outside the
    cylinder. Returns ``pair`` and the command (held where there is no conflict), with no speed band: the
    engine's aircraft have none (:meth:`~pncag.policies.base.AircraftLimits.none`)."""
    conflict = cylinder_conflict_within(rx, ry, rz, wx, wy, wz, R, H, look_ahead)
    if conflict:
        dx, dy, dz = mvp_change(rx, ry, rz, -wx, -wy, -wz, R, H, look_ahead)
        cx, cy, cz = clip_speed3(vx - dx, vy - dy, vz - dz, 0.0, math.inf, vx, vy, vz)
    past = (-(rx * wx + ry * wy + rz * wz) > 0.0) and (math.sqrt(rx * rx + ry * ry) >= R or abs(rz) >= H)
    return conflict or (pair and not past), cx, cy, cz


@njit(cache=True, inline="always", error_model="numpy")
def _apf_within(rx, ry, rz, R_P, H_law, margin, rho_0):
    """Whether the intruder at ``r`` is within the potential field's range of influence ``rho_0`` of its
    ellipsoid (semi-axes ``margin R_P`` and ``margin H_law``): where the field acts."""
    return _norm(rx, ry, rz * (R_P / H_law)) - margin * R_P < rho_0


@njit(cache=True, error_model="numpy")
def _engages(method, par, gate_row, mvp_look, influence, rx, ry, rz, wx, wy, wz, svx, svy, svz, pvx, pvy, pvz):
    """Whether ``method`` (with its encounter's row ``par`` of :func:`run_sampled` and ``gate_row``: detection
    range, look-ahead, plane, avoidance) first acts at this step of a flight on which it has not acted yet:
    the decision of :func:`_fly` from its initial state (mode 0, MVP's pair unresolved). ``p`` is the
    preferred (the reference's) velocity, VO's."""
    if gate_row[3] == 0.0:
        return False
    R_P, H_law, margin = par[0], par[1], par[2]
    if method == METHOD_MVP:
        return cylinder_conflict_within(rx, ry, rz, wx, wy, wz, R_P, H_law, mvp_look)
    if method == METHOD_VO:
        return vo_in_cone3(rx, ry, rz, svx, svy, svz, pvx, pvy, pvz, R_P, H_law, margin)
    if method == METHOD_APF:
        return _apf_within(rx, ry, rz, R_P, H_law, margin, apf_gain(R_P, par[5], influence)[0])
    return _decide(0, rx, ry, rz, wx, wy, wz, R_P, H_law, margin * R_P, R_P / H_law, True, gate_row[0],
                   gate_row[1], int(gate_row[2]), margin * H_law) == 1


@njit(cache=True, error_model="numpy")
def _stage(px, py, pz, vx, vy, vz, sx, sy, sz, svx, svy, svz, ref, resolving, plane, sphere, R_P, R_law, scale, N,
           side, lx, ly, lz, a_lim, dt, vz_lim, az_lim, H_vert, omega, tau, one_sided, method, cmd, track_tau, base):
    """The acceleration of one RK4 stage and the rate into ``theta_travel`` (the loop's ``accel``); ``tau`` and
    ``one_sided`` are the robust PNCAG's (R1) and (R2); ``cmd`` is MVP's or VO's velocity command, ``base``
    the baselines' volume and the potential field's gains (``H``, ``k``, ``rho_0``, ``eta``): tuples, so that
    the call passes numbers, not arrays to count references to."""
    if resolving and (method == METHOD_MVP or method == METHOD_VO):
        ax, ay, az = velocity_accel(vx, vy, vz, cmd[0], cmd[1], cmd[2], track_tau, a_lim, vz_lim, az_lim)
        return ax, ay, az, 0.0
    if resolving and method == METHOD_APF:
        nx, ny, nz = _track_raw(px, py, pz, vx, vy, vz, ref[0], ref[1], ref[2], ref[3], ref[4], ref[5], ref[6],
                                ref[7], ref[8], omega)
        qx, qy, qz = apf_repulsion(sx - px, sy - py, sz - pz, R_P, base[0], base[1], base[2], base[3], a_lim)
        ax, ay, az = _limits(vz, nx + qx, ny + qy, nz + qz, a_lim, vz_lim, az_lim)
        return ax, ay, az, 0.0
    if resolving:
        return accel3(px, py, pz, vx, vy, vz, sx, sy, sz, svx, svy, svz, 0.0, 0.0, 0.0, True, plane, sphere, R_P,
                      R_law, scale, N, side, lx, ly, lz, a_lim, False, 0.0, 0.0, dt, vz_lim, az_lim, H_vert, tau,
                      one_sided)
    ax, ay, az = track_accel(px, py, pz, vx, vy, vz, ref[0], ref[1], ref[2], ref[3], ref[4], ref[5], ref[6],
                             ref[7], ref[8], omega, a_lim, vz_lim, az_lim)
    return ax, ay, az, 0.0


@njit(cache=True, error_model="numpy")
def _fly(i, own_P, own_V, int_P, int_V, trk_P, trk_V, period, latency, is_tracked, par, n_steps, dt, t_max,
         step, tol, avoidance, detection_range, look_ahead, plane, cylinder, vz_lim, az_lim, omega, method, mvp_look,
         track_tau, influence, F, I, K0, S0, PM, PP, PG, KF, S, full):
    R_P, H_law, margin, N_fixed, K, a_lim = par[i, 0], par[i, 1], par[i, 2], par[i, 3], par[i, 4], par[i, 5]
    tau, one_sided, release = par[i, 6], par[i, 7] != 0.0, par[i, 8]
    reach_lim = vz_lim if par[i, 9] != 0.0 else math.inf  # (R8)
    scale = R_P / H_law
    R_law = margin * R_P
    sphere = H_law == R_P
    H_vert = margin * H_law
    last = own_P.shape[1] - 1
    gx, gy, gz = own_P[i, last, 0], own_P[i, last, 1], own_P[i, last, 2]
    sx0, sy0, sz0 = own_P[i, 0, 0], own_P[i, 0, 1], own_P[i, 0, 2]
    px, py, pz = sx0, sy0, sz0
    vx, vy, vz = own_V[i, 0, 0], own_V[i, 0, 1], own_V[i, 0, 2]
    mode = 0
    side, lx, ly, lz, N_ep = 0.0, 0.0, 0.0, 0.0, 2.0
    pair = False
    cmd = (0.0, 0.0, 0.0)  # MVP's or VO's velocity command
    rho_0, eta = apf_gain(R_P, a_lim, influence)
    base = (H_law, margin, rho_0, eta)  # the baselines' H and k, the potential field's rho_0 and eta
    min_sep2, t_min, avoid_t, a_int, travel = math.inf, 0.0, 0.0, 0.0, 0.0
    max_a, max_a_avoid, max_xt, arrival, end_t = 0.0, 0.0, 0.0, math.nan, 0.0
    first_N, xi0, min_h2, z_at_min = math.nan, math.nan, math.inf, 0.0
    wcv_t = math.nan  # the first sample in violation of well clear
    entries, exits, hwc, steps, fallbacks, cyl_los, cyl_nmac = 0, 0, 0, 0, 0, 0, 0
    cx, cy, cz = gx - sx0, gy - sy0, gz - sz0
    course_len = _norm(cx, cy, cz)
    t = 0.0
    # the intruder's true state, and its estimate, carried from the end of each step to the start of the next
    tr = hermite(int_P, int_V, i, t, step, t)
    tx, ty, tz, tvx, tvy, tvz = tr[0], tr[1], tr[2], tr[3], tr[4], tr[5]
    ex, ey, ez, evx, evy, evz = tx, ty, tz, tvx, tvy, tvz
    if is_tracked:
        ex, ey, ez, evx, evy, evz = tracked(trk_P, trk_V, i, t, period, latency)
    # the reference at the end of a step, and its piece: the next step's start where that is the same piece
    ref_e = hermite(own_P, own_V, i, t, step, t)
    piece_e = -1
    k0 = 0
    if K0.shape[0] > 0:  # resume where the method first acts, from the probe's state there
        q = S0[i]
        k0, t = K0[i], q[0]
        px, py, pz, vx, vy, vz = q[1], q[2], q[3], q[4], q[5], q[6]
        tx, ty, tz, tvx, tvy, tvz = q[7], q[8], q[9], q[10], q[11], q[12]
        ex, ey, ez, evx, evy, evz = q[13], q[14], q[15], q[16], q[17], q[18]
        ref_e = (q[19], q[20], q[21], q[22], q[23], q[24], q[25], q[26], q[27])
        piece_e = int(q[28])
        min_sep2, t_min, a_int, max_a, max_xt, end_t, min_h2, z_at_min, wcv_t = (q[29], q[30], q[31], q[32], q[33],
                                                                                 q[34], q[35], q[36], q[37])
        hwc, steps, cyl_los, cyl_nmac = int(q[38]), int(q[39]), int(q[40]), int(q[41])
    n_probe = PM.shape[0]
    for k in range(k0, n_steps + 1):
        sx, sy, sz, svx, svy, svz = ex, ey, ez, evx, evy, evz
        ref0 = ref_e if _piece(t, step, own_P.shape[1]) == piece_e else hermite(own_P, own_V, i, t, step, t)
        # the decision, on what the law sees
        rx, ry, rz = sx - px, sy - py, sz - pz
        wx, wy, wz = vx - svx, vy - svy, vz - svz
        if n_probe > 0:
            waiting = 0
            for m in range(n_probe):
                if KF[m, i] < 0:
                    if _engages(PM[m], PP[m, i], PG[m], mvp_look, influence, rx, ry, rz, wx, wy, wz, svx, svy, svz,
                                ref0[3], ref0[4], ref0[5]):
                        KF[m, i] = k
                        # the state at the top of this step (unchanged so far), from which the method resumes
                        state = (t, px, py, pz, vx, vy, vz, tx, ty, tz, tvx, tvy, tvz, ex, ey, ez, evx, evy,
                                 evz) + ref_e + (float(piece_e), min_sep2, t_min, a_int, max_a, max_xt, end_t,
                                                 min_h2, z_at_min, wcv_t, float(hwc), float(steps),
                                                 float(cyl_los), float(cyl_nmac))
                        for j in range(S_COLUMNS):
                            S[m, i, j] = state[j]
                    else:
                        waiting += 1
            if waiting == 0 and not full:
                break  # every method acts from here on: the rest of the probe's own flight is not needed
        if method == METHOD_MVP:
            if avoidance:
                pair, c0, c1, c2 = decide_mvp(rx, ry, rz, wx, wy, wz, vx, vy, vz, R_P, H_law, mvp_look, pair, cmd[0],
                                              cmd[1], cmd[2])
                cmd = (c0, c1, c2)
            new_mode = 1 if pair else 0
        elif method == METHOD_VO:
            in_cone, c0, c1, c2 = vo_choice3(rx, ry, rz, svx, svy, svz, ref0[3], ref0[4], ref0[5], R_P, H_law,
                                             margin, 0.0, math.inf)
            cmd = (c0, c1, c2)
            new_mode = 1 if (in_cone and avoidance) else 0
        elif method == METHOD_APF:
            new_mode = 1 if (_apf_within(rx, ry, rz, R_P, H_law, margin, rho_0) and avoidance) else 0
        else:
            new_mode = _decide(mode, rx, ry, rz, wx, wy, wz, R_P, H_law, R_law, scale, avoidance, detection_range,
                               look_ahead, plane, H_vert)
        if new_mode == 1 and mode == 0 and method != METHOD_PNCAG:
            entries += 1
        elif new_mode == 1 and mode == 0:
            entries += 1
            side, lx, ly, lz, N_ep, xi_ep, fallback = _episode_start(plane, K, N_fixed, rx, ry, rz, wx, wy, wz, svx,
                                                                     svy, svz, R_P, H_vert, R_law, scale, dt, side,
                                                                     lx, ly, lz, vz, reach_lim)
            fallbacks += fallback
            if math.isnan(first_N):
                first_N = N_ep
                xi0 = xi_ep
        elif new_mode == 0 and mode == 1:
            exits += 1
        elif new_mode == 1 and method == METHOD_PNCAG and plane == PLANE_HORIZONTAL:
            side = released_side(rx, ry, wx, wy, side, release * R_P)  # (R3)
        elif new_mode == 1 and method == METHOD_PNCAG and plane != PLANE_VERTICAL:
            lx, ly, lz = released_normal(rx, ry, rz * scale, wx, wy, wz * scale, lx, ly, lz, release * R_law)  # (R3)
            lx, ly, lz = avoidance_normal(rx, ry, rz * scale, wx, wy, wz * scale, lx, ly, lz, True)
        mode = new_mode
        resolving = mode == 1
        N = N_ep if resolving else 2.0
        a1x, a1y, a1z, q1 = _stage(px, py, pz, vx, vy, vz, sx, sy, sz, svx, svy, svz, ref0, resolving, plane,
                                   sphere, R_P, R_law, scale, N, side, lx, ly, lz, a_lim, dt, vz_lim, az_lim,
                                   H_vert, omega, tau, one_sided, method, cmd, track_tau, base)
        ox, oy, oz = px - sx0, py - sy0, pz - sz0
        if course_len > 0.0:
            qx, qy, qz = _cross(cx, cy, cz, ox, oy, oz)
            cross = _norm(qx, qy, qz) / course_len
        else:
            cross = _norm(ox, oy, oz)
        mag1 = _norm(a1x, a1y, a1z)
        max_xt = max(max_xt, cross)
        max_a = max(max_a, mag1)
        if resolving:
            max_a_avoid = max(max_a_avoid, mag1)
        # well clear, on the truth
        if well_clear(tx - px, ty - py, tz - pz, vx - tvx, vy - tvy, vz - tvz):
            if hwc == 0:
                wcv_t = t
            hwc = 1
        end_t = t
        if k == n_steps or not math.isnan(arrival):
            break
        h = min(dt, t_max - t)
        tm = t + 0.5 * h
        te = t + h
        # the truth at the end of the step: the last stage where the law sees the truth, and the metrics
        te_ = hermite(int_P, int_V, i, te, step, te)
        ntx, nty, ntz, ntvx, ntvy, ntvz = te_[0], te_[1], te_[2], te_[3], te_[4], te_[5]
        if is_tracked:
            mx, my, mz, mvx, mvy, mvz = tracked(trk_P, trk_V, i, tm, period, latency)
            ex, ey, ez, evx, evy, evz = tracked(trk_P, trk_V, i, te, period, latency)
        else:
            tmid = hermite(int_P, int_V, i, tm, step, tm)
            mx, my, mz, mvx, mvy, mvz = tmid[0], tmid[1], tmid[2], tmid[3], tmid[4], tmid[5]
            ex, ey, ez, evx, evy, evz = ntx, nty, ntz, ntvx, ntvy, ntvz
        ref_m = hermite(own_P, own_V, i, tm, step, tm)
        ref_e = hermite(own_P, own_V, i, te, step, tm)
        piece_e = _piece(tm, step, own_P.shape[1])
        p2x, p2y, p2z = px + 0.5 * h * vx, py + 0.5 * h * vy, pz + 0.5 * h * vz
        v2x, v2y, v2z = vx + 0.5 * h * a1x, vy + 0.5 * h * a1y, vz + 0.5 * h * a1z
        a2x, a2y, a2z, q2 = _stage(p2x, p2y, p2z, v2x, v2y, v2z, mx, my, mz, mvx, mvy, mvz, ref_m, resolving,
                                   plane, sphere, R_P, R_law, scale, N, side, lx, ly, lz, a_lim, dt, vz_lim,
                                   az_lim, H_vert, omega, tau, one_sided, method, cmd, track_tau, base)
        p3x, p3y, p3z = px + 0.5 * h * v2x, py + 0.5 * h * v2y, pz + 0.5 * h * v2z
        v3x, v3y, v3z = vx + 0.5 * h * a2x, vy + 0.5 * h * a2y, vz + 0.5 * h * a2z
        a3x, a3y, a3z, q3 = _stage(p3x, p3y, p3z, v3x, v3y, v3z, mx, my, mz, mvx, mvy, mvz, ref_m, resolving,
                                   plane, sphere, R_P, R_law, scale, N, side, lx, ly, lz, a_lim, dt, vz_lim,
                                   az_lim, H_vert, omega, tau, one_sided, method, cmd, track_tau, base)
        p4x, p4y, p4z = px + h * v3x, py + h * v3y, pz + h * v3z
        v4x, v4y, v4z = vx + h * a3x, vy + h * a3y, vz + h * a3z
        a4x, a4y, a4z, q4 = _stage(p4x, p4y, p4z, v4x, v4y, v4z, ex, ey, ez, evx, evy, evz, ref_e, resolving,
                                   plane, sphere, R_P, R_law, scale, N, side, lx, ly, lz, a_lim, dt, vz_lim,
                                   az_lim, H_vert, omega, tau, one_sided, method, cmd, track_tau, base)
        w6 = h / 6.0
        npx = px + w6 * (vx + 2.0 * v2x + 2.0 * v3x + v4x)
        npy = py + w6 * (vy + 2.0 * v2y + 2.0 * v3y + v4y)
        npz = pz + w6 * (vz + 2.0 * v2z + 2.0 * v3z + v4z)
        nvx = vx + w6 * (a1x + 2.0 * a2x + 2.0 * a3x + a4x)
        nvy = vy + w6 * (a1y + 2.0 * a2y + 2.0 * a3y + a4y)
        nvz = vz + w6 * (a1z + 2.0 * a2z + 2.0 * a3z + a4z)
        a_int += w6 * (mag1 + 2.0 * _norm(a2x, a2y, a2z) + 2.0 * _norm(a3x, a3y, a3z) + _norm(a4x, a4y, a4z))
        travel += w6 * (q1 + 2.0 * q2 + 2.0 * q3 + q4)
        if resolving:
            avoid_t += h
        steps += 1
        r0x, r0y, r0z = tx - px, ty - py, tz - pz
        r1x, r1y, r1z = ntx - npx, nty - npy, ntz - npz
        d, frac, d_h, dz, h_end = _separations(r0x, r0y, r0z, tvx - vx, tvy - vy, tvz - vz, r1x, r1y, r1z,
                                               ntvx - nvx, ntvy - nvy, ntvz - nvz, h)
        if d * d < min_sep2:
            min_sep2 = d * d
            t_min = t + frac * h
        if tol > -math.inf and math.isnan(arrival):  # a campaign's ownship has no goal (tol = -inf)
            dg, frac_g = segment_min(px - gx, py - gy, pz - gz, vx, vy, vz, npx - gx, npy - gy, npz - gz, nvx, nvy,
                                     nvz, h)
            if dg <= tol:
                arrival = t + frac_g * h
        if d_h * d_h < min_h2:
            min_h2 = d_h * d_h
            z_at_min = abs(dz)
        if cylinder and (_entered(d_h, dz, R_P, H_law) or _entered(h_end, r1z, R_P, H_law)):
            cyl_los = 1
        if _entered(d_h, dz, NMAC_DISTANCE, NMAC_HEIGHT) or _entered(h_end, r1z, NMAC_DISTANCE, NMAC_HEIGHT):
            cyl_nmac = 1
        px, py, pz, vx, vy, vz = npx, npy, npz, nvx, nvy, nvz
        tx, ty, tz, tvx, tvy, tvz = ntx, nty, ntz, ntvx, ntvy, ntvz
        t = t + h
    F[i, F_MIN_SEP] = math.sqrt(min_sep2)
    F[i, F_T_MIN], F[i, F_AVOID_T], F[i, F_A_INT], F[i, F_MAX_A] = t_min, avoid_t, a_int, max_a
    F[i, F_MAX_A_AVOID], F[i, F_MAX_XT], F[i, F_ARRIVAL] = max_a_avoid, max_xt, arrival
    F[i, F_SPEED] = _norm(vx, vy, vz)
    F[i, F_FIRST_N], F[i, F_XI0], F[i, F_TRAVEL], F[i, F_END_T] = first_N, xi0, travel, end_t
    F[i, F_MIN_H], F[i, F_Z_AT_MIN] = math.sqrt(min_h2), z_at_min
    F[i, F_PX], F[i, F_PY], F[i, F_PZ] = px, py, pz
    F[i, F_WCV_T] = wcv_t
    I[i, I_ENTRIES], I[i, I_EXITS], I[i, I_HWC], I[i, I_STEPS] = entries, exits, hwc, steps
    I[i, I_FALLBACKS], I[i, I_CYL_LOS], I[i, I_CYL_NMAC] = fallbacks, cyl_los, cyl_nmac


@njit(cache=True, parallel=True, error_model="numpy")
def run_sampled(own_P, own_V, int_P, int_V, trk_P, trk_V, period, latency, is_tracked, par, n_steps, dt, t_max,
                step, tol, avoidance, detection_range, look_ahead, plane, cylinder, vz_lim, az_lim, omega, method,
                mvp_look, track_tau, influence, F, I, K0, S0, PM, PP, PG, KF, S, full):
    """Fly every encounter (rows of ``par``, :data:`PAR_COLUMNS`: R_P, the law's H, margin, N, K,
    acceleration limit, and tau, one_sided, side_release and (R8)'s reachable sense (1 or 0) of the robust
    PNCAG) to the end, with PNCAG, MVP,
    VO or the potential field (``method``; MVP's look-ahead ``mvp_look`` [s], the velocity commands tracked
    with the time constant ``track_tau`` [s], the potential field's ``influence`` as a multiple of R_P). For the baselines the margin column is their
    ellipsoid's ``k``.

    The shared prefix (:func:`pncag.sim.sampled.simulate_sampled_methods`; empty arrays where unused):
    ``K0`` (M,) and ``S0`` (M, :data:`S_COLUMNS`) resume each encounter at step ``K0`` from the state ``S0``
    (``K0 < 0``: not flown). ``PM`` (P,), ``PP`` (P, M, :data:`PAR_COLUMNS`) and ``PG`` (P, 4): the method,
    the ``par`` rows and the gate (detection range, look-ahead, plane, avoidance) of P runs whose first action
    this flight looks for; each one's first step goes into ``KF`` (P, M, -1 where it never acts) and its state there into
    ``S`` (P, M, :data:`S_COLUMNS`). ``full`` False stops an encounter's flight once every run has acted."""
    for i in prange(par.shape[0]):
        if K0.shape[0] > 0 and K0[i] < 0:
            continue  # the method never acts: its flight is the probe's (the caller copies it)
        # an int64 index: the prange index is int64 when numba first types the loop and unsigned in the
        # parallel body, and each type would compile _fly (and what it calls) once more
        _fly(np.int64(i), own_P, own_V, int_P, int_V, trk_P, trk_V, period, latency, is_tracked, par, n_steps, dt, t_max,
             step, tol, avoidance, detection_range, look_ahead, plane, cylinder, vz_lim, az_lim, omega, method, mvp_look,
             track_tau, influence, F, I, K0, S0, PM, PP, PG, KF, S, full)
