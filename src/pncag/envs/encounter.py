"""``pncag/Encounter-v0``: one ownship against one or more intruders, as a Gymnasium environment.

* **Observation** (``Box``, float64, SI): the ownship's position and velocity, the goal relative to it, and
  ``slots`` intruders nearest first, each its relative position and velocity as the surveillance model
  gives them and a presence flag (:mod:`pncag.policies.observation`).
* **Action**: ``continuous`` (``Box(-1, 1, (D,))``), the acceleration command as a fraction of the
  aircraft's limit; or ``discrete`` (``Discrete``), a heading change at a rate of ``turn_rates`` [deg/s]
  and in 3-D a change of vertical speed of ``climb_changes`` [m/s] over the step: the acceleration that
  takes the velocity there in one step (:func:`discrete_command`); index ``i`` is turn ``i % n_turns``,
  climb ``i // n_turns``. Either is held over the step and flown as every method's command is
  (:mod:`pncag.envs.world`).
* **Reward**: :class:`~pncag.envs.config.RewardConfig`.
* **End**: ``terminated`` at the goal or at an NMAC; ``truncated`` at ``t_max``.
* **World**: the compiled one (:class:`~pncag.envs.kernels.CompiledWorld`) for constant-velocity intruders
  seen perfectly, else the NumPy one (:class:`~pncag.envs.world.World`); ``engine="numpy"`` asks for the
  NumPy one always. They are the same world (the tests hold them to 1e-9).
* **Info**: ``t``, ``arrived``, ``nmac``, ``loss_of_separation``, ``well_clear``, ``effort``,
  ``min_separation`` (per intruder, so far), ``encounter`` (its label), and ``terms`` (the reward's).

``reset(seed=...)`` draws the encounter from the source with the environment's generator, so a seed gives
the same episodes; ``reset(options={"encounter": {...}})`` flies a given one
(:func:`~pncag.envs.sources.encounter_from`).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..core.errors import InputError
from ..model import ConstantVelocityIntruders
from ..policies.observation import observation_bounds
from .config import EnvConfig, config_from
from .sources import EncounterSource, encounter_from
from .kernels import CompiledWorld
from .world import World

__all__ = ["EncounterEnv", "discrete_command", "reward_of"]


def discrete_command(action, v: np.ndarray, config: EnvConfig) -> np.ndarray:
    """The accelerations (M, D) [m/s^2] of discrete actions (M,) at velocities ``v`` (M, D) (module docs):
    held over the step, each takes the velocity to ``v`` turned by ``omega dt`` (horizontally, at its speed)
    with ``dv_z`` added, ``a = (v_target - v) / dt``, so that a turn keeps the speed (within the limits)."""
    a = np.asarray(action).reshape(-1)
    n_turns = len(config.turn_rates)
    angle = np.radians(np.asarray(config.turn_rates))[a % n_turns] * config.dt
    c, s = np.cos(angle), np.sin(angle)
    target = v.copy()
    target[:, 0] = c * v[:, 0] - s * v[:, 1]
    target[:, 1] = s * v[:, 0] + c * v[:, 1]
    if v.shape[1] == 3:
        target[:, 2] = v[:, 2] + np.asarray(config.climb_changes)[a // n_turns]
    return (target - v) / config.dt


def reward_of(outcome: dict, speed0: np.ndarray, h: float, config: EnvConfig) -> tuple[np.ndarray, dict]:
    """The reward (M,) of one step's outcome (:meth:`pncag.envs.world.World.step`) and its terms."""
    w = config.reward
    terms = {
        "progress": w.progress * outcome["gained"] / (speed0 * config.dt),
        "arrival": w.arrival * outcome["arrived"],
        "well_clear": w.well_clear * h * outcome["well_clear"],
        "separation": w.separation * h * outcome["los"],
        "nmac": w.nmac * outcome["nmac"],
        "effort": w.effort * outcome["effort"],
    }
    return sum(terms.values()), terms


class EncounterEnv(gym.Env):
    """``pncag/Encounter-v0`` (see the module docs); ``EncounterEnv(config)`` or ``EncounterEnv(**options)``
    with the fields of :class:`~pncag.envs.config.EnvConfig`."""

    metadata = {"render_modes": []}

    def __init__(self, config: EnvConfig | None = None, **options) -> None:
        if config is not None and options:
            raise InputError("options: expected an EnvConfig or its fields as keywords, found both")
        if config is not None and not isinstance(config, EnvConfig):
            raise InputError(f"config: expected a pncag.envs.EnvConfig, found {type(config).__name__}")
        self.config = config if config is not None else config_from(EnvConfig, options)
        c = self.config
        D = c.dimensions
        self.observation_space = spaces.Box(*observation_bounds(D, c.slots), dtype=np.float64)
        if c.action == "continuous":
            self.action_space = spaces.Box(-1.0, 1.0, (D,), np.float64)
        else:
            self.action_space = spaces.Discrete(c.discrete_actions)
        self.source = EncounterSource(c)
        self.world: World | None = None

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = sorted(set(options) - {"encounter"})
        if unknown:
            raise InputError(f"reset options: expected 'encounter' or none, found {', '.join(unknown)}")
        c = self.config
        d = encounter_from(options["encounter"], c) if "encounter" in options else self.source.draw(self.np_random)
        self.encounter = d
        compiled = (c.engine == "auto" and d.perceived is None and isinstance(d.intruders, ConstantVelocityIntruders)
                    and np.all(np.isfinite(d.intruders.position)))
        self.world = (CompiledWorld if compiled else World)(
            d.p, d.v, d.goal, d.intruders, d.perceived, c.limits, c.safety_radius, c.half_height,
            c.navigation.goal_tolerance, c.slots, c.order)
        self.steps = 0
        return self.world.observation()[0], self._info({}, None)

    def command(self, action) -> np.ndarray:
        """The acceleration (1, D) [m/s^2] of one action."""
        w = self.world
        if self.config.action == "discrete":
            a = np.asarray(action)
            if a.size != 1 or not np.issubdtype(a.dtype, np.integer) or not 0 <= int(a.reshape(-1)[0]) < self.action_space.n:
                raise InputError(f"action: expected an integer in [0, {self.action_space.n}), found {action!r}")
            return discrete_command(action, w.v, self.config)
        a = np.asarray(action, dtype=float).reshape(1, -1)
        if a.shape[1] != self.config.dimensions or not np.all(np.isfinite(a)):
            raise InputError(f"action: expected {self.config.dimensions} finite numbers in [-1, 1], found "
                             f"{np.asarray(action).tolist()}")
        return a * w.a_max  # the aircraft saturates the norm, as it does every method's command

    def step(self, action):
        if self.world is None:
            raise InputError("step: expected reset() first, found none")
        c, w = self.config, self.world
        h = min(c.dt, c.t_max - w.t)
        outcome = w.step(self.command(action), h)
        self.steps += 1
        reward, terms = reward_of(outcome, w.speed0, h, c)
        terminated = bool(outcome["arrived"][0] or outcome["nmac"][0])
        truncated = (not terminated) and self.steps >= c.steps
        return w.observation()[0], float(reward[0]), terminated, truncated, self._info(outcome, terms)

    def _info(self, outcome: dict, terms: dict | None) -> dict:
        w = self.world
        info = {"t": w.t, "encounter": self.encounter.label, "min_separation": w.min_sep[0].copy()}
        for key, name in (("arrived", "arrived"), ("nmac", "nmac"), ("los", "loss_of_separation"),
                          ("well_clear", "well_clear")):
            info[name] = bool(outcome[key][0]) if key in outcome else False
        info["effort"] = float(outcome["effort"][0]) if "effort" in outcome else 0.0
        if terms is not None:
            info["terms"] = {k: float(np.asarray(v)[0]) for k, v in terms.items()}
        return info

    @property
    def state(self) -> dict:
        """The true state now: ``p``, ``v`` (D,), and the intruders' ``p_T``, ``v_T`` (K, D)."""
        pT, vT = self.world.intruder_state
        return {"p": self.world.p[0].copy(), "v": self.world.v[0].copy(), "p_T": pT[0].copy(), "v_T": vT[0].copy()}

