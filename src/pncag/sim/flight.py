"""Policy simulator: any avoidance method flying the shared point-mass aircraft.

:func:`simulate_policy` flies ``M`` encounters side by side under one
:class:`~pncag.policies.base.Policy`. The ownship is the point mass of
:mod:`pncag.core.dynamics` (``dp/dt = v``, ``dv/dt = a``), integrated with
fixed-step RK4; the intruders move as an
:class:`~pncag.model.intruders.IntruderModel` says (constant velocity, or a
recorded track). Each step:

1. the policy decides from the states at the start of the step;
2. where it is resolving, its command flies the ownship: an acceleration
   evaluated at every RK4 stage, or a velocity held over the step and
   tracked with ``a = (v_cmd - v) / tau`` (speed clipped to the band first);
   elsewhere the navigation law of :mod:`pncag.core.navigation` flies it
   to its goal;
3. every acceleration is saturated at the common limit, and at the edge of
   the speed band its along-track part is removed (:func:`speed_envelope`),
   whichever method commands it (:class:`~pncag.policies.base.AircraftLimits`).
   The navigation law only turns the velocity, so it is never affected;
   PNCAG's command, normal to ``v_rel`` rather than ``v``, changes the speed
   and can meet the envelope.

The metrics are those of the batch engine, computed the same way as the
reference simulator :func:`pncag.sim.encounter.simulate_encounters`: the
minimum separation and the arrival on the cubic Hermite path between
samples (:func:`~pncag.sim.encounter.step_closest_approach`), ``integral |a| dt``
with the RK4 weights, the largest ``|a|`` and cross-track distance at the
samples. With :class:`~pncag.policies.pncag_law.PNCAGPolicy` and
constant-velocity intruders it reproduces the reference simulator.

The wall time spent inside the policy (``decide`` and ``acceleration``) is
measured, so methods can be compared per decision.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..core.geometry import cross2, norm2
from ..core.navigation import navigation_command
from ..policies.base import AircraftLimits, CommandKind, Policy, PolicyContext, clip_norm, clip_speed
from ..model import NavigationConfig, SimulationConfig, check_vectors
from .encounter import step_closest_approach
from ..model.intruders import ConstantVelocityIntruders, IntruderModel

__all__ = ["FlightResult", "simulate_policy", "speed_envelope"]


def speed_envelope(v: np.ndarray, a: np.ndarray, v_min: np.ndarray, v_max: np.ndarray) -> np.ndarray:
    """Remove the along-track part of ``a`` that would take the speed out of ``[v_min, v_max]``.

    At or above ``v_max`` the aircraft cannot speed up, at or below ``v_min``
    it cannot slow down; turning is always possible.
    """
    speed = norm2(v)
    u = v / np.where(speed > 0.0, speed, 1.0)[:, None]
    a_t = a[:, 0] * u[:, 0] + a[:, 1] * u[:, 1]
    blocked = ((speed >= v_max) & (a_t > 0.0)) | ((speed <= v_min) & (a_t < 0.0))
    return a - np.where(blocked, a_t, 0.0)[:, None] * u


@dataclass(frozen=True)
class FlightResult:
    """Per-encounter metrics of one policy run (arrays of shape (M,)), SI units.

    ``arrival_time`` is NaN where the ownship did not arrive. ``decision_time_s``
    is the wall time spent inside the policy over the whole run and
    ``decisions`` the number of (encounter, step) decisions it made, so
    ``decision_time_s / decisions`` is the cost of one decision.
    ``trajectories`` holds, for the encounters asked for, the sample times
    ``t`` (n,) and the positions ``ownship`` and ``intruder`` (k, n, 2),
    NaN after an encounter ended.
    """

    policy: str
    min_separation: np.ndarray
    t_min_separation: np.ndarray
    avoidance_time: np.ndarray
    avoidance_entries: np.ndarray
    accel_integral: np.ndarray
    max_accel: np.ndarray
    max_cross_track: np.ndarray
    arrived: np.ndarray
    arrival_time: np.ndarray
    final_speed: np.ndarray
    steps: np.ndarray
    decisions: int
    decision_time_s: float
    trajectories: dict | None = None

    def __len__(self) -> int:
        return len(self.min_separation)

    @property
    def time_per_decision_s(self) -> float:
        return self.decision_time_s / self.decisions if self.decisions else math.nan


def simulate_policy(
    policy: Policy,
    ownship_position,
    ownship_velocity,
    goal,
    intruders: IntruderModel | tuple,
    *,
    safety_radius: float | np.ndarray = 1000.0,
    limits: AircraftLimits | None = None,
    navigation: NavigationConfig | None = None,
    simulation: SimulationConfig | None = None,
    record: np.ndarray | list[int] | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> FlightResult:
    """Fly ``M`` encounters under ``policy``.

    Parameters
    ----------
    policy : Policy
        It is reset at the start.
    ownship_position, ownship_velocity, goal : array_like, shape (M, 2)
        Initial ownship states [m, m/s] and goals [m]. Every speed must be > 0.
    intruders : IntruderModel or (positions, velocities)
        A pair of (M, 2) arrays means constant-velocity intruders.
    safety_radius : float or ndarray (M,)
        ``R_P`` [m].
    limits : AircraftLimits, optional
    navigation, simulation : optional
        As for the reference simulator (:mod:`pncag.model.options`).
    record : sequence of int, optional
        Encounters whose trajectories to keep.
    progress : callable, optional
        Called as ``progress(step, n_steps)`` every 50 steps.
    """
    p = check_vectors("ownship_position", ownship_position)
    M = len(p)
    if M == 0:
        raise ValueError("ownship_position: expected at least one encounter, found none")
    v = check_vectors("ownship_velocity", ownship_velocity, M)
    goal = check_vectors("goal", goal, M)
    if not isinstance(intruders, IntruderModel):
        intruders = ConstantVelocityIntruders(*intruders)
    if len(intruders) != M:
        raise ValueError(f"intruders: expected {M} intruders, one per ownship, found {len(intruders)}")
    speed0 = norm2(v)
    if np.any(speed0 <= 0.0):
        raise ValueError(f"ownship_velocity: expected speeds > 0, found 0 in row {int(np.argmin(speed0))}")
    R_P = np.broadcast_to(np.asarray(safety_radius, dtype=float), (M,)).copy()
    if not np.all(np.isfinite(R_P) & (R_P > 0)):
        raise ValueError(f"safety_radius: expected numbers > 0 m, found {R_P[~(np.isfinite(R_P) & (R_P > 0))][0]!r}")
    limits = limits or AircraftLimits()
    navigation = navigation or NavigationConfig()
    simulation = simulation or SimulationConfig()
    dt = simulation.dt
    a_max = limits.accel_limit
    tau = limits.tracking_time_constant
    ctx = PolicyContext(goal=goal, safety_radius=R_P, nominal_speed=speed0, limits=limits,
                        navigation=navigation, dt=dt)
    policy.reset(ctx)
    kind = policy.commands
    v_lo, v_hi = ctx.min_speed, ctx.max_speed
    rec = None if record is None else np.asarray(record, dtype=int)

    start = p.copy()
    course = goal - start
    course_len = norm2(course)
    active = np.ones(M, dtype=bool)
    resolving = np.zeros(M, dtype=bool)
    min_sep = np.full(M, np.inf)
    t_min = np.zeros(M)
    avoid_time = np.zeros(M)
    entries = np.zeros(M, dtype=int)
    a_integral = np.zeros(M)
    max_accel = np.zeros(M)
    max_cross = np.zeros(M)
    arrival = np.full(M, np.nan)
    steps = np.zeros(M, dtype=int)
    decisions = 0
    policy_time = 0.0
    log_t, log_p, log_pT = [], [], []

    def accel(ts: float, ps: np.ndarray, vs: np.ndarray, v_cmd, pT_s, vT_s) -> np.ndarray:
        nonlocal policy_time
        _, a_nav = navigation_command(ps, vs, goal, navigation.law, navigation.gain, navigation.max_turn_rate, a_max)
        if not np.all(np.isfinite(a_nav)):  # at zero speed: track the preferred velocity
            a_track = (ctx.preferred_velocity(ps) - vs) / tau
            a_nav = np.where(np.isfinite(a_nav), a_nav, a_track)
        if not resolving.any():
            return clip_norm(a_nav, a_max)
        if kind is CommandKind.ACCELERATION:
            t0 = time.perf_counter()
            a_res = policy.acceleration(ps, vs, pT_s, vT_s, a_nav)
            policy_time += time.perf_counter() - t0
        else:
            a_res = (v_cmd - vs) / tau
        return speed_envelope(vs, clip_norm(np.where(resolving[:, None], a_res, a_nav), a_max), v_lo, v_hi)

    n_steps = int(math.ceil(simulation.t_max / dt - 1e-9))
    t = 0.0
    pT, vT = intruders.state(t)
    for k in range(n_steps + 1):
        t0 = time.perf_counter()
        decision = policy.decide(t, p, v, pT, vT, active)
        policy_time += time.perf_counter() - t0
        decisions += int(active.sum())
        now = np.asarray(decision.resolving, dtype=bool) & active
        entries += now & ~resolving
        resolving = np.where(active, now, resolving)
        v_cmd = None
        if kind is CommandKind.VELOCITY:
            v_cmd = clip_speed(np.asarray(decision.velocity, dtype=float), ctx.min_speed, ctx.max_speed, v)

        offset = p - start
        cross = np.where(course_len > 0, np.abs(cross2(course, offset)) / np.where(course_len > 0, course_len, 1.0),
                         norm2(offset))
        max_cross = np.where(active, np.maximum(max_cross, cross), max_cross)
        if rec is not None:
            log_t.append(t)
            log_p.append(np.where(active[rec, None], p[rec], np.nan))
            log_pT.append(np.where(active[rec, None], pT[rec], np.nan))

        done = (k == n_steps) | ~np.isnan(arrival)
        active = active & ~done
        if not active.any():
            break
        h = min(dt, simulation.t_max - t)
        pT_mid, vT_mid = intruders.state(t + 0.5 * h)
        pT1, vT1 = intruders.state(t + h)
        # RK4 on (p, v) with dp/dt = v, dv/dt = a (35)-(38) in Cartesian form
        a1 = accel(t, p, v, v_cmd, pT, vT)
        p2, v2 = p + 0.5 * h * v, v + 0.5 * h * a1
        a2 = accel(t + 0.5 * h, p2, v2, v_cmd, pT_mid, vT_mid)
        p3, v3 = p + 0.5 * h * v2, v + 0.5 * h * a2
        a3 = accel(t + 0.5 * h, p3, v3, v_cmd, pT_mid, vT_mid)
        p4, v4 = p + h * v3, v + h * a3
        a4 = accel(t + h, p4, v4, v_cmd, pT1, vT1)
        w = h / 6.0
        p_next = p + w * (v + 2.0 * v2 + 2.0 * v3 + v4)
        v_next = v + w * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
        q = w * (norm2(a1) + 2.0 * norm2(a2) + 2.0 * norm2(a3) + norm2(a4))

        a_integral += np.where(active, q, 0.0)
        max_accel = np.where(active, np.maximum(max_accel, norm2(a1)), max_accel)
        avoid_time += np.where(active & resolving, h, 0.0)
        steps += active
        min_sep, t_min, arrival = step_closest_approach(
            active, t, h, (p, v, pT, vT), (p_next, v_next, pT1, vT1), goal, navigation.goal_tolerance,
            min_sep, t_min, arrival,
        )
        p = np.where(active[:, None], p_next, p)
        v = np.where(active[:, None], v_next, v)
        pT, vT = pT1, vT1
        t = t + h
        if progress is not None and k % 50 == 0:
            progress(k, n_steps)

    trajectories = None
    if rec is not None:
        trajectories = {"index": rec, "t": np.asarray(log_t), "ownship": np.stack(log_p, axis=1),
                        "intruder": np.stack(log_pT, axis=1)}
    return FlightResult(
        policy=policy.name,
        min_separation=min_sep,
        t_min_separation=t_min,
        avoidance_time=avoid_time,
        avoidance_entries=entries,
        accel_integral=a_integral,
        max_accel=max_accel,
        max_cross_track=max_cross,
        arrived=~np.isnan(arrival),
        arrival_time=arrival,
        final_speed=norm2(v),
        steps=steps,
        decisions=decisions,
        decision_time_s=policy_time,
        trajectories=trajectories,
    )
