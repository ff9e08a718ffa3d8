"""The compiled engine on sampled trajectories: PNCAG, MVP, VO or the potential field against manoeuvring
intruders, seen through a tracker.

:func:`simulate_sampled` flies ``M`` encounters in 3-D where both aircraft have trajectories of their own
(an encounter model's, :mod:`pncag.scenarios.model_encounters`): the intruder flies its trajectory, the
ownship follows its own until the method acts, and returns to it after. The method sees the intruder
perfectly or through a tracker's estimates (:mod:`pncag.model.surveillance`). It is the numba copy
(:mod:`pncag.sim.kernels_sampled`) of :func:`pncag.sim.loop.simulate` with
:class:`~pncag.policies.pncag_law.PNCAGPolicy`, :class:`~pncag.policies.mvp.ModifiedVoltagePotential`,
:class:`~pncag.policies.velocity_obstacle.VelocityObstacle` or :class:`~pncag.policies.potential_field.PotentialField`,
``reference``, ``perceived`` and :meth:`AircraftLimits.none <pncag.policies.base.AircraftLimits.none>`; its
results equal the loop's to rounding (``tests/sim/test_sampled_engine.py``).
"""

from __future__ import annotations

import math
import time
from typing import NamedTuple

import numpy as np

from ..core.errors import InputError
from ..core.guidance3d import AVOIDANCE_PLANES, CYLINDER_MARGIN
from ..core.navigation import TRACK_OMEGA
from ..metrics import loss_of_separation
from ..model import GuidanceConfig, SimulationConfig
from ..model.options import WELL_CLEAR
from ..model.intruders import SampledTrajectories, TrackedIntruders
from ..policies.base import AircraftLimits
from ..policies.mvp import MVP_LOOKAHEAD
from ..policies.potential_field import APF_INFLUENCE
from .engine_checks import check_compiled_simulation, check_gate, check_law, check_volume_3d, engine_arguments
from .result import SimulationResult

__all__ = ["SAMPLED_METHODS", "SharedFlights", "simulate_sampled", "simulate_sampled_methods"]

#: The methods the engine flies: the PNCAG law (with the options of ``guidance``), MVP, the velocity obstacle
#: and the potential field
SAMPLED_METHODS = ("pncag", "mvp", "vo", "apf")


def simulate_sampled(
    reference: SampledTrajectories,
    intruders: SampledTrajectories,
    perceived: TrackedIntruders | None = None,
    *,
    guidance: GuidanceConfig | None = None,
    per_encounter=None,
    avoidance: bool = True,
    simulation: SimulationConfig | None = None,
    method: str = "pncag",
) -> SimulationResult:
    """Fly PNCAG or a baseline on ``M`` pairs of sampled trajectories (see the module docs).

    Parameters
    ----------
    reference, intruders : SampledTrajectories
        The ownship's own trajectory (it starts on it) and the intruder's, (M, K, 3), the same clock step.
    perceived : TrackedIntruders, optional
        What the law sees; default the truth (``intruders``).
    guidance : GuidanceConfig, optional
        The guidance options, as for :func:`pncag.sim.batch.simulate_batch`; default
        :data:`~pncag.model.options.WELL_CLEAR` (DO-365's cylinder, N = 3).
    per_encounter : mapping, optional
        (M,) arrays in place of options of ``guidance``, as for :func:`~pncag.sim.batch.simulate_batch`
        (a campaign's acceleration limit is each ownship's own).
    avoidance : bool
        False flies every encounter unmitigated: both aircraft on their trajectories.
    simulation : optional
        ``dt`` and ``t_max``: every run lasts ``t_max`` (the ownship has no goal to arrive at, and follows
        its reference instead of a navigation law).
    method : {"pncag", "mvp", "vo", "apf"}
        ``"pncag"``: PNCAG with the law's options of ``guidance`` (its gain, margin, plane, gate and the robust
        terms). The baselines, at their policies' defaults, around ``guidance``'s cylinder (``safety_radius``
        by ``half_height``; a sphere without one), the law's options aside: ``"mvp"``,
        :class:`~pncag.policies.mvp.ModifiedVoltagePotential`; ``"vo"``,
        :class:`~pncag.policies.velocity_obstacle.VelocityObstacle` (the ownship's own trajectory gives the
        preferred velocity; no speed band); ``"apf"``, :class:`~pncag.policies.potential_field.PotentialField`
        (the tracking law is the attraction). MVP's and VO's velocity commands are flown through the aircraft's
        velocity tracker (the loop's, time constant
        :attr:`~pncag.policies.base.AircraftLimits.tracking_time_constant`).
    """
    if method not in SAMPLED_METHODS:
        raise InputError(f"method: expected one of {', '.join(SAMPLED_METHODS)}, found {method!r}")
    kw = engine_arguments(guidance, per_encounter, default=WELL_CLEAR)
    return _run_sampled(reference, intruders, perceived, avoidance=avoidance, simulation=simulation, method=method,
                        **kw)


class SharedFlights(NamedTuple):
    """What :func:`simulate_sampled_methods` returns."""

    #: the probe's flight to the end, the unequipped one, where it was asked for
    unequipped: SimulationResult | None
    #: each run's result, in the order of the runs
    results: list
    #: each run's own seconds (its flight from its first action on)
    seconds: list
    #: each run's first action: the step (M,) at which its method first acts, -1 where it never does; None
    #: for a run flown whole
    first_step: list
    #: the probe's seconds
    probe_s: float


def simulate_sampled_methods(
    reference: SampledTrajectories,
    intruders: SampledTrajectories,
    perceived: TrackedIntruders | None = None,
    runs=(),
    *,
    per_encounter=None,
    simulation: SimulationConfig | None = None,
    unequipped: GuidanceConfig | None = None,
) -> SharedFlights:
    """Fly several methods on the same encounters, each to the same numbers, bit for bit, as
    :func:`simulate_sampled` flies it alone, in less time: what their flights share is flown once.

    Until a method first acts, its flight is the unequipped one: the ownship follows its reference, and the
    method's state is its initial one (PNCAG's mode 0, MVP's pair unresolved and no command held; VO and the
    potential field hold none). So one flight with avoidance off, the *probe*, evaluates each method's decision
    at every step until that method first acts, and keeps its own state there (the 42 numbers of
    :data:`~pncag.sim.kernels_sampled.S_COLUMNS`). Each method is then flown from that step and state on; in
    an encounter where a method never acts, the probe's flight is its result. On the campaign's encounters
    methods first act at a median 4 to 10 s of 90, and 23 to 57 % never do, so the methods fly 32 to 64 %
    fewer steps (``docs/engine.md``).

    Parameters
    ----------
    reference, intruders, perceived, per_encounter, simulation
        As for :func:`simulate_sampled`, the same for every run.
    runs : sequence of (method, guidance, avoidance)
        :func:`simulate_sampled`'s ``method``, ``guidance`` and ``avoidance`` of each run. A run whose flight
        out of avoidance differs from the probe's (another safety volume or acceleration limit) is flown
        whole, alone.
    unequipped : GuidanceConfig, optional
        Given, the probe flies every encounter to the end with these options and is returned as the unequipped
        flight (``simulate_sampled(..., avoidance=False)``); without it, the probe flies ``runs[0]``'s options
        and stops an encounter once every method has acted.
    """
    runs = list(runs)
    for method, _, _ in runs:
        if method not in SAMPLED_METHODS:
            raise InputError(f"method: expected one of {', '.join(SAMPLED_METHODS)}, found {method!r}")
    if not runs and unequipped is None:
        raise InputError("runs: expected at least one (method, guidance, avoidance), or the unequipped options, "
                         "found neither")
    flights = [_Run(reference, intruders, perceived, avoidance=bool(avoid), simulation=simulation, method=method,
                    **engine_arguments(g, per_encounter, default=WELL_CLEAR)) for method, g, avoid in runs]
    probe = _Run(reference, intruders, perceived, avoidance=False, simulation=simulation, method="pncag",
                 **engine_arguments(unequipped if unequipped is not None else runs[0][1], per_encounter,
                                    default=WELL_CLEAR))
    shared = [f for f in flights if _same_flight(f, probe)]
    t0 = time.perf_counter()
    if shared:
        F0, I0, KF, S = probe.fly(probes=shared, full=unequipped is not None)
    elif unequipped is not None:
        F0, I0 = probe.fly()
    # else no run shares the probe's flight, and no unequipped flight is asked for: there is nothing to fly
    probe_s = time.perf_counter() - t0
    results, seconds, first = [], [], []
    for f in flights:
        t1 = time.perf_counter()
        j = next((n for n, g in enumerate(shared) if g is f), None)
        if j is not None:
            F, I = f.fly(K0=KF[j], S0=S[j])
            never = KF[j] < 0
            F[never], I[never] = F0[never], I0[never]
        else:
            F, I = f.fly()
        results.append(f.result(F, I))
        seconds.append(time.perf_counter() - t1)
        first.append(None if j is None else KF[j].copy())
    return SharedFlights(probe.result(F0, I0) if unequipped is not None else None, results, seconds, first, probe_s)


def _same_flight(a: "_Run", b: "_Run") -> bool:
    """Whether ``a`` and ``b`` fly alike out of avoidance (the same volume, acceleration limits and clock)."""
    return bool(np.array_equal(a.flight[0], b.flight[0]) and a.flight[1:] == b.flight[1:])


def _run_sampled(reference, intruders, perceived, **kw) -> SimulationResult:
    """:func:`simulate_sampled` with the guidance options unpacked (:func:`~pncag.sim.engine_checks.engine_arguments`)."""
    run = _Run(reference, intruders, perceived, **kw)
    F, I = run.fly()
    return run.result(F, I)


class _Run:
    """One call of :func:`~pncag.sim.kernels_sampled.run_sampled`: its inputs checked and laid out, and its
    results read back."""

    def __init__(self, reference, intruders, perceived, *, safety_radius, half_height, nav_constant, weight, margin,
                 accel_limit, avoidance, detection_range, look_ahead, avoidance_plane, vertical_speed_limit,
                 vertical_accel_limit, simulation, time_constant=math.inf, one_sided=False, side_release=math.inf,
                 resolution_margin=1.0, reachable_sense=False, method="pncag"):
        for name, tr in (("reference", reference), ("intruders", intruders)):
            if not isinstance(tr, SampledTrajectories) or tr.p.shape[2] != 3:
                raise InputError(f"{name}: expected SampledTrajectories in 3-D, found {type(tr).__name__}")
        if reference.p.shape != intruders.p.shape or reference.step_s != intruders.step_s or reference.t0 != 0.0 \
                or intruders.t0 != 0.0:
            raise InputError(f"reference, intruders: expected trajectories of the same shape and clock from t = 0, "
                             f"found {reference.p.shape} and {intruders.p.shape}")
        M = len(reference)
        if perceived is not None and (not isinstance(perceived, TrackedIntruders) or len(perceived) != M
                                      or perceived.p.shape[2] != 3):
            raise InputError(f"perceived: expected TrackedIntruders of {M} intruders in 3-D, found "
                             f"{type(perceived).__name__}")
        simulation = check_compiled_simulation(simulation or SimulationConfig())
        R_P, N, Kw, a_lim = check_law(M, safety_radius, nav_constant, weight, accel_limit)
        cylinder, H, k, vz_lim, az_lim = check_volume_3d(M, R_P, half_height, margin, avoidance_plane, Kw,
                                                         vertical_speed_limit, vertical_accel_limit)
        gate = check_gate(detection_range, look_ahead)
        if method != "pncag":  # the baselines' ellipsoid: the one around the cylinder, or the sphere
            k = CYLINDER_MARGIN if cylinder else 1.0
        elif resolution_margin != 1.0:
            # (R4): the ellipsoid of the volume scaled by f is the ellipsoid of k f around the volume, and in
            # the plane "any" the law, its gate, gain and (R3) see the volume through that ellipsoid alone
            # (its semi-axes and R_P / H), as the loop's law does with the scaled context
            if avoidance_plane != "any":
                raise InputError(f"resolution_margin: expected 1 with avoidance_plane {avoidance_plane!r} on the "
                                 f"engine on sampled trajectories (it flies a larger volume in the plane 'any'; "
                                 f"the NumPy loop flies it in every plane), found {resolution_margin:g}")
            k = k * resolution_margin
        self.par = np.ascontiguousarray(np.stack([R_P, H, np.full(M, k), N, Kw, a_lim,
                                                  np.full(M, float(time_constant)),
                                                  np.full(M, 1.0 if one_sided else 0.0),
                                                  np.full(M, float(side_release)),
                                                  np.full(M, 1.0 if reachable_sense else 0.0)], axis=1))
        dt, t_max = simulation.dt, simulation.t_max
        n_steps = int(math.ceil(t_max / dt - 1e-9))
        if perceived is None:
            trk_p = trk_v = np.zeros((1, 1, 3))
            period, latency = 1.0, 0.0
        else:
            trk_p, trk_v = np.ascontiguousarray(perceived.p), np.ascontiguousarray(perceived.v)
            period, latency = perceived.period, perceived.latency
        self.plane = AVOIDANCE_PLANES.index(avoidance_plane)
        self.gate_row = np.array([gate[0], gate[1], float(self.plane), 1.0 if avoidance else 0.0])
        self.method = SAMPLED_METHODS.index(method)
        # the arguments of run_sampled before the par row, and those between it and the results
        self.head = (np.ascontiguousarray(reference.p), np.ascontiguousarray(reference.v),
                     np.ascontiguousarray(intruders.p), np.ascontiguousarray(intruders.v), trk_p, trk_v,
                     float(period), float(latency), perceived is not None)
        self.tail = (n_steps, float(dt), float(t_max), float(reference.step_s), -math.inf, bool(avoidance), gate[0],
                     gate[1], self.plane, cylinder, vz_lim, az_lim, TRACK_OMEGA, self.method, MVP_LOOKAHEAD,
                     AircraftLimits.none().tracking_time_constant, APF_INFLUENCE)
        # what a flight out of avoidance depends on: a flight that shares another's prefix must agree in it
        self.flight = (self.par[:, [0, 1, 5]], self.head[6:], (n_steps, float(dt), float(t_max), cylinder, vz_lim,
                                                               az_lim))
        self.M, self.R_P, self.H, self.cylinder = M, R_P, H, cylinder
        if method != "pncag":
            self.name = method
        else:
            self.name = "pncag-robust" if math.isfinite(time_constant) or one_sided or math.isfinite(side_release) \
                or reachable_sense else "pncag"
        self.name = self.name if avoidance else "nominal"

    def fly(self, K0=None, S0=None, probes=(), full=True):
        """Run the kernel: from the start, or (``K0``, ``S0``) from each encounter's step ``K0`` and state ``S0``
        (``K0 < 0``: not flown); ``probes``, runs whose first action to look for along this flight (then also
        returns their first steps and states there); ``full`` False stops an encounter's flight once every probe
        has acted."""
        from . import kernels_sampled as KS

        M, n = self.M, len(probes)
        F = np.zeros((M, KS.F_COLUMNS))
        I = np.zeros((M, KS.I_COLUMNS), dtype=np.int64)
        K0 = np.zeros(0, dtype=np.int64) if K0 is None else K0
        S0 = np.zeros((0, KS.S_COLUMNS)) if S0 is None else S0
        PM = np.array([p.method for p in probes], dtype=np.int64)
        PP = np.ascontiguousarray(np.stack([p.par for p in probes])) if n else np.zeros((0, M, KS.PAR_COLUMNS))
        PG = np.ascontiguousarray(np.stack([p.gate_row for p in probes])) if n else np.zeros((0, 4))
        KF = np.full((n, M), -1, dtype=np.int64)
        S = np.zeros((n, M, KS.S_COLUMNS))
        KS.run_sampled(*self.head, self.par, *self.tail, F, I, K0, S0, PM, PP, PG, KF, S, bool(full))
        return (F, I, KF, S) if n else (F, I)

    def result(self, F, I) -> SimulationResult:
        from . import kernels_sampled as KS

        R_P, H = self.R_P, self.H
        return SimulationResult(
            policy=self.name,
            safety_radius=R_P,
            min_separation=F[:, KS.F_MIN_SEP],
            t_min_separation=F[:, KS.F_T_MIN],
            avoidance_time=F[:, KS.F_AVOID_T],
            avoidance_entries=I[:, KS.I_ENTRIES],
            avoidance_exits=I[:, KS.I_EXITS],
            accel_integral=F[:, KS.F_A_INT],
            max_accel=F[:, KS.F_MAX_A],
            max_avoidance_accel=F[:, KS.F_MAX_A_AVOID],
            max_cross_track=F[:, KS.F_MAX_XT],
            arrival_time=F[:, KS.F_ARRIVAL],
            final_speed=F[:, KS.F_SPEED],
            nav_constant=F[:, KS.F_FIRST_N],
            xi_0=F[:, KS.F_XI0],
            theta_travel=F[:, KS.F_TRAVEL],
            gain_fallbacks=I[:, KS.I_FALLBACKS],
            well_clear_violation=I[:, KS.I_HWC].astype(bool),
            well_clear_time=F[:, KS.F_WCV_T].copy(),
            steps=I[:, KS.I_STEPS],
            end_time=F[:, KS.F_END_T],
            decisions=int(I[:, KS.I_STEPS].sum() + self.M),
            half_height=H,
            min_horizontal_separation=F[:, KS.F_MIN_H],
            vertical_separation_at_min=F[:, KS.F_Z_AT_MIN],
            cylinder_nmac=I[:, KS.I_CYL_NMAC].astype(bool),
            cylinder_los=I[:, KS.I_CYL_LOS].astype(bool) if self.cylinder else loss_of_separation(F[:, KS.F_MIN_SEP],
                                                                                                   R_P),
            final_position=F[:, KS.F_PX:KS.F_PZ + 1].copy(),
        )
