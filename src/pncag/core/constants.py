"""The field's constants, defined once, in SI units.

Units: the international foot, knot and nautical mile, and standard gravity (exact by definition).

Thresholds (RTCA DO-365, Minimum Operational Performance Standards for Detect and Avoid, and the NMAC of
the ACAS literature):

=================  ==========  =====================================================================
name               value       meaning
=================  ==========  =====================================================================
``DMOD``           4,000 ft    well clear's horizontal distance threshold (DO-365)
``HMD_STAR``       4,000 ft    well clear's horizontal miss-distance threshold, HMD* (DO-365)
``TAU_MOD_STAR``   35 s        well clear's modified tau threshold, tau_mod* (DO-365)
``ZTHR``           450 ft      well clear's vertical threshold (DO-365)
``NMAC_DISTANCE``  500 ft      near mid-air collision: horizontal
``NMAC_HEIGHT``    100 ft      near mid-air collision: vertical
``ZONE_RADIUS``    5 NM        the traffic engine's protected zone: BlueSky's default (``rpz``)
``ZONE_HEIGHT``    1,000 ft    its half-height: BlueSky's default (``hpz``, ``ZONEDH``)
=================  ==========  =====================================================================

The compiled kernels (:mod:`pncag.sim.kernels`, :mod:`pncag.sim.kernels3d`, :mod:`pncag.sim.kernels_traffic`)
import these names, so numba freezes these values into the machine code; ``tests/core/test_constants.py``
checks that every module that uses a threshold holds this module's object, and that a compiled kernel
decides at these values.
"""

from __future__ import annotations

__all__ = ["DMOD", "FOOT", "G0", "HMD_STAR", "KNOT", "NAUTICAL_MILE", "NMAC_DISTANCE", "NMAC_HEIGHT",
           "TAU_MOD_STAR", "ZONE_HEIGHT", "ZONE_RADIUS", "ZTHR"]

FOOT = 0.3048  # m
NAUTICAL_MILE = 1852.0  # m
KNOT = NAUTICAL_MILE / 3600.0  # m/s
G0 = 9.80665  # m/s^2, standard gravity

DMOD = 4000.0 * FOOT
HMD_STAR = 4000.0 * FOOT
TAU_MOD_STAR = 35.0
ZTHR = 450.0 * FOOT
NMAC_DISTANCE = 500.0 * FOOT
NMAC_HEIGHT = 100.0 * FOOT
ZONE_RADIUS = 5.0 * NAUTICAL_MILE
ZONE_HEIGHT = 1000.0 * FOOT
