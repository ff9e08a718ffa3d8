"""The registry's methods as policies on the environments' observations.

:class:`ReferencePolicy` flies a method of :mod:`pncag.policies.registry` (``pncag``, ``pncag-robust``,
``mvp``, ``vo``, ...) from the observation alone: it rebuilds the states from it
(:func:`~pncag.policies.observation.unpack`), asks the method's policy for its decision at the start of the
step, and returns the command the closed loop would hold over that step
(``SimulationConfig(command_hold=True)``): the method's command where it resolves, the navigation law's
elsewhere, as a fraction of the acceleration limit. A velocity-kind method's command is its tracker's
``(v_cmd - v) / tau``.

Flown through :class:`~pncag.envs.encounter.EncounterEnv` or :class:`~pncag.envs.vector.EncounterVectorEnv`,
it gives the closed loop's trajectories (the tests hold them to 1e-9 m), which is what shows that the
environment is the loop's world.
"""

from __future__ import annotations

import numpy as np

from ..core.errors import InputError
from ..core.navigation import navigation_command
from ..model import GuidanceConfig
from ..policies.base import CommandKind, PolicyContext, clip_speed
from ..policies.observation import unpack
from ..policies.registry import MethodSpec, resolve
from .config import EnvConfig

__all__ = ["ReferencePolicy"]


class ReferencePolicy:
    """``policy = ReferencePolicy("pncag", config)``; ``policy.reset(obs)`` at the start of an episode, then
    ``action = policy(obs)`` each step. Observations (n,) or a batch (M, n); actions (D,) or (M, D).

    ``options``: the guidance options the method is built from (default: the environment's protection
    volume, otherwise the defaults), as :meth:`pncag.policies.registry.MethodSpec.policy` takes them.
    """

    def __init__(self, method: str | MethodSpec, config: EnvConfig, options: GuidanceConfig | None = None) -> None:
        self.spec = method if isinstance(method, MethodSpec) else resolve(method, "compare")
        if config.action != "continuous":
            raise InputError("config.action: expected 'continuous' for a reference policy (it commands an "
                             "acceleration), found 'discrete'")
        self.config = config
        if options is None:
            options = GuidanceConfig(safety_radius=config.safety_radius,
                                     half_height=config.half_height if config.dimensions == 3 else None)
        self.options = options
        self.policy = self.spec.policy(options)
        if config.dimensions not in self.policy.dimensions:
            raise InputError(f"{self.spec.name}: expected a {config.dimensions}-D method, found one of "
                             f"{self.policy.dimensions} dimensions")
        if config.slots > 1 and not self.policy.multi:
            raise InputError(f"{self.spec.name}: expected one intruder slot (the method has no multi-intruder form), "
                             f"found {config.slots}")
        self.t = 0.0

    def reset(self, obs) -> None:
        """Start an episode (a batch of them) from its first observation."""
        c = self.config
        p, v, goal, _, _ = unpack(obs, c.dimensions, c.slots)
        M = len(p)
        self.goal = goal
        self.context = PolicyContext(
            goal=goal, safety_radius=np.full(M, c.safety_radius), nominal_speed=np.linalg.norm(v, axis=1),
            limits=c.limits, navigation=c.navigation, dt=c.dt,
            half_height=None if c.dimensions == 2 else np.full(M, c.half_height))
        self.policy.reset(self.context)
        self.a_max = np.full(M, float(c.limits.accel_limit))
        self.t = 0.0

    def __call__(self, obs) -> np.ndarray:
        c = self.config
        single = np.asarray(obs).ndim == 1
        p, v, _, pT, vT = unpack(obs, c.dimensions, c.slots)
        if c.slots == 1:
            pT, vT = pT[:, 0], vT[:, 0]
        ctx, nav = self.context, c.navigation
        decision = self.policy.decide(self.t, p, v, pT, vT, np.ones(len(p), dtype=bool))
        present = np.any(np.isfinite((pT if pT.ndim == 3 else pT[:, None])[..., 0]), axis=1)
        now = np.asarray(decision.resolving, dtype=bool) & present
        _, a_nav = navigation_command(p, v, self.goal, nav.law, nav.gain, nav.max_turn_rate, self.a_max)
        if not np.all(np.isfinite(a_nav)):
            a_nav = np.where(np.isfinite(a_nav), a_nav, (ctx.preferred_velocity(p) - v) / c.limits.tracking_time_constant)
        raw = a_nav
        if now.any():
            if self.policy.commands is CommandKind.ACCELERATION:
                a_res = self.policy.command(p, v, pT, vT, a_nav)[0]
            else:
                v_cmd = clip_speed(np.asarray(decision.velocity, dtype=float), ctx.min_speed, ctx.max_speed, v)
                a_res = (v_cmd - v) / c.limits.tracking_time_constant
            raw = np.where(now[:, None], a_res, a_nav)
        self.t += c.dt
        out = raw / self.a_max[:, None]
        return out[0] if single else out


class ParallelReference:
    """A :class:`ReferencePolicy` flying every agent of a :class:`~pncag.envs.traffic.TrafficParallelEnv`:
    ``policy.reset(observations)``, then ``actions = policy(observations)`` (dicts by agent)."""

    def __init__(self, method: str | MethodSpec, env, options: GuidanceConfig | None = None) -> None:
        c = env.config
        config = EnvConfig(dimensions=2, slots=c.slots, order=c.order, safety_radius=c.safety_radius, dt=c.dt, t_max=c.t_max,
                           limits=c.limits, navigation=c.navigation)
        self.reference = ReferencePolicy(method, config, options)
        self.env = env

    def _stack(self, observations: dict) -> np.ndarray:
        for a, o in observations.items():
            self.last[self.row[a]] = o
        return self.last

    def reset(self, observations: dict) -> None:
        agents = self.env.possible_agents
        self.row = {a: i for i, a in enumerate(agents)}
        self.last = np.array([observations[a] for a in agents])
        self.reference.reset(self.last)

    def __call__(self, observations: dict) -> dict:
        actions = self.reference(self._stack(observations))
        return {a: actions[self.row[a]] for a in observations}
