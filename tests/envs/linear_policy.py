"""A policy on observations for the tests: a fixed linear feedback, as a trained network would be a fixed
function (importable, so that a method file names it)."""

from __future__ import annotations

import numpy as np


def act(obs: np.ndarray) -> np.ndarray:
    """Steer towards the goal and away from the first slot's intruder, as fractions of the limit (M, 2)."""
    obs = np.atleast_2d(obs)
    v, goal, r = obs[:, 2:4], obs[:, 4:6], obs[:, 6:8]
    speed = np.linalg.norm(v, axis=1, keepdims=True)
    u = v / speed
    left = np.stack([-u[:, 1], u[:, 0]], axis=1)
    to_goal = np.sum(left * goal, axis=1) / np.linalg.norm(goal, axis=1)
    rng = np.linalg.norm(r, axis=1)
    away = -np.sum(left * r, axis=1) / rng * np.exp(-rng / 5000.0) * obs[:, 10]
    return np.clip(to_goal + 3.0 * away, -1.0, 1.0)[:, None] * left


def make(gain: float):
    """A factory: ``act`` scaled by ``gain`` (the method file's ``params``)."""
    return lambda obs: gain * act(obs)
