"""Learning environments on pncag's world: Gymnasium and PettingZoo (``pip install 'pncag[envs]'``).

===========================  ===================================================================
``pncag/Encounter-v0``       :class:`EncounterEnv`: one ownship against one or more intruders
:class:`EncounterVectorEnv`  ``M`` encounters stepped at once on a compiled kernel (Gymnasium's
                             vector API; ``gymnasium.make_vec("pncag/Encounter-v0", M)``)
``pncag/Traffic-v0``         :class:`~pncag.envs.traffic.TrafficParallelEnv`: a PettingZoo parallel
                             environment, one agent per equipped aircraft of a scene
:class:`ReferencePolicy`     the registry's methods acting on the observations
===========================  ===================================================================

Importing this package registers ``pncag/Encounter-v0`` with Gymnasium (``gymnasium.make``,
``gymnasium.make_vec``); PettingZoo has no registry, so :func:`make` builds either by its id. See
``docs/learning.md``.
"""

from __future__ import annotations

import gymnasium as gym

from ..core.errors import InputError
from ..policies.observation import ObservationPolicy, observation_size, observe, unpack
from .config import ACTIONS, SOURCES, EnvConfig, RewardConfig
from .encounter import EncounterEnv
from .reference import ReferencePolicy
from .vector import EncounterVectorEnv

__all__ = ["ACTIONS", "IDS", "SOURCES", "EncounterEnv", "EncounterVectorEnv", "EnvConfig", "ObservationPolicy",
           "ReferencePolicy", "RewardConfig", "make", "observation_size", "observe", "register_envs", "unpack"]


#: The environments' ids
IDS = ("pncag/Encounter-v0", "pncag/Traffic-v0")


def make(id: str, **options):
    """The environment ``id`` (:data:`IDS`) with ``options`` (the fields of :class:`EnvConfig`, or of
    :class:`~pncag.envs.traffic.TrafficEnvConfig`)."""
    if id == "pncag/Encounter-v0":
        return EncounterEnv(**options)
    if id == "pncag/Traffic-v0":
        from .traffic import TrafficParallelEnv

        return TrafficParallelEnv(**options)
    raise InputError(f"id: expected one of {', '.join(IDS)}, found {id!r}")


def register_envs() -> None:
    """Register ``pncag/Encounter-v0`` with Gymnasium (done on import)."""
    if "pncag/Encounter-v0" not in gym.registry:
        gym.register("pncag/Encounter-v0", entry_point="pncag.envs.encounter:EncounterEnv",
                     vector_entry_point="pncag.envs.vector:EncounterVectorEnv")


register_envs()
