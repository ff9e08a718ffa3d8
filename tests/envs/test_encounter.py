"""``pncag/Encounter-v0``: Gymnasium's checks, seeding, the world against the closed loop, rewards and ends by
hand, and bad configurations."""

from __future__ import annotations

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import pncag.envs  # noqa: F401  (registers the environments)
from pncag.core.constants import NMAC_DISTANCE
from pncag.core.errors import InputError
from pncag.envs import EncounterEnv, EnvConfig, ObservationPolicy, ReferencePolicy
from pncag.model import GuidanceConfig, SimulationConfig
from pncag.policies.registry import resolve, user_method
from pncag.sim.loop import simulate

from .linear_policy import act as linear_act

VARIANTS = [
    {}, {"dimensions": 3}, {"intruders": 3}, {"action": "discrete"}, {"dimensions": 3, "action": "discrete"},
    {"source": "model", "dimensions": 3}, {"source": "tracks"}, {"surveillance": "adsb"},
    {"source": "model", "dimensions": 3, "surveillance": "radar"}, {"intruders": 3, "slots": 2, "order": "range"},
]


@pytest.mark.engine  # whole episodes of the NumPy world and the loop: seconds
@pytest.mark.parametrize("options", VARIANTS, ids=lambda o: ",".join(f"{k}={v}" for k, v in o.items()) or "default")
def test_gymnasium_check_env_passes_without_a_warning(options):
    env = gym.make("pncag/Encounter-v0", **options)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped, skip_render_check=True)


def _episode(env, seed, actions):
    obs, info = env.reset(seed=seed)
    out = [obs]
    for a in actions:
        obs, r, term, trunc, info = env.step(a)
        out.append(np.append(obs, r))
        if term or trunc:
            break
    return out, info["encounter"]


@pytest.mark.engine  # whole episodes of the NumPy world and the loop: seconds
def test_a_seed_gives_the_same_episodes_and_another_seed_others():
    env = EncounterEnv(EnvConfig(surveillance="adsb"))
    actions = np.random.default_rng(0).uniform(-1, 1, (40, 2))
    a, label_a = _episode(env, 11, actions)
    b, label_b = _episode(env, 11, actions)
    c, label_c = _episode(env, 12, actions)
    assert label_a == label_b != label_c
    assert all(np.array_equal(x, y) for x, y in zip(a, b)) and len(a) == len(b)
    assert not np.array_equal(a[0], c[0])
    # the episodes after the first follow the seed too
    env.reset(seed=11)
    second = env.reset()[0]
    env.reset(seed=11)
    assert np.array_equal(env.reset()[0], second)


def _fly_env(env, policy, seed):
    obs, _ = env.reset(seed=seed)
    policy.reset(obs) if hasattr(policy, "reset") else None
    p = [env.state["p"]]
    done = False
    while not done:
        obs, _, term, trunc, _ = env.step(policy(obs))
        p.append(env.state["p"])
        done = term or trunc
    return np.array(p)


def _fly_loop(env, policy, config, hold):
    d = env.encounter
    g = GuidanceConfig(safety_radius=config.safety_radius, half_height=config.half_height)
    res = simulate(policy, d.p, d.v, d.goal, d.intruders, g, limits=config.limits, navigation=config.navigation,
                   simulation=SimulationConfig(dt=config.dt, t_max=config.t_max, command_hold=hold), record=True,
                   perceived=d.perceived)
    return res.trajectories.state[0, :, :config.dimensions], res


def _close(a, b):
    n = min(len(a), len(b))
    assert abs(len(a) - len(b)) <= 1  # the env stops at the step that ends the episode, the loop at the next sample
    ok = ~np.isnan(b[:n, 0])
    assert ok.sum() >= n - 1
    return float(np.max(np.abs(a[:n][ok] - b[:n][ok])))


REFERENCE_CASES = [
    ("pncag", {}), ("pncag-robust", {}), ("vo", {}), ("mvp", {}), ("orca", {}),
    ("pncag", {"dimensions": 3}), ("pncag-robust", {"dimensions": 3}), ("vo", {"dimensions": 3}),
    ("pncag-robust", {"intruders": 3}), ("vo", {"intruders": 3}), ("mvp", {"intruders": 3}),
    ("pncag", {"source": "model", "dimensions": 3}), ("pncag-robust", {"source": "tracks"}),
    ("pncag-robust", {"surveillance": "adsb"}), ("vo", {"surveillance": "adsb"}),
    # the NumPy world where the compiled one would fly
    ("pncag-robust", {"engine": "numpy"}), ("vo", {"engine": "numpy", "intruders": 3}),
    ("pncag", {"engine": "numpy", "dimensions": 3}),
]


@pytest.mark.engine  # whole episodes of the NumPy world and the loop: seconds
@pytest.mark.parametrize("method,options", REFERENCE_CASES, ids=lambda x: str(x))
def test_the_reference_policies_fly_the_closed_loop_trajectories(method, options):
    """Through the environment, each method gives the closed loop's trajectory (with the command held over
    the step, as the environment holds the action) to 1e-9 m: the environment is the loop's world."""
    config = EnvConfig(**options)
    env = EncounterEnv(config)
    for seed in range(3):
        ref = ReferencePolicy(method, config)
        p_env = _fly_env(env, ref, seed)
        p_loop, res = _fly_loop(env, resolve(method).policy(ref.options), config, hold=True)
        assert _close(p_env, p_loop) < 1e-9
        assert env.state is not None


@pytest.mark.engine  # whole episodes of the NumPy world and the loop: seconds
def test_the_held_command_differs_from_the_stage_by_stage_one():
    """The loop's hold is not its default: PNCAG evaluated at every stage flies another trajectory."""
    config = EnvConfig()
    env = EncounterEnv(config)
    ref = ReferencePolicy("pncag", config)
    p_env = _fly_env(env, ref, 0)
    p_loop, _ = _fly_loop(env, resolve("pncag").policy(ref.options), config, hold=False)
    assert _close(p_env, p_loop) > 1e-3


@pytest.mark.engine  # whole episodes of the NumPy world and the loop: seconds
@pytest.mark.parametrize("options", [{}, {"intruders": 3, "slots": 3}], ids=["one", "three"])
def test_a_callable_on_observations_flies_the_same_in_the_loop_as_in_the_environment(options):
    """A user's policy is judged by compare and campaign (the loop, its default stage-by-stage mode) on the
    trajectory it flies in the environment."""
    config = EnvConfig(**options)
    env = EncounterEnv(config)
    for seed in range(3):
        p_env = _fly_env(env, lambda o: linear_act(o)[0] if o.ndim == 1 else linear_act(o), seed)
        p_loop, res = _fly_loop(env, ObservationPolicy(linear_act, slots=config.slots), config, hold=False)
        assert _close(p_env, p_loop) < 1e-9
        assert res.avoidance_time[0] == pytest.approx(res.steps[0] * config.dt)  # it flies throughout


# the tests by hand fly the NumPy world (the compiled one equals it: tests/envs/test_vector.py)
def _given(**changes):
    e = dict(ownship_position=[0.0, 0.0], ownship_velocity=[100.0, 0.0], goal=[20000.0, 0.0],
             intruder_position=[0.0, 90000.0], intruder_velocity=[0.0, 50.0])
    e.update(changes)
    return {"encounter": e}


def test_straight_flight_earns_one_per_step_and_the_arrival_bonus_by_hand():
    env = EncounterEnv(EnvConfig(engine="numpy"))
    env.reset(options=_given())
    rewards, infos = [], []
    done = False
    while not done:
        _, r, term, trunc, info = env.step(np.zeros(2))
        rewards.append(r)
        infos.append(info)
        done = term or trunc
    # 20 km at 100 m/s: the path passes within the goal tolerance (50 m) in the 200th step, and its closest
    # approach to the goal, the arrival, is the goal itself at that step's end
    assert len(rewards) == 200 and infos[-1]["arrived"] and term
    assert infos[-1]["t"] == pytest.approx(200.0)
    assert np.allclose(rewards[:-1], 1.0, rtol=0, atol=1e-12)  # progress 100 m over 100 m, no effort
    assert env.world.arrival[0] == pytest.approx(200.0)
    assert rewards[-1] == pytest.approx(1.0 + 10.0)
    assert np.allclose(env.state["p"], [20000.0, 0.0])


def test_a_held_acceleration_flies_the_constant_acceleration_parabola_by_hand():
    """RK4 is exact for a constant acceleration: 1 m/s^2 along the track for 10 s from 100 m/s."""
    env = EncounterEnv(EnvConfig(engine="numpy"))
    env.reset(options=_given())
    a = 1.0 / 9.80665
    for _ in range(10):
        _, r, *_ = env.step(np.array([a, 0.0]))
    assert env.state["v"] == pytest.approx([110.0, 0.0], abs=1e-12)
    assert env.state["p"] == pytest.approx([100.0 * 10 + 0.5 * 100.0, 0.0], abs=1e-9)
    # the last step: 1050 - 940.5 = 109.5 m gained over 100 m, and the effort term, -0.01 per m/s of |a| dt
    assert r == pytest.approx(109.5 / 100.0 - 0.01, abs=1e-9)


def test_a_head_on_collision_ends_at_the_nmac_by_hand():
    """Closing at 200 m/s from 10 km, the range falls below 500 ft at t = (10000 - 152.4) / 200 = 49.238 s."""
    env = EncounterEnv(EnvConfig(engine="numpy"))
    env.reset(options=_given(intruder_position=[10000.0, 0.0], intruder_velocity=[-100.0, 0.0]))
    steps = 0
    while True:
        _, r, term, trunc, info = env.step(np.zeros(2))
        steps += 1
        if term or trunc:
            break
    assert term and info["nmac"] and info["loss_of_separation"] and steps == math.ceil((10000 - NMAC_DISTANCE) / 200)
    assert r == pytest.approx(1.0 - 100.0 - 10.0 - 1.0)  # progress, NMAC, a second inside R_P, well clear lost
    assert info["min_separation"][0] == pytest.approx(0.0, abs=1e-6)


def test_the_discrete_action_turns_at_its_rate():
    """Turn 3 deg/s for 30 s: the heading turns 90 degrees at constant speed."""
    config = EnvConfig(action="discrete", engine="numpy")
    env = EncounterEnv(config)
    env.reset(options=_given())
    left = config.turn_rates.index(3.0)
    for _ in range(30):
        env.step(left)
    v = env.state["v"]
    assert math.degrees(math.atan2(v[1], v[0])) == pytest.approx(90.0, abs=1e-9)
    assert np.hypot(*v) == pytest.approx(100.0, abs=1e-9)


def test_the_discrete_climb_changes_the_vertical_speed():
    config = EnvConfig(action="discrete", dimensions=3, engine="numpy")
    env = EncounterEnv(config)
    env.reset(options={"encounter": dict(ownship_position=[0, 0, 0], ownship_velocity=[100, 0, 0],
                                         goal=[20000, 0, 0], intruder_position=[0, 90000, 0],
                                         intruder_velocity=[0, 50, 0])})
    straight_climb = config.turn_rates.index(0.0) + 2 * len(config.turn_rates)
    env.step(straight_climb)
    assert env.state["v"][2] == pytest.approx(1.0)


BAD = [
    ({"sourc": "generated"}, "options: expected options among source, dimensions"),
    ({"source": "sim"}, "source: expected one of generated, model, tracks, found 'sim'"),
    ({"source": "model"}, "dimensions: expected 3 for source = 'model'"),
    ({"source": "tracks", "dimensions": 3}, "dimensions: expected 2 for source = 'tracks'"),
    ({"intruders": 3, "dimensions": 3}, "intruders: expected 1 for a 3-D generated source"),
    ({"intruders": 0}, "intruders: expected a whole number from 1 to 64, found 0"),
    ({"slots": 2.5}, "slots: expected a whole number from 1 to 64, found 2.5"),
    ({"order": "nearest"}, "order: expected one of identity, range, found 'nearest'"),
    ({"surveillance": "tcas"}, "surveillance: expected one of"),
    ({"action": "box"}, "action: expected one of continuous, discrete, found 'box'"),
    ({"dt": 2.0}, "dt: expected a step of at most 1 s"),
    ({"t_max": 0.5}, "dt: expected dt < t_max = 0.5 s"),
    ({"limits": {"accel_limit": math.inf}}, "limits.accel_limit: expected one finite number"),
    ({"limits": {"accel": 3}}, "limits: expected options among accel_limit"),
    ({"reward": {"nmac": math.nan}}, "reward.nmac: expected a finite number, found nan"),
    ({"reward": "high"}, "reward: expected a RewardConfig or a table of its fields, found str"),
    ({"half_height": 100.0}, "half_height: expected none in 2-D, found one"),
    ({"safety_radius": -1.0}, "safety_radius: expected a radius > 0 m, found -1.0"),
    ({"turn_rates": []}, "turn_rates: expected a list of numbers, found []"),
    ({"model_file": "/nonexistent/model.txt", "source": "model", "dimensions": 3},
     "model_file: expected a readable file, found '/nonexistent/model.txt' (no such file)"),
]


@pytest.mark.parametrize("options,fragment", BAD, ids=[b[1][:40] for b in BAD])
def test_a_bad_configuration_is_refused_with_its_name(options, fragment):
    with pytest.raises(InputError, match=None) as exc:
        gym.make("pncag/Encounter-v0", **options)
    assert fragment in str(exc.value)


def test_bad_actions_and_calls_are_refused():
    env = EncounterEnv(EnvConfig(engine="numpy"))
    with pytest.raises(InputError, match="step: expected reset"):
        env.step(np.zeros(2))
    env.reset(seed=0)
    with pytest.raises(InputError, match=r"action: expected 2 finite numbers in \[-1, 1\], found \[0.0, nan\]"):
        env.step(np.array([0.0, np.nan]))
    with pytest.raises(InputError, match="action: expected 2 finite numbers"):
        env.step(np.zeros(3))
    with pytest.raises(InputError, match="reset options: expected 'encounter' or none, found seed"):
        env.reset(options={"seed": 1})
    with pytest.raises(InputError, match="encounter.goal: expected 2 numbers, found none"):
        env.reset(options={"encounter": {"ownship_position": [0, 0], "ownship_velocity": [1, 0]}})
    discrete = EncounterEnv(EnvConfig(action="discrete", engine="numpy"))
    discrete.reset(seed=0)
    with pytest.raises(InputError, match=r"action: expected an integer in \[0, 5\), found 7"):
        discrete.step(7)
    with pytest.raises(InputError, match="action: expected an integer"):
        discrete.step(1.5)
    with pytest.raises(InputError, match="config.action: expected 'continuous' for a reference policy"):
        ReferencePolicy("vo", EnvConfig(action="discrete"))
    planar = user_method("turn-right", "tests.policies.turn_right:TurnRight")
    with pytest.raises(InputError, match="turn-right: expected a 3-D method, found one of"):
        ReferencePolicy(planar, EnvConfig(dimensions=3))
    with pytest.raises(InputError, match="turn-right: expected one intruder slot"):
        ReferencePolicy(planar, EnvConfig(intruders=3))
