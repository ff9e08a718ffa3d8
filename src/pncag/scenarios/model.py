"""A named scenario: one encounter and the options to simulate it.

A scenario is data; :func:`pncag.reproduce.run_scenario` simulates it.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from ..core.errors import InputError
from ..model import (
    Encounter,
    FixedGain,
    GuidanceConfig,
    NavigationConfig,
    PaperOptimalGain,
    SimulationConfig,
)

__all__ = ["Scenario"]


@dataclass(frozen=True)
class Scenario:
    """An encounter with its guidance, navigation and simulation options.

    Attributes
    ----------
    name : str
    encounter : Encounter
    guidance : GuidanceConfig
    navigation : NavigationConfig
    simulation : SimulationConfig
    """

    name: str
    encounter: Encounter
    guidance: GuidanceConfig = field(default_factory=GuidanceConfig)
    navigation: NavigationConfig = field(default_factory=NavigationConfig)
    simulation: SimulationConfig = field(default_factory=SimulationConfig)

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
