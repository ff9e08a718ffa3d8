"""The compiled world of the learning environments: :class:`~pncag.envs.world.World`'s step and observation
as Numba kernels over ``M`` encounters of constant-velocity intruders (:func:`step_kernel`,
:func:`observe_kernel`), and :class:`CompiledWorld`, one or more encounters on them.

The kernels do the NumPy world's arithmetic in its order (the RK4 step of the held command, the limits at
each stage, the Hermite closest approaches, NMAC, loss of separation and DO-365 well clear, the observation
and its slots), so that they equal it to the rounding of a few operations; ``tests/envs/test_vector.py``
holds them to it over whole episodes.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from ..core.constants import NMAC_DISTANCE, NMAC_HEIGHT
from ..metrics import LOS_TOLERANCE
from ..sim.kernels3d import _entered, segment_min, well_clear
from ..model.intruders import ConstantVelocityIntruders
from ..policies.base import AircraftLimits

__all__ = ["CompiledWorld", "observe_kernel", "step_kernel"]


@nb.njit(cache=True, inline="always")
def _limit(v, a, out, a_max, v_lo, v_hi, envelope, vs_lim, va_lim):
    """``World.limit``: ``a`` (D,) saturated, in the speed band, within the vertical limits, into ``out``."""
    D = a.shape[0]
    n2 = 0.0
    for d in range(D):
        n2 += a[d] * a[d]
    n = math.sqrt(n2)
    scale = a_max / (n if n > 0.0 else 1.0) if n > a_max else 1.0
    for d in range(D):
        out[d] = a[d] * scale
    if envelope:
        s2 = 0.0
        for d in range(D):
            s2 += v[d] * v[d]
        speed = math.sqrt(s2)
        den = speed if speed > 0.0 else 1.0
        a_t = 0.0
        for d in range(D):
            a_t += out[d] * (v[d] / den)
        if (speed >= v_hi and a_t > 0.0) or (speed <= v_lo and a_t < 0.0):
            for d in range(D):
                out[d] = out[d] - a_t * (v[d] / den)
    if D == 3 and not (math.isinf(vs_lim) and math.isinf(va_lim)):
        az = min(max(out[2], -va_lim), va_lim)
        vz = v[2]
        if (vz >= vs_lim and az > 0.0) or (vz <= -vs_lim and az < 0.0):
            az = 0.0
        out[2] = az


@nb.njit(cache=True)
def _segment_min(x0, d0v, x1, d1v, h, D):
    """:func:`pncag.sim.kernels3d.segment_min` of the first ``D`` components of one path (z = 0 in the plane):
    ``(distance, fraction)``."""
    if D == 2:
        return segment_min(x0[0], x0[1], 0.0, d0v[0], d0v[1], 0.0, x1[0], x1[1], 0.0, d1v[0], d1v[1], 0.0, h)
    return segment_min(x0[0], x0[1], x0[2], d0v[0], d0v[1], d0v[2], x1[0], x1[1], x1[2], d1v[0], d1v[1], d1v[2], h)


@nb.njit(cache=True, parallel=True)
def step_kernel(p, v, goal, pT, vT, a_cmd, v_lo, v_hi, arrival, min_sep, t, h, run, a_max, envelope, vs_lim,
                va_lim, R_P, H_P, tol, out_arrived, out_nmac, out_los, out_wc, out_effort, out_gained, work):
    """One step of the encounters ``run`` (M,): :meth:`pncag.envs.world.World.step` on arrays, in place.

    ``p``, ``v``, ``goal``, ``a_cmd`` (M, D); ``pT``, ``vT`` (M, K, D) at constant velocity; ``arrival``
    (M,) NaN until the goal; ``min_sep`` (M, K); ``t`` (M,) [s]; ``H_P`` the cylinder's half-height (0: 2-D;
    < 0: a sphere of ``R_P``); ``work`` (M, 15, D) scratch space (no allocation in the loop).
    """
    M, D = p.shape
    K = pT.shape[1]
    w = h / 6.0
    for i in nb.prange(M):
        if not run[i]:
            continue
        a1, a2, a3, a4 = work[i, 0], work[i, 1], work[i, 2], work[i, 3]
        v2, v3, v4, p1, v1 = work[i, 4], work[i, 5], work[i, 6], work[i, 7], work[i, 8]
        _limit(v[i], a_cmd[i], a1, a_max, v_lo[i], v_hi[i], envelope, vs_lim, va_lim)
        for d in range(D):
            v2[d] = v[i, d] + 0.5 * h * a1[d]
        _limit(v2, a_cmd[i], a2, a_max, v_lo[i], v_hi[i], envelope, vs_lim, va_lim)
        for d in range(D):
            v3[d] = v[i, d] + 0.5 * h * a2[d]
        _limit(v3, a_cmd[i], a3, a_max, v_lo[i], v_hi[i], envelope, vs_lim, va_lim)
        for d in range(D):
            v4[d] = v[i, d] + h * a3[d]
        _limit(v4, a_cmd[i], a4, a_max, v_lo[i], v_hi[i], envelope, vs_lim, va_lim)
        n1 = 0.0
        n2 = 0.0
        n3 = 0.0
        n4 = 0.0
        for d in range(D):
            p1[d] = p[i, d] + w * (v[i, d] + 2.0 * v2[d] + 2.0 * v3[d] + v4[d])
            v1[d] = v[i, d] + w * (a1[d] + 2.0 * a2[d] + 2.0 * a3[d] + a4[d])
            n1 += a1[d] * a1[d]
            n2 += a2[d] * a2[d]
            n3 += a3[d] * a3[d]
            n4 += a4[d] * a4[d]
        out_effort[i] = w * (math.sqrt(n1) + 2.0 * math.sqrt(n2) + 2.0 * math.sqrt(n3) + math.sqrt(n4))
        # the goal on the step's Hermite path
        x0, x1 = work[i, 9], work[i, 10]
        g_before = 0.0
        g_after = 0.0
        for d in range(D):
            x0[d] = p[i, d] - goal[i, d]
            x1[d] = p1[d] - goal[i, d]
            g_before += (goal[i, d] - p[i, d]) ** 2
            g_after += (goal[i, d] - p1[d]) ** 2
        out_gained[i] = math.sqrt(g_before) - math.sqrt(g_after)
        dg, fg = _segment_min(x0, v[i], x1, v1, h, D)
        out_arrived[i] = False
        if math.isnan(arrival[i]) and dg <= tol:
            arrival[i] = t[i] + fg * h
            out_arrived[i] = True
        nmac = False
        los = False
        wc = False
        r0, r1, w0, w1 = work[i, 11], work[i, 12], work[i, 13], work[i, 14]
        for k in range(K):
            for d in range(D):
                tk1 = pT[i, k, d] + w * (vT[i, k, d] + 2.0 * vT[i, k, d] + 2.0 * vT[i, k, d] + vT[i, k, d])
                r0[d] = pT[i, k, d] - p[i, d]
                r1[d] = tk1 - p1[d]
                w0[d] = vT[i, k, d] - v[i, d]
                w1[d] = vT[i, k, d] - v1[d]
                pT[i, k, d] = tk1
            dmin, _ = _segment_min(r0, w0, r1, w1, h, D)
            if dmin < min_sep[i, k]:
                min_sep[i, k] = dmin
            if D == 2 or H_P < 0.0:
                if D == 2 and dmin < NMAC_DISTANCE:
                    nmac = True
                if dmin < R_P * (1.0 - LOS_TOLERANCE):
                    los = True
            if D == 3:
                dh, fh = _segment_min(r0, w0, r1, w1, h, 2)
                m0 = h * w0[2]
                m1 = h * w1[2]
                c2 = 3.0 * (r1[2] - r0[2]) - 2.0 * m0 - m1
                c3 = 2.0 * (r0[2] - r1[2]) + m0 + m1
                dz = r0[2] + fh * (m0 + fh * (c2 + fh * c3))
                he = math.sqrt(r1[0] * r1[0] + r1[1] * r1[1])
                if _entered(dh, dz, NMAC_DISTANCE, NMAC_HEIGHT) or _entered(he, r1[2], NMAC_DISTANCE, NMAC_HEIGHT):
                    nmac = True
                if H_P > 0.0 and (_entered(dh, dz, R_P, H_P) or _entered(he, r1[2], R_P, H_P)):
                    los = True
            # DO-365 well clear at the step's end: r = intruder - ownship, v_rel = ownship - intruder
            if well_clear(r1[0], r1[1], r1[2] if D == 3 else 0.0, -w1[0], -w1[1], -w1[2] if D == 3 else 0.0):
                wc = True
        out_nmac[i] = nmac
        out_los[i] = los
        out_wc[i] = wc
        for d in range(D):
            p[i, d] = p1[d]
            v[i, d] = v1[d]
        t[i] = t[i] + h


@nb.njit(cache=True, parallel=True)
def observe_kernel(p, v, goal, pT, vT, slots, by_range, out, rng_work, order_work):
    """:func:`pncag.policies.observation.observe` of constant-velocity intruders (all present), in place;
    ``by_range``: nearest first, else in the intruders' order; ``rng_work`` (M, K) and ``order_work`` (M, K)
    of int64, scratch space."""
    M, D = p.shape
    K = pT.shape[1]
    for i in nb.prange(M):
        rng = rng_work[i]
        order = order_work[i]
        for d in range(D):
            out[i, d] = p[i, d]
            out[i, D + d] = v[i, d]
            out[i, 2 * D + d] = goal[i, d] - p[i, d]
        for k in range(K):
            s = 0.0
            for d in range(D):
                x = pT[i, k, d] - p[i, d]
                s += x * x
            rng[k] = s
            # insertion, stable: after every earlier slot of the same range
            j = k
            while j > 0 and rng[order[j - 1]] > s:
                order[j] = order[j - 1]
                j -= 1
            order[j] = k
        if not by_range:  # the nearest slots, by index
            n = min(slots, K)
            for a in range(1, n):
                x = order[a]
                b = a
                while b > 0 and order[b - 1] > x:
                    order[b] = order[b - 1]
                    b -= 1
                order[b] = x
        base = 3 * D
        for j in range(slots):
            at = base + j * (2 * D + 1)
            if j < K:
                k = order[j]
                for d in range(D):
                    out[i, at + d] = pT[i, k, d] - p[i, d]
                    out[i, at + D + d] = vT[i, k, d] - v[i, d]
                out[i, at + 2 * D] = 1.0
            else:
                for d in range(2 * D + 1):
                    out[i, at + d] = 0.0


class CompiledWorld:
    """:class:`~pncag.envs.world.World` on the kernels, for constant-velocity intruders seen perfectly: the
    same constructor's arguments (``perceived`` None), attributes and methods."""

    def __init__(self, p, v, goal, intruders: ConstantVelocityIntruders, perceived, limits: AircraftLimits,
                 safety_radius: float, half_height: float | None, goal_tolerance: float, slots: int,
                 order: str = "identity") -> None:
        if perceived is not None or not isinstance(intruders, ConstantVelocityIntruders):
            raise TypeError("CompiledWorld: constant-velocity intruders with perfect surveillance only")
        self.p, self.v, self.goal = (np.array(x, dtype=float) for x in (p, v, goal))
        pT, vT = intruders.state(0.0)
        self.pT, self.vT = (np.array(x if x.ndim == 3 else x[:, None], dtype=float) for x in (pT, vT))
        M, D = self.p.shape
        K = self.pT.shape[1]
        self.limits, self.R_P = limits, float(safety_radius)
        self.H = 0.0 if D == 2 else (-1.0 if half_height is None else float(half_height))
        self.goal_tolerance, self.slots, self.by_range = float(goal_tolerance), slots, order == "range"
        self.speed0 = np.sqrt(np.sum(self.v * self.v, axis=1))
        self.v_lo, self.v_hi = limits.min_speed_ratio * self.speed0, limits.max_speed_ratio * self.speed0
        self.envelope = limits.min_speed_ratio > 0.0 or math.isfinite(limits.max_speed_ratio)
        self.a_max = float(limits.accel_limit)
        self.arrival, self.min_sep = np.full(M, np.nan), np.full((M, K), np.inf)
        self._t, self._run = np.zeros(M), np.ones(M, dtype=bool)
        self._out = [np.zeros(M, bool) for _ in range(4)] + [np.zeros(M), np.zeros(M)]
        self._work = np.empty((M, 15, D))
        self._rng_work, self._order_work = np.empty((M, K)), np.empty((M, K), dtype=np.int64)
        self._obs = np.zeros((M, 3 * D + slots * (2 * D + 1)))

    @property
    def t(self) -> float:
        return float(self._t[0])

    @property
    def intruder_state(self) -> tuple[np.ndarray, np.ndarray]:
        return self.pT, self.vT

    def observation(self) -> np.ndarray:
        observe_kernel(self.p, self.v, self.goal, self.pT, self.vT, self.slots, self.by_range, self._obs,
                       self._rng_work, self._order_work)
        return self._obs.copy()

    def step(self, a_cmd: np.ndarray, h: float) -> dict:
        lim = self.limits
        arrived, nmac, los, wc, effort, gained = self._out
        step_kernel(self.p, self.v, self.goal, self.pT, self.vT, np.ascontiguousarray(a_cmd, dtype=float), self.v_lo,
                    self.v_hi, self.arrival, self.min_sep, self._t, h, self._run, self.a_max, self.envelope,
                    lim.vertical_speed_limit, lim.vertical_accel_limit, self.R_P, self.H, self.goal_tolerance,
                    arrived, nmac, los, wc, effort, gained, self._work)
        return dict(arrived=arrived.copy(), nmac=nmac.copy(), los=los.copy(), well_clear=wc.copy(),
                    effort=effort.copy(), gained=gained.copy())
