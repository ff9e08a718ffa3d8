"""A user's method, defined outside pncag, for the plug-in tests (``tests.policies.turn_right:TurnRight``)."""

import numpy as np

from pncag.policies import CommandKind, Decision, Policy


class TurnRight(Policy):
    """Turn right at 1 g whenever the intruder is closer than 5 km."""

    name = "turn-right"
    commands = CommandKind.ACCELERATION

    def decide(self, t, p, v, p_T, v_T, active):
        return Decision(resolving=np.hypot(*(p_T - p).T) < 5000.0)

    def acceleration(self, p, v, p_T, v_T, a_nav):
        return 9.81 * np.stack([v[:, 1], -v[:, 0]], axis=1) / np.hypot(*v.T)[:, None]


class Broken(TurnRight):
    """A user's method with a bug: its command is NaN (``tests.policies.turn_right:Broken``)."""

    name = "broken"

    def acceleration(self, p, v, p_T, v_T, a_nav):
        return np.full_like(v, np.nan)
