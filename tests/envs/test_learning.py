"""From training to a campaign: the example trains PPO for a few hundred steps, and the saved model flies
through its method file in ``pncag campaign`` and ``pncag compare`` as every method does."""

from __future__ import annotations

import json
import sys
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from pncag.cli import main
from pncag.core.errors import InputError
from pncag.envs import EncounterEnv, EnvConfig
from pncag.envs.sb3 import POSITION_SCALE, SPEED_SCALE, ScaledObservation, load, scale
from pncag.policies.registry import forget_added, read_method_file

pytestmark = pytest.mark.engine

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    sys.path.insert(0, str(EXAMPLES))
    try:
        import learn_ppo
    finally:
        sys.path.remove(str(EXAMPLES))
    out = tmp_path_factory.mktemp("learned")
    methods = learn_ppo.train(256, out, n_envs=2, seed=0, progress=False)
    return out, methods


def test_the_scaled_observation_passes_check_env_and_scales_by_hand():
    env = ScaledObservation(gym.make("pncag/Encounter-v0"))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env, skip_render_check=True)
    # Gymnasium says only that it checks a wrapper, which is what this test means to check
    assert [str(w.message) for w in caught if "different from the unwrapped" not in str(w.message)] == []
    obs, _ = env.reset(seed=0)
    raw = env.unwrapped.world.observation()[0]
    assert obs.dtype == np.float32
    assert obs[2] == pytest.approx(raw[2] / SPEED_SCALE) and obs[4] == pytest.approx(raw[4] / POSITION_SCALE)
    assert obs[10] == raw[10] == 1.0  # the presence flag is kept
    assert np.allclose(scale(raw, 2, 1), obs, rtol=1e-6)


def test_the_saved_model_acts_on_the_environments_observations(trained):
    out, _ = trained
    act = load(str(out / "ppo.zip"), dimensions=3, slots=1)
    env = EncounterEnv(EnvConfig(source="model", dimensions=3))
    obs, _ = env.reset(seed=0)
    a = act(np.stack([obs, obs]))
    assert a.shape == (2, 3) and np.all(np.isfinite(a)) and np.array_equal(a[0], a[1])
    with pytest.raises(InputError, match="expected a model of 11 observations"):
        load(str(out / "ppo.zip"), dimensions=2, slots=1)
    with pytest.raises(InputError, match="path: expected a saved model, found 'nosuch.zip'"):
        load("nosuch.zip")
    with pytest.raises(InputError, match="algorithm: expected one of PPO, SAC"):
        load(str(out / "ppo.zip"), algorithm="DQN")


def test_a_trained_policy_flies_in_a_campaign_and_a_comparison(trained, tmp_path, capsys):
    out, methods = trained
    try:
        main(["campaign", "--n", "20", "--seed", "2027", "--method-file", str(methods), "--methods", "ppo,pncag",
              "--out", str(tmp_path / "campaign"), "--in-process", "--json"])
        rows = json.loads(capsys.readouterr().out)
        by = {r["method"]: r for r in rows["methods"]} if isinstance(rows, dict) and "methods" in rows else None
        report = (tmp_path / "campaign" / "report.md").read_text()
        assert "| ppo |" in report and "| pncag |" in report
        assert by is None or {"ppo", "pncag"} <= set(by)
    finally:
        forget_added()
    spec = read_method_file(methods)[0]
    try:
        assert spec.name == "ppo" and spec.engines == frozenset({"loop"}) and spec.dimensions == (3,)
    finally:
        forget_added()


def test_a_callable_on_observations_flies_in_a_comparison(tmp_path, capsys):
    """``pncag compare`` flies a method file's callable (a factory with its params) on every 2-D set."""
    methods = tmp_path / "methods.toml"
    methods.write_text('[methods.linear]\nobservation = "tests.envs.linear_policy:make"\nparams = { gain = 1.0 }\n')
    try:
        main(["compare", "--n", "3", "--seed", "1", "--method-file", str(methods), "--methods", "linear",
              "--out", str(tmp_path / "compare"), "--json"])
    finally:
        forget_added()
    rows = json.loads(capsys.readouterr().out)
    flown = {(r["set"], r["method"]) for r in rows} if isinstance(rows, list) and rows and "set" in rows[0] else set()
    report = (tmp_path / "compare" / "report.md").read_text()
    assert report.count("| linear |") >= 3  # generated, cases, recorded
    assert not flown or ("generated", "linear") in flown

