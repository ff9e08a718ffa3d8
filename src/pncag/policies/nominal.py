"""No avoidance: the navigation law alone flies the ownship to its goal."""

from __future__ import annotations

import numpy as np

from .base import CommandKind, Decision, Policy

__all__ = ["NoAvoidance"]


class NoAvoidance(Policy):
    """Never resolves; the unmitigated flight every other method is measured against."""

    name = "none"
    commands = CommandKind.ACCELERATION
    dimensions = (2, 3)
    multi = True

    def decide(self, t, p, v, p_T, v_T, active) -> Decision:
        return Decision(resolving=np.zeros(len(p), dtype=bool))

    def acceleration(self, p, v, p_T, v_T, a_nav):
        return a_nav
