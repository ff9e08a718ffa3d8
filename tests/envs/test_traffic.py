"""``pncag/Traffic-v0``: PettingZoo's API test, the world against the closed loop's scenes, ends by hand and bad
configurations."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test

from pncag.core.constants import NMAC_DISTANCE
from pncag.core.errors import InputError
from pncag.envs import make
from pncag.envs.reference import ParallelReference
from pncag.envs.traffic import TrafficParallelEnv
from pncag.model import GuidanceConfig, OtherAircraft, SimulationConfig
from pncag.policies.registry import resolve
from pncag.sim.loop import simulate


@pytest.mark.engine  # whole episodes of a scene: seconds
@pytest.mark.parametrize("options", [{"scene": "converging-4"}, {"scene": "traffic", "aircraft": 30, "density": 300.0},
                                     {"scene": "circle-20", "order": "range", "slots": 2}], ids=str)
def test_pettingzoo_parallel_api_test_passes(options):
    parallel_api_test(TrafficParallelEnv(**options), num_cycles=100)


def _fly(env, method, seed):
    obs, _ = env.reset(seed=seed)
    ref = ParallelReference(method, env)
    ref.reset(obs)
    p = [env.p.copy()]
    while env.agents:
        obs, *_ = env.step(ref({a: obs[a] for a in env.agents}))
        p.append(env.p.copy())
    return np.array(p), ref


@pytest.mark.engine  # whole episodes of a scene: seconds
@pytest.mark.parametrize("method", ["pncag", "pncag-robust", "vo", "mvp"])
def test_the_reference_policies_fly_the_closed_loop_scene(method):
    """Every agent flying a method gives the loop's scene of the same aircraft (each the others' intruder,
    the command held over the step) to 1e-9 m."""
    env = TrafficParallelEnv(scene="traffic", aircraft=12, density=400.0, slots=11, t_max=300.0)
    for seed in (5, 6):
        p_env, ref = _fly(env, method, seed)
        p0, v0, goal = env._initial
        N = len(p0)
        res = simulate(resolve(method).policy(ref.reference.options), p0, v0, goal, OtherAircraft.all_pairs(N),
                       GuidanceConfig(safety_radius=env.config.safety_radius), limits=env.config.limits,
                       navigation=env.config.navigation,
                       simulation=SimulationConfig(dt=1.0, t_max=300.0, command_hold=True), record=True)
        p_loop = res.trajectories.state[:, :, :2].transpose(1, 0, 2)
        n = min(len(p_loop), len(p_env))
        assert n == 301
        assert np.nanmax(np.abs(p_loop[:n] - p_env[:n])) < 1e-9


@pytest.mark.engine  # the traffic engine's grid finds the neighbours
def test_aircraft_flying_straight_into_each_other_end_at_the_nmac_by_hand():
    """converging-3 with no command: the three aircraft close on the centre from 10 km at 100 m/s, 120
    degrees apart; a pair's range is sqrt(3) times the distance to the centre, below 500 ft at
    t = (10000 - 152.4 / sqrt 3) / 100 = 99.12 s, in the 100th step."""
    env = TrafficParallelEnv(scene="converging-3", slots=2)
    obs, _ = env.reset(seed=0)
    steps = 0
    while env.agents:
        obs, rewards, terms, truncs, infos = env.step({a: np.zeros(2) for a in env.agents})
        steps += 1
    assert steps == math.ceil((10000.0 - NMAC_DISTANCE / math.sqrt(3.0)) / 100.0)
    assert all(terms.values()) and all(i["nmac"] for i in infos.values())


@pytest.mark.engine  # whole episodes of a scene: seconds
def test_an_agent_at_its_goal_leaves_the_scene():
    env = TrafficParallelEnv(scene="head-on-crossing", slots=2)
    obs, _ = env.reset(seed=0)
    ref = ParallelReference("vo", env)
    ref.reset(obs)
    arrived = {}
    while env.agents:
        live = list(env.agents)
        obs, rewards, terms, truncs, infos = env.step(ref({a: obs[a] for a in live}))
        for a in live:
            if infos[a]["arrived"]:
                arrived[a] = env.t
                assert a not in env.agents and terms[a]
                i = env.index[a]
                # the others see it no longer: its slot is empty in every observation that follows
                assert not env.present[i]
    assert len(arrived) == 3


def test_make_names_both_environments():
    assert isinstance(make("pncag/Traffic-v0", scene="converging-3"), TrafficParallelEnv)
    with pytest.raises(InputError, match="id: expected one of pncag/Encounter-v0, pncag/Traffic-v0, found 'x'"):
        make("x")


@pytest.mark.parametrize("options,fragment", [
    ({"scene": "circle-2"}, "scene: expected one of converging-3, converging-4, converging-8, circle-20, "
                            "head-on-crossing, traffic, found 'circle-2'"),
    ({"aircraft": 1, "scene": "traffic"}, "aircraft: expected a whole number from 2 to 10000, found 1"),
    ({"slots": 0}, "slots: expected a whole number from 1 to 64, found 0"),
    ({"order": "random"}, "order: expected one of identity, range, found 'random'"),
    ({"dt": 0.0}, "dt: expected a finite number > 0"),
    ({"reward": {"bonus": 1.0}}, "reward: expected options among progress, arrival"),
    ({"scenes": "traffic"}, "options: expected options among scene, aircraft"),
], ids=lambda x: str(x)[:30])
def test_a_bad_configuration_is_refused(options, fragment):
    with pytest.raises(InputError) as exc:
        TrafficParallelEnv(**options)
    assert fragment in str(exc.value)


@pytest.mark.engine
def test_bad_actions_are_refused():
    env = TrafficParallelEnv(scene="converging-3")
    env.reset(seed=0)
    a = {x: np.zeros(2) for x in env.agents}
    with pytest.raises(InputError, match="actions: expected an action for every live agent, found none for converging-3/2"):
        env.step({k: v for k, v in a.items() if k != "converging-3/2"})
    with pytest.raises(InputError, match=r"actions\[converging-3/0\]: expected 2 finite numbers"):
        env.step({**a, "converging-3/0": np.array([np.nan, 0.0])})
    with pytest.raises(InputError, match="actions: expected actions of the live agents, found AC"):
        env.step({**a, "AC": np.zeros(2)})
