"""A named scenario: one encounter (and further obstacles) and the options to simulate it.

A scenario is data; :func:`pncag.experiments.reproduce.run_scenario` simulates it.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from ..core.errors import InputError
from ..model import (
    geometry_problems,
    Encounter,
    FixedGain,
    GuidanceConfig,
    NavigationConfig,
    PaperOptimalGain,
    SimulationConfig,
)

__all__ = ["Scenario", "name_problem"]


def name_problem(name) -> str | None:
    """What a scenario name must be, if ``name`` is not that: it names the output files (``case_<name>.png``)."""
    if not isinstance(name, str) or not name.strip():
        return "a non-empty string"
    if any(c in name for c in '/\\\0') or name in (".", ".."):
        return "a name without '/', '\\' or NUL that can stand in a file name (it names the figure)"
    return None


@dataclass(frozen=True)
class Scenario:
    """An encounter with its guidance, navigation and simulation options.

    Attributes
    ----------
    name : str
    encounter : Encounter
        The ownship and the first obstacle.
    guidance : GuidanceConfig
    navigation : NavigationConfig
    simulation : SimulationConfig
    others : tuple of (position, velocity)
        Further obstacles at constant velocity (a file's ``[[obstacles]]`` after the first): the ownship then
        avoids all of them at once (the closed loop with several intruders, docs/theory.md).
    """

    name: str
    encounter: Encounter
    guidance: GuidanceConfig = field(default_factory=GuidanceConfig)
    navigation: NavigationConfig = field(default_factory=NavigationConfig)
    simulation: SimulationConfig = field(default_factory=SimulationConfig)
    others: tuple = ()

    def __post_init__(self) -> None:
        problem = name_problem(self.name)
        if problem is not None:
            raise InputError(f"name: expected {problem}, found {self.name!r}")
        if self.guidance.half_height is not None and self.encounter.dimensions != 3:
            raise InputError("guidance.vertical_half_height: expected none in a 2-D scenario (a cylinder is 3-D), "
                             f"found {self.guidance.half_height:g}")
        problems = geometry_problems(self.encounter, self.guidance.safety_radius, self.navigation.goal_tolerance,
                                     self.guidance.half_height)
        e = self.encounter
        for k, (pos, vel) in enumerate(self.others, start=1):
            other = Encounter(e.ownship_position, e.ownship_velocity, e.goal, pos, vel)
            problems += [(f"obstacles[{k}]" if f == "ownship.position" else f, x, y) for f, x, y in
                         geometry_problems(other, self.guidance.safety_radius, self.navigation.goal_tolerance,
                                           self.guidance.half_height) if f != "ownship.goal"]
        if problems:
            field_, expected, found = problems[0]
            raise InputError(f"{field_}: expected {expected}, found {found}")

    def with_options(
        self,
        *,
        safety_radius: float | None = None,
        nav_constant: float | None = None,
        weight: float | None = None,
        dt: float | None = None,
    ) -> "Scenario":
        """A copy with some options replaced (``nav_constant`` and ``weight`` exclude each other)."""
        if nav_constant is not None and weight is not None:
            raise InputError("nav_constant, weight: expected at most one of them, found both")
        guidance = self.guidance
        if safety_radius is not None:
            guidance = dataclasses.replace(guidance, safety_radius=safety_radius)
        if nav_constant is not None:
            guidance = dataclasses.replace(guidance, gain=FixedGain(nav_constant))
        if weight is not None:
            guidance = dataclasses.replace(guidance, gain=PaperOptimalGain(weight))
        simulation = self.simulation if dt is None else dataclasses.replace(self.simulation, dt=dt)
        return dataclasses.replace(self, guidance=guidance, simulation=simulation)
