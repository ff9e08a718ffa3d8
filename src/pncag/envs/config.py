"""The options of the learning environments, declared and checked once.

:class:`EnvConfig` is what ``gymnasium.make("pncag/Encounter-v0", **options)`` takes (every keyword is one
of its fields), and :class:`RewardConfig` its ``reward``. A bad value is an
:class:`~pncag.core.errors.InputError` naming the option, what was expected and what was found.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

from ..core.errors import InputError
from ..model import NavigationConfig, SimulationConfig
from ..model.options import DEFAULT_SAFETY_RADIUS
from ..model.surveillance import SURVEILLANCE, Surveillance
from ..policies.base import AircraftLimits
from ..policies.observation import SLOT_ORDERS

__all__ = ["ACTIONS", "ENGINES", "SOURCES", "EnvConfig", "RewardConfig", "check_aircraft_and_reward", "config_from"]

#: Where the encounters come from: the generator (2-D or 3-D, one or several intruders), the encounter model
#: (3-D, one intruder on its sampled trajectory) or recorded tracks (2-D, one intruder on its track)
SOURCES = ("generated", "model", "tracks")
#: The action spaces: an acceleration (a Box), or a turn rate and a vertical-speed change (a Discrete)
ACTIONS = ("continuous", "discrete")
#: The worlds an environment flies: the compiled one where it can, or the NumPy one
ENGINES = ("auto", "numpy")


def _finite(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InputError(f"{name}: expected a finite number, found {value!r}")
    return float(value)


@dataclass(frozen=True)
class RewardConfig:
    """The reward of one step, a sum of weighted terms (each weight finite; 0 turns a term off).

    ==================  =========================================================================  =======
    term                per step                                                                   default
    ==================  =========================================================================  =======
    ``progress``        the distance to the goal gained, over ``nominal speed * dt`` (1 flying      1.0
                        straight at it at the initial speed)
    ``arrival``         once, when the ownship passes within the goal tolerance                      10.0
    ``well_clear``      per second of DO-365 well clear lost to any intruder (at the step's end)    -1.0
    ``separation``      per second inside the protection volume of any intruder (at the step's     -10.0
                        end)
    ``nmac``            once, at a near mid-air collision (the episode ends there)                 -100.0
    ``effort``          per m/s of ``integral |a| dt`` over the step                                -0.01
    ==================  =========================================================================  =======
    """

    progress: float = 1.0
    arrival: float = 10.0
    well_clear: float = -1.0
    separation: float = -10.0
    nmac: float = -100.0
    effort: float = -0.01

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            object.__setattr__(self, f.name, _finite(f"reward.{f.name}", getattr(self, f.name)))


@dataclass(frozen=True)
class EnvConfig:
    """One environment's world, observation, action and reward.

    Attributes
    ----------
    source : str
        ``generated``, ``model`` or ``tracks`` (:data:`SOURCES`).
    dimensions : int
        2 or 3 (``model`` is 3-D, ``tracks`` 2-D).
    intruders : int
        Intruders per encounter of the generator (several: 2-D, :func:`~pncag.scenarios.geometries.k_intruder_encounters`).
    slots : int or None
        Intruder slots of the observation (default ``intruders``).
    order : str
        The slots' order (:data:`~pncag.policies.observation.SLOT_ORDERS`): ``identity`` (the intruders' own
        order among the nearest ``slots``; a slot keeps its intruder) or ``range`` (nearest first).
    encounter_set : str
        ``conflicts`` or ``mixed``, the generator's draws.
    safety_radius, half_height : float
        ``R_P`` [m] and, in 3-D, the cylinder's ``H_P`` [m] (None: 150 m); the volume the ``separation``
        reward and the metrics score.
    surveillance : str
        ``perfect``, ``adsb`` or ``radar`` (:class:`~pncag.model.surveillance.Surveillance`): how the
        observation sees the intruders.
    action : str
        ``continuous`` or ``discrete`` (:data:`ACTIONS`).
    turn_rates : tuple of float
        The discrete action's turn rates [deg/s], counter-clockwise positive.
    climb_changes : tuple of float
        In 3-D, the discrete action's changes of vertical speed over one step [m/s].
    dt, t_max : float
        The decision step [s] (at most 1 s) and the time limit of an episode [s].
    limits : AircraftLimits or dict
        The aircraft; its acceleration limit must be finite (the action is a fraction of it).
    navigation : NavigationConfig or dict
        The goal tolerance, and the navigation law of the reference policies.
    reward : RewardConfig or dict
    model_file, tracks_file : str or None
        The encounter model (default the bundled ``cor_v1``) and the tracks (default the bundled tankers).
    engine : str
        ``auto``: the compiled world (:class:`~pncag.envs.kernels.CompiledWorld`) where it flies the episode
        (constant-velocity intruders seen perfectly), else the NumPy one; ``numpy``: the NumPy world always
        (:class:`~pncag.envs.world.World`, the reference the kernels are tested against).
    """

    source: str = "generated"
    dimensions: int = 2
    intruders: int = 1
    slots: int | None = None
    order: str = "identity"
    encounter_set: str = "conflicts"
    safety_radius: float = DEFAULT_SAFETY_RADIUS
    half_height: float | None = None
    surveillance: str = "perfect"
    action: str = "continuous"
    turn_rates: tuple = (-6.0, -3.0, 0.0, 3.0, 6.0)
    climb_changes: tuple = (-1.0, 0.0, 1.0)
    dt: float = 1.0
    t_max: float = 300.0
    limits: AircraftLimits = field(default_factory=AircraftLimits)
    navigation: NavigationConfig = field(default_factory=NavigationConfig)
    reward: RewardConfig = field(default_factory=RewardConfig)
    model_file: str | None = None
    tracks_file: str | None = None
    engine: str = "auto"

    def __post_init__(self) -> None:
        def choice(name, options):
            if getattr(self, name) not in options:
                raise InputError(f"{name}: expected one of {', '.join(map(str, options))}, found "
                                 f"{getattr(self, name)!r}")

        choice("source", SOURCES)
        choice("dimensions", (2, 3))
        choice("action", ACTIONS)
        choice("encounter_set", ("conflicts", "mixed"))
        choice("surveillance", SURVEILLANCE)
        choice("order", SLOT_ORDERS)
        choice("engine", ENGINES)
        for name in ("intruders", "slots"):
            x = getattr(self, name)
            if name == "slots" and x is None:
                continue
            if isinstance(x, bool) or not isinstance(x, int) or not 1 <= x <= 64:
                raise InputError(f"{name}: expected a whole number from 1 to 64, found {x!r}")
        if self.slots is None:
            object.__setattr__(self, "slots", self.intruders)
        if self.source == "model" and self.dimensions != 3:
            raise InputError("dimensions: expected 3 for source = 'model' (the encounter model is 3-D), found 2")
        if self.source == "tracks" and self.dimensions != 2:
            raise InputError("dimensions: expected 2 for source = 'tracks' (the recorded tracks are planar), found 3")
        if self.intruders > 1 and (self.source != "generated" or self.dimensions != 2):
            raise InputError(f"intruders: expected 1 for a {self.dimensions}-D {self.source} source (several "
                             f"intruders are the generator's, in 2-D), found {self.intruders}")
        r = _finite("safety_radius", self.safety_radius)
        if r <= 0:
            raise InputError(f"safety_radius: expected a radius > 0 m, found {self.safety_radius!r}")
        object.__setattr__(self, "safety_radius", r)
        if self.half_height is not None:
            if self.dimensions != 3:
                raise InputError("half_height: expected none in 2-D, found one")
            if _finite("half_height", self.half_height) <= 0:
                raise InputError(f"half_height: expected a half-height > 0 m, found {self.half_height!r}")
        elif self.dimensions == 3:
            object.__setattr__(self, "half_height", 150.0)
        for name in ("turn_rates", "climb_changes"):
            x = getattr(self, name)
            if not isinstance(x, (tuple, list)) or not x:
                raise InputError(f"{name}: expected a list of numbers, found {x!r}")
            object.__setattr__(self, name, tuple(_finite(f"{name}[{i}]", v) for i, v in enumerate(x)))
        SimulationConfig(dt=self.dt, t_max=self.t_max)  # dt > 0, at most MAX_DT, below t_max
        object.__setattr__(self, "dt", float(self.dt))
        object.__setattr__(self, "t_max", float(self.t_max))
        check_aircraft_and_reward(self)
        for name in ("model_file", "tracks_file"):
            x = getattr(self, name)
            if x is not None:
                if not Path(x).is_file():
                    raise InputError(f"{name}: expected a readable file, found {x!r} (no such file)")
                object.__setattr__(self, name, str(x))

    @property
    def surveillance_model(self) -> Surveillance:
        return Surveillance.named(self.surveillance)

    @property
    def steps(self) -> int:
        """Steps of an episode that reaches the time limit."""
        return int(math.ceil(self.t_max / self.dt - 1e-9))

    @property
    def discrete_actions(self) -> int:
        """The size of the discrete action space: every turn rate, with every climb change in 3-D."""
        return len(self.turn_rates) * (len(self.climb_changes) if self.dimensions == 3 else 1)


def check_aircraft_and_reward(config) -> None:
    """``config.limits``, ``navigation`` and ``reward`` (an environment's options, frozen) made objects from
    tables where given so, each checked; the acceleration limit finite (the action is a fraction of it)."""
    for name, cls in (("limits", AircraftLimits), ("navigation", NavigationConfig), ("reward", RewardConfig)):
        x = getattr(config, name)
        if isinstance(x, dict):
            x = config_from(cls, x, name)
        if not isinstance(x, cls):
            raise InputError(f"{name}: expected a {cls.__name__} or a table of its fields, found {type(x).__name__}")
        object.__setattr__(config, name, x)
    a = config.limits.accel_limit
    if not (isinstance(a, float) and math.isfinite(a)):
        raise InputError(f"limits.accel_limit: expected one finite number (the action is a fraction of it), "
                         f"found {a!r}")


def config_from(cls, table: dict, where: str = "options"):
    """``cls(**table)``, with an unknown or a bad key named (and the valid ones listed)."""
    names = [f.name for f in dataclasses.fields(cls)]
    unknown = sorted(set(table) - set(names))
    if unknown:
        raise InputError(f"{where}: expected options among {', '.join(names)}, found {', '.join(map(str, unknown))}")
    return cls(**table)
