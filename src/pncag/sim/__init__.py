"""Simulation: options, the encounter simulator and closed-loop gain tuning."""

from . import config, encounter, tuning

__all__ = ["config", "encounter", "tuning"]
