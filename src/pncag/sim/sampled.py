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

__all__ = ["SAMPLED_METHODS", "simulate_sampled"]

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


def _run_sampled(reference, intruders, perceived, *, safety_radius, half_height, nav_constant, weight, margin,
                 accel_limit, avoidance, detection_range, look_ahead, avoidance_plane, vertical_speed_limit,
                 vertical_accel_limit, simulation, time_constant=math.inf, one_sided=False,
                 method="pncag") -> SimulationResult:
    """:func:`simulate_sampled` with the guidance options unpacked (:func:`~pncag.sim.engine_checks.engine_arguments`)."""
    from . import kernels_sampled as KS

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
    par = np.ascontiguousarray(np.stack([R_P, H, np.full(M, k), N, Kw, a_lim, np.full(M, float(time_constant)),
                                         np.full(M, 1.0 if one_sided else 0.0)], axis=1))
    dt, t_max = simulation.dt, simulation.t_max
    n_steps = int(math.ceil(t_max / dt - 1e-9))
    F = np.zeros((M, KS.F_COLUMNS))
    I = np.zeros((M, KS.I_COLUMNS), dtype=np.int64)
    if perceived is None:
        trk_p = trk_v = np.zeros((1, 1, 3))
        period, latency = 1.0, 0.0
    else:
        trk_p, trk_v = np.ascontiguousarray(perceived.p), np.ascontiguousarray(perceived.v)
        period, latency = perceived.period, perceived.latency
    KS.run_sampled(np.ascontiguousarray(reference.p), np.ascontiguousarray(reference.v),
                   np.ascontiguousarray(intruders.p), np.ascontiguousarray(intruders.v), trk_p, trk_v,
                   float(period), float(latency), perceived is not None, par, n_steps, float(dt), float(t_max),
                   float(reference.step_s), -math.inf, bool(avoidance), gate[0], gate[1],
                   AVOIDANCE_PLANES.index(avoidance_plane), cylinder, vz_lim, az_lim, TRACK_OMEGA,
                   SAMPLED_METHODS.index(method), MVP_LOOKAHEAD, AircraftLimits.none().tracking_time_constant,
                   APF_INFLUENCE, F, I)
    if method != "pncag":
        name = method
    else:
        name = "pncag-robust" if math.isfinite(time_constant) or one_sided else "pncag"
    return SimulationResult(
        policy=name if avoidance else "nominal",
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
        decisions=int(I[:, KS.I_STEPS].sum() + M),
        half_height=H,
        min_horizontal_separation=F[:, KS.F_MIN_H],
        vertical_separation_at_min=F[:, KS.F_Z_AT_MIN],
        cylinder_nmac=I[:, KS.I_CYL_NMAC].astype(bool),
        cylinder_los=I[:, KS.I_CYL_LOS].astype(bool) if cylinder else loss_of_separation(F[:, KS.F_MIN_SEP], R_P),
        final_position=F[:, KS.F_PX:KS.F_PZ + 1].copy(),
    )
