"""``pncag/Traffic-v0``: a PettingZoo parallel environment, one agent per equipped aircraft of a scene.

The aircraft of a planar scene are each other's intruders, as in the closed loop's scenes
(:class:`~pncag.model.intruders.OtherAircraft`): a standard geometry (``converging-3`` ... ``circle-20``,
:mod:`pncag.scenarios.geometries`), or ``traffic``, ``aircraft`` aircraft of the traffic generator
(:func:`~pncag.scenarios.traffic.generate_traffic`, drawn from the reset's seed) flown in one plane: their
flight levels are dropped, so that every pair can conflict. Each agent observes itself and its ``slots``
nearest aircraft within ``sensor_range`` (:mod:`pncag.policies.observation`; the traffic engine's grid
finds them, :func:`~pncag.sim.kernels_traffic.grid_neighbours`) and commands its acceleration
(``Box(-1, 1, (2,))``, a fraction of the limit), held over the step; the unequipped aircraft fly the
navigation law to their goals. Every aircraft is integrated as :func:`~pncag.envs.world.held_rk4` does
(the closed loop with ``command_hold``).

Per step and agent: the reward of :class:`~pncag.envs.config.RewardConfig` (its terms against each aircraft's
:data:`PAIR_NEIGHBOURS` nearest: a loss of separation or an NMAC on the Hermite path of the step, DO-365
well clear at its end);
``terminations`` at the agent's goal or at an NMAC, ``truncations`` at ``t_max``. An aircraft at its goal
leaves the scene, as in the loop; one in an NMAC leaves the agents but flies on as a non-cooperative
intruder (it is still there for the others).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from ..core.constants import DMOD, TAU_MOD_STAR
from ..core.errors import InputError
from ..core.geometry import norm, segment_min_distance
from ..core.navigation import navigation_command
from ..metrics import NMAC_DISTANCE, loss_of_separation, well_clear_violation
from ..model import NavigationConfig, SimulationConfig
from ..model.options import DEFAULT_SAFETY_RADIUS
from ..policies.base import AircraftLimits, clip_norm
from ..policies.observation import SLOT_ORDERS, observation_bounds, observe
from ..scenarios.geometries import GEOMETRY_NAMES, geometry
from ..scenarios.traffic import generate_traffic
from ..sim.kernels_traffic import build_grid, grid_neighbours
from ..sim.loop import speed_envelope
from .config import RewardConfig, check_aircraft_and_reward, config_from
from .encounter import reward_of
from .world import held_rk4

__all__ = ["PAIR_NEIGHBOURS", "SCENES", "TrafficEnvConfig", "TrafficParallelEnv"]

#: The scenes: the standard geometries, and generated traffic
SCENES = GEOMETRY_NAMES + ("traffic",)
#: The nearest aircraft each one's pairs are scored against (a loss of separation, an NMAC, well clear)
PAIR_NEIGHBOURS = 64


@dataclass(frozen=True)
class TrafficEnvConfig:
    """The options of ``pncag/Traffic-v0`` (see the module docs).

    ``scene`` (:data:`SCENES`); ``aircraft`` and ``density`` (aircraft per 10,000 km^2, None: the
    generator's default) of ``traffic``; ``slots``, the aircraft each agent observes, and ``order``, how
    (:data:`~pncag.policies.observation.SLOT_ORDERS`: by the aircraft's index, or nearest first), within
    ``sensor_range`` [m] (the traffic engine's default, 100 km); ``safety_radius``
    [m]; ``dt``, ``t_max`` [s]; ``limits``, ``navigation`` and ``reward`` as :class:`~pncag.envs.EnvConfig`
    has them.
    """

    scene: str = "circle-20"
    aircraft: int = 20
    density: float | None = None
    slots: int = 4
    order: str = "identity"
    sensor_range: float = 100000.0
    safety_radius: float = DEFAULT_SAFETY_RADIUS
    dt: float = 1.0
    t_max: float = 600.0
    limits: AircraftLimits = field(default_factory=AircraftLimits)
    navigation: NavigationConfig = field(default_factory=NavigationConfig)
    reward: RewardConfig = field(default_factory=RewardConfig)

    def __post_init__(self) -> None:
        if self.order not in SLOT_ORDERS:
            raise InputError(f"order: expected one of {', '.join(SLOT_ORDERS)}, found {self.order!r}")
        if self.scene not in SCENES:
            raise InputError(f"scene: expected one of {', '.join(SCENES)}, found {self.scene!r}")
        for name, low, high in (("aircraft", 2, 10000), ("slots", 1, 64)):
            x = getattr(self, name)
            if isinstance(x, bool) or not isinstance(x, int) or not low <= x <= high:
                raise InputError(f"{name}: expected a whole number from {low} to {high}, found {x!r}")
        if not (isinstance(self.safety_radius, (int, float)) and math.isfinite(self.safety_radius)
                and self.safety_radius > 0):
            raise InputError(f"safety_radius: expected a radius > 0 m, found {self.safety_radius!r}")
        if not (isinstance(self.sensor_range, (int, float)) and math.isfinite(self.sensor_range)
                and self.sensor_range >= self.safety_radius):
            raise InputError(f"sensor_range: expected a range of at least the safety radius ({self.safety_radius:g} "
                             f"m), found {self.sensor_range!r}")
        SimulationConfig(dt=self.dt, t_max=self.t_max)
        check_aircraft_and_reward(self)

    @property
    def steps(self) -> int:
        return int(math.ceil(self.t_max / self.dt - 1e-9))


class TrafficParallelEnv(ParallelEnv):
    """``pncag/Traffic-v0`` (see the module docs): ``TrafficParallelEnv(**options)`` with the fields of
    :class:`TrafficEnvConfig`, or ``TrafficParallelEnv(config)``."""

    metadata = {"name": "pncag/Traffic-v0", "render_modes": [], "is_parallelizable": True}

    def __init__(self, config: TrafficEnvConfig | None = None, **options) -> None:
        if config is not None and options:
            raise InputError("options: expected a TrafficEnvConfig or its fields as keywords, found both")
        self.config = c = config if config is not None else config_from(TrafficEnvConfig, options)
        self.render_mode = None
        self._load(None)
        self.possible_agents = [self.names[i] for i in np.flatnonzero(self.equipped)]
        self.agents = []
        self._obs_space = spaces.Box(*observation_bounds(2, c.slots), dtype=np.float64)
        self._act_space = spaces.Box(-1.0, 1.0, (2,), np.float64)
        low, high = observation_bounds(2, 0)
        self.state_space = spaces.Box(np.tile(low[:4], len(self.names)).reshape(-1, 4),
                                      np.tile(high[:4], len(self.names)).reshape(-1, 4), dtype=np.float64)

    def _load(self, seed: int | None) -> None:
        """The scene's initial states (its aircraft's names, equipage, p, v, goals)."""
        c = self.config
        if c.scene == "traffic":
            tr = generate_traffic(c.aircraft, 0 if seed is None else seed, c.density, safety_radius=c.safety_radius)
            p0, v0, goal = tr.position[:, :2], tr.velocity[:, :2], tr.waypoints[:, 0, :2]
            names, equipped = list(tr.names), tr.equipped
        else:
            sc = geometry(c.scene)
            p0, v0, goal, equipped = sc.position, sc.velocity, sc.goal, sc.equipped
            names = [f"{c.scene}/{i}" for i in range(len(p0))]
        self.names, self.equipped = names, np.asarray(equipped, dtype=bool)
        self._initial = (np.array(p0, dtype=float), np.array(v0, dtype=float), np.array(goal, dtype=float))

    @functools.lru_cache(maxsize=None)
    def observation_space(self, agent):
        return self._obs_space

    @functools.lru_cache(maxsize=None)
    def action_space(self, agent):
        return self._act_space

    def reset(self, seed: int | None = None, options: dict | None = None):
        # ``options`` has no keys of this environment: it is taken and left unread, as PettingZoo's API asks
        if self.config.scene == "traffic":
            self._load(0 if seed is None else int(seed))
            self.possible_agents = [self.names[i] for i in np.flatnonzero(self.equipped)]
        c = self.config
        self.p, self.v, self.goal = (x.copy() for x in self._initial)
        N = len(self.p)
        self.speed0 = norm(self.v)
        lim = c.limits
        self.v_lo, self.v_hi = lim.min_speed_ratio * self.speed0, lim.max_speed_ratio * self.speed0
        self.present = np.ones(N, dtype=bool)  # in the scene: not yet at the goal
        self.flying = self.equipped.copy()  # the agents still acting
        self.arrival = np.full(N, np.nan)
        self.t, self.steps = 0.0, 0
        self.index = {a: i for i, a in enumerate(self.names)}
        self.agents = list(self.possible_agents)
        obs = self._observations()
        return obs, {a: {} for a in self.agents}

    def _limit(self, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        a = clip_norm(a, float(self.config.limits.accel_limit))
        return speed_envelope(v, a, self.v_lo, self.v_hi)

    def _neighbours(self, k: int, radius: float) -> tuple[np.ndarray, np.ndarray]:
        """Each aircraft's ``k`` nearest in the scene within ``radius`` (horizontal), by the traffic engine's
        grid (:func:`~pncag.sim.kernels_traffic.grid_neighbours`): indices (N, k) in index order, -1 where
        none, and their distances."""
        N = len(self.p)
        px, py = np.ascontiguousarray(self.p[:, 0]), np.ascontiguousarray(self.p[:, 1])
        mask = (1 << max(4, int(math.ceil(math.log2(2 * N))))) - 1
        start, order, cx, cy = build_grid(px, py, self.present, radius, mask)
        nb, nb_d, nb_n = np.full((N, k), -1, dtype=np.int64), np.full((N, k), np.inf), np.zeros(N, dtype=np.int64)
        grid_neighbours(px, py, self.present, start, order, cx, cy, mask, radius, nb, nb_d, nb_n)
        empty = np.arange(k)[None, :] >= nb_n[:, None]
        return np.where(empty, -1, nb), np.where(empty, np.inf, nb_d)

    def _observations(self) -> dict:
        c = self.config
        rows = np.array([self.index[a] for a in self.agents], dtype=np.int64)
        if len(rows) == 0:
            return {}
        nb, d = self._neighbours(c.slots, c.sensor_range)
        nb, d = nb[rows], d[rows]
        if c.order == "range":
            nb = np.take_along_axis(nb, np.argsort(d, axis=1, kind="stable"), axis=1)
        pT = np.where((nb >= 0)[..., None], self.p[np.maximum(nb, 0)], np.nan)
        vT = np.where((nb >= 0)[..., None], self.v[np.maximum(nb, 0)], np.nan)
        obs = observe(self.p[rows], self.v[rows], self.goal[rows], pT, vT, c.slots, c.order)
        return {a: obs[n] for n, a in enumerate(self.agents)}

    def _pairs(self, radius: float) -> np.ndarray:
        """The pairs (P, 2) of aircraft in the scene within ``radius`` of each other now (each aircraft's
        :data:`PAIR_NEIGHBOURS` nearest), once each."""
        nb, _ = self._neighbours(PAIR_NEIGHBOURS, radius)
        i = np.repeat(np.arange(len(nb)), nb.shape[1]).reshape(nb.shape)
        ok = nb >= 0
        lo, hi = np.minimum(i[ok], nb[ok]), np.maximum(i[ok], nb[ok])
        keys = np.unique(lo * len(nb) + hi)
        return np.stack([keys // len(nb), keys % len(nb)], axis=1)

    def step(self, actions: dict):
        c = self.config
        N = len(self.p)
        h = min(c.dt, c.t_max - self.t)
        a_max = float(c.limits.accel_limit)
        nav = c.navigation
        _, a_cmd = navigation_command(self.p, self.v, self.goal, nav.law, nav.gain, nav.max_turn_rate,
                                      np.full(N, a_max))
        unknown = sorted(set(actions) - set(self.agents))
        if unknown:
            raise InputError(f"actions: expected actions of the live agents, found {', '.join(map(str, unknown[:3]))}")
        for a in self.agents:
            if a not in actions:
                raise InputError(f"actions: expected an action for every live agent, found none for {a}")
            x = np.asarray(actions[a], dtype=float).reshape(-1)
            if x.shape != (2,) or not np.all(np.isfinite(x)):
                raise InputError(f"actions[{a}]: expected 2 finite numbers in [-1, 1], found {np.asarray(actions[a]).tolist()}")
            a_cmd[self.index[a]] = x * a_max
        p, v = self.p, self.v
        max_speed = float(np.max(self.v_hi)) if N else 0.0
        reach = max(c.safety_radius, NMAC_DISTANCE) + 2.0 * max_speed * h
        near = self._pairs(reach)
        wc_pairs = self._pairs(DMOD + TAU_MOD_STAR * 2.0 * max_speed + 2.0 * max_speed * h)
        p1, v1, effort = held_rk4(p, v, a_cmd, h, self._limit)
        p1 = np.where(self.present[:, None], p1, p)
        v1 = np.where(self.present[:, None], v1, v)
        los, nmac, wc = (np.zeros(N, dtype=bool) for _ in range(3))
        if len(near):
            i, j = near[:, 0], near[:, 1]
            d, _ = segment_min_distance(p[j] - p[i], v[j] - v[i], p1[j] - p1[i], v1[j] - v1[i], h)
            for flag, hit in ((los, loss_of_separation(d, c.safety_radius)), (nmac, d < NMAC_DISTANCE)):
                np.logical_or.at(flag, i, hit)
                np.logical_or.at(flag, j, hit)
        if len(wc_pairs):
            i, j = wc_pairs[:, 0], wc_pairs[:, 1]
            hit = well_clear_violation(p1[j] - p1[i], v1[i] - v1[j])
            np.logical_or.at(wc, i, hit)
            np.logical_or.at(wc, j, hit)
        dg, frac = segment_min_distance(p - self.goal, v, p1 - self.goal, v1, h)
        arrived = self.present & np.isnan(self.arrival) & (dg <= nav.goal_tolerance)
        self.arrival = np.where(arrived, self.t + frac * h, self.arrival)
        gained = norm(self.goal - p) - norm(self.goal - p1)
        self.p, self.v = p1, v1
        self.t += h
        self.steps += 1
        self.present &= ~arrived
        outcome = dict(arrived=arrived, nmac=nmac, los=los, well_clear=wc, effort=effort, gained=gained)
        reward, _ = reward_of(outcome, self.speed0, h, c)
        rewards, terms, truncs, infos = {}, {}, {}, {}
        for a in self.agents:
            k = self.index[a]
            rewards[a] = float(reward[k])
            terms[a] = bool(arrived[k] or nmac[k])
            truncs[a] = (not terms[a]) and self.steps >= c.steps
            infos[a] = {"arrived": bool(arrived[k]), "nmac": bool(nmac[k]), "loss_of_separation": bool(los[k]),
                        "well_clear": bool(wc[k]), "t": self.t}
        live = [a for a in self.agents if not (terms[a] or truncs[a])]
        finished = set(self.agents) - set(live)
        for a in finished:
            self.flying[self.index[a]] = False
        self.agents = live
        obs_live = self._observations()
        # an agent that has finished gets its last observation
        obs = {a: obs_live.get(a) for a in live}
        if finished:
            keep = self.agents
            self.agents = sorted(finished, key=self.index.get)
            obs.update(self._observations())
            self.agents = keep
        return obs, rewards, terms, truncs, infos

    def state(self) -> np.ndarray:
        """Every aircraft's ``(x, y, v_x, v_y)`` now, (N, 4)."""
        return np.concatenate([self.p, self.v], axis=1)

    def close(self) -> None:
        pass

