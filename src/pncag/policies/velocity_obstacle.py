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

from ..core.geometry import avoidance_direction, cross2, dot2, in_obstacle_cone, norm, norm2
from ..core.guidance3d import (ProtectionVolume, avoidance_direction3, avoidance_normal, cross3, dot3, from_sphere,
                               in_obstacle_cone3, norm3, to_sphere)
from .base import CommandKind, Decision, Policy

__all__ = ["VelocityObstacle", "strictly_inside_cone", "velocity_obstacle_choice", "velocity_obstacle_choice_3d",
           "velocity_obstacle_choice_multi"]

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
    with np.errstate(invalid="ignore"):  # an unbounded band (inf) gives no crossing: its NaN is masked
        for speed in (v_min, v_max):
            # |v_T + s u|^2 = speed^2  ->  s^2 + 2 b s + (c - speed^2) = 0
            disc = b * b - (c - speed * speed)
            root = np.sqrt(np.maximum(disc, 0.0))
            for s in (-b - root, -b + root):
                ss.append(np.where((disc >= 0.0) & (s >= 0.0), s, np.nan))
    s = np.stack(ss, axis=1)
    with np.errstate(invalid="ignore"):  # inf * 0 on an unbounded band: not finite, so never feasible
        return v_T[:, None, :] + s[..., None] * u[:, None, :], s


def _edges_2d(r, v_T, v_pref, R_P, v_min, v_max):
    """The candidates on one intruder's two cone edges (M, 12, 2), the edge projections (side -1, +1) and
    the test of whether velocities (M, C, 2) lie strictly inside its cone (M, C)."""
    cands, projections = [], []
    for side in (-1.0, 1.0):
        u = avoidance_direction(r, R_P, np.full(len(r), side))
        pts, _ = _edge_candidates(v_T, u, v_pref, v_min, v_max)
        cands.append(pts)
        projections.append(pts[:, 0, :])

    def inside(cand):
        C = cand.shape[1]
        return strictly_inside_cone(np.repeat(r[:, None, :], C, 1), cand - v_T[:, None, :], np.asarray(R_P)[:, None])

    return np.concatenate(cands, axis=1), projections, inside


def _edges_3d(r_real, v_T, v_pref, vol, v_min, v_max):
    """:func:`_edges_2d` in 3-D: the candidates on the two generators of the plane of ``r`` and
    ``v_pref - v_T`` in the sphere's frame (side +1: the normal ``n``, then -1)."""
    R = vol.sphere_radius
    r = to_sphere(r_real, vol)
    vTs = to_sphere(v_T, vol)
    w = to_sphere(v_pref, vol) - vTs
    n = avoidance_normal(r, w)
    cands, projections = [], []
    for sign in (1.0, -1.0):
        u = avoidance_direction3(r, R, sign * n)
        a = from_sphere(u, vol)  # the generator's direction in the real frame
        # s on v_T + s a: the projection of v_pref (in the sphere's frame), the apex, the band's crossings
        ss = [np.maximum(dot3(w, u), 0.0), np.zeros(len(r))]
        aa, ab, bb = dot3(a, a), dot3(a, v_T), dot3(v_T, v_T)
        # an unbounded band (inf) or an absent intruder's NaN gives no crossing: the NaN it makes is masked
        with np.errstate(invalid="ignore"):
            for speed in (v_min, v_max):
                disc = ab * ab - aa * (bb - speed * speed)
                root = np.sqrt(np.maximum(disc, 0.0))
                for sv in ((-ab - root) / aa, (-ab + root) / aa):
                    ss.append(np.where((disc >= 0.0) & (sv >= 0.0), sv, np.nan))
        sarr = np.stack(ss, axis=1)
        with np.errstate(invalid="ignore"):  # inf * 0 on an unbounded band: not finite, so never feasible
            pts = v_T[:, None, :] + sarr[..., None] * a[:, None, :]
        cands.append(pts)
        projections.append(pts[:, 0, :])
    scale = np.broadcast_to(vol.vertical_scale(), (len(r),))
    R_k = np.broadcast_to(np.asarray(R, dtype=float), (len(r),))[:, None]

    def inside(cand):
        C = cand.shape[1]
        rel = np.concatenate([cand[..., :2], cand[..., 2:] * scale[:, None, None]], axis=-1) - vTs[:, None, :]
        rr = np.repeat(r[:, None, :], C, 1)
        with np.errstate(invalid="ignore"):
            return (dot3(rr, rel) > 0.0) & (norm3(cross3(rr, rel)) < R_k * (1.0 - _SLACK) * norm3(rel))

    return np.concatenate(cands, axis=1), projections, inside


def _edge_crossings(p, p_T, v_T, present, R_P):
    """The points where an edge of one intruder's cone crosses an edge of another's, (M, 4 K (K - 1) / 2, 2):
    for each pair ``k < m`` and sides ``(-1, -1), (-1, 1), (1, -1), (1, 1)``, ``v_Tk + s u_k = v_Tm + t u_m``
    with ``s, t >= 0``; NaN where the edges are parallel or do not cross, or a slot is absent."""
    M, K, _ = p_T.shape
    r = p_T - p[:, None]
    R = np.broadcast_to(np.asarray(R_P, dtype=float), (M,))
    # u[:, k, side]: the edge directions, side -1 then +1
    u = np.stack([avoidance_direction(r, R[:, None], np.full((M, K), side)) for side in (-1.0, 1.0)], axis=2)
    kk, mm = np.triu_indices(K, 1)
    u1 = u[:, kk][:, :, :, None, :]  # (M, P, 2, 1, 2): the first edge's side
    u2 = u[:, mm][:, :, None, :, :]  # (M, P, 1, 2, 2): the second's
    d = (v_T[:, mm] - v_T[:, kk])[:, :, None, None, :]
    det = cross2(u1, u2)
    safe = np.where(det != 0.0, det, 1.0)
    s_ = cross2(d, u2) / safe
    t_ = cross2(d, u1) / safe
    ok = (det != 0.0) & (s_ >= 0.0) & (t_ >= 0.0) & (present[:, kk] & present[:, mm])[:, :, None, None]
    pts = v_T[:, kk][:, :, None, None, :] + s_[..., None] * u1
    return np.where(ok[..., None], pts, np.nan).reshape(M, -1, 2)


def velocity_obstacle_choice_multi(p, p_T, v_T, v_pref, R_P, v_min, v_max, half_height=None):
    """The velocity nearest ``v_pref`` outside the union of the intruders' velocity obstacles, within the
    speed band; ``p_T`` and ``v_T`` of shape (M, K, D) (an all-NaN slot is absent).

    The candidates are those of every present intruder's edges (the single choice's,
    :func:`velocity_obstacle_choice` and :func:`velocity_obstacle_choice_3d`) and, in the plane, the points
    where two intruders' edges cross (:func:`_edge_crossings`: the corners of the union, where the nearest
    feasible velocity lies when it is on no single edge's projection and no speed circle); one is feasible when
    it lies inside none of the cones. In the plane the choice is then exact: the boundary of the feasible set
    is made of cone edges and speed circles, and the nearest point of it is a projection onto one of them or
    a corner where two meet.
    Where none is, the edge projection inside the fewest other cones, the nearest among those; inside an
    intruder's disc (volume), the preferred speed straight away from the nearest such intruder. With one
    intruder this is the single choice, number for number. Returns ``(v_cmd, in_cone)``.
    """
    M, K, D = p_T.shape
    present = np.all(np.isfinite(p_T), axis=2)
    far = np.zeros_like(p_T)
    far[..., 0] = 1e12
    p_T = np.where(present[..., None], p_T, far + p[:, None])
    v_T = np.where(present[..., None], v_T, 0.0)
    vol = None
    if D == 3:
        vol = ProtectionVolume.sphere(R_P) if half_height is None else ProtectionVolume(R_P, half_height)
    cands = [v_pref[:, None, :]]
    projections, tests, in_cone = [], [], np.zeros(M, dtype=bool)
    for k in range(K):
        r = p_T[:, k] - p
        if D == 2:
            pts, proj, inside = _edges_2d(r, v_T[:, k], v_pref, R_P, v_min, v_max)
            in_cone |= present[:, k] & in_obstacle_cone(r, v_pref - v_T[:, k], R_P)
        else:
            pts, proj, inside = _edges_3d(r, v_T[:, k], v_pref, vol, v_min, v_max)
            in_cone |= present[:, k] & in_obstacle_cone3(to_sphere(r, vol), to_sphere(v_pref - v_T[:, k], vol),
                                                         vol.sphere_radius)
        cands.append(np.where(present[:, k, None, None], pts, np.nan))  # an absent slot offers no candidate
        projections += [(k, x) for x in proj]
        tests.append(inside)
    speed_pref = norm(v_pref)
    unit_pref = v_pref / np.where(speed_pref > 0.0, speed_pref, 1.0)[:, None]
    for speed in (v_min, v_max):
        with np.errstate(invalid="ignore"):  # an unbounded speed gives inf * 0: such candidates are not feasible
            cands.append((unit_pref * speed[:, None])[:, None, :])
    if D == 2 and K > 1:  # where two edges cross: a corner of the union, where the nearest point can lie
        cands.append(_edge_crossings(p, p_T, v_T, present, R_P))
    cand = np.concatenate(cands, axis=1)  # (M, C, D)
    speed = norm(cand)
    inside_any = np.zeros(cand.shape[:2], dtype=bool)
    with np.errstate(invalid="ignore"):  # an unbounded band's candidates (inf) are tested, and not feasible
        for k, inside in enumerate(tests):
            inside_any |= present[:, k:k + 1] & inside(cand)
    with np.errstate(invalid="ignore"):
        in_band = (speed >= v_min[:, None] * (1 - _SLACK)) & (speed <= v_max[:, None] * (1 + _SLACK))
    feasible = ~inside_any & in_band & np.all(np.isfinite(cand), axis=2)
    dist = np.where(feasible, norm(cand - v_pref[:, None, :]), np.inf)
    rows = np.arange(M)
    best = np.argmin(dist, axis=1)
    v_cmd = cand[rows, best]
    none_ok = ~np.isfinite(dist[rows, best])
    if none_ok.any():  # the edge projection inside the fewest other cones, then the nearest
        proj = np.stack([x for _, x in projections], axis=1)  # (M, 2K, D)
        count = np.zeros(proj.shape[:2])
        for k, inside in enumerate(tests):
            own = np.array([kk == k for kk, _ in projections])
            count += np.where(own[None, :], 0, present[:, k:k + 1] & inside(proj))
        ok = np.array([present[:, kk] for kk, _ in projections]).T
        score = np.where(ok, count * 1e30 + norm(proj - v_pref[:, None, :]), np.inf)
        v_cmd = np.where(none_ok[:, None], proj[rows, np.argmin(score, axis=1)], v_cmd)
    # inside a disc (the volume): straight away from the nearest such intruder
    rr = p_T - p[:, None]
    R_T = norm(rr) if D == 2 else norm(to_sphere(rr, ProtectionVolume(*(np.asarray(f, dtype=float)[..., None]
                                                                         if np.ndim(f) else f for f in vol))))
    radius = np.asarray(R_P if D == 2 else vol.sphere_radius, dtype=float)
    within = present & (R_T <= (radius[:, None] if radius.ndim else radius))
    if within.any():
        k_near = np.argmin(np.where(within, norm(rr), np.inf), axis=1)
        d = rr[rows, k_near]
        size = norm(d)
        away = -d / np.where(size > 0.0, size, 1.0)[:, None] * speed_pref[:, None]
        hit = within.any(axis=1)
        v_cmd = np.where(hit[:, None], away, v_cmd)
        in_cone = in_cone | hit
    return v_cmd, in_cone


def velocity_obstacle_choice(p, p_T, v_T, v_pref, R_P, v_min, v_max):
    """Velocity nearest ``v_pref`` outside the cone and within the speed band (module docs).

    All arrays along the first axis (M encounters). Returns ``(v_cmd, in_cone)``
    where ``in_cone`` says whether ``v_pref`` was inside the velocity obstacle.
    """
    return velocity_obstacle_choice_multi(p, p_T[:, None], v_T[:, None], v_pref, R_P, v_min, v_max)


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
    return velocity_obstacle_choice_multi(p, p_T[:, None], v_T[:, None], v_pref, R_P, v_min, v_max, half_height)


class VelocityObstacle(Policy):
    """Velocity Obstacle: the nearest velocity to the preferred one outside the collision cone (2-D, or
    3-D around PNCAG's ellipsoid: :func:`velocity_obstacle_choice_3d`)."""

    name = "vo"
    commands = CommandKind.VELOCITY
    dimensions = (2, 3)
    multi = True

    def decide(self, t, p, v, p_T, v_T, active) -> Decision:
        ctx = self.context
        if p_T.ndim == 2:
            p_T, v_T = p_T[:, None], v_T[:, None]
        v_cmd, in_cone = velocity_obstacle_choice_multi(p, p_T, v_T, ctx.preferred_velocity(p, t), ctx.safety_radius,
                                                        ctx.min_speed, ctx.max_speed,
                                                        ctx.half_height if p.shape[1] == 3 else None)
        return Decision(resolving=in_cone & active, velocity=v_cmd)
