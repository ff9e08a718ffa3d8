"""Simulation: the one NumPy closed loop (any policy), its result type, PNCAG on Encounter objects, and
closed-loop gain tuning.

The compiled batch engine lives in :mod:`pncag.sim.batch` (with its numba
kernels in :mod:`pncag.sim.kernels`); it is not imported here, so that
importing :mod:`pncag` does not load numba.
"""

from . import encounter, loop, result, tuning

__all__ = ["encounter", "loop", "result", "tuning"]
