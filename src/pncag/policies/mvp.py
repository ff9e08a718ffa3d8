"""Modified Voltage Potential (Eby, 1994), as BlueSky 1.1.1 computes it: horizontal, and in 3-D with its
vertical component.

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

**In 3-D** (:func:`mvp_velocity_change_3d`) the zone is the cylinder of ``R`` and ``H`` (the context's
``half_height``; ``R`` for a sphere), the conflict is the state-based one of that cylinder
(:func:`pncag.core.guidance3d.cylinder_conflict`), the horizontal change is the planar one, and the
vertical change is BlueSky's: the intrusion ``i_V = H`` (``H - |dz|`` without vertical closure) solved in
``t_V = |dz / dvz|`` (the time to the loss of separation where that exceeds the look-ahead, or without
vertical closure), against the vertical closure; BlueSky halves it, as both aircraft of a pair resolve,
and so does this ownship.

Reference: M. S. Eby, "A self-organizational approach for resolving air
traffic conflicts", Lincoln Laboratory Journal 7(2), 1994.
"""

from __future__ import annotations

import numpy as np

from ..core.errors import InputError
from ..core.geometry import dot2, norm2
from ..core.guidance3d import cylinder_conflict
from .base import CommandKind, Decision, Policy, clip_speed, fill_absent

__all__ = ["MVP_LOOKAHEAD", "ModifiedVoltagePotential", "mvp_velocity_change", "mvp_velocity_change_3d", "state_based_conflict"]

#: The conflict look-ahead [s]: BlueSky's default
MVP_LOOKAHEAD = 300.0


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


def _entry_time(d_rel: np.ndarray, v_rel: np.ndarray, R, H) -> np.ndarray:
    """When the straight paths enter the cylinder of ``R`` and ``H`` (``d_rel = p_T - p``, ``v_rel = v_T - v``):
    the later of the horizontal and the vertical entries, at least 0 (BlueSky's ``tLOS``)."""
    a = v_rel[:, 0] ** 2 + v_rel[:, 1] ** 2
    b = d_rel[:, 0] * v_rel[:, 0] + d_rel[:, 1] * v_rel[:, 1]
    c = d_rel[:, 0] ** 2 + d_rel[:, 1] ** 2 - R * R
    root = np.sqrt(np.maximum(b * b - a * c, 0.0))
    t_h = np.where(a > 0.0, (-b - root) / np.where(a > 0.0, a, 1.0), 0.0)
    vz = v_rel[:, 2]
    t1, t2 = (-H - d_rel[:, 2]) / np.where(vz != 0.0, vz, 1.0), (H - d_rel[:, 2]) / np.where(vz != 0.0, vz, 1.0)
    t_v = np.where(vz != 0.0, np.minimum(t1, t2), 0.0)
    return np.maximum(np.maximum(t_h, t_v), 0.0)


def mvp_velocity_change_3d(d_rel: np.ndarray, v_rel: np.ndarray, R: np.ndarray, H: np.ndarray,
                           lookahead: float) -> np.ndarray:
    """MVP's ``dv`` (M, 3) in 3-D, BlueSky's vertical component halved (see the module docs).

    ``d_rel = p_T - p`` and ``v_rel = v_T - v``, shape (M, 3).
    """
    dv = np.zeros_like(d_rel)
    dv[:, :2] = mvp_velocity_change(d_rel[:, :2], v_rel[:, :2], R)
    t_los = _entry_time(d_rel, v_rel, R, H)
    dz, vz = d_rel[:, 2], v_rel[:, 2]
    closing = np.abs(vz) > 0.0
    i_v = np.where(closing, H, H - np.abs(dz))
    t_v = np.where(closing, np.abs(dz / np.where(closing, vz, 1.0)), t_los)
    late = t_v > lookahead
    t_v = np.where(late, t_los, t_v)
    i_v = np.where(late, H, i_v)
    t_v = np.maximum(t_v, 1e-9)
    dv[:, 2] = 0.5 * np.where(closing, (i_v / t_v) * (-np.sign(vz)), i_v / t_v)
    return dv


class ModifiedVoltagePotential(Policy):
    """MVP as BlueSky uses it (see the module docs).

    Parameters
    ----------
    lookahead : float
        Conflict look-ahead [s]; default :data:`MVP_LOOKAHEAD`, BlueSky's 300 s.
    """

    name = "mvp"
    commands = CommandKind.VELOCITY
    dimensions = (2, 3)
    multi = True

    def __init__(self, lookahead: float = MVP_LOOKAHEAD):
        if not lookahead > 0:
            raise InputError(f"lookahead: expected a time > 0 s, found {lookahead!r}")
        self.lookahead = float(lookahead)

    def reset(self, context) -> None:
        super().reset(context)
        self.pairs = None
        self.v_res = None

    def decide(self, t, p, v, p_T, v_T, active) -> Decision:
        """Each pair in conflict adds its MVP change, as BlueSky sums them (one intruder: ``K = 1``); an
        ownship resolves until every pair it resolved is past: range opening, outside the zone."""
        ctx = self.context
        if p_T.ndim == 2:
            p_T, v_T = p_T[:, None], v_T[:, None]
        M, K, D = p_T.shape
        p_T, v_T, present = fill_absent(p, v, p_T, v_T)
        R = np.repeat(np.broadcast_to(ctx.safety_radius, (M,)), K)
        d_rel = (p_T - p[:, None]).reshape(M * K, D)
        v_rel = (v_T - v[:, None]).reshape(M * K, D)
        if self.v_res is None:
            self.v_res = np.zeros_like(v)
            self.pairs = np.zeros((M, K), dtype=bool)
        if D == 3:
            H = R if ctx.half_height is None else np.repeat(np.broadcast_to(ctx.half_height, (M,)), K)
            conflict = cylinder_conflict(d_rel, -v_rel, R, H, self.lookahead)
            change = (lambda: mvp_velocity_change_3d(d_rel, v_rel, R, H, self.lookahead))
            outside = (np.hypot(d_rel[:, 0], d_rel[:, 1]) >= R) | (np.abs(d_rel[:, 2]) >= H)
        else:
            conflict = state_based_conflict(d_rel, v_rel, R, self.lookahead)
            change = (lambda: mvp_velocity_change(d_rel, v_rel, R))
            outside = norm2(d_rel) >= R
        conflict = conflict.reshape(M, K) & present & active[:, None]
        if conflict.any():
            dv = np.where(conflict[..., None], change().reshape(M, K, D), 0.0)
            total = dv[:, 0] if K == 1 else dv.sum(axis=1)
            new_v = clip_speed(v - total, ctx.min_speed, ctx.max_speed, v)
            self.v_res = np.where(conflict.any(axis=1)[:, None], new_v, self.v_res)
        past = ((np.sum(d_rel * v_rel, axis=1) > 0.0) & outside).reshape(M, K) | ~present
        self.pairs = conflict | (self.pairs & ~past & active[:, None])
        return Decision(resolving=self.pairs.any(axis=1), velocity=self.v_res)
