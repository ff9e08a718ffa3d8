"""The options of the compiled engines (:mod:`pncag.sim.batch`, :mod:`pncag.sim.sampled`), checked once
for both: the guidance options (:class:`~pncag.model.options.GuidanceConfig`) unpacked into the kernels'
per-encounter arrays at the last step, the 3-D protection volume, and the gate."""

from __future__ import annotations

import math

import numpy as np

from ..core.errors import InputError
from ..core.gains import FixedGain, PaperOptimalGain
from ..model import DEFAULT_NAV_CONSTANT, GuidanceConfig, check_per_encounter

__all__ = ["PER_ENCOUNTER", "check_compiled_simulation", "check_gate", "check_law", "check_volume_3d",
           "engine_arguments"]

#: The options that may differ from one encounter to the next (``per_encounter`` of the compiled engines)
PER_ENCOUNTER = ("safety_radius", "half_height", "nav_constant", "weight", "accel_limit")


def engine_arguments(guidance: GuidanceConfig | None, per_encounter=None, default: GuidanceConfig | None = None) -> dict:
    """The kernels' arguments from the guidance options (``default`` where ``guidance`` is None), with the
    arrays of ``per_encounter`` (a mapping of :data:`PER_ENCOUNTER` names to (M,) arrays) in place of
    their fields. A ``nav_constant`` per encounter flies fixed gains, a ``weight`` per encounter the
    paper's (33)-(34). The compiled engines fly a FixedGain or a PaperOptimalGain; the direct optimum
    (:class:`~pncag.core.gains.DirectOptimalGain`) flies on the loop (``pncag-direct``)."""
    g = guidance if guidance is not None else (default or GuidanceConfig())
    if not isinstance(g, GuidanceConfig):
        raise InputError(f"guidance: expected a pncag.model.GuidanceConfig, found {type(g).__name__}")
    if not isinstance(g.gain, (FixedGain, PaperOptimalGain)):
        raise InputError(f"guidance.gain: expected FixedGain or PaperOptimalGain on the compiled engines, found "
                         f"{type(g.gain).__name__} (pncag-direct flies on the NumPy loop)")
    kw = dict(safety_radius=g.safety_radius, half_height=g.half_height, margin=g.margin,
              nav_constant=g.gain.nav_constant if isinstance(g.gain, FixedGain) else None,
              weight=g.gain.weight if isinstance(g.gain, PaperOptimalGain) else None,
              accel_limit=g.accel_limit, detection_range=g.detection_range, look_ahead=g.look_ahead,
              avoidance_plane=g.avoidance_plane, vertical_speed_limit=g.vertical_speed_limit,
              vertical_accel_limit=g.vertical_accel_limit, time_constant=g.time_constant, one_sided=g.one_sided,
              side_release=g.side_release, resolution_margin=g.resolution_margin,
              reachable_sense=g.reachable_sense)
    per = dict(per_encounter or {})
    unknown = sorted(set(per) - set(PER_ENCOUNTER))
    if unknown:
        raise InputError(f"per_encounter: expected arrays of {', '.join(PER_ENCOUNTER)}, found {unknown}")
    if "nav_constant" in per and "weight" in per:
        raise InputError("per_encounter: expected nav_constant or weight, found both")
    if "nav_constant" in per:
        kw["weight"] = None
    if "weight" in per:
        kw["nav_constant"] = None
    kw.update(per)
    return kw


def check_compiled_simulation(simulation):
    """``simulation`` as the compiled engines fly it: every run to ``t_max``, every command evaluated at each
    RK4 stage (``stop_after_avoidance`` and ``command_hold`` are the NumPy loop's)."""
    if simulation.command_hold:
        raise InputError("simulation.command_hold: expected False on the compiled engines (they evaluate the "
                         "command at every RK4 stage; the NumPy loop, pncag.sim.loop.simulate, holds it over the "
                         "step), found True")
    if simulation.stop_after_avoidance:
        raise InputError("simulation.stop_after_avoidance: expected False on the compiled engines (they fly every "
                         "run to t_max; the NumPy loop, pncag.sim.loop.simulate, ends a run at its first exit), "
                         "found True")
    return simulation


def check_law(M: int, safety_radius, nav_constant, weight, accel_limit):
    """``(R_P, N, K, a_lim)`` for ``M`` encounters, each (M,), checked (an InputError naming the bad one):
    ``R_P > 0``; ``N > 1`` (default 3) or ``K`` in [0, 1) (NaN where none), not both; the acceleration
    limit > 0 (inf for None)."""
    R_P = check_per_encounter("safety_radius", safety_radius, M, lambda a: np.isfinite(a) & (a > 0), "a safety radius > 0 m")
    if nav_constant is not None and weight is not None:
        raise InputError("nav_constant, weight: expected at most one of them, found both")
    N = check_per_encounter(
        "nav_constant", DEFAULT_NAV_CONSTANT if nav_constant is None else nav_constant, M,
        lambda a: np.isfinite(a) & (a > 1), "N > 1 (convergence condition, eq. (10))",
    )
    Kw = np.full(M, np.nan)
    if weight is not None:
        Kw = check_per_encounter("weight", weight, M, lambda a: np.isfinite(a) & (a >= 0) & (a < 1), "K in [0, 1)")
    a_lim = check_per_encounter(
        "accel_limit", np.inf if accel_limit is None else accel_limit, M,
        lambda a: ~np.isnan(a) & (a > 0), "an acceleration limit > 0 m/s^2 (None for none)",
    )
    return R_P, N, Kw, a_lim


def check_volume_3d(M: int, R_P, half_height, margin, plane, Kw, vz_limit, az_limit):
    """The 3-D law's options, checked: ``(cylinder, H, k, vz_lim, az_lim)``, ``H`` (M,) the cylinder's
    half-height (``R_P`` for a sphere) and ``k`` the margin (``sqrt(2)`` around a cylinder, 1 for a sphere,
    unless given)."""
    from ..core.guidance3d import AVOIDANCE_PLANES, CYLINDER_MARGIN

    if plane not in AVOIDANCE_PLANES:
        raise InputError(f"avoidance_plane: expected one of {', '.join(AVOIDANCE_PLANES)}, found {plane!r}")
    if plane == "vertical" and not np.all(np.isnan(Kw)):
        raise InputError("weight: expected none with avoidance_plane='vertical' ((33)-(34) are the planar "
                         "law's; give nav_constant), found one")
    cylinder = half_height is not None
    H = R_P.copy()
    if cylinder:
        H = check_per_encounter("half_height", half_height, M, lambda a: np.isfinite(a) & (a > 0),
                                "a half-height > 0 m")
    k = 1.0 if not cylinder else CYLINDER_MARGIN
    if margin is not None:
        k = check_per_encounter("margin", margin, 1, lambda a: np.isfinite(a) & (a > 0), "a margin k > 0")[0]
    vz_lim = float(vz_limit)
    az_lim = float(az_limit)
    for name, value in (("vertical_speed_limit", vz_lim), ("vertical_accel_limit", az_lim)):
        if math.isnan(value) or value <= 0.0:
            raise InputError(f"{name}: expected a number > 0 (inf for none), found {value!r}")
    return cylinder, H, k, vz_lim, az_lim


def check_gate(detection_range, look_ahead) -> tuple[float, float]:
    """``(detection_range, look_ahead)`` as floats > 0 (inf for any), or an InputError naming the bad one."""
    out = []
    for name, value, unit in (("detection_range", detection_range, "a range > 0 m"),
                              ("look_ahead", look_ahead, "a time > 0 s")):
        try:
            x = float(value)
        except (TypeError, ValueError):
            raise InputError(f"{name}: expected {unit} (inf for any), found {value!r}") from None
        if math.isnan(x) or x <= 0.0:
            raise InputError(f"{name}: expected {unit} (inf for any), found {value!r}")
        out.append(x)
    return out[0], out[1]
