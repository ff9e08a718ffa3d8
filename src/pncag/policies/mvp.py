"""Modified Voltage Potential (Eby, 1994), horizontal, as BlueSky 1.1.1 computes it.

For an intruder in conflict (predicted miss distance below the zone within
the look-ahead time) MVP displaces the predicted closest approach to the
edge of the zone: with ``d_rel = p_T - p``, ``v_rel = v_T - v``,
``t_cpa = -d_rel . v_rel / |v_rel|^2`` and the miss vector
``d_cpa = d_rel + v_rel t_cpa``, the velocity change is

``dv = (R / erratum - |d_cpa|) d_cpa / (|t_cpa| |d_cpa|)``,
``erratum = cos(asin(R / |r|) - asin(|d_cpa| / |r|))``

(``(R - |d_cpa|)`` instead of ``R / erratum - |d_cpa|`` inside the zone),
and the ownship flies ``v - dv`` with its speed clipped to the speed band.
A miss distance below 10 m is replaced by 10 m normal to the line of sight,
as in BlueSky. This is :meth:`bluesky.traffic.asas.mvp.MVP.MVP` (tested
against it), for the ownship alone: the intruder does not cooperate, so the
ownship takes the whole displacement, which is what BlueSky's MVP gives an
ownship whose intruder does not resolve.

As in BlueSky, the resolution velocity is recomputed while the conflict is
detected and held afterwards, until the aircraft are past the closest point
(range opening) and outside the zone; then the navigation law resumes.

Reference: M. S. Eby, "A self-organizational approach for resolving air
traffic conflicts", Lincoln Laboratory Journal 7(2), 1994.
"""

from __future__ import annotations

import numpy as np

from ..core.errors import InputError
from ..core.geometry import dot2, norm2
from .base import CommandKind, Decision, Policy, clip_speed

__all__ = ["ModifiedVoltagePotential", "mvp_velocity_change", "state_based_conflict"]


def state_based_conflict(d_rel: np.ndarray, v_rel: np.ndarray, R: np.ndarray, lookahead: float) -> np.ndarray:
    """Conflict within ``lookahead`` seconds, as BlueSky's ``StateBased`` detection: the straight-line paths
    enter the zone before ``lookahead`` and have not yet left it."""
    w2 = dot2(v_rel, v_rel)
    safe = np.where(w2 > 0.0, w2, 1.0)
    t_cpa = -dot2(d_rel, v_rel) / safe
    d_cpa2 = np.maximum(dot2(d_rel, d_rel) - t_cpa * t_cpa * w2, 0.0)
    half = np.sqrt(np.maximum(R * R - d_cpa2, 0.0) / safe)
    return (w2 > 0.0) & (d_cpa2 < R * R) & (t_cpa - half <= lookahead) & (t_cpa + half > 0.0)


def mvp_velocity_change(d_rel: np.ndarray, v_rel: np.ndarray, R: np.ndarray) -> np.ndarray:
    """MVP's horizontal ``dv`` (M, 2) for intruder offsets ``d_rel`` and velocities ``v_rel`` (see the module docs)."""
    dist = norm2(d_rel)
    w2 = dot2(v_rel, v_rel)
    t_cpa = -dot2(d_rel, v_rel) / np.where(w2 > 0.0, w2, 1.0)
    d_cpa = d_rel + v_rel * t_cpa[:, None]
    d_abs = norm2(d_cpa)
    intrusion = R - d_abs
    small = d_abs <= 10.0
    safe_dist = np.where(dist > 0.0, dist, 1.0)
    normal = np.stack([d_rel[:, 1], -d_rel[:, 0]], axis=1) / safe_dist[:, None] * 10.0
    d_cpa = np.where(small[:, None], normal, d_cpa)
    d_abs = np.where(small, 10.0, d_abs)
    outside = (R < dist) & (d_abs < dist)
    with np.errstate(invalid="ignore"):
        erratum = np.cos(np.arcsin(np.minimum(R / safe_dist, 1.0)) - np.arcsin(np.minimum(d_abs / safe_dist, 1.0)))
    push = np.where(outside, R / np.where(outside, erratum, 1.0) - d_abs, intrusion)
    scale = push / (np.maximum(np.abs(t_cpa), 1e-9) * d_abs)
    return d_cpa * scale[:, None]


class ModifiedVoltagePotential(Policy):
    """MVP as BlueSky uses it (see the module docs).

    Parameters
    ----------
    lookahead : float
        Conflict look-ahead [s]; BlueSky's default 300 s.
    """

    name = "mvp"
    commands = CommandKind.VELOCITY

    def __init__(self, lookahead: float = 300.0):
        if not lookahead > 0:
            raise InputError(f"lookahead: expected a time > 0 s, found {lookahead!r}")
        self.lookahead = float(lookahead)

    def reset(self, context) -> None:
        super().reset(context)
        M = len(context)
        self.active = np.zeros(M, dtype=bool)
        self.v_res = np.zeros((M, 2))

    def decide(self, t, p, v, p_T, v_T, active) -> Decision:
        ctx = self.context
        R = ctx.safety_radius
        d_rel = p_T - p
        v_rel = v_T - v
        conflict = state_based_conflict(d_rel, v_rel, R, self.lookahead) & active
        if conflict.any():
            new_v = clip_speed(v - mvp_velocity_change(d_rel, v_rel, R), ctx.min_speed, ctx.max_speed, v)
            self.v_res = np.where(conflict[:, None], new_v, self.v_res)
        past = (dot2(d_rel, v_rel) > 0.0) & (norm2(d_rel) >= R)  # range opening, outside the zone
        self.active = conflict | (self.active & ~past & active)
        return Decision(resolving=self.active.copy(), velocity=self.v_res)
