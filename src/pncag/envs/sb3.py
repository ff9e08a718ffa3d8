"""Stable-Baselines3 on pncag's environments: the scaled observation a network trains on, and a trained model
as a method (``pncag[learn]``; see ``docs/learning.md``).

A network learns poorly from metres and metres per second side by side (positions of 10^4, flags of 1).
:class:`ScaledObservation` divides positions by :data:`POSITION_SCALE` and velocities by
:data:`SPEED_SCALE`, and keeps the flags; :func:`load` gives a saved model as a callable on the
environment's own observations (it applies the same scaling), which a method file names::

    [methods.ppo]
    observation = "pncag.envs.sb3:load"
    params = { path = "out/learned/ppo.zip", dimensions = 3 }
    dimensions = 3
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..core.errors import InputError
from ..policies.observation import observation_size

__all__ = ["ALGORITHMS", "POSITION_SCALE", "SPEED_SCALE", "ScaledObservation", "load", "scale"]

#: The scaled observation's units: 10 km, and 100 m/s
POSITION_SCALE = 1.0e4
SPEED_SCALE = 100.0


def _factors(D: int, K: int) -> np.ndarray:
    slot = [1.0 / POSITION_SCALE] * D + [1.0 / SPEED_SCALE] * D + [1.0]
    return np.array([1.0 / POSITION_SCALE] * D + [1.0 / SPEED_SCALE] * D + [1.0 / POSITION_SCALE] * D + slot * K)


def scale(obs: np.ndarray, D: int, K: int) -> np.ndarray:
    """Observations (..., n) in the scaled units (module docs)."""
    return np.asarray(obs, dtype=float) * _factors(D, K)


class ScaledObservation(gym.ObservationWrapper, gym.utils.RecordConstructorArgs):
    """``pncag/Encounter-v0`` with observations in the units of :func:`scale` (float32, as the networks
    take them)."""

    def __init__(self, env: gym.Env) -> None:
        gym.utils.RecordConstructorArgs.__init__(self)
        gym.ObservationWrapper.__init__(self, env)
        c = env.unwrapped.config
        self.D, self.K = c.dimensions, c.slots
        box = env.observation_space
        f = _factors(self.D, self.K)
        self.observation_space = spaces.Box((box.low * f).astype(np.float32), (box.high * f).astype(np.float32),
                                            dtype=np.float32)

    def observation(self, obs):
        return scale(obs, self.D, self.K).astype(np.float32)


#: The algorithms :func:`load` reads
ALGORITHMS = ("PPO", "SAC", "TD3", "A2C", "DDPG")


def load(path: str, dimensions: int = 2, slots: int = 1, algorithm: str = "PPO", deterministic: bool = True):
    """A model of ``algorithm`` (:data:`ALGORITHMS`) saved at ``path`` as a callable on observations (M, n) of
    ``dimensions`` and ``slots``, returning actions (M, D)."""
    try:
        import stable_baselines3 as sb3
    except ImportError as exc:
        raise InputError(f"path: expected Stable-Baselines3 to read {path} (pip install 'pncag[learn]'), "
                         f"found {exc}") from None
    if algorithm not in ALGORITHMS:
        raise InputError(f"algorithm: expected one of {', '.join(ALGORITHMS)}, found {algorithm!r}")
    p = Path(path)
    if not p.is_file():
        raise InputError(f"path: expected a saved model, found {str(path)!r} (no such file)")
    model = getattr(sb3, algorithm).load(p, device="cpu")
    n = observation_size(dimensions, slots)
    if model.observation_space.shape != (n,):
        raise InputError(f"{path}: expected a model of {n} observations ({dimensions}-D, {slots} slots), found "
                         f"{model.observation_space.shape}")

    def act(obs: np.ndarray) -> np.ndarray:
        out, _ = model.predict(scale(obs, dimensions, slots).astype(np.float32), deterministic=deterministic)
        return np.asarray(out, dtype=float).reshape(len(obs), dimensions)

    act.__qualname__ = f"load({p.name})"
    return act
