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
from ..core.guidance3d import (ProtectionVolume, avoidance_direction3, avoidance_normal, cross3, dot3, from_sphere,
                               in_obstacle_cone3, norm3, to_sphere)
from .base import CommandKind, Decision, Policy

__all__ = ["VelocityObstacle", "strictly_inside_cone", "velocity_obstacle_choice", "velocity_obstacle_choice_3d"]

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


def velocity_obstacle_choice_3d(p, p_T, v_T, v_pref, R_P, v_min, v_max, half_height=None):
    """:func:`velocity_obstacle_choice` in 3-D, against the ellipsoid PNCAG steers around
    (:class:`~pncag.core.guidance3d.ProtectionVolume`: the one that contains the cylinder of ``R_P`` and
    ``half_height``, or the sphere of ``R_P``).

    In the sphere's frame the velocity obstacle is the cone of the sphere with its apex at ``v_T``. The
    point of its surface nearest the preferred velocity lies in the plane of ``r`` and ``v_pref - v_T``, so
    the candidates are those of the planar choice on that plane's two generators (the projection, the apex,
    the crossings of the speed band, measured in the real frame), and the preferred direction at the band's
    speeds. With the speed band active the true nearest point may leave that plane; this choice does not
    look for it. In a horizontal plane with a sphere it is the planar choice.
    """
    vol = ProtectionVolume.sphere(R_P) if half_height is None else ProtectionVolume(R_P, half_height)
    R = vol.sphere_radius
    r = to_sphere(p_T - p, vol)
    vTs = to_sphere(v_T, vol)
    w = to_sphere(v_pref, vol) - vTs
    in_cone = in_obstacle_cone3(r, w, R)
    n = avoidance_normal(r, w)
    cands = [v_pref[:, None, :]]
    edges = []
    for sign in (1.0, -1.0):
        u = avoidance_direction3(r, R, sign * n)
        a = from_sphere(u, vol)  # the generator's direction in the real frame
        # s on v_T + s a: the projection of v_pref (in the sphere's frame), the apex, the band's crossings
        ss = [np.maximum(dot3(w, u), 0.0), np.zeros(len(r))]
        aa, ab, bb = dot3(a, a), dot3(a, v_T), dot3(v_T, v_T)
        for speed in (v_min, v_max):
            disc = ab * ab - aa * (bb - speed * speed)
            root = np.sqrt(np.maximum(disc, 0.0))
            for sv in ((-ab - root) / aa, (-ab + root) / aa):
                ss.append(np.where((disc >= 0.0) & (sv >= 0.0), sv, np.nan))
        sarr = np.stack(ss, axis=1)
        pts = v_T[:, None, :] + sarr[..., None] * a[:, None, :]
        cands.append(pts)
        edges.append(pts[:, 0, :])
    speed_pref = norm3(v_pref)
    unit_pref = v_pref / np.where(speed_pref > 0.0, speed_pref, 1.0)[:, None]
    for speed in (v_min, v_max):
        cands.append((unit_pref * speed[:, None])[:, None, :])
    cand = np.concatenate(cands, axis=1)  # (M, K, 3)
    K = cand.shape[1]
    scale = np.broadcast_to(vol.vertical_scale(), (len(r),))
    rel = np.concatenate([cand[..., :2], cand[..., 2:] * scale[:, None, None]], axis=-1) - vTs[:, None, :]
    speed = norm3(cand)
    rr = np.repeat(r[:, None, :], K, 1)
    with np.errstate(invalid="ignore"):
        R_k = np.broadcast_to(np.asarray(R, dtype=float), (len(r),))[:, None]
        inside = (dot3(rr, rel) > 0.0) & (norm3(cross3(rr, rel)) < R_k * (1.0 - _SLACK) * norm3(rel))
        in_band = (speed >= v_min[:, None] * (1 - _SLACK)) & (speed <= v_max[:, None] * (1 + _SLACK))
    feasible = ~inside & in_band & np.all(np.isfinite(cand), axis=2)
    dist = np.where(feasible, norm3(cand - v_pref[:, None, :]), np.inf)
    rows = np.arange(len(r))
    best = np.argmin(dist, axis=1)
    v_cmd = cand[rows, best]
    none_ok = ~np.isfinite(dist[rows, best])
    if none_ok.any():
        da, db = norm3(edges[0] - v_pref), norm3(edges[1] - v_pref)
        v_cmd = np.where(none_ok[:, None], np.where((da <= db)[:, None], edges[0], edges[1]), v_cmd)
    inside_volume = norm3(r) <= R
    if inside_volume.any():
        away = -(p_T - p) / np.where(norm3(p_T - p) > 0.0, norm3(p_T - p), 1.0)[:, None] * speed_pref[:, None]
        v_cmd = np.where(inside_volume[:, None], away, v_cmd)
        in_cone = in_cone | inside_volume
    return v_cmd, in_cone


class VelocityObstacle(Policy):
    """Velocity Obstacle: the nearest velocity to the preferred one outside the collision cone (2-D, or
    3-D around PNCAG's ellipsoid: :func:`velocity_obstacle_choice_3d`)."""

    name = "vo"
    commands = CommandKind.VELOCITY
    dimensions = (2, 3)

    def decide(self, t, p, v, p_T, v_T, active) -> Decision:
        ctx = self.context
        args = (p, p_T, v_T, ctx.preferred_velocity(p, t), ctx.safety_radius, ctx.min_speed, ctx.max_speed)
        if p.shape[1] == 3:
            v_cmd, in_cone = velocity_obstacle_choice_3d(*args, ctx.half_height)
        else:
            v_cmd, in_cone = velocity_obstacle_choice(*args)
        return Decision(resolving=in_cone & active, velocity=v_cmd)
