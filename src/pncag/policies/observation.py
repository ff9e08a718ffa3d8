"""What a learned method sees and commands: the observation and the action of :mod:`pncag.envs`.

One ownship in ``D`` dimensions (2 or 3) against ``K`` intruder slots; float64, SI units:

==============================  ==========================================================================
``obs[0:D]``                    the ownship's position ``p`` [m], in the encounter's frame
``obs[D:2D]``                   its velocity ``v`` [m/s]
``obs[2D:3D]``                  the goal relative to it, ``goal - p`` [m]
then, slot ``j`` of ``K``       ``r = p_T - p`` (D) [m], ``w = v_T - v`` (D) [m/s], and ``present`` (1 or 0)
==============================  ==========================================================================

The slots hold the ``K`` nearest intruders as surveillance gives them, in their own order (``identity``: a
slot keeps its intruder while the ``K`` nearest are the same ones, which a method that holds a target or
a side needs) or nearest first (``range``); a slot without an intruder (fewer than ``K``, or one not yet
seen) is zeros with ``present = 0``. The size is ``3 D + K (2 D + 1)``
(:func:`observation_size`).

The action is the acceleration command as a fraction of the aircraft's acceleration limit, ``D`` numbers in
[-1, 1]. The aircraft flies it as it flies every method's command (:func:`pncag.sim.loop.simulate`): the
norm saturated at the limit, the along-track part removed at the edges of the speed band, and in 3-D the
vertical limits.

:class:`ObservationPolicy` flies any callable on these observations as a method of the registry, so that a
learned policy is judged by ``pncag compare`` and ``pncag campaign`` as every other method is.
"""

from __future__ import annotations

import inspect
from typing import Callable

import numpy as np

from ..core.errors import InputError
from .base import CommandKind, Decision, Policy, PolicyContext

__all__ = ["POSITION_BOUND", "SLOT_ORDERS", "SPEED_BOUND", "ObservationPolicy", "observation_bounds",
           "observation_size", "observe", "unpack"]

#: How the slots are ordered: the intruders' own order (among the nearest ``K``), or nearest first
SLOT_ORDERS = ("identity", "range")
#: The observation space's bounds on a coordinate [m] and on a velocity component [m/s]: beyond any flight
#: (an hour at 270 km/s) and any aircraft's speed
POSITION_BOUND = 1.0e9
SPEED_BOUND = 1.0e4


def observation_size(D: int, K: int) -> int:
    """The length of one observation of ``K`` slots in ``D`` dimensions."""
    return 3 * D + K * (2 * D + 1)


def observation_bounds(D: int, K: int) -> tuple[np.ndarray, np.ndarray]:
    """``(low, high)`` of one observation: :data:`POSITION_BOUND` on positions, :data:`SPEED_BOUND` on
    velocities, [0, 1] on the presence flags."""
    slot = [POSITION_BOUND] * D + [SPEED_BOUND] * D + [1.0]
    high = np.array([POSITION_BOUND] * D + [SPEED_BOUND] * D + [POSITION_BOUND] * D + slot * K)
    low = -high
    low[3 * D + 2 * D::2 * D + 1] = 0.0
    return low, high


def observe(p: np.ndarray, v: np.ndarray, goal: np.ndarray, p_T: np.ndarray, v_T: np.ndarray, K: int,
            order: str = "identity") -> np.ndarray:
    """The observations (M, n) of ownships ``p``, ``v`` (M, D) with goals ``goal`` (M, D) and intruders
    ``p_T``, ``v_T`` (M, L, D) as surveillance gives them (an absent one all NaN), in ``K`` slots: the ``K``
    nearest present intruders, in their own order (``order="identity"``, so that a slot keeps its
    intruder from step to step while the set is the same) or nearest first (``"range"``)."""
    if order not in SLOT_ORDERS:
        raise InputError(f"order: expected one of {', '.join(SLOT_ORDERS)}, found {order!r}")
    M, D = p.shape
    out = np.zeros((M, observation_size(D, K)))
    out[:, 0:D] = p
    out[:, D:2 * D] = v
    out[:, 2 * D:3 * D] = goal - p
    if p_T.ndim == 2:
        p_T, v_T = p_T[:, None], v_T[:, None]
    r = p_T - p[:, None]
    w = v_T - v[:, None]
    present = np.all(np.isfinite(r), axis=2) & np.all(np.isfinite(w), axis=2)
    rng = np.where(present, np.einsum("mkd,mkd->mk", np.where(present[..., None], r, 0.0),
                                      np.where(present[..., None], r, 0.0)), np.inf)
    nearest = np.argsort(rng, axis=1, kind="stable")[:, :K]
    if order == "identity":  # the nearest K by index, the absent ones last
        rows = np.arange(M)[:, None]
        key = np.where(present[rows, nearest], nearest, nearest + r.shape[1])
        nearest = np.take_along_axis(nearest, np.argsort(key, axis=1, kind="stable"), axis=1)
    rows = np.arange(M)[:, None]
    r, w, present = r[rows, nearest], w[rows, nearest], present[rows, nearest]
    slot = np.concatenate([np.where(present[..., None], r, 0.0), np.where(present[..., None], w, 0.0),
                           present[..., None].astype(float)], axis=2)
    n_slots = slot.shape[1]
    out[:, 3 * D:3 * D + n_slots * (2 * D + 1)] = slot.reshape(M, -1)
    return out


def unpack(obs: np.ndarray, D: int, K: int):
    """``(p, v, goal, p_T, v_T)`` of observations (M, n): the intruders (M, K, D) absolute, an empty slot NaN.

    ``goal = p + (goal - p)`` and ``p_T = p + r`` are exact to the rounding of one addition (about 1e-16 of
    the coordinates)."""
    obs = np.atleast_2d(np.asarray(obs, dtype=float))
    if obs.shape[1] != observation_size(D, K):
        raise InputError(f"observation: expected {observation_size(D, K)} numbers ({D}-D, {K} intruder slots), "
                         f"found {obs.shape[1]}")
    p, v = obs[:, 0:D], obs[:, D:2 * D]
    goal = p + obs[:, 2 * D:3 * D]
    slot = obs[:, 3 * D:].reshape(len(obs), K, 2 * D + 1)
    present = slot[..., 2 * D] > 0.5
    p_T = np.where(present[..., None], p[:, None] + slot[..., 0:D], np.nan)
    v_T = np.where(present[..., None], v[:, None] + slot[..., D:2 * D], np.nan)
    return p, v, goal, p_T, v_T


class ObservationPolicy(Policy):
    """A callable on observations, flown as a method.

    Parameters
    ----------
    act : callable
        ``act(obs) -> action``: observations (M, n) of :func:`observe` to actions (M, D), fractions of the
        acceleration limit (the layout of the module docs). A callable of one observation ((n,) to (D,)),
        say ``lambda o: model.predict(o, deterministic=True)[0]`` of Stable-Baselines3, works as well: it is
        then called row by row (``vectorized=False``).
    slots : int
        ``K``, the intruder slots the callable was trained on (the nearest ``K`` intruders are shown).
    order : str
        The slots' order it was trained on (:data:`SLOT_ORDERS`).
    dimensions : int
        The scenes it flies, 2 or 3 (its observation's).
    name : str
        The method's name in reports.
    vectorized : bool or None
        Whether ``act`` takes the batch; None tries the batch and falls back to rows when the output's
        shape is not (M, D).

    The command is decided at the start of each step and held over it, as the environment's action is;
    the ownship flies it throughout (the method is always resolving: its avoidance time is its flight time).
    The aircraft's acceleration limit must be finite (the action is a fraction of it).
    """

    name = "observed"
    commands = CommandKind.ACCELERATION
    multi = True

    def __init__(self, act: Callable, slots: int = 1, name: str | None = None, vectorized: bool | None = None,
                 order: str = "identity", dimensions: int = 2) -> None:
        if not callable(act):
            raise InputError(f"act: expected a callable on observations, found {type(act).__name__}")
        if isinstance(slots, bool) or int(slots) != slots or slots < 1:
            raise InputError(f"slots: expected a whole number of intruder slots >= 1, found {slots!r}")
        if vectorized not in (None, True, False):
            raise InputError(f"vectorized: expected True, False or None, found {vectorized!r}")
        if order not in SLOT_ORDERS:
            raise InputError(f"order: expected one of {', '.join(SLOT_ORDERS)}, found {order!r}")
        if dimensions not in (2, 3):
            raise InputError(f"dimensions: expected 2 or 3, found {dimensions!r}")
        self.dimensions = (int(dimensions),)
        self.act, self.slots, self.vectorized, self.order = act, int(slots), vectorized, order
        if name is not None:
            self.name = str(name)
        self._held = None

    def reset(self, context: PolicyContext) -> None:
        super().reset(context)
        a = context.accel_limit
        if not np.all(np.isfinite(a)):
            raise InputError(f"{self.name}: expected a finite acceleration limit (the action is a fraction of it), "
                             "found none; give the aircraft one (AircraftLimits(accel_limit=...))")
        self._a_max = np.asarray(a, dtype=float)
        self._held = None

    def actions(self, obs: np.ndarray) -> np.ndarray:
        """``act`` on observations (M, n): actions (M, D), checked."""
        M, D = len(obs), self.dimensions[0]
        out = None
        if self.vectorized is not False:
            out = np.asarray(self.act(obs), dtype=float)
            if out.shape != (M, D):
                if self.vectorized:
                    raise InputError(f"{self.name}: expected actions of shape ({M}, {D}), found {out.shape}")
                out = None
        if out is None:
            out = np.array([np.asarray(self.act(o), dtype=float).reshape(-1) for o in obs])
            if out.shape != (M, D):
                raise InputError(f"{self.name}: expected an action of {D} numbers per observation, found "
                                 f"shape {out.shape[1:]}")
        if not np.all(np.isfinite(out)):
            i = int(np.flatnonzero(~np.all(np.isfinite(out), axis=1))[0])
            raise InputError(f"{self.name}: expected a finite action, found {out[i].tolist()} for encounter {i}")
        return out

    def decide(self, t, p, v, p_T, v_T, active) -> Decision:
        obs = observe(p, v, self.context.goal, p_T, v_T, self.slots, self.order)
        self._held = self.actions(obs) * self._a_max[:, None]
        return Decision(resolving=np.ones(len(p), dtype=bool))

    def acceleration(self, p, v, p_T, v_T, a_nav) -> np.ndarray:
        return self._held

    def __repr__(self) -> str:
        target = getattr(self.act, "__qualname__", type(self.act).__name__)
        module = inspect.getmodule(self.act)
        where = f"{module.__name__}:{target}" if module is not None else target
        return f"ObservationPolicy({where}, slots={self.slots}, dimensions={self.dimensions[0]})"
