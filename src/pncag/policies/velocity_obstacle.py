"""Velocity Obstacle (Fiorini & Shiller, 1998).

The velocity obstacle of an intruder is the set of ownship velocities ``v``
whose relative velocity ``v - v_T`` points into the collision cone of the
safety disc: closing, with straight-line miss distance below ``R_P``
(the same cone as PNCAG's Table 1, :func:`pncag.core.geometry.in_obstacle_cone`).
Its apex is ``v_T`` and its edges are the two tangent directions
``u_+-`` (:func:`pncag.core.geometry.avoidance_direction`).

Each step the policy takes the velocity nearest the preferred one (nominal
speed straight at the goal) among those outside the cone and inside the
speed band ``[v_min, v_max]``. When the preferred velocity is already
outside the cone the policy is not resolving and the navigation law flies.
The nearest feasible velocity is found exactly: it is the preferred one, or
lies on a cone edge ``v_T + s u`` (the projection ``s*``, or where the edge
crosses a speed circle, or the apex), or on a speed circle along the
preferred direction; every candidate is tested and the nearest feasible
one kept. The turn limit acts through the tracker: a velocity change is
flown at no more than the acceleration limit, so the turn rate is at most
``a_max / |v|``.

Inside the safety disc the cone is undefined; the policy then commands
the preferred speed straight away from the intruder. If no velocity in the
speed band is outside the cone (an intruder much faster than the ownship),
the policy takes the edge point nearest the preferred velocity regardless
of speed, and the simulator clips its speed.

Reference: P. Fiorini and Z. Shiller, "Motion planning in dynamic
environments using velocity obstacles", Int. J. Robotics Research 17(7),
1998.
"""

from __future__ import annotations

import numpy as np

from ..core.geometry import avoidance_direction, cross2, dot2, in_obstacle_cone, norm2
from .base import CommandKind, Decision, Policy

__all__ = ["VelocityObstacle", "strictly_inside_cone", "velocity_obstacle_choice"]

#: Relative slack on the speed band and the cone edge when testing candidates:
#: the edge points lie on the boundary, which rounding must not move inside.
_SLACK = 1e-9


def strictly_inside_cone(r: np.ndarray, w: np.ndarray, R_P) -> np.ndarray:
    """``w`` closing with a miss distance below ``R_P (1 - 1e-9)``: inside the cone, not on its edge."""
    return (dot2(r, w) > 0.0) & (np.abs(cross2(r, w)) < np.asarray(R_P) * (1.0 - _SLACK) * norm2(w))


def _edge_candidates(v_T, u, v_pref, v_min, v_max):
    """Points ``v_T + s u`` (s >= 0) worth testing: projection, speed-circle crossings, apex. Shape (M, 6, 2)."""
    b = dot2(v_T, u)
    c = dot2(v_T, v_T)
    ss = [np.maximum(dot2(v_pref - v_T, u), 0.0), np.zeros_like(b)]
    for speed in (v_min, v_max):
        # |v_T + s u|^2 = speed^2  ->  s^2 + 2 b s + (c - speed^2) = 0
        disc = b * b - (c - speed * speed)
        root = np.sqrt(np.maximum(disc, 0.0))
        for s in (-b - root, -b + root):
            ss.append(np.where((disc >= 0.0) & (s >= 0.0), s, np.nan))
    s = np.stack(ss, axis=1)
    return v_T[:, None, :] + s[..., None] * u[:, None, :], s


def velocity_obstacle_choice(p, p_T, v_T, v_pref, R_P, v_min, v_max):
    """Velocity nearest ``v_pref`` outside the cone and within the speed band (module docs).

    All arrays along the first axis (M encounters). Returns ``(v_cmd, in_cone)``
    where ``in_cone`` says whether ``v_pref`` was inside the velocity obstacle.
    """
    r = p_T - p
    in_cone = in_obstacle_cone(r, v_pref - v_T, R_P)
    cands = [v_pref[:, None, :]]
    edge_points = []
    for side in (-1.0, 1.0):
        u = avoidance_direction(r, R_P, np.full(len(r), side))
        pts, s = _edge_candidates(v_T, u, v_pref, v_min, v_max)
        cands.append(pts)
        edge_points.append((pts[:, 0, :], s[:, 0]))
    speed_pref = norm2(v_pref)
    unit_pref = v_pref / np.where(speed_pref > 0.0, speed_pref, 1.0)[:, None]
    for speed in (v_min, v_max):
        cands.append((unit_pref * speed[:, None])[:, None, :])
    cand = np.concatenate(cands, axis=1)  # (M, K, 2)
    K = cand.shape[1]
    rel = cand - v_T[:, None, :]
    speed = norm2(cand)
    with np.errstate(invalid="ignore"):
        outside = ~strictly_inside_cone(np.repeat(r[:, None, :], K, 1), rel, np.asarray(R_P)[:, None])
        in_band = (speed >= v_min[:, None] * (1 - _SLACK)) & (speed <= v_max[:, None] * (1 + _SLACK))
    feasible = outside & in_band & np.all(np.isfinite(cand), axis=2)
    dist = np.where(feasible, norm2(cand - v_pref[:, None, :]), np.inf)
    best = np.argmin(dist, axis=1)
    v_cmd = cand[np.arange(len(r)), best]
    # no feasible velocity in the band: nearest edge projection
    none_ok = ~np.isfinite(dist[np.arange(len(r)), best])
    if none_ok.any():
        (pa, _), (pb, _) = edge_points
        da, db = norm2(pa - v_pref), norm2(pb - v_pref)
        v_cmd = np.where(none_ok[:, None], np.where((da <= db)[:, None], pa, pb), v_cmd)
    # inside the disc: straight away from the intruder
    R_T = norm2(r)
    inside = R_T <= R_P
    if inside.any():
        away = -r / np.where(R_T > 0.0, R_T, 1.0)[:, None] * speed_pref[:, None]
        v_cmd = np.where(inside[:, None], away, v_cmd)
        in_cone = in_cone | inside
    return v_cmd, in_cone


class VelocityObstacle(Policy):
    """Velocity Obstacle: the nearest velocity to the preferred one outside the collision cone."""

    name = "vo"
    commands = CommandKind.VELOCITY

    def decide(self, t, p, v, p_T, v_T, active) -> Decision:
        ctx = self.context
        v_cmd, in_cone = velocity_obstacle_choice(
            p, p_T, v_T, ctx.preferred_velocity(p), ctx.safety_radius, ctx.min_speed, ctx.max_speed
        )
        return Decision(resolving=in_cone & active, velocity=v_cmd)
