"""Encounter simulator: the reference implementation of PNCAG in closed loop.

Each encounter is one ownship, its goal and one constant-velocity obstacle,
integrated with
fixed-step RK4 on the Cartesian point-mass model
(:mod:`pncag.core.dynamics`). At the start of every step the mode logic of
Table 1 and sec. 2.2 (:func:`pncag.core.guidance.next_mode`) decides the
mode, which is then held over the step; the command itself is evaluated at
every RK4 stage. When avoidance starts, the supervisor
(:func:`pncag.core.supervisor.start_episode`) latches the tangent (left or
right) and the navigation constant for the episode; with
:class:`~pncag.core.gains.PaperOptimalGain` it is computed from (33)-(34) at
that moment.

The minimum separation is found between samples, on the cubic Hermite path
through the end points of each step (:func:`~pncag.core.geometry.segment_min_distance`);
likewise the arrival at the goal. The integral of ``|a|`` and the travel of
theta are integrated with the RK4 weights.

:func:`simulate_encounters` runs several independent encounters side by side
in NumPy (one shared time loop, the encounters along the first axis; an
encounter that has finished is frozen). :func:`simulate_encounter` is the
same with one encounter; a batch gives exactly what a loop over single
calls gives.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from ..core.dynamics import pack_state, point_mass_derivative, rk4_step, unpack_state
from ..core.geometry import (
    avoidance_angle,
    avoidance_side,
    cross2,
    norm2,
    segment_min_distance,
)
from ..core.guidance import Mode, pncag_command
from ..core.navigation import navigation_command
from ..core.supervisor import start_episode, transition
from ..model import (
    Encounter,
    GuidanceConfig,
    NavigationConfig,
    SimulationConfig,
)

_AVOID = int(Mode.AVOIDANCE)

__all__ = ["EncounterSummary", "EncounterResult", "simulate_encounter", "simulate_encounters", "step_closest_approach"]


@dataclass(frozen=True)
class EncounterSummary:
    """Scalar results of one encounter, SI units.

    Attributes
    ----------
    min_separation, t_min_separation : float
        Minimum range [m] (between samples, see module docs) and its time [s].
    avoidance_time : float
        Total time in avoidance mode [s].
    max_accel : float
        Largest commanded ``|a|`` at the samples [m/s^2], in either mode.
    max_avoidance_accel : float
        The same, over avoidance mode only (0 if there was none).
    accel_integral : float
        ``integral |a| dt`` [m/s].
    max_cross_track : float
        Largest distance from the straight line start-goal [m].
    arrived : bool
    arrival_time : float or None
        When the ownship passed closest to its goal, within tolerance [s].
    final_speed : float
        Ownship speed at the end [m/s].
    nav_constant : float or None
        N of the first avoidance episode (None if there was none).
    weight : float or None
        K, when N came from the cost (19): (33)-(34) or the direct optimum.
    gain_fallbacks : int
        Avoidance episodes in which (33)-(34) had no root and the direct optimum was flown
        (:mod:`pncag.core.supervisor`).
    avoidance_entries, avoidance_exits : int
    theta_travel : float
        ``integral |theta_dot| dt`` over avoidance [rad]; the cost (19) of a
        constant N is ``(K + (1-K) N^2) theta_travel``.
    xi_0 : float or None
        Heading error ``theta - psi_rel`` at the first entry into avoidance.
    end_time : float
        Time of the last sample [s].
    """

    min_separation: float
    t_min_separation: float
    avoidance_time: float
    max_accel: float
    max_avoidance_accel: float
    accel_integral: float
    max_cross_track: float
    arrived: bool
    arrival_time: float | None
    final_speed: float
    nav_constant: float | None
    weight: float | None
    gain_fallbacks: int
    avoidance_entries: int
    avoidance_exits: int
    theta_travel: float
    xi_0: float | None
    end_time: float

    def to_dict(self) -> dict:
        """Plain-Python dictionary (JSON-ready)."""
        return asdict(self)


@dataclass(frozen=True)
class EncounterResult:
    """Time series and summary of one simulated encounter.

    Arrays have one row per sample, ``n = len(t)``.

    Attributes
    ----------
    t : ndarray, shape (n,)
    ownship_position, ownship_velocity, obstacle_position, obstacle_velocity : ndarray, shape (n, 2)
    mode : ndarray of int8, shape (n,)
        :class:`~pncag.core.guidance.Mode` used from each sample on.
    accel : ndarray, shape (n,)
        Signed commanded acceleration [m/s^2] (along the CCW normal of
        ``v_rel`` in avoidance, of ``v`` in navigation).
    theta : ndarray, shape (n,)
        Direction of the collision avoidance vector [rad] (the latched
        tangent in avoidance, the nearer one otherwise).
    psi_rel : ndarray, shape (n,)
    range : ndarray, shape (n,)
    summary : EncounterSummary
    """

    t: np.ndarray
    ownship_position: np.ndarray
    ownship_velocity: np.ndarray
    obstacle_position: np.ndarray
    obstacle_velocity: np.ndarray
    mode: np.ndarray
    accel: np.ndarray
    theta: np.ndarray
    psi_rel: np.ndarray
    range: np.ndarray
    summary: EncounterSummary
    encounter: Encounter
    guidance: GuidanceConfig = field(repr=False)

    def plot(self, title: str | None = None):
        """Five-panel figure in the manner of the paper's Figs. 5-7 (see :mod:`pncag.plots`)."""
        from ..plots import plot_encounter

        return plot_encounter(self, title=title)


def _as_sequence(value, n: int, kind: type, name: str) -> list:
    if isinstance(value, kind):
        return [value] * n
    items = list(value)
    if len(items) != n:
        raise ValueError(f"{name}: expected one {kind.__name__} or {n} of them, found {len(items)}")
    for i, item in enumerate(items):
        if not isinstance(item, kind):
            raise TypeError(f"{name}[{i}]: expected {kind.__name__}, found {type(item).__name__}")
    return items


def step_closest_approach(active, t, h, start, end, goal, goal_tolerance, min_sep, t_min, arrival):
    """The separation and arrival bookkeeping of one step, shared by the simulators.

    ``start`` and ``end`` are ``(p, v, p_T, v_T)`` at both ends of the step
    (shape (M, 2) each). The minimum separation and the closest approach to
    the goal are taken on the cubic Hermite path between them
    (:func:`~pncag.core.geometry.segment_min_distance`). Where ``active``, a
    smaller separation replaces ``min_sep`` with its time in ``t_min``, and
    the first pass within ``goal_tolerance`` of the goal sets ``arrival``.
    Returns the updated ``(min_sep, t_min, arrival)``.
    """
    p, v, p_T, v_T = start
    p1, v1, p_T1, v_T1 = end
    d, frac = segment_min_distance(p_T - p, v_T - v, p_T1 - p1, v_T1 - v1, h)
    better = active & (d < min_sep)
    min_sep = np.where(better, d, min_sep)
    t_min = np.where(better, t + frac * h, t_min)
    dg, frac_g = segment_min_distance(p - goal, v, p1 - goal, v1, h)
    arrival = np.where(active & np.isnan(arrival) & (dg <= goal_tolerance), t + frac_g * h, arrival)
    return min_sep, t_min, arrival


def simulate_encounter(
    encounter: Encounter,
    guidance: GuidanceConfig | None = None,
    navigation: NavigationConfig | None = None,
    simulation: SimulationConfig | None = None,
    *,
    stop_after_avoidance: bool = False,
) -> EncounterResult:
    """Simulate one encounter under PNCAG.

    Parameters
    ----------
    encounter : Encounter
        Initial states and goal.
    guidance, navigation, simulation : optional
        Defaults as in :mod:`pncag.model.options`.
    stop_after_avoidance : bool
        End the run when the first avoidance episode ends (used by the
        closed-loop gain optimiser).

    Returns
    -------
    EncounterResult
    """
    return simulate_encounters(
        [encounter], guidance, navigation, simulation, stop_after_avoidance=stop_after_avoidance
    )[0]


def simulate_encounters(
    encounters,
    guidance: GuidanceConfig | list[GuidanceConfig] | None = None,
    navigation: NavigationConfig | None = None,
    simulation: SimulationConfig | None = None,
    *,
    stop_after_avoidance: bool = False,
) -> list[EncounterResult]:
    """Simulate independent encounters side by side.

    Parameters
    ----------
    encounters : sequence of Encounter
    guidance : GuidanceConfig or sequence of GuidanceConfig, optional
        One for all encounters, or one each (``R_P``, N and the acceleration
        limit may differ between encounters).
    navigation, simulation : optional
        Shared by all encounters.
    stop_after_avoidance : bool
        End each run when its first avoidance episode ends.

    Returns
    -------
    list of EncounterResult
        ``simulate_encounters(es)[i]`` equals ``simulate_encounter(es[i])``.
    """
    encounters = [encounters] if isinstance(encounters, Encounter) else list(encounters)
    M = len(encounters)
    if M == 0:
        raise ValueError("encounters: expected at least one Encounter, found none")
    encounters = _as_sequence(encounters, M, Encounter, "encounters")
    guidances = _as_sequence(guidance or GuidanceConfig(), M, GuidanceConfig, "guidance")
    navigation = navigation or NavigationConfig()
    simulation = simulation or SimulationConfig()
    dt = simulation.dt

    R_P = np.array([g.safety_radius for g in guidances])
    a_lim = np.array([np.inf if g.accel_limit is None else g.accel_limit for g in guidances])
    gains = [g.gain for g in guidances]
    weight = np.array([getattr(g, "weight", np.nan) for g in gains])
    goal = np.array([e.goal for e in encounters])
    start = np.array([e.ownship_position for e in encounters])
    y = pack_state(
        start,
        np.array([e.ownship_velocity for e in encounters]),
        np.array([e.obstacle_position for e in encounters]),
        np.array([e.obstacle_velocity for e in encounters]),
    )

    mode = np.zeros(M, dtype=np.int8)
    side = -np.ones(M)
    N = np.full(M, np.nan)
    first_N = np.full(M, np.nan)
    xi_0 = np.full(M, np.nan)
    entries = np.zeros(M, dtype=int)
    fallbacks = np.zeros(M, dtype=int)
    exits = np.zeros(M, dtype=int)
    active = np.ones(M, dtype=bool)
    end_index = np.zeros(M, dtype=int)
    min_sep = np.full(M, np.inf)
    t_min = np.zeros(M)
    avoid_time = np.zeros(M)
    a_integral = np.zeros(M)
    theta_travel = np.zeros(M)
    arrival = np.full(M, np.nan)

    def command(y_s: np.ndarray, mode_s: np.ndarray):
        """Signed accel, accel vector and |theta_dot| for every encounter."""
        p, v, p_T, v_T = unpack_state(y_s)
        in_avoid = mode_s == _AVOID
        any_avoid = bool(in_avoid.any())
        if any_avoid:
            avoid = pncag_command(p_T - p, v - v_T, R_P, np.where(in_avoid, N, 2.0), side, dt, a_lim)
            if in_avoid.all():
                return avoid.accel, avoid.accel_vec, np.abs(avoid.theta_dot)
        a_nav, nav_vec = navigation_command(p, v, goal, navigation.law, navigation.gain, navigation.max_turn_rate,
                                            a_lim)
        if not any_avoid:
            return a_nav, nav_vec, np.zeros(M)
        a = np.where(in_avoid, avoid.accel, a_nav)
        a_vec = np.where(in_avoid[:, None], avoid.accel_vec, nav_vec)
        return a, a_vec, np.where(in_avoid, np.abs(avoid.theta_dot), 0.0)

    n_steps = int(math.ceil(simulation.t_max / dt - 1e-9))
    log_t, log_y, log_mode, log_a, log_theta = [], [], [], [], []
    t = 0.0
    for k in range(n_steps + 1):
        p, v, p_T, v_T = unpack_state(y)
        r = p_T - p
        v_rel = v - v_T
        new_mode, entering, leaving = transition(mode, r, v_rel, R_P, active)
        if entering.any():
            idx = np.flatnonzero(entering)
            ep = start_episode(r[idx], v_rel[idx], v_T[idx], R_P[idx], [gains[i] for i in idx])
            side[idx] = ep.side
            N[idx] = ep.nav_constant
            fallbacks[idx] += ep.fallback
            fresh = np.isnan(first_N[idx])
            first_N[idx[fresh]] = ep.nav_constant[fresh]
            xi_0[idx[fresh]] = ep.xi_0[fresh]
            entries += entering
        exits += leaving
        mode = new_mode

        a_sample, _, _ = command(y, mode)
        s_log = np.where(mode == _AVOID, side, avoidance_side(r, v_rel))
        theta_sample = avoidance_angle(r, R_P, s_log)
        log_t.append(t)
        log_y.append(y)
        log_mode.append(mode)
        log_a.append(a_sample)
        log_theta.append(theta_sample)
        end_index = np.where(active, k, end_index)

        done = (k == n_steps) | ~np.isnan(arrival)
        if stop_after_avoidance:
            done = done | (exits > 0)
        active = active & ~done
        if not active.any():
            break
        h = min(dt, simulation.t_max - t)

        def stage(y_s: np.ndarray, mode_s: np.ndarray = mode):
            a, a_vec, td = command(y_s, mode_s)
            return point_mass_derivative(y_s, a_vec), np.stack([np.abs(a), td])

        y_next, q = rk4_step(stage, y, h)
        y_next = np.where(active[:, None], y_next, y)
        a_integral += np.where(active, q[0], 0.0)
        theta_travel += np.where(active, q[1], 0.0)
        avoid_time += np.where(active & (mode == _AVOID), h, 0.0)
        p1, v1, p_T1, v_T1 = unpack_state(y_next)
        min_sep, t_min, arrival = step_closest_approach(
            active, t, h, (p, v, p_T, v_T), (p1, v1, p_T1, v_T1), goal, navigation.goal_tolerance,
            min_sep, t_min, arrival,
        )
        y = y_next
        t = t + h

    T = np.asarray(log_t)
    Y = np.stack(log_y, axis=1)  # (M, n, 8)
    MODE = np.stack(log_mode, axis=1)
    A = np.stack(log_a, axis=1)
    TH = np.stack(log_theta, axis=1)
    results = []
    for i in range(M):
        n = end_index[i] + 1
        pos, vel, pos_T, vel_T = (x.copy() for x in unpack_state(Y[i, :n]))
        course = goal[i] - start[i]
        course_len = float(norm2(course))
        offset = pos - start[i]
        cross_track = np.abs(cross2(course, offset)) / course_len if course_len > 0 else norm2(offset)
        v_rel = vel - vel_T
        arrived = not math.isnan(arrival[i])
        summary = EncounterSummary(
            min_separation=float(min_sep[i]),
            t_min_separation=float(t_min[i]),
            avoidance_time=float(avoid_time[i]),
            max_accel=float(np.max(np.abs(A[i, :n]))),
            max_avoidance_accel=float(np.max(np.abs(A[i, :n]) * (MODE[i, :n] == _AVOID))),
            accel_integral=float(a_integral[i]),
            max_cross_track=float(np.max(cross_track)),
            arrived=arrived,
            arrival_time=float(arrival[i]) if arrived else None,
            final_speed=float(norm2(vel[-1])),
            nav_constant=None if math.isnan(first_N[i]) else float(first_N[i]),
            weight=None if math.isnan(weight[i]) else float(weight[i]),
            gain_fallbacks=int(fallbacks[i]),
            avoidance_entries=int(entries[i]),
            avoidance_exits=int(exits[i]),
            theta_travel=float(theta_travel[i]),
            xi_0=None if math.isnan(xi_0[i]) else float(xi_0[i]),
            end_time=float(T[n - 1]),
        )
        results.append(
            EncounterResult(
                t=T[:n].copy(),
                ownship_position=pos,
                ownship_velocity=vel,
                obstacle_position=pos_T,
                obstacle_velocity=vel_T,
                mode=MODE[i, :n].copy(),
                accel=A[i, :n].copy(),
                theta=TH[i, :n].copy(),
                psi_rel=np.arctan2(v_rel[:, 1], v_rel[:, 0]),
                range=norm2(pos_T - pos),
                summary=summary,
                encounter=encounters[i],
                guidance=guidances[i],
            )
        )
    return results
