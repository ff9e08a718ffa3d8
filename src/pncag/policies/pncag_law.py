"""PNCAG as a policy of the one NumPy closed loop (:func:`pncag.sim.loop.simulate`).

The decision at the start of each step is the supervisor's
(:mod:`pncag.core.supervisor`): the mode transition of Table 1 and, on
entering avoidance, the latched tangent and navigation constant of the
episode. The command (:func:`pncag.core.guidance.pncag_command`) is evaluated
at every Runge-Kutta stage, and its ``|theta_dot|`` is integrated into the
result's ``theta_travel``. :func:`pncag.sim.encounter.simulate_encounters`
is this policy configured by :class:`~pncag.model.GuidanceConfig`, and the
compiled engine is tested against it.

The navigation constant is one :data:`~pncag.core.gains.Gain`, as everywhere
in the library:

* ``PNCAGPolicy(FixedGain(N))``: a fixed N (default 3);
* ``PNCAGPolicy(PaperOptimalGain(K))``: N from (33)-(34) as printed, solved
  at each entry into avoidance from the geometry then;
* ``PNCAGPolicy(DirectOptimalGain(K))``: the minimiser of the closed-loop
  cost (19), ``N* = 1 + 1/sqrt(1 - K)``.

Where (33)-(34) have no root the episode flies the direct optimum, as in
every simulator (:mod:`pncag.core.supervisor`); :attr:`PNCAGPolicy.fallbacks`
counts those episodes.
"""

from __future__ import annotations

import numpy as np

from ..core.errors import InputError
from ..core.gains import DirectOptimalGain, FixedGain, Gain, PaperOptimalGain
from ..core.guidance import Mode, pncag_command
from ..core.supervisor import start_episode, transition
from .base import CommandKind, Decision, Policy

__all__ = ["PNCAGPolicy"]

_AVOID = int(Mode.AVOIDANCE)
_NAMES = {FixedGain: "pncag", PaperOptimalGain: "pncag-optimal", DirectOptimalGain: "pncag-direct"}


class PNCAGPolicy(Policy):
    """PNCAG with a fixed, paper-optimal or directly optimal navigation constant.

    Parameters
    ----------
    gain : FixedGain, PaperOptimalGain or DirectOptimalGain, or a list of them
        The navigation constant (default ``FixedGain(3)``), for all encounters or one per encounter.

    Attributes
    ----------
    fallbacks : int
        Episodes of the last run in which (33)-(34) had no root and the
        direct optimum was flown (``PaperOptimalGain`` only).
    """

    commands = CommandKind.ACCELERATION

    def __init__(self, gain: Gain | list[Gain] | None = None):
        gain = FixedGain() if gain is None else gain
        gains = list(gain) if isinstance(gain, (list, tuple)) else [gain]
        for g in gains:
            if type(g) not in _NAMES:
                raise TypeError(
                    f"gain: expected FixedGain, PaperOptimalGain or DirectOptimalGain, found {type(g).__name__}"
                )
        self.gain = gain
        self.name = _NAMES[type(gains[0])] if len({type(g) for g in gains}) == 1 else "pncag-mixed"

    def __repr__(self) -> str:
        return f"PNCAGPolicy({self.gain!r})"

    def reset(self, context) -> None:
        super().reset(context)
        M = len(context)
        self.mode = np.zeros(M, dtype=np.int8)
        self.side = -np.ones(M)
        self.N = np.full(M, np.nan)
        self.first_N = np.full(M, np.nan)
        self.xi_0 = np.full(M, np.nan)
        self.episode_fallbacks = np.zeros(M, dtype=int)
        if isinstance(self.gain, (list, tuple)) and len(self.gain) != M:
            raise InputError(f"gain: expected one gain or {M}, one per encounter, found {len(self.gain)}")

    def decide(self, t, p, v, p_T, v_T, active) -> Decision:
        r = p_T - p
        v_rel = v - v_T
        R_P = self.context.safety_radius
        new_mode, entering, _ = transition(self.mode, r, v_rel, R_P, active)
        if entering.any():
            idx = np.flatnonzero(entering)
            gains = [self.gain[i] for i in idx] if isinstance(self.gain, (list, tuple)) else self.gain
            ep = start_episode(r[idx], v_rel[idx], v_T[idx], np.broadcast_to(R_P, entering.shape)[idx], gains)
            self.side[idx] = ep.side
            self.N[idx] = ep.nav_constant
            self.episode_fallbacks[idx] += ep.fallback
            fresh = np.isnan(self.first_N[idx])
            self.first_N[idx[fresh]] = ep.nav_constant[fresh]
            self.xi_0[idx[fresh]] = ep.xi_0[fresh]
        self.mode = new_mode
        return Decision(resolving=new_mode == _AVOID)

    @property
    def fallbacks(self) -> int:
        """Episodes of the last run that flew the direct optimum because (33)-(34) had no root."""
        return int(self.episode_fallbacks.sum())

    def acceleration(self, p, v, p_T, v_T, a_nav) -> np.ndarray:
        return self.command(p, v, p_T, v_T, a_nav)[0]

    def command(self, p, v, p_T, v_T, a_nav):
        avoid = self.mode == _AVOID
        cmd = pncag_command(p_T - p, v - v_T, self.context.safety_radius, np.where(avoid, self.N, 2.0), self.side,
                            self.context.dt, self.context.accel_limit)
        return cmd.accel_vec, np.where(avoid, np.abs(cmd.theta_dot), 0.0)

    def summary(self) -> dict[str, np.ndarray]:
        return {"nav_constant": self.first_N, "xi_0": self.xi_0, "gain_fallbacks": self.episode_fallbacks}
