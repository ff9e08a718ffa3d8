"""Simulation: the encounter simulator and closed-loop gain tuning.

The compiled batch engine lives in :mod:`pncag.sim.batch` (with its numba
kernels in :mod:`pncag.sim.kernels`); it is not imported here, so that
importing :mod:`pncag` does not load numba.
"""

from . import encounter, tuning

__all__ = ["encounter", "tuning"]
