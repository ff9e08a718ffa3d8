"""The options of the compiled engines (:mod:`pncag.sim.batch`, :mod:`pncag.sim.sampled`), checked once
for both: per-encounter arrays of the law's parameters, the 3-D protection volume, and the gate."""

from __future__ import annotations

import math

import numpy as np

from ..core.errors import InputError
from ..model import DEFAULT_NAV_CONSTANT, check_per_encounter

__all__ = ["check_gate", "check_law", "check_volume_3d"]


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
