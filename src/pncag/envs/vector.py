"""``M`` encounters stepped at once on a compiled kernel: Gymnasium's vector API for ``pncag/Encounter-v0``.

:class:`EncounterVectorEnv` is ``M`` copies of :class:`~pncag.envs.encounter.EncounterEnv` whose world
(:class:`~pncag.envs.world.World`) is one Numba kernel over the encounters
(:func:`~pncag.envs.kernels.step_kernel`, both cores): the same RK4 step of the held command, the same limits at each stage, the same Hermite closest
approaches, NMAC, loss of separation and well clear, and the same observation; the tests hold it to the
NumPy world. It flies the generator's encounters (2-D or 3-D, one or several intruders at constant
velocity) with perfect surveillance; the encounter model, recorded tracks and trackers are the single
environment's.

Encounters are drawn in blocks of :data:`BLOCK` from the environment's seed (the generator's vectorised
draws), and a finished sub-environment takes the next one. Autoreset is Gymnasium's ``NEXT_STEP``: the
step after an episode ends returns the next episode's first observation, with reward 0 and neither flag.
"""

from __future__ import annotations

import math

import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from ..core.errors import InputError
from ..policies.observation import observation_bounds
from ..scenarios.generator import generate_encounters, generate_encounters_3d
from ..scenarios.geometries import k_intruder_encounters
from .config import EnvConfig, config_from
from .encounter import discrete_command, reward_of
from .kernels import observe_kernel, step_kernel

__all__ = ["BLOCK", "EncounterVectorEnv"]

#: Encounters drawn at a time
BLOCK = 4096


class EncounterVectorEnv(VectorEnv):
    """``M`` generated encounters stepped at once (see the module docs).

    ``EncounterVectorEnv(num_envs, config)`` or ``EncounterVectorEnv(num_envs, **options)`` with the fields of
    :class:`~pncag.envs.config.EnvConfig` (``source = "generated"``, ``surveillance = "perfect"``);
    ``gymnasium.make_vec("pncag/Encounter-v0", num_envs, vectorization_mode="vector_entry_point", **options)``.
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, config: EnvConfig | None = None, **options) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            raise InputError(f"num_envs: expected a whole number >= 1, found {num_envs!r}")
        if config is not None and options:
            raise InputError("options: expected an EnvConfig or its fields as keywords, found both")
        self.config = c = config if config is not None else config_from(EnvConfig, options)
        if c.source != "generated":
            raise InputError(f"source: expected 'generated' on the vector environment (the compiled kernel flies "
                             f"constant-velocity intruders), found {c.source!r}; use gymnasium.make_vec with "
                             f"vectorization_mode='sync' for the others")
        if c.surveillance != "perfect":
            raise InputError(f"surveillance: expected 'perfect' on the vector environment, found {c.surveillance!r}; "
                             f"use gymnasium.make_vec with vectorization_mode='sync' for a tracker")
        if abs(c.t_max / c.dt - round(c.t_max / c.dt)) > 1e-9:
            raise InputError(f"t_max: expected a whole number of steps of dt = {c.dt:g} s on the vector environment, "
                             f"found {c.t_max:g} s")
        self.num_envs = M = num_envs
        D = c.dimensions
        self.single_observation_space = spaces.Box(*observation_bounds(D, c.slots), dtype=np.float64)
        self.single_action_space = (spaces.Box(-1.0, 1.0, (D,), np.float64) if c.action == "continuous"
                                    else spaces.Discrete(c.discrete_actions))
        self.observation_space = batch_space(self.single_observation_space, M)
        self.action_space = batch_space(self.single_action_space, M)
        K = c.intruders
        self.p, self.v, self.goal = (np.zeros((M, D)) for _ in range(3))
        self.pT, self.vT = np.zeros((M, K, D)), np.zeros((M, K, D))
        self.speed0, self.v_lo, self.v_hi = np.ones(M), np.zeros(M), np.zeros(M)
        self.arrival, self.t = np.full(M, np.nan), np.zeros(M)
        self.min_sep = np.full((M, K), np.inf)
        self.steps = np.zeros(M, dtype=np.int64)
        self.done = np.zeros(M, dtype=bool)
        self._obs = np.zeros((M, self.single_observation_space.shape[0]))
        self._out = dict(arrived=np.zeros(M, bool), nmac=np.zeros(M, bool), los=np.zeros(M, bool),
                         well_clear=np.zeros(M, bool), effort=np.zeros(M), gained=np.zeros(M))
        self._work = np.empty((M, 15, D))
        self._rng_work, self._order_work = np.empty((M, K)), np.empty((M, K), dtype=np.int64)
        self._block, self._next = None, 0
        self._rng = np.random.default_rng()
        lim = c.limits
        self._envelope = lim.min_speed_ratio > 0.0 or math.isfinite(lim.max_speed_ratio)
        self._H = 0.0 if D == 2 else float(c.half_height)

    def _draw(self, n: int):
        """``n`` encounters: ``(p, v, goal, pT, vT)``, (n, D) and (n, K, D)."""
        c = self.config
        parts = []
        while sum(len(x[0]) for x in parts) < n:
            if self._block is None or self._next >= len(self._block[0]):
                if c.intruders > 1:
                    self._block = k_intruder_encounters(BLOCK, c.intruders, int(self._rng.integers(2**31 - 1)),
                                                        c.safety_radius)
                else:
                    g = (generate_encounters(BLOCK, self._rng, c.encounter_set, c.safety_radius) if c.dimensions == 2
                         else generate_encounters_3d(BLOCK, self._rng, c.encounter_set, c.safety_radius, c.half_height))
                    self._block = (g.ownship_position, g.ownship_velocity, g.goal, g.intruder_position[:, None],
                                   g.intruder_velocity[:, None])
                self._next = 0
            take = min(n - sum(len(x[0]) for x in parts), len(self._block[0]) - self._next)
            parts.append(tuple(x[self._next:self._next + take] for x in self._block))
            self._next += take
        return tuple(np.concatenate([x[j] for x in parts]) for j in range(5))

    def _start(self, rows: np.ndarray, encounters) -> None:
        p, v, goal, pT, vT = encounters
        lim = self.config.limits
        self.p[rows], self.v[rows], self.goal[rows], self.pT[rows], self.vT[rows] = p, v, goal, pT, vT
        speed = np.sqrt(np.sum(v * v, axis=1))  # as the NumPy world's norm
        if np.any(speed <= 0.0):
            raise InputError("encounters: expected ownship speeds > 0, found 0")
        self.speed0[rows] = speed
        self.v_lo[rows], self.v_hi[rows] = lim.min_speed_ratio * self.speed0[rows], lim.max_speed_ratio * self.speed0[rows]
        self.arrival[rows], self.t[rows], self.min_sep[rows], self.steps[rows] = np.nan, 0.0, np.inf, 0
        self.done[rows] = False

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start every sub-environment; ``options={"encounters": (p, v, goal, p_T, v_T)}`` (arrays of
        ``num_envs`` rows, intruders (M, K, D)) flies given ones."""
        super().reset(seed=seed)
        if seed is not None:
            self._rng = np.random.default_rng(seed)
            self._block = None
        options = dict(options or {})
        unknown = sorted(set(options) - {"encounters"})
        if unknown:
            raise InputError(f"reset options: expected 'encounters' or none, found {', '.join(unknown)}")
        M, D, K = self.num_envs, self.config.dimensions, self.config.intruders
        if "encounters" in options:
            enc = tuple(np.asarray(x, dtype=float) for x in options["encounters"])
            shapes = [(M, D)] * 3 + [(M, K, D)] * 2
            if len(enc) != 5 or any(x.shape != s for x, s in zip(enc, shapes)):
                raise InputError(f"encounters: expected (p, v, goal, p_T, v_T) of shapes {shapes}, found "
                                 f"{[x.shape for x in enc]}")
        else:
            enc = self._draw(M)
        self._start(np.arange(M), enc)
        observe_kernel(self.p, self.v, self.goal, self.pT, self.vT, self.config.slots, self.config.order == "range", self._obs,
                       self._rng_work, self._order_work)
        return self._obs.copy(), {}

    def step(self, actions):
        c = self.config
        M, D = self.num_envs, c.dimensions
        restart = self.done.copy()
        if c.action == "continuous":
            a = np.asarray(actions, dtype=float)
            if a.shape != (M, D) or not np.all(np.isfinite(a)):
                raise InputError(f"actions: expected ({M}, {D}) finite numbers in [-1, 1], found shape {a.shape}")
            a_cmd = a * float(c.limits.accel_limit)
        else:
            a = np.asarray(actions)
            if a.shape != (M,) or not np.issubdtype(a.dtype, np.integer) or np.any((a < 0) | (a >= c.discrete_actions)):
                raise InputError(f"actions: expected {M} integers in [0, {c.discrete_actions}), found {a!r}")
            a_cmd = discrete_command(a, self.v, c)
        a_cmd = np.ascontiguousarray(a_cmd)
        run = ~restart
        h = c.dt
        o = self._out
        lim = c.limits
        step_kernel(self.p, self.v, self.goal, self.pT, self.vT, a_cmd, self.v_lo, self.v_hi, self.arrival,
                    self.min_sep, self.t, h, run, float(lim.accel_limit), self._envelope, lim.vertical_speed_limit,
                    lim.vertical_accel_limit, c.safety_radius, self._H if D == 3 else 0.0,
                    c.navigation.goal_tolerance, o["arrived"], o["nmac"], o["los"], o["well_clear"], o["effort"],
                    o["gained"], self._work)
        self.steps += run
        reward, _ = reward_of(o, self.speed0, h, c)
        reward = np.where(run, reward, 0.0)
        terminated = run & (o["arrived"] | o["nmac"])
        truncated = run & ~terminated & (self.steps >= c.steps)
        if restart.any():
            self._start(np.flatnonzero(restart), self._draw(int(restart.sum())))
        self.done = terminated | truncated
        observe_kernel(self.p, self.v, self.goal, self.pT, self.vT, c.slots, c.order == "range", self._obs, self._rng_work,
                       self._order_work)
        info = {"nmac": o["nmac"] & run, "loss_of_separation": o["los"] & run, "well_clear": o["well_clear"] & run,
                "arrived": o["arrived"] & run}
        return self._obs.copy(), reward, terminated, truncated, info
