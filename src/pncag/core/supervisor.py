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

__all__ = ["Episode", "episode_gain", "next_mode", "start_episode", "transition"]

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
    """

    side: np.ndarray
    theta_0: np.ndarray
    xi_0: np.ndarray
    nav_constant: np.ndarray
    fallback: np.ndarray


def transition(mode, r, v_rel, R_P, active=True):
    """One step of Table 1: the new mode and where avoidance starts and ends.

    Parameters
    ----------
    mode : ndarray of int8, shape (M,)
        Current :class:`~pncag.core.guidance.Mode`.
    r, v_rel : ndarray, shape (M, 2)
        Line of sight and relative velocity at the start of the step.
    R_P : float or ndarray, shape (M,)
    active : bool or ndarray of bool, shape (M,)
        Encounters still running; the others keep their mode.

    Returns
    -------
    new_mode, entering, leaving : ndarray, shape (M,)
    """
    mode = np.asarray(mode, dtype=np.int8)
    new_mode = np.where(active, next_mode(mode, r, v_rel, R_P), mode).astype(np.int8)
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


def start_episode(r, v_rel, v_T, R_P, gains) -> Episode:
    """Start avoidance episodes: side, theta_0, xi_0 and N for each row.

    Parameters
    ----------
    r, v_rel, v_T : ndarray, shape (M, 2)
        Line of sight, relative velocity and obstacle velocity at the start of the episode.
    R_P : float or ndarray, shape (M,)
    gains : Gain or sequence of Gain
        One for all rows, or one per row.
    """
    r = np.atleast_2d(np.asarray(r, dtype=float))
    v_rel = np.atleast_2d(np.asarray(v_rel, dtype=float))
    v_T = np.atleast_2d(np.asarray(v_T, dtype=float))
    M = r.shape[0]
    R_P = np.broadcast_to(np.asarray(R_P, dtype=float), (M,))
    per_row = list(gains) if isinstance(gains, (list, tuple)) else [gains] * M
    side = avoidance_side(r, v_rel)
    theta_0 = avoidance_angle(r, R_P, side)
    xi_0 = wrap_angle(theta_0 - np.arctan2(v_rel[:, 1], v_rel[:, 0]))
    N = np.empty(M)
    fallback = np.zeros(M, dtype=bool)
    for i in range(M):
        N[i], fallback[i] = episode_gain(per_row[i], r[i], v_rel[i], v_T[i], float(R_P[i]), float(side[i]))
    return Episode(side=side, theta_0=theta_0, xi_0=xi_0, nav_constant=N, fallback=fallback)
