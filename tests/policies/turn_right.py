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


class TurnAt(Policy):
    """Turn right at ``accel_g`` whenever the intruder is closer than ``trigger`` safety radii: a user's method
    with parameters (``tests.policies.turn_right:TurnAt``), given them by a method file, and the command's
    guidance options."""

    name = "turn-at"
    commands = CommandKind.ACCELERATION
    dimensions = (2, 3)

    def __init__(self, accel_g: float = 1.0, trigger: float = 5.0, options=None):
        self.accel = 9.80665 * float(accel_g)
        self.trigger_m = float(trigger) * (1000.0 if options is None else options.safety_radius)

    def decide(self, t, p, v, p_T, v_T, active):
        return Decision(resolving=np.hypot(*(p_T - p)[:, :2].T) < self.trigger_m)

    def acceleration(self, p, v, p_T, v_T, a_nav):
        right = np.zeros_like(v)  # to the right of the horizontal velocity, in the horizontal plane
        right[:, 0], right[:, 1] = v[:, 1], -v[:, 0]
        return self.accel * right / np.hypot(v[:, 0], v[:, 1])[:, None]
