"""Environment steps per second: pncag's environments against ``bluesky-gym`` on a comparable task, in one run.

The task: one ownship against five intruders in the plane, random actions, episodes reset as they end.

* ``bluesky-gym``'s ``HorizontalCREnv-v0`` (one ownship, five intruders; a step is ten BlueSky steps of 5 s)
  is the reference. It runs in a child process (BlueSky is one simulator per process, and bluesky-gym starts
  its own), with its home in a temporary folder. bluesky-gym 0.2.0 on BlueSky 1.1.1 fails under NumPy 2
  at its first reset (``Windfield.getdata`` takes ``float()`` of a one-element array); the child replaces
  that one method by one that takes the element, and changes nothing else. Where bluesky-gym is not
  installed, its row says so.
* ``pncag/Encounter-v0`` (``intruders=5``), one environment, NumPy.
* :class:`~pncag.envs.vector.EncounterVectorEnv` at several sizes, the compiled kernel on every core.

Steps are compared as steps, and as simulated seconds per wall second (a pncag step is ``dt = 1`` s, a
bluesky-gym step 50 s).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from importlib.util import find_spec

import numpy as np

from ..output import machine_description
from .config import EnvConfig
from .encounter import EncounterEnv
from .vector import EncounterVectorEnv

__all__ = ["BLUESKY_GYM_CHILD", "run_env_benchmark"]

#: The child process that times bluesky-gym: prints {"steps_per_s", "sim_s_per_step", "steps"} as JSON
BLUESKY_GYM_CHILD = r"""
import json, sys, time
import numpy as np
import bluesky.traffic.windfield as wf
original = wf.Windfield.getdata
def getdata(self, userlat, userlon, useralt=100.0):
    if isinstance(userlat, np.ndarray):
        return original(self, userlat, userlon, useralt)
    vn, ve = original(self, np.atleast_1d(np.asarray(userlat, float)), np.atleast_1d(np.asarray(userlon, float)),
                      np.atleast_1d(np.asarray(useralt, float)))
    return float(vn[0]), float(ve[0])
wf.Windfield.getdata = getdata
import gymnasium as gym
import bluesky_gym
import bluesky_gym.envs.horizontal_cr_env as cr
bluesky_gym.register_envs()
env = gym.make("HorizontalCREnv-v0")
env.reset(seed=0)
env.action_space.seed(0)
seconds = float(sys.argv[1])
n, t0 = 0, time.perf_counter()
while time.perf_counter() - t0 < seconds:
    _, _, term, trunc, _ = env.step(env.action_space.sample())
    n += 1
    if term or trunc:
        env.reset()
elapsed = time.perf_counter() - t0
import bluesky as bs
print(json.dumps({"steps_per_s": n / elapsed, "steps": n, "sim_s_per_step": cr.ACTION_FREQUENCY * float(bs.sim.simdt)}))
"""


def _bluesky_gym(seconds: float) -> dict:
    if find_spec("bluesky_gym") is None:
        return {"note": "bluesky-gym is not installed (pip install 'pncag[learn]')"}
    with tempfile.TemporaryDirectory(prefix="pncag-bluesky-gym-") as home:
        env = dict(os.environ, HOME=home, MPLBACKEND="Agg", SDL_VIDEODRIVER="dummy")
        proc = subprocess.run([sys.executable, "-c", BLUESKY_GYM_CHILD, str(seconds)], capture_output=True, text=True,
                              env=env, cwd=home, timeout=600 + 10 * seconds)
    lines = [x for x in proc.stdout.splitlines() if x.startswith("{")]
    if proc.returncode != 0 or not lines:
        last = (proc.stderr.strip().splitlines() or ["no output"])[-1]
        return {"note": f"bluesky-gym failed: {last}"}
    return json.loads(lines[-1])


def _single(config: EnvConfig, seconds: float) -> float:
    env = EncounterEnv(config)
    env.reset(seed=0)
    env.action_space.seed(0)
    env.step(env.action_space.sample())  # compiled (or loaded from the cache) before the clock starts
    env.reset(seed=0)
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        _, _, term, trunc, _ = env.step(env.action_space.sample())
        n += 1
        if term or trunc:
            env.reset()
    return n / (time.perf_counter() - t0)


def _vector(config: EnvConfig, M: int, seconds: float) -> float:
    venv = EncounterVectorEnv(M, config)
    venv.reset(seed=0)
    actions = np.random.default_rng(0).uniform(-1.0, 1.0, (16, M, config.dimensions))
    venv.step(actions[0])  # compiled (or loaded from the cache) before the clock starts
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        venv.step(actions[n % 16])
        n += 1
    return n * M / (time.perf_counter() - t0)


def run_env_benchmark(seconds: float = 10.0, sizes=(1024, 16384, 65536), progress=None) -> dict:
    """The rows of the benchmark (see the module docs): ``rows`` of ``what``, ``steps_per_s``,
    ``sim_s_per_s``, ``vs_reference`` (steps/s over bluesky-gym's), and ``reference``, ``machine``."""
    say = progress or (lambda msg: None)
    say(f"bluesky-gym HorizontalCREnv-v0, {seconds:g} s ...")
    ref = _bluesky_gym(seconds)
    config = EnvConfig(intruders=5)
    rows = []
    ref_rate = ref.get("steps_per_s")
    if ref_rate is not None:
        rows.append({"what": "bluesky-gym HorizontalCREnv-v0 (one environment)", "steps_per_s": ref_rate,
                     "sim_s_per_s": ref_rate * ref["sim_s_per_step"], "vs_reference": 1.0})
    say(f"pncag/Encounter-v0, one environment, {seconds:g} s ...")
    rate = _single(config, seconds)
    rows.append({"what": "pncag/Encounter-v0 (one environment)", "steps_per_s": rate, "sim_s_per_s": rate * config.dt})
    for M in sizes:
        say(f"EncounterVectorEnv, {M} environments, {seconds:g} s ...")
        rate = _vector(config, M, seconds)
        rows.append({"what": f"EncounterVectorEnv ({M} environments)", "steps_per_s": rate,
                     "sim_s_per_s": rate * config.dt})
    for r in rows[1:]:
        r["vs_reference"] = None if ref_rate is None else r["steps_per_s"] / ref_rate
    return {"rows": rows, "reference": ref, "machine": machine_description(), "seconds": seconds,
            "task": "one ownship against five intruders in the plane, random actions"}
