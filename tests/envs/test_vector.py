"""The compiled vector environment against the NumPy world, its autoreset, seeding and bad input."""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import numpy as np
import pytest

from pncag.core.errors import InputError
from pncag.envs import EncounterEnv, EncounterVectorEnv, EnvConfig, ReferencePolicy
from pncag.envs.kernels import CompiledWorld
from pncag.envs.world import World

pytestmark = pytest.mark.engine  # compiles the kernel


def _world(config):
    env = EncounterEnv(config)
    env.reset(seed=0)
    return env.world


def test_the_single_environment_flies_the_compiled_world_where_it_can():
    assert isinstance(_world(EnvConfig()), CompiledWorld)
    assert isinstance(_world(EnvConfig(engine="numpy")), World)
    assert isinstance(_world(EnvConfig(surveillance="adsb")), World)
    assert isinstance(_world(EnvConfig(source="tracks")), World)


def _single_episodes(config, enc, actions):
    """Each encounter of ``enc`` flown by the NumPy environment under ``actions`` (T, M, ...)."""
    env = EncounterEnv(dataclasses.replace(config, engine="numpy"))
    K = config.intruders
    out = []
    for i in range(len(enc[0])):
        given = dict(ownship_position=enc[0][i], ownship_velocity=enc[1][i], goal=enc[2][i],
                     intruder_position=enc[3][i] if K > 1 else enc[3][i, 0],
                     intruder_velocity=enc[4][i] if K > 1 else enc[4][i, 0])
        obs, _ = env.reset(options={"encounter": given})
        rows = [(obs, 0.0, False, False)]
        for k in range(len(actions)):
            obs, r, term, trunc, _ = env.step(actions[k, i])
            rows.append((obs, r, term, trunc))
            if term or trunc:
                break
        out.append(rows)
    return out


@pytest.mark.parametrize("options", [{}, {"dimensions": 3}, {"intruders": 3}, {"intruders": 3, "slots": 2},
                                     {"intruders": 3, "order": "range"}, {"action": "discrete", "dimensions": 3}],
                         ids=str)
def test_the_kernel_steps_the_numpy_world(options):
    """Every sub-environment is the NumPy environment on the same encounter and actions: observations,
    rewards and ends, to 1e-9, over whole episodes (random actions, some of them ending in an NMAC)."""
    config = EnvConfig(t_max=120.0, **options)
    M = 48
    venv = EncounterVectorEnv(M, config)
    obs, _ = venv.reset(seed=3)
    enc = (venv.p.copy(), venv.v.copy(), venv.goal.copy(), venv.pT.copy(), venv.vT.copy())
    rng = np.random.default_rng(0)
    T = config.steps
    if config.action == "discrete":
        actions = rng.integers(config.discrete_actions, size=(T, M))
    else:
        actions = rng.uniform(-1.0, 1.0, (T, M, config.dimensions))
    single = _single_episodes(config, enc, actions)
    assert np.max(np.abs(np.array([s[0][0] for s in single]) - obs)) < 1e-9
    ends = 0
    for k in range(T):
        obs, r, term, trunc, _ = venv.step(actions[k])
        for i in range(M):
            if k + 1 < len(single[i]):
                so, sr, sterm, strunc = single[i][k + 1]
                assert np.max(np.abs(so - obs[i])) < 1e-9 and abs(sr - r[i]) < 1e-9
                assert (sterm, strunc) == (bool(term[i]), bool(trunc[i]))
                ends += sterm
    assert ends > 0 or config.intruders == 1  # some episodes end early, so that both branches are compared


def test_the_reference_policy_flies_the_vector_environment_as_the_single_one():
    config = EnvConfig(intruders=3)
    M = 16
    venv = EncounterVectorEnv(M, config)
    obs, _ = venv.reset(seed=5)
    enc = (venv.p.copy(), venv.v.copy(), venv.goal.copy(), venv.pT.copy(), venv.vT.copy())
    ref = ReferencePolicy("pncag-robust", config)
    ref.reset(obs)
    steps = []
    for _ in range(80):
        a = ref(obs)
        steps.append(a)
        obs, r, term, trunc, _ = venv.step(a)
    env = EncounterEnv(dataclasses.replace(config, engine="numpy"))
    single_ref = ReferencePolicy("pncag-robust", config)
    for i in (0, 7, 15):
        o, _ = env.reset(options={"encounter": dict(ownship_position=enc[0][i], ownship_velocity=enc[1][i],
                                                    goal=enc[2][i], intruder_position=enc[3][i],
                                                    intruder_velocity=enc[4][i])})
        single_ref.reset(o)
        for k in range(80):
            a = single_ref(o)
            assert np.max(np.abs(a - steps[k][i])) < 1e-9
            o, *_ = env.step(a)


def test_autoreset_is_next_step():
    """The step after an episode ends gives the next episode's first observation, reward 0 and no flag."""
    config = EnvConfig()
    venv = EncounterVectorEnv(4, config)
    venv.reset(seed=0)
    zero = np.zeros((4, 2))
    for k in range(config.steps + 1):
        obs, r, term, trunc, _ = venv.step(zero)
        if (term | trunc).any():
            break
    ended = np.flatnonzero(term | trunc)
    assert len(ended)
    before = venv.steps[ended].copy()
    obs, r, term, trunc, _ = venv.step(zero)
    assert np.all(r[ended] == 0.0) and not term[ended].any() and not trunc[ended].any()
    assert np.all(venv.steps[ended] == 0) and np.all(before > 0)
    assert np.all(obs[ended, 0:2] == 0.0)  # a generated encounter starts at the origin
    assert np.all(venv.t[ended] == 0.0)


def test_a_seed_gives_the_same_episodes():
    a, b = (EncounterVectorEnv(8, EnvConfig()) for _ in range(2))
    runs = []
    for venv in (a, b):
        out = [venv.reset(seed=9)[0]]
        for _ in range(300):
            out.append(venv.step(np.full((8, 2), 0.3))[0])
        runs.append(np.array(out))
    assert np.array_equal(runs[0], runs[1])
    c = EncounterVectorEnv(8, EnvConfig())
    assert not np.array_equal(c.reset(seed=10)[0], runs[0][0])


def test_make_vec_builds_it():
    venv = gym.make_vec("pncag/Encounter-v0", num_envs=3, vectorization_mode="vector_entry_point", dimensions=3)
    assert isinstance(venv, EncounterVectorEnv)
    obs, _ = venv.reset(seed=0)
    assert obs.shape == (3, 9 + 7) and venv.action_space.shape == (3, 3)


@pytest.mark.parametrize("make,fragment", [
    (lambda: EncounterVectorEnv(0), "num_envs: expected a whole number >= 1, found 0"),
    (lambda: EncounterVectorEnv(2, source="tracks"), "source: expected 'generated' on the vector environment"),
    (lambda: EncounterVectorEnv(2, surveillance="adsb"), "surveillance: expected 'perfect' on the vector environment"),
    (lambda: EncounterVectorEnv(2, t_max=10.5), "t_max: expected a whole number of steps of dt = 1 s"),
    (lambda: EncounterVectorEnv(2, EnvConfig(), dt=0.5), "options: expected an EnvConfig or its fields"),
], ids=["num_envs", "source", "surveillance", "t_max", "both"])
def test_a_bad_configuration_is_refused(make, fragment):
    with pytest.raises(InputError) as exc:
        make()
    assert fragment in str(exc.value)


def test_bad_actions_are_refused():
    venv = EncounterVectorEnv(2, EnvConfig())
    venv.reset(seed=0)
    with pytest.raises(InputError, match=r"actions: expected \(2, 2\) finite numbers"):
        venv.step(np.zeros((3, 2)))
    with pytest.raises(InputError, match=r"actions: expected \(2, 2\) finite numbers"):
        venv.step(np.array([[0.0, np.inf], [0.0, 0.0]]))
    d = EncounterVectorEnv(2, EnvConfig(action="discrete"))
    d.reset(seed=0)
    with pytest.raises(InputError, match=r"actions: expected 2 integers in \[0, 5\)"):
        d.step(np.array([0, 5]))
