"""The PNCAG supervisor: the mode transition of Table 1 and the start of an avoidance episode.

This is the one copy of the supervisor. The NumPy simulator, the policies and the BlueSky plugin call
it; the compiled engine (:mod:`pncag.sim.kernels`) has a hand-shaped copy that the test suite compares
with these functions, state by state.

Each step of a closed loop:

1. :func:`next_mode` decides the mode from the states at the start of the step (Table 1, sec. 2.2):
   navigation switches to avoidance when ``v_rel`` enters the obstacle cone; avoidance switches back
   only when the three sufficient conditions hold (:func:`~pncag.core.guidance.avoidance_complete`).
2. Where avoidance starts, :func:`start_episode` latches the tangent (left or right, ties to the right
   turn: :func:`~pncag.core.geometry.avoidance_side`), its direction ``theta_0`` (40), the heading
   error ``xi_0`` (7) and the navigation constant of the episode (:func:`episode_gain`).
3. The command (:func:`~pncag.core.guidance.pncag_command`) is evaluated at every RK4 stage with the
   latched side and N.

**No root of (33)-(34).** For some geometries (for instance a re-entry into avoidance with ``xi_0``
near 0 and an intruder several times faster than the relative speed) the paper's conditions have no
root with ``N > 1``. The episode then flies the direct optimum ``1 + 1/sqrt(1 - K)`` of the same cost
(19), and :attr:`Episode.fallback` is True. The NumPy simulator, the policy, the engine and the plugin
all do this, so a campaign of many encounters never stops on one geometry, and each result counts its
fallback episodes.

Notation follows the paper (see :mod:`pncag.core.geometry`).

References
----------
.. [1] S.-C. Han and H. Bang, "Proportional navigation-based optimal collision avoidance for UAVs",
   2004.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .gains import (
    DirectOptimalGain,
    FixedGain,
    Gain,
    NoOptimalGainError,
    PaperOptimalGain,
    closed_form_optimum,
    paper_optimal_nav_constant,
)
from .geometry import avoidance_angle, avoidance_side, wrap_angle
from .guidance import Mode, next_mode
from .guidance3d import ProtectionVolume, avoidance_normal, cross3, dot3, next_mode3, norm3, to_sphere

__all__ = ["Episode", "conflict_gate", "episode_gain", "next_mode", "plane_axes", "start_episode", "transition"]

_AVOID = int(Mode.AVOIDANCE)


class Episode(NamedTuple):
    """What is latched when an avoidance episode starts (arrays, batched like the inputs).

    Attributes
    ----------
    side : ndarray
        Tangent: +1 left (``theta = phi + gamma``), -1 right.
    theta_0 : ndarray
        Direction of the collision avoidance vector then [rad].
    xi_0 : ndarray
        Heading error ``theta_0 - psi_rel`` (7), wrapped to (-pi, pi] [rad].
    nav_constant : ndarray
        N for the episode.
    fallback : ndarray of bool
        True where (33)-(34) had no root and N is the direct optimum.
    normal : ndarray, shape (M, 3), or None
        In 3-D, the unit normal of the avoidance plane (:func:`~pncag.core.guidance3d.avoidance_normal`);
        ``side``, ``theta_0`` and ``xi_0`` are then measured in that plane (see :func:`start_episode`).
    """

    side: np.ndarray
    theta_0: np.ndarray
    xi_0: np.ndarray
    nav_constant: np.ndarray
    fallback: np.ndarray
    normal: np.ndarray | None = None


def conflict_gate(r, v_rel, detection_range=math.inf, look_ahead=math.inf, r_real=None, radius=None) -> np.ndarray:
    """Where a conflict may start avoidance: the intruder is within ``detection_range`` (of the real line
    of sight ``r_real``, default ``r``), and the straight-line closest approach ``t_cpa = r . v_rel /
    |v_rel|^2`` is at most ``look_ahead`` seconds ahead, or, given the ``radius`` of the circle (sphere) in
    the frame of ``r``, the straight path enters it within ``look_ahead`` (the time to the loss of
    separation, BlueSky's ``tin``). Without the second, two aircraft that close slowly are each other's
    conflict only once they are inside the circle, where no episode starts: at 17 m/s of closure and a
    miss of 5 km, the circle of 9,260 m is reached 450 s before the closest approach. Any dimension; True
    everywhere by default (the paper's aircraft sees every intruder at any range and acts on any
    conflict)."""
    r = np.asarray(r, dtype=float)
    v_rel = np.asarray(v_rel, dtype=float)
    gate = np.ones(r.shape[:-1], dtype=bool)
    if math.isfinite(detection_range):
        rr = r if r_real is None else np.asarray(r_real, dtype=float)
        gate &= np.sqrt(np.sum(rr * rr, axis=-1)) <= detection_range
    if math.isfinite(look_ahead):
        w2 = np.sum(v_rel * v_rel, axis=-1)
        b = np.sum(r * v_rel, axis=-1)
        soon = b <= look_ahead * w2
        if radius is not None:  # or the circle entered within the look-ahead
            c = np.sum(r * r, axis=-1) - np.asarray(radius, dtype=float) ** 2
            disc = b * b - w2 * c
            t_in = (b - np.sqrt(np.maximum(disc, 0.0))) / np.where(w2 > 0.0, w2, 1.0)
            soon |= (c <= 0.0) | ((w2 > 0.0) & (b > 0.0) & (disc >= 0.0) & (t_in <= look_ahead))
        gate &= soon
    return gate


def transition(mode, r, v_rel, R_P, active=True, *, volume: ProtectionVolume | None = None,
               detection_range: float = math.inf, look_ahead: float = math.inf, may_enter=True):
    """One step of Table 1: the new mode and where avoidance starts and ends.

    Parameters
    ----------
    mode : ndarray of int8, shape (M,)
        Current :class:`~pncag.core.guidance.Mode`.
    r, v_rel : ndarray, shape (M, 2) or (M, 3)
        Line of sight and relative velocity at the start of the step.
    R_P : float or ndarray, shape (M,)
        The safety radius (2-D), or the horizontal radius of ``volume``'s cylinder (3-D).
    active : bool or ndarray of bool, shape (M,)
        Encounters still running; the others keep their mode.
    volume : ProtectionVolume, optional
        In 3-D, the protection volume (default the sphere of ``R_P``); the cone is the one of its
        ellipsoid (:mod:`pncag.core.guidance3d`).
    detection_range, look_ahead : float
        Avoidance starts only where the intruder is within ``detection_range`` [m] and the conflict within
        ``look_ahead`` [s] (:func:`conflict_gate`). Leaving avoidance is not gated.
    may_enter : bool or ndarray of bool, shape (M,)
        A further condition of entry (the 3-D conflict, where the resolution is confined to the horizontal
        plane and this transition sees the horizontal components only).

    Returns
    -------
    new_mode, entering, leaving : ndarray, shape (M,)
    """
    mode = np.asarray(mode, dtype=np.int8)
    r = np.asarray(r, dtype=float)
    v_rel = np.asarray(v_rel, dtype=float)
    if r.shape[-1] == 3:
        volume = ProtectionVolume.sphere(R_P) if volume is None else volume
        rs, vs = to_sphere(r, volume), to_sphere(v_rel, volume)
        gate = conflict_gate(rs, vs, detection_range, look_ahead, r_real=r, radius=volume.sphere_radius) & may_enter
        proposed = next_mode3(mode, rs, vs, volume.sphere_radius, gate)
    else:
        gate = conflict_gate(r, v_rel, detection_range, look_ahead, radius=R_P) & may_enter
        proposed = next_mode(mode, r, v_rel, R_P, gate)
    new_mode = np.where(active, proposed, mode).astype(np.int8)
    entering = (new_mode == _AVOID) & (mode != _AVOID)
    leaving = (new_mode != _AVOID) & (mode == _AVOID)
    return new_mode, entering, leaving


def episode_gain(gain: Gain, r, v_rel, v_T, R_P: float, side: float) -> tuple[float, bool]:
    """N of one avoidance episode and whether it is the fallback (see the module docs).

    ``r``, ``v_rel`` and ``v_T`` are 2-vectors at the start of the episode; ``side`` is the tangent
    chosen, whose direction is theta_0 of (33)-(34).
    """
    if isinstance(gain, (FixedGain, DirectOptimalGain)):
        return gain.nav_constant, False
    if not isinstance(gain, PaperOptimalGain):
        raise TypeError(f"gain: expected FixedGain, PaperOptimalGain or DirectOptimalGain, found {type(gain).__name__}")
    theta_0 = float(avoidance_angle(np.asarray(r, dtype=float), R_P, side))
    try:
        return paper_optimal_nav_constant(
            gain.weight,
            theta_0=theta_0,
            psi_rel_0=math.atan2(v_rel[1], v_rel[0]),
            rel_speed=math.hypot(v_rel[0], v_rel[1]),
            obstacle_speed=math.hypot(v_T[0], v_T[1]),
            obstacle_heading=math.atan2(v_T[1], v_T[0]),
        ).N, False
    except NoOptimalGainError:
        return closed_form_optimum(gain.weight), True


def start_episode(r, v_rel, v_T, R_P, gains, volume: ProtectionVolume | None = None, side=None) -> Episode:
    """Start avoidance episodes: side, theta_0, xi_0 and N for each row.

    Parameters
    ----------
    r, v_rel, v_T : ndarray, shape (M, 2) or (M, 3)
        Line of sight, relative velocity and obstacle velocity at the start of the episode.
    R_P : float or ndarray, shape (M,)
    gains : Gain or sequence of Gain
        One for all rows, or one per row.
    volume : ProtectionVolume, optional
        In 3-D, the protection volume (default the sphere of ``R_P``).
    side : ndarray, shape (M,), optional
        The side chosen by another rule (several intruders: :func:`pncag.core.multi.choose_avoidance`):
        in 2-D the tangent, +1 or -1, instead of the nearer one; in 3-D a factor of the avoidance plane's
        normal (-1 flies the far generator of the plane). Default: the nearer side, the single law's.

    Notes
    -----
    In 3-D the episode latches the normal ``n`` of the avoidance plane, and (33)-(34) are solved in that
    plane: the vectors (in the sphere's frame) are expressed in the plane's axes ``e1`` (east made normal
    to ``n``) and ``e2 = n_up x e1`` (``n_up``: ``n`` turned upward), the obstacle's velocity projected on
    it, and ``side`` is +1 where ``n = n_up``. In a horizontal plane ``e1, e2`` are east and north, and every
    number is the planar one.
    """
    r = np.atleast_2d(np.asarray(r, dtype=float))
    v_rel = np.atleast_2d(np.asarray(v_rel, dtype=float))
    v_T = np.atleast_2d(np.asarray(v_T, dtype=float))
    M = r.shape[0]
    normal = None
    if r.shape[-1] == 3:
        volume = ProtectionVolume.sphere(R_P) if volume is None else volume
        r, v_rel, v_T = (to_sphere(x, volume) for x in (r, v_rel, v_T))
        R_P = volume.sphere_radius
        normal = avoidance_normal(r, v_rel)
        if side is not None:
            normal = normal * np.asarray(side, dtype=float).reshape(M, 1)
        e1, e2, up = plane_axes(normal)
        r, v_rel, v_T = (np.stack([dot3(x, e1), dot3(x, e2)], axis=-1) for x in (r, v_rel, v_T))
        side = np.where(up, 1.0, -1.0)
    else:
        side = avoidance_side(r, v_rel) if side is None else np.asarray(side, dtype=float).reshape(M)
    R_P = np.broadcast_to(np.asarray(R_P, dtype=float), (M,))
    per_row = list(gains) if isinstance(gains, (list, tuple)) else [gains] * M
    theta_0 = avoidance_angle(r, R_P, side)
    xi_0 = wrap_angle(theta_0 - np.arctan2(v_rel[:, 1], v_rel[:, 0]))
    N = np.empty(M)
    fallback = np.zeros(M, dtype=bool)
    for i in range(M):
        N[i], fallback[i] = episode_gain(per_row[i], r[i], v_rel[i], v_T[i], float(R_P[i]), float(side[i]))
    return Episode(side=side, theta_0=theta_0, xi_0=xi_0, nav_constant=N, fallback=fallback, normal=normal)


def plane_axes(normal) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Axes ``e1, e2`` of the planes of unit normals ``normal`` (M, 3), and where ``normal`` points up.

    ``n_up`` is the normal turned upward (z >= 0); ``e1`` is east made normal to it (north where east is
    normal to the plane), and ``e2 = n_up x e1``. For a horizontal plane they are exactly east and north.
    """
    n = np.asarray(normal, dtype=float)
    up = n[..., 2] >= 0.0
    n_up = np.where(up[..., None], n, -n)
    east = np.zeros_like(n_up)
    east[..., 0] = 1.0
    e1 = east - n_up[..., 0:1] * n_up
    size = norm3(e1)
    north = np.zeros_like(n_up)
    north[..., 1] = 1.0
    alt = north - n_up[..., 1:2] * n_up
    use_north = size < 1e-6
    e1 = np.where(use_north[..., None], alt, e1)
    e1 = e1 / np.where(use_north, norm3(alt), size)[..., None]
    return e1, cross3(n_up, e1), up
