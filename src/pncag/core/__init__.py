"""Pure numerical core: geometry, guidance law, gains, navigation and dynamics.

Functions on NumPy arrays with leading batch axes and a trailing spatial
axis, in SI units and radians, without I/O or global state. The notation
follows Han & Bang (2004); see :mod:`pncag.core.geometry`.
"""

from . import dynamics, gains, geometry, guidance, navigation

__all__ = ["dynamics", "gains", "geometry", "guidance", "navigation"]
