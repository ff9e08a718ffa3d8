"""The NumPy closed loop: any avoidance method flying the shared point-mass aircraft.

:func:`simulate` flies ``M`` encounters side by side under one :class:`~pncag.policies.base.Policy`.
This is the one NumPy closed loop of the library: PNCAG is one policy in it
(:class:`~pncag.policies.pncag_law.PNCAGPolicy`, which :func:`pncag.sim.encounter.simulate_encounters`
builds from a :class:`~pncag.model.GuidanceConfig`), and it is the reference the compiled engine
(:mod:`pncag.sim.batch`) is tested against.

The ownship is the point mass of :mod:`pncag.core.dynamics` (``dp/dt = v``, ``dv/dt = a``), integrated
with fixed-step RK4; the intruders move as an :class:`~pncag.model.IntruderModel` says (constant
velocity, integrated in the RK4 state as (35)-(38) do; or a recorded track, followed exactly). Each step:

1. the policy decides from the states at the start of the step (for PNCAG, the supervisor of Table 1:
   :mod:`pncag.core.supervisor`);
2. where it is resolving, its command flies the ownship: an acceleration evaluated at every RK4 stage
   (with ``SimulationConfig.command_hold``, at the first and held over the step), or a velocity held
   over the step and tracked with ``a = (v_cmd - v) / tau`` (speed clipped to the band
   first); elsewhere the navigation law of :mod:`pncag.core.navigation` flies it to its goal;
3. every acceleration is saturated at the aircraft's limit, and at the edge of the speed band its
   along-track part is removed (:func:`speed_envelope`), whichever method commands it
   (:class:`~pncag.policies.base.AircraftLimits`; the default, ``AircraftLimits.none()``, is the paper's
   aircraft with neither).

Metrics: the minimum separation and the arrival on the cubic Hermite path between samples
(:func:`step_closest_approach`); ``integral |a| dt`` (and, for PNCAG, the travel of theta) with the RK4
weights; the largest ``|a|``, the cross-track distance and DO-365 well clear at the samples
(:mod:`pncag.metrics`). The wall time spent inside the policy is measured, so methods can be compared per
decision.
"""

from __future__ import annotations

import math
import time
from typing import Callable

import numpy as np

from ..core.errors import InputError
from ..core.geometry import cross2, dot, norm, segment_min_distance
from ..core.guidance3d import cross3, norm3
from ..core.navigation import navigation_command, track_command
from ..metrics import (NMAC_DISTANCE, NMAC_HEIGHT, cylinder_entered, loss_of_separation, near_mid_air_collision,
                       well_clear_violation)
from ..model import GuidanceConfig, NavigationConfig, SimulationConfig, check_per_encounter, check_vectors
from ..model.options import PAPER
from ..model.intruders import ConstantVelocityIntruders, IntruderModel, OtherAircraft, SampledTrajectories
from ..policies.base import AircraftLimits, CommandKind, Policy, PolicyContext, clip_norm, clip_speed, vertical_limits
from .result import SimulationResult, Trajectories

__all__ = ["LOOP_PER_ENCOUNTER", "simulate", "speed_envelope", "step_closest_approach"]

#: The options of ``guidance`` that may differ from one encounter to the next on the loop (the volume; the
#: policy holds its own gain)
LOOP_PER_ENCOUNTER = ("safety_radius", "half_height")

def speed_envelope(v: np.ndarray, a: np.ndarray, v_min: np.ndarray, v_max: np.ndarray) -> np.ndarray:
    """Remove the along-track part of ``a`` that would take the speed out of ``[v_min, v_max]``.

    At or above ``v_max`` the aircraft cannot speed up, at or below ``v_min``
    it cannot slow down; turning is always possible.
    """
    speed = norm(v)
    u = v / np.where(speed > 0.0, speed, 1.0)[:, None]
    a_t = dot(a, u)
    blocked = ((speed >= v_max) & (a_t > 0.0)) | ((speed <= v_min) & (a_t < 0.0))
    return a - np.where(blocked, a_t, 0.0)[:, None] * u


def step_closest_approach(active, t, h, start, end, goal, goal_tolerance, min_sep, t_min, arrival, present=None):
    """The separation and arrival bookkeeping of one step.

    ``start`` and ``end`` are ``(p, v, p_T, v_T)`` at both ends of the step: the ownships' (M, D) and the
    intruders' (M, D), or (M, K, D) for ``K`` intruders each, with ``min_sep`` and ``t_min`` then (M, K)
    per pair and ``present`` (M, K) the pairs flying the step. The minimum separation and the closest
    approach to the goal are taken on the cubic Hermite path between them
    (:func:`~pncag.core.geometry.segment_min_distance`). Where ``active``, a smaller separation replaces
    ``min_sep`` with its time in ``t_min``, and the first pass within ``goal_tolerance`` of the goal sets
    ``arrival`` (M,). Returns the updated ``(min_sep, t_min, arrival)``.
    """
    p, v, p_T, v_T = start
    p1, v1, p_T1, v_T1 = end
    on = active
    if p_T.ndim == 3:
        on = active[:, None] if present is None else active[:, None] & present
        p, v, p1, v1 = (x[:, None] for x in (p, v, p1, v1))
    d, frac = segment_min_distance(p_T - p, v_T - v, p_T1 - p1, v_T1 - v1, h)
    better = on & (d < min_sep)
    min_sep = np.where(better, d, min_sep)
    t_min = np.where(better, t + frac * h, t_min)
    if p_T.ndim == 3:
        p, v, p1, v1 = (x[:, 0] for x in (p, v, p1, v1))
    dg, frac_g = segment_min_distance(p - goal, v, p1 - goal, v1, h)
    arrival = np.where(active & np.isnan(arrival) & (dg <= goal_tolerance), t + frac_g * h, arrival)
    return min_sep, t_min, arrival


def _signed(a_vec: np.ndarray, along: np.ndarray) -> np.ndarray:
    """Component of ``a_vec`` along the counter-clockwise normal of ``along`` (both (M, 2)); in 3-D the size
    of its component normal to ``along``."""
    n = norm(along)
    c = cross2(along, a_vec) if along.shape[1] == 2 else norm3(cross3(along, a_vec))
    return c / np.where(n > 0.0, n, 1.0)


def _hermite(x0, m0, x1, m1, s):
    """The cubic Hermite interpolant of one step at fractions ``s`` (M,), with ``m = h dx/dt``."""
    sv = np.asarray(s)[..., None]
    c2 = 3.0 * (x1 - x0) - 2.0 * m0 - m1
    c3 = 2.0 * (x0 - x1) + m0 + m1
    return x0 + sv * (m0 + sv * (c2 + sv * c3))


def _volume_and_limits(guidance, per_encounter, limits, M: int, D: int):
    """``(R_P, H_P, limits)`` of a run: the protection volume, (M,) arrays (``H_P`` None for the sphere), and
    the aircraft, from the guidance options and ``per_encounter`` (see :func:`simulate`)."""
    g = PAPER if guidance is None else guidance
    if not isinstance(g, GuidanceConfig):
        raise InputError(f"guidance: expected a pncag.model.GuidanceConfig, found {type(g).__name__}")
    per = dict(per_encounter or {})
    unknown = sorted(set(per) - set(LOOP_PER_ENCOUNTER))
    if unknown:
        raise InputError(f"per_encounter: expected arrays of {', '.join(LOOP_PER_ENCOUNTER)} on the loop (the "
                         f"policy holds the rest), found {unknown}")
    R_P = check_per_encounter("safety_radius", per.get("safety_radius", g.safety_radius), M,
                              lambda a: np.isfinite(a) & (a > 0), "a safety radius > 0 m")
    H_P = None
    half_height = per.get("half_height", g.half_height)
    if half_height is not None:
        if D != 3:
            raise InputError("half_height: expected none in a 2-D scene (a protection cylinder is 3-D), found one")
        H_P = check_per_encounter("half_height", half_height, M, lambda a: np.isfinite(a) & (a > 0),
                                  "a half-height > 0 m")
    own = (g.accel_limit is not None or math.isfinite(g.vertical_speed_limit)
           or math.isfinite(g.vertical_accel_limit))
    if limits is None:
        limits = AircraftLimits.none(math.inf if g.accel_limit is None else g.accel_limit,
                                     g.vertical_speed_limit, g.vertical_accel_limit)
    elif not isinstance(limits, AircraftLimits):
        raise InputError(f"limits: expected a pncag.policies.AircraftLimits, found {type(limits).__name__}")
    elif own:
        raise InputError("limits: expected the aircraft's limits in one place, found them both in guidance "
                         "(accel_limit, vertical_speed_limit, vertical_accel_limit) and in limits")
    return R_P, H_P, limits


def simulate(
    policy: Policy,
    ownship_position,
    ownship_velocity,
    goal,
    intruders: IntruderModel | tuple,
    guidance: GuidanceConfig | None = None,
    *,
    per_encounter=None,
    limits: AircraftLimits | None = None,
    navigation: NavigationConfig | None = None,
    simulation: SimulationConfig | None = None,
    record=None,
    progress: Callable[[int, int], None] | None = None,
    reference: SampledTrajectories | None = None,
    perceived: IntruderModel | None = None,
) -> SimulationResult:
    """Fly ``M`` encounters under ``policy``.

    Parameters
    ----------
    policy : Policy
        It is reset at the start.
    ownship_position, ownship_velocity, goal : array_like, shape (M, 2) or (M, 3)
        Initial ownship states [m, m/s] and goals [m]; in 3-D, z is up. Every speed must be > 0.
    intruders : IntruderModel or (positions, velocities)
        A pair of (M, 2) or (M, 3) arrays means constant-velocity intruders; a pair of (M, K, 2) or
        (M, K, 3) arrays, ``K`` of them per ownship (an all-NaN position marks an absent one);
        :class:`~pncag.model.intruders.OtherAircraft`, a scene whose aircraft are each other's intruders
        (its unequipped aircraft only navigate, and are non-cooperative intruders for the rest).
        With several intruders the policy must have a multi-intruder form (``Policy.multi``): it then sees
        arrays of shape (M, K, D), and the result carries the per-pair fields.
    guidance : GuidanceConfig, optional
        The guidance options (:class:`~pncag.model.options.GuidanceConfig`, default :data:`~pncag.model.PAPER`),
        as the compiled engines take them. The loop reads the protection volume from it, which the policy
        steers around (through :class:`~pncag.policies.base.PolicyContext`) and the metrics score:
        ``safety_radius`` ``R_P`` [m], the circle (2-D) or the cylinder's horizontal radius (3-D), and in 3-D
        ``half_height`` ``H_P`` [m] (None: a sphere of radius ``R_P``, the paper's circle in every plane,
        scored as the cylinder of ``R_P`` and ``H_P = R_P``). Its limits (``accel_limit``,
        ``vertical_speed_limit``, ``vertical_accel_limit``) are the aircraft's when ``limits`` is not given.
        The policy's own options (gain, margin, gate, plane) are the policy's: the registry builds it from
        the same object (:meth:`pncag.policies.registry.MethodSpec.policy`).
    per_encounter : mapping, optional
        (M,) arrays of ``safety_radius`` or ``half_height``, one value per encounter, in place of those of
        ``guidance`` (as ``per_encounter`` of :func:`pncag.sim.batch.simulate_batch`).
    limits : AircraftLimits, optional
        The aircraft: its acceleration, vertical limits, speed envelope and velocity tracker. Default
        :meth:`AircraftLimits.none` with the limits of ``guidance`` (the paper's aircraft when it has none).
        Given, ``guidance`` must not hold limits as well (one place for each option).
    navigation, simulation : optional
        Defaults as in :mod:`pncag.model.options`. With ``simulation.stop_after_avoidance`` each encounter
        ends when its first avoidance episode ends (the closed-loop gain optimiser's runs).
    record : True or sequence of int, optional
        Encounters whose trajectories to keep (True for all).
    progress : callable, optional
        Called as ``progress(step, n_steps)`` every 50 steps.
    reference : SampledTrajectories, optional
        The ownship's own trajectory (an encounter model's). Out of avoidance the ownship follows it
        (:func:`~pncag.core.navigation.track_command`) instead of flying to ``goal``, and it is the
        policies' preferred velocity. The ownship should start on it (``reference.state(0)``). There is no
        arrival then: every run lasts ``t_max``.
    perceived : IntruderModel, optional
        What the policy sees of the intruders (a tracker's estimates, :class:`~pncag.model.TrackedIntruders`);
        default: ``intruders`` themselves, perfect surveillance. The metrics always use ``intruders``.

    Returns
    -------
    SimulationResult
        ``simulate(...)`` on a batch equals a loop of single calls, row by row.
    """
    p = check_vectors("ownship_position", ownship_position, dims=(2, 3))
    M, D = p.shape
    if M == 0:
        raise InputError("ownship_position: expected at least one encounter, found none")
    v = check_vectors("ownship_velocity", ownship_velocity, M, dims=(D,))
    goal = check_vectors("goal", goal, M, dims=(D,))
    if D not in policy.dimensions:
        raise InputError(f"{policy.name}: expected a scene in {' or '.join(f'{d}-D' for d in policy.dimensions)} "
                         f"(the method has no {D}-D form), found a {D}-D one")
    if not isinstance(intruders, IntruderModel):
        intruders = ConstantVelocityIntruders(*intruders)
    if len(intruders) != M:
        raise InputError(f"intruders: expected {M} intruders, one per ownship, found {len(intruders)}")
    scene = intruders if isinstance(intruders, OtherAircraft) else None
    multi = scene is not None or (isinstance(intruders, ConstantVelocityIntruders) and intruders.position.ndim == 3)
    if multi and not policy.multi:
        raise InputError(f"{policy.name}: expected one intruder per ownship (the method has no multi-intruder "
                         f"form), found several")
    if scene is not None and perceived is not None:
        raise InputError("perceived: expected none in a scene of aircraft (each sees the others as they are), "
                         "found a model")
    fly = scene.equipped if scene is not None else np.ones(M, dtype=bool)
    speed0 = norm(v)
    if np.any(speed0 <= 0.0):
        raise InputError(f"ownship_velocity: expected speeds > 0, found 0 in row {int(np.argmin(speed0))}")
    R_P, H_P, limits = _volume_and_limits(guidance, per_encounter, limits, M, D)
    a_lim = np.asarray(limits.accel_limit, dtype=float)
    if a_lim.ndim == 1 and a_lim.size != M:
        raise InputError(f"limits.accel_limit: expected one number or {M}, found {a_lim.size}")
    a_max = np.broadcast_to(a_lim, (M,)).copy()
    navigation = navigation or NavigationConfig()
    simulation = simulation or SimulationConfig()
    dt = simulation.dt
    tau = limits.tracking_time_constant
    for name, model in (("reference", reference), ("perceived", perceived)):
        if model is not None and len(model) != M:
            raise InputError(f"{name}: expected {M} trajectories, one per ownship, found {len(model)}")
    ctx = PolicyContext(goal=goal, safety_radius=R_P, nominal_speed=speed0, limits=limits, navigation=navigation,
                        dt=dt, half_height=H_P, reference=reference)
    policy.reset(ctx)
    kind = policy.commands
    v_lo, v_hi = ctx.min_speed, ctx.max_speed
    envelope = limits.min_speed_ratio > 0.0 or math.isfinite(limits.max_speed_ratio)
    rec = np.arange(M) if record is True else (None if record is None else np.asarray(record, dtype=int))

    def expand(x):
        """Intruder arrays with the intruder axis: (M, K, D)."""
        return x if x.ndim == 3 else x[:, None, :]

    def view(x):
        """What the policy sees: (M, K, D) for a multi-intruder policy run, (M, D) with one intruder."""
        return x if multi else x[:, 0]

    start = p.copy()
    course = goal - start
    course_len = norm(course)
    if D == 3:  # the metrics' volumes: protection (the cylinder R_P, H_P, or the sphere R_P) and NMAC
        H_metric = R_P if H_P is None else H_P
        min_h = z_at_min = cyl_los = cyl_nmac = None
    active = np.ones(M, dtype=bool)
    resolving = np.zeros(M, dtype=bool)
    # per (ownship, intruder) pair; the ownship's metrics are over its intruders at the end
    pair_min = None
    pair_t = None
    avoid_time = np.zeros(M)
    entries = np.zeros(M, dtype=int)
    exits = np.zeros(M, dtype=int)
    a_integral = np.zeros(M)
    theta_travel = np.zeros(M)
    max_accel = np.zeros(M)
    max_avoid_accel = np.zeros(M)
    max_cross = np.zeros(M)
    well_clear = np.zeros(M, dtype=bool)
    well_clear_time = np.full(M, np.nan)  # its first sample
    arrival = np.full(M, np.nan)
    steps = np.zeros(M, dtype=int)
    end_time = np.zeros(M)
    decisions = 0
    policy_time = 0.0
    log_t, log_y, log_mode, log_a, log_o = [], [], [], [], []

    def accel(ps: np.ndarray, vs: np.ndarray, v_cmd, pT_s, vT_s, ref_s=None, held=None):
        """The acceleration flown at one stage (M, 2), the policy's integrated rate (M,) or None, and the
        command before the aircraft's limits; with ``held`` (the first stage's ``(rate, command)``,
        ``simulation.command_hold``) that command, limited at this stage."""
        if held is not None:
            return limit(vs, held[1]), held[0], held[1]
        nonlocal policy_time
        if ref_s is None:
            _, a_nav = navigation_command(ps, vs, goal, navigation.law, navigation.gain, navigation.max_turn_rate,
                                          a_max)
        else:
            a_nav = track_command(ps, vs, *ref_s)
        if not np.all(np.isfinite(a_nav)):  # at zero speed: track the preferred velocity
            a_track = (ctx.preferred_velocity(ps) - vs) / tau  # not reached with a reference
            a_nav = np.where(np.isfinite(a_nav), a_nav, a_track)
        if not resolving.any():
            return limit(vs, a_nav), None, a_nav
        rate = None
        if kind is CommandKind.ACCELERATION:
            t0 = time.perf_counter()
            a_res, rate = policy.command(ps, vs, view(pT_s), view(vT_s), a_nav)
            policy_time += time.perf_counter() - t0
        else:
            a_res = (v_cmd - vs) / tau
        bad = resolving & fly & ~np.all(np.isfinite(a_res), axis=1)
        if bad.any():  # a policy's bug (a user's method): said, not flown as NaN
            i = int(np.flatnonzero(bad)[0])
            raise InputError(f"{type(policy).__name__}: expected a finite command, found {a_res[i].tolist()} for "
                             f"encounter {i} at t = {t:g} s")
        raw = np.where((resolving & fly)[:, None], a_res, a_nav)
        return limit(vs, raw), rate, raw

    def limit(vs: np.ndarray, raw: np.ndarray) -> np.ndarray:
        """A command ``raw`` as the aircraft flies it at a stage of velocity ``vs``: saturated, within the
        speed band and the vertical limits, whoever commands it (the navigation law too: in 3-D its climb
        has an along-track part)."""
        a = clip_norm(raw, a_max)
        a = speed_envelope(vs, a, v_lo, v_hi) if envelope else a
        return vertical_limits(vs, a, limits)

    n_steps = int(math.ceil(simulation.t_max / dt - 1e-9))
    # with a trajectory of its own the ownship has no goal to arrive at: every run lasts t_max
    goal_tolerance = -math.inf if reference is not None else navigation.goal_tolerance
    t = 0.0
    if scene is not None:
        pT, vT = scene.gather(p, v, active)
    else:
        pT_raw, vT_raw = intruders.state(t)
        pT, vT = expand(pT_raw), expand(vT_raw)
    K = pT.shape[1]
    pair_min = np.full((M, K), np.inf)
    pair_t = np.zeros((M, K))
    if D == 3:
        min_h = np.full((M, K), np.inf)
        z_at_min = np.zeros((M, K))
        cyl_los = np.zeros((M, K), dtype=bool)
        cyl_nmac = np.zeros((M, K), dtype=bool)
    for k in range(n_steps + 1):
        if perceived is None:
            pS, vS = pT, vT
        else:
            pS_raw, vS_raw = perceived.state(t)
            pS, vS = expand(pS_raw), expand(vS_raw)
        ref0 = None if reference is None else reference.kinematics(t)
        t0 = time.perf_counter()
        decision = policy.decide(t, p, v, view(pS), view(vS), active)
        policy_time += time.perf_counter() - t0
        decisions += int(active.sum())
        # with no intruder present (one yet to appear: AppearingIntruders) there is nothing to resolve
        present = np.any(np.isfinite(pS[..., 0]), axis=1)
        now = np.asarray(decision.resolving, dtype=bool) & active & fly & present
        entries += now & ~resolving
        exits += active & resolving & ~now
        resolving = np.where(active, now, resolving)
        v_cmd = None
        if kind is CommandKind.VELOCITY:
            v_cmd = clip_speed(np.asarray(decision.velocity, dtype=float), ctx.min_speed, ctx.max_speed, v)

        # the sample: the command at the start of the step is also the first RK4 stage
        a1, rate1, raw1 = accel(p, v, v_cmd, pS, vS, ref0)
        held = (rate1, raw1) if simulation.command_hold else None
        a_sample = np.where(resolving, _signed(a1, v - vS[:, 0]), _signed(a1, v)) if K == 1 else _signed(a1, v)
        offset = p - start
        off_line = np.abs(cross2(course, offset)) if D == 2 else norm3(cross3(course, offset))
        cross = np.where(course_len > 0, off_line / np.where(course_len > 0, course_len, 1.0), norm(offset))
        mag = norm(a1)
        max_cross = np.where(active, np.maximum(max_cross, cross), max_cross)
        max_accel = np.where(active, np.maximum(max_accel, mag), max_accel)
        max_avoid_accel = np.where(active & resolving, np.maximum(max_avoid_accel, mag), max_avoid_accel)
        violated = active & np.any(well_clear_violation(pT - p[:, None], v[:, None] - vT), axis=1)
        well_clear_time = np.where(violated & ~well_clear, t, well_clear_time)
        well_clear |= violated
        end_time = np.where(active, t, end_time)
        if rec is not None:
            live = active[rec]
            log_t.append(t)
            log_y.append(np.where(live[:, None], np.concatenate([p[rec], v[rec], pT[rec, 0], vT[rec, 0]], axis=1),
                                  np.nan))
            if multi:
                log_o.append(np.where(live[:, None, None], np.concatenate([pT[rec], vT[rec]], axis=2), np.nan))
            log_mode.append(np.where(live, resolving[rec], 0).astype(np.int8))
            log_a.append(np.where(live, a_sample[rec], np.nan))

        done = (k == n_steps) | ~np.isnan(arrival)
        if simulation.stop_after_avoidance:
            done = done | (exits > 0)
        active = active & ~done
        if not active.any():
            break
        h = min(dt, simulation.t_max - t)
        if scene is None:
            stages, end = intruders.step(pT_raw, vT_raw, t, h)
            if perceived is not None:
                stages = perceived.step(pS_raw, vS_raw, t, h)[0]
            stages = [(expand(a), expand(b)) for a, b in stages]
            (pT_raw, vT_raw) = end
            pT1, vT1 = expand(pT_raw), expand(vT_raw)
        refs = (None,) * 3
        if reference is not None:
            mid_ref = reference.kinematics(t + 0.5 * h)
            refs = (mid_ref, mid_ref, reference.kinematics(t + h, within=t + 0.5 * h))
        # RK4 on (p, v) with dp/dt = v, dv/dt = a: (35)-(38) in Cartesian form
        # in a scene the intruders' stages are the other aircraft's, gathered as each stage is computed
        stage = (lambda i, ps, vs: stages[i]) if scene is None else (lambda i, ps, vs: scene.gather(ps, vs, active))
        p2, v2 = p + 0.5 * h * v, v + 0.5 * h * a1
        a2, rate2, _ = accel(p2, v2, v_cmd, *stage(1, p2, v2), refs[0], held)
        p3, v3 = p + 0.5 * h * v2, v + 0.5 * h * a2
        a3, rate3, _ = accel(p3, v3, v_cmd, *stage(2, p3, v3), refs[1], held)
        p4, v4 = p + h * v3, v + h * a3
        a4, rate4, _ = accel(p4, v4, v_cmd, *stage(3, p4, v4), refs[2], held)
        w = h / 6.0
        p_next = p + w * (v + 2.0 * v2 + 2.0 * v3 + v4)
        v_next = v + w * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
        if scene is not None:
            pT1, vT1 = scene.gather(p_next, v_next, active)
        a_integral += np.where(active, w * (norm(a1) + 2.0 * norm(a2) + 2.0 * norm(a3) + norm(a4)), 0.0)
        if rate1 is not None:
            theta_travel += np.where(active, w * (rate1 + 2.0 * rate2 + 2.0 * rate3 + rate4), 0.0)
        avoid_time += np.where(active & resolving, h, 0.0)
        steps += active
        on = active[:, None] & np.isfinite(pT[..., 0]) & np.isfinite(pT1[..., 0])  # the pairs flying this step
        pair_min, pair_t, arrival = step_closest_approach(
            active, t, h, (p, v, pT, vT), (p_next, v_next, pT1, vT1), goal, goal_tolerance, pair_min, pair_t,
            arrival, present=on,
        )
        if D == 3:
            # the horizontal closest point of the step, the vertical separation then, and the cylinders
            r0, r1 = pT - p[:, None], pT1 - p_next[:, None]
            m0, m1 = h * (vT - v[:, None]), h * (vT1 - v_next[:, None])
            d_h, frac_h = segment_min_distance(r0[..., :2], m0[..., :2] / h, r1[..., :2], m1[..., :2] / h, h)
            dz = _hermite(r0[..., 2:], m0[..., 2:], r1[..., 2:], m1[..., 2:], frac_h)[..., 0]
            better_h = on & (d_h < min_h)
            min_h = np.where(better_h, d_h, min_h)
            z_at_min = np.where(better_h, np.abs(dz), z_at_min)
            R3, H3 = R_P[:, None], (None if H_P is None else H_P[:, None])
            for hor, ver in ((d_h, dz), (norm(r1[..., :2]), r1[..., 2])):
                if H_P is not None:  # a sphere's loss of separation is its range's, below
                    cyl_los |= on & cylinder_entered(hor, ver, R3, H3)
                cyl_nmac |= on & cylinder_entered(hor, ver, NMAC_DISTANCE, NMAC_HEIGHT)
        p = np.where(active[:, None], p_next, p)
        v = np.where(active[:, None], v_next, v)
        pT, vT = pT1, vT1
        if scene is not None:  # an aircraft that has arrived leaves the others' scene
            pT, vT = scene.gather(p, v, active & ~(~np.isnan(arrival)))
        t = t + h
        if progress is not None and k % 50 == 0:
            progress(k, n_steps)

    rows = np.arange(M)
    k_min = np.argmin(pair_min, axis=1)
    min_sep, t_min = pair_min[rows, k_min], pair_t[rows, k_min]
    if D == 3:
        k_h = np.argmin(min_h, axis=1)
        pair_cyl_los = cyl_los if H_P is not None else loss_of_separation(pair_min, R_P[:, None])
        pair_cyl_nmac = cyl_nmac
        min_h, z_at_min = min_h[rows, k_h], z_at_min[rows, k_h]
        cyl_los, cyl_nmac = pair_cyl_los.any(axis=1), cyl_nmac.any(axis=1)
    pairs = {}
    if multi:
        pair_los = pair_cyl_los if D == 3 else loss_of_separation(pair_min, R_P[:, None])
        pair_nmac = pair_cyl_nmac if D == 3 else near_mid_air_collision(pair_min)
        pairs = dict(pair_min_separation=pair_min, pair_los=pair_los, pair_nmac=pair_nmac)
    trajectories = None
    if rec is not None:
        trajectories = Trajectories(
            index=rec, t=np.asarray(log_t), state=np.stack(log_y, axis=1), mode=np.stack(log_mode, axis=1),
            accel=np.stack(log_a, axis=1), samples=steps[rec] + 1,
            intruders=np.stack(log_o, axis=1) if multi else None,
        )
    extra = {"nav_constant": np.full(M, np.nan), "xi_0": np.full(M, np.nan), "gain_fallbacks": np.zeros(M, dtype=int)}
    extra.update(policy.summary())
    return SimulationResult(
        policy=policy.name,
        safety_radius=R_P,
        min_separation=min_sep,
        t_min_separation=t_min,
        avoidance_time=avoid_time,
        avoidance_entries=entries,
        avoidance_exits=exits,
        accel_integral=a_integral,
        max_accel=max_accel,
        max_avoidance_accel=max_avoid_accel,
        max_cross_track=max_cross,
        arrival_time=arrival,
        final_speed=norm(v),
        final_position=p.copy(),
        theta_travel=theta_travel,
        well_clear_violation=well_clear,
        well_clear_time=well_clear_time,
        steps=steps,
        end_time=end_time,
        decisions=decisions,
        decision_time_s=policy_time,
        trajectories=trajectories,
        **extra,
        **pairs,
        **({} if D == 2 else dict(
            half_height=np.asarray(H_metric, dtype=float), min_horizontal_separation=min_h,
            vertical_separation_at_min=z_at_min, cylinder_nmac=cyl_nmac, cylinder_los=cyl_los)),
    )
