"""PNCAG against several intruders at once: which cone to steer around, and on which side.

The paper's law avoids one obstacle: it steers the relative velocity ``v_rel = v - v_T`` onto the nearer
tangent of the obstacle's cone (the collision avoidance vector). With ``K`` intruders, each has its own
cone, in its own relative velocity. In the ownship's velocity space the cone of intruder ``k`` is the
velocity obstacle ``VO_k = {v : v - v_Tk in cone_k}``, and the ownship is clear of every intruder where
its velocity lies outside all of them.

The choice made here (:func:`choose_avoidance`):

1. **The most urgent intruder** ``j`` is, among those whose cone holds the relative velocity, the one the
   ownship would reach first: the smallest time to its protection circle on the straight paths
   (:func:`time_to_circle`), the range breaking a tie.
2. **Its two tangents** give two target velocities of the ownship. PNCAG's command is normal to
   ``v_rel``, so it turns ``v_rel`` at constant length: the target on side ``s`` is
   ``v_s = v_Tj + |v - v_Tj| u_s``, ``u_s`` the unit tangent direction (:func:`avoidance_direction`).
3. **A side clear of every other cone** is taken: ``v_s - v_Tk`` outside ``cone_k`` for every ``k != j``
   (:func:`penetration`: how far inside, as a miss-distance deficit). Where both sides are clear, the
   nearer one, as with one intruder (:func:`avoidance_side`); where one is, that one.
4. **The fallback**, where neither side clears every cone: the side whose deepest penetration of the other
   cones is smaller (the nearer side on a tie), and the choice is flagged so that it can be counted.

With one intruder this is the planar law's choice exactly: the most urgent is that intruder and the
nearer side is clear of the empty set of other cones.

Two refinements, the robust PNCAG's (R5) (docs/theory-robust.md), both off by default:

* **The graze** (``graze`` = ``epsilon``): an intruder whose straight-line miss falls short of its radius by
  at most ``epsilon R`` is not the most urgent while another is deeper in conflict. The one-sided command
  of (R2) holds ``v_rel`` on the target's tangent, a hair inside the cone; without the tolerance the
  grazed target stays the earliest to be reached, and a second intruder, deep in conflict behind the
  plan, waits until it is nearer than the law can turn.
* **The reachable side** (``accel_limit`` = ``a``): PNCAG turns ``v_rel`` at constant length, at a rate of
  at most ``a / |v_rel|``, so the target's side ``s`` takes at least ``T_s = phi_s |v_rel| / a``,
  ``phi_s`` the angle from ``v_rel`` to the tangent ``u_s``. The far side is taken (step 3 or 4) only
  where ``T_far`` is no longer than the straight path takes to the target's circle
  (:func:`time_to_circle`; 0 on it). Near the circle the far tangent lies almost behind ``v_rel``, and a
  turn onto it flies through the intruder.

**In 3-D** (vectors of 3 components, in the frame where the protection volume is a sphere:
:func:`~pncag.core.guidance3d.to_sphere`) the cone's generators form a circle, and the single law flies the
one in the plane of ``r`` and ``v_rel``, the avoidance plane of normal ``n``
(:func:`~pncag.core.guidance3d.avoidance_normal`). The two sides are the two generators of that plane:
``n`` (the nearer, ``side = +1``) and ``-n`` (``side = -1``, the far one), each
:func:`~pncag.core.guidance3d.avoidance_direction3`; the rest is the same.

Pure, batched functions in SI units.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .geometry import avoidance_direction, avoidance_side, cross2, dot, norm
from .guidance3d import avoidance_direction3, avoidance_normal, cross3, norm3

__all__ = ["SIDE_RULES", "MultiChoice", "choose_avoidance", "penetration", "time_to_circle"]

#: How :func:`choose_avoidance` picks the side: clear of the other cones, or always the nearer
SIDE_RULES = ("clear", "nearer")


class MultiChoice(NamedTuple):
    """The choice of :func:`choose_avoidance`: the intruder ``index`` (M,) (-1 where no cone holds the
    relative velocity), its ``side`` (M,) (+1 left, -1 right, as :func:`avoidance_side`), whether the
    ``fallback`` was taken (M,), and the chosen target's deepest penetration of the other cones (M,) [m]."""

    index: np.ndarray
    side: np.ndarray
    fallback: np.ndarray
    worst: np.ndarray


def penetration(r: np.ndarray, w: np.ndarray, R) -> np.ndarray:
    """How far the straight relative path ``r - w t`` (``r = p_T - p``, ``w = v - v_T``, shape (..., 2) or (..., 3))
    passes inside the circle of radius ``R``: ``R - miss`` where the intruder is ahead (``r . w > 0``) and
    the miss distance ``|r x w| / |w|`` is below ``R``; 0 elsewhere. Inside the circle already: ``R``."""
    r = np.asarray(r, dtype=float)
    w = np.asarray(w, dtype=float)
    R = np.asarray(R, dtype=float)
    speed = norm(w)
    c = np.abs(cross2(r, w)) if r.shape[-1] == 2 else norm3(cross3(r, w))
    miss = c / np.where(speed > 0.0, speed, 1.0)
    ahead = dot(r, w) > 0.0
    inside = norm(r) < R
    return np.where(inside, R, np.where(ahead & (speed > 0.0), np.maximum(R - miss, 0.0), 0.0))


def time_to_circle(r: np.ndarray, w: np.ndarray, R) -> np.ndarray:
    """When the straight relative path enters the circle of radius ``R`` [s]: the smaller root of
    ``|r - w t| = R`` with ``r = p_T - p``, ``w = v - v_T``; 0 inside; inf where it never does."""
    r = np.asarray(r, dtype=float)
    w = np.asarray(w, dtype=float)
    R = np.asarray(R, dtype=float)
    a = dot(w, w)
    b = dot(r, w)
    c = dot(r, r) - R * R
    disc = b * b - a * c
    hits = (a > 0.0) & (b > 0.0) & (disc >= 0.0)
    t = (b - np.sqrt(np.maximum(disc, 0.0))) / np.where(a > 0.0, a, 1.0)
    return np.where(c <= 0.0, 0.0, np.where(hits, np.maximum(t, 0.0), np.inf))


def choose_avoidance(r: np.ndarray, v: np.ndarray, v_T: np.ndarray, R, active=None, rule: str = "clear",
                     graze: float = 0.0, accel_limit=None) -> MultiChoice:
    """The intruder to steer around and the side (see the module docs).

    Parameters
    ----------
    r : ndarray, shape (M, K, D), D = 2 or 3
        Intruder positions relative to the ownship, ``p_Tk - p`` [m]; in 3-D in the sphere's frame.
    v : ndarray, shape (M, D)
        Ownship velocity [m/s].
    v_T : ndarray, shape (M, K, D)
        Intruder velocities [m/s].
    R : float or ndarray, shape (M, K)
        Protection radii [m].
    active : ndarray of bool, shape (M, K), optional
        The intruders the ownship knows of (within its sensor's range; padding slots False). Default all.
    rule : {"clear", "nearer"}
        ``"clear"``: steps 3-4 of the module docs. ``"nearer"``: always the nearer side (step 3 skipped);
        the fallback flags where it is not clear of the other cones.
    graze : float
        ``epsilon`` >= 0 of the graze (module docs): the most urgent is chosen among the intruders that
        penetrate by more than ``epsilon R``, where one does. 0 (default): among all in conflict.
    accel_limit : float or ndarray, shape (M,), optional
        ``a`` [m/s^2] of the reachable side (module docs): the far side only where the turn onto it at ``a``
        ends before the target's circle. None (default): every side is reachable.

    Returns
    -------
    MultiChoice
        In 2-D ``side`` is the tangent (+1 left, -1 right); in 3-D it multiplies the nearer avoidance
        plane's normal ``n`` of the chosen intruder (+1: ``n``, the single law's; -1: ``-n``).
    """
    r = np.asarray(r, dtype=float)
    v = np.asarray(v, dtype=float)
    v_T = np.asarray(v_T, dtype=float)
    M, K, D = r.shape
    R = np.broadcast_to(np.asarray(R, dtype=float), (M, K))
    active = np.ones((M, K), dtype=bool) if active is None else np.asarray(active, dtype=bool)
    w = v[:, None, :] - v_T
    deficit = penetration(r, w, R)
    conflict = active & (deficit > 0.0)
    urgent = conflict
    if graze > 0.0:  # a grazed intruder is not the most urgent while another is deeper in conflict
        deep = conflict & (deficit > graze * R)
        urgent = np.where(deep.any(axis=1, keepdims=True), deep, conflict)
    t_hit = np.where(urgent, time_to_circle(r, w, R), np.inf)
    rng_ = np.where(urgent, norm(r), np.inf)
    # the most urgent: the earliest entry, then the nearest (lexicographic), then the lowest index
    order = np.lexsort((np.arange(K)[None, :].repeat(M, 0), rng_, t_hit), axis=1)
    j = order[:, 0]
    rows = np.arange(M)
    any_conflict = conflict[rows, j]
    rj, wj, vTj, Rj = r[rows, j], w[rows, j], v_T[rows, j], R[rows, j]
    if D == 2:
        nearer = avoidance_side(rj, wj)
        direction = lambda side: avoidance_direction(rj, Rj, side)  # noqa: E731
    else:
        nearer = np.ones(M)
        n = avoidance_normal(rj, wj)
        direction = lambda side: avoidance_direction3(rj, Rj, side[:, None] * n)  # noqa: E731
    speed = norm(wj)[:, None]
    worst, u = {}, {}
    for s in (1.0, -1.0):
        u[s] = direction(np.full(M, s))
        target = vTj + speed * u[s]  # the ownship's velocity on side s
        d = penetration(r, target[:, None, :] - v_T, R)
        others = active & (np.arange(K)[None, :] != j[:, None])
        worst[s] = np.where(others, d, 0.0).max(axis=1) if K > 1 else np.zeros(M)
    near_worst = np.where(nearer > 0, worst[1.0], worst[-1.0])
    far_worst = np.where(nearer > 0, worst[-1.0], worst[1.0])
    near_clear = near_worst <= 0.0
    far_clear = far_worst <= 0.0
    if accel_limit is not None:  # the far side only where the turn onto it ends before the target's circle
        u_far = np.where((nearer > 0)[:, None], u[-1.0], u[1.0])
        far_turn = np.arccos(np.clip(dot(wj, u_far) / np.where(speed[:, 0] > 0.0, speed[:, 0], 1.0), -1.0, 1.0))
        with np.errstate(divide="ignore", invalid="ignore"):
            t_turn = np.where(far_turn > 0.0, far_turn * speed[:, 0] / np.asarray(accel_limit, dtype=float), 0.0)
        reachable = t_turn <= t_hit[rows, j]  # the target's time to its circle (inf where there is no target)
        far_clear = far_clear & reachable
        far_worst = np.where(reachable, far_worst, np.inf)
    take_far = (~near_clear & far_clear) | (~near_clear & ~far_clear & (far_worst < near_worst))
    if rule == "nearer":
        take_far = np.zeros(M, dtype=bool)
        far_clear = np.zeros(M, dtype=bool)
    side = np.where(take_far, -nearer, nearer)
    fallback = any_conflict & ~near_clear & ~far_clear
    chosen_worst = np.where(take_far, far_worst, near_worst)
    return MultiChoice(index=np.where(any_conflict, j, -1), side=np.where(any_conflict, side, nearer),
                       fallback=fallback, worst=np.where(any_conflict, chosen_worst, 0.0))
