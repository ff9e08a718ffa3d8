"""Train a small PPO policy on ``pncag/Encounter-v0`` and write the method file that flies it beside PNCAG.

The world is the campaign's: the encounter model (``cor_v1``, 3-D, one intruder on its sampled trajectory),
seeds drawn by the environment, the ownship's acceleration limited to 0.25 g and no speed band, as
``pncag campaign`` flies its aircraft. After training::

    pncag campaign --n 1000 --seed 2027 --method-file OUT/methods.toml --methods ppo,pncag,pncag-robust,vo,mvp \\
        --out OUT/campaign

    python examples/learn_ppo.py --steps 200000 --out out/learned      # docs/learning.md: its figures

Stable-Baselines3 and the CPU build of PyTorch come with ``pip install 'pncag[learn]'``.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

#: The campaign's aircraft (pncag.experiments.campaign.config: accel_limit = 0.25 g, no speed band)
LIMITS = {"accel_limit": 0.25 * 9.80665, "min_speed_ratio": 0.0, "max_speed_ratio": math.inf}
OPTIONS = dict(source="model", dimensions=3, limits=LIMITS, t_max=90.0)


def train(steps: int, out: Path, n_envs: int = 4, seed: int = 0, progress: bool = True) -> Path:
    """Train PPO for ``steps`` environment steps; returns the method file that flies the saved model."""
    import gymnasium as gym
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv

    import pncag.envs  # noqa: F401  (registers pncag/Encounter-v0)
    from pncag.envs.sb3 import ScaledObservation

    torch.set_num_threads(1)
    out.mkdir(parents=True, exist_ok=True)

    def make(i: int):
        def build():
            env = ScaledObservation(gym.make("pncag/Encounter-v0", **OPTIONS))
            env.reset(seed=seed + i)
            return env
        return build

    vec = DummyVecEnv([make(i) for i in range(n_envs)])
    model = PPO("MlpPolicy", vec, n_steps=min(512, max(16, steps // n_envs)), batch_size=64, seed=seed,
                device="cpu", verbose=0, policy_kwargs={"net_arch": [64, 64]})
    t0 = time.perf_counter()
    model.learn(total_timesteps=steps, progress_bar=False)
    if progress:
        print(f"trained {steps} steps in {time.perf_counter() - t0:.0f} s")
    path = out / "ppo.zip"
    model.save(path)
    methods = out / "methods.toml"
    methods.write_text(
        "[methods.ppo]\n"
        'summary = "PPO trained on pncag/Encounter-v0 (cor_v1, 3-D)"\n'
        'observation = "pncag.envs.sb3:load"\n'
        f'params = {{ path = "{path.resolve()}", dimensions = 3, slots = 1 }}\n'
        "dimensions = 3\n",
        encoding="utf-8")
    return methods


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--steps", type=int, default=200_000, help="environment steps of training (default 200000)")
    p.add_argument("--envs", type=int, default=4, help="environments stepped side by side (default 4)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, default=Path("out/learned"))
    args = p.parse_args(argv)
    methods = train(args.steps, args.out, args.envs, args.seed)
    print(f"wrote {methods}")


if __name__ == "__main__":
    main()
