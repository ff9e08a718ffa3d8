"""ORCA (van den Berg et al., 2011) through the RVO2 C++ library (PyPI ``pyrvo``).

Needs the ``orca`` extra (``pip install 'pncag[orca]'``). Each encounter has its own ``pyrvo.RVOSimulator`` with two agents, the
ownship and the intruder, each of radius ``R_P / 2`` so that their discs
touch at range ``R_P``. Every step the agents are placed at their current
states, in coordinates centred on the ownship (RVO2 computes in float32,
and small coordinates keep its rounding small), the ownship's preferred
velocity is the nominal speed at the goal and the intruder's its current
velocity; one ``do_step`` gives ORCA's new velocity for the ownship, which
the ownship then tracks. Its maximum speed is the top of the speed band.
The policy is resolving where ORCA's velocity differs from the preferred
one.

ORCA is *reciprocal*: it assumes the other agent takes half of the
avoidance. Here the intruder does not manoeuvre, so the ownship flies only
its half. This is ORCA as the library computes it, not a re-implementation,
and the comparison reports what happens.

In 3-D the library is RVO2-3D (PyPI ``jt-pyrvo23d``, module ``rvo23d``, in the same extra), whose agents
are spheres. The protection volume is the ellipsoid that contains the cylinder of ``R_P`` and ``H_P``, of
semi-axes ``k R_P`` and ``k H_P`` with ``k = sqrt(2)`` (:class:`~pncag.core.guidance3d.ProtectionVolume`,
the one PNCAG and VO steer around; the sphere of ``R_P`` without a cylinder), so the agents, of radius
``k R_P / 2`` each, are placed in the frame where it is the sphere of ``k R_P``: every vertical
coordinate and velocity scaled by ``R_P / H_P`` (:func:`pncag.core.guidance3d.to_sphere`), and ORCA's new
velocity mapped back. ORCA's least change of velocity is then measured in that frame, and its
maximum speed (the top of the speed band) applies there; the simulator clips the commanded speed to the
band in real units afterwards.

Reference: J. van den Berg, S. J. Guy, M. Lin and D. Manocha, "Reciprocal
n-body collision avoidance", Robotics Research, Springer, 2011.
"""

from __future__ import annotations

import numpy as np

from ..core.errors import InputError
from ..core.guidance3d import CYLINDER_MARGIN
from .base import CommandKind, Decision, Policy

__all__ = ["ORCA"]


class ORCA(Policy):
    """ORCA of the RVO2 library (see the module docs).

    Parameters
    ----------
    time_horizon : float
        ORCA's ``timeHorizon`` [s]: velocities are collision-free for this
        long. Default 120 s.
    """

    name = "orca"
    commands = CommandKind.VELOCITY
    dimensions = (2, 3)

    def __init__(self, time_horizon: float = 120.0):
        if not time_horizon > 0:
            raise InputError(f"time_horizon: expected a time > 0 s, found {time_horizon!r}")
        self.time_horizon = float(time_horizon)
        try:
            import pyrvo  # noqa: F401
        except ImportError as exc:  # pragma: no cover - pyrvo is a dependency
            raise ImportError("method 'orca' needs the RVO2 library: pip install 'pncag[orca]'") from exc

    def reset(self, context) -> None:
        super().reset(context)
        self.three_d = context.goal.shape[1] == 3
        if self.three_d:
            self._reset_3d(context)
            return
        from pyrvo import RVOSimulator, Vector2

        self._sims = []
        for i in range(len(context)):
            radius = 0.5 * float(context.safety_radius[i])
            vmax = float(context.max_speed[i])
            sim = RVOSimulator(
                float(context.dt), 1e7, 1, self.time_horizon, self.time_horizon, radius, vmax, Vector2(0.0, 0.0)
            )
            sim.add_agent((0.0, 0.0))
            sim.add_agent((0.0, 0.0))
            sim.set_agent_max_speed(1, 1e6)
            self._sims.append(sim)
        self.v_cmd = np.zeros((len(context), 2))

    def _reset_3d(self, context) -> None:
        try:
            from rvo23d import PyRVOSimulator
        except ImportError as exc:  # pragma: no cover - in the orca extra
            raise ImportError("method 'orca' in 3-D needs RVO2-3D: pip install 'pncag[orca]'") from exc
        M = len(context)
        R = np.broadcast_to(np.asarray(context.safety_radius, dtype=float), (M,))
        H = R if context.half_height is None else np.broadcast_to(np.asarray(context.half_height, dtype=float), (M,))
        self.scale = R / H
        k = 1.0 if context.half_height is None else CYLINDER_MARGIN
        self._sims = []
        for i in range(M):
            sim = PyRVOSimulator(float(context.dt), 1e7, 1, self.time_horizon, 0.5 * k * float(R[i]),
                                 float(context.max_speed[i]))
            sim.addAgent((0.0, 0.0, 0.0))
            sim.addAgent((0.0, 0.0, 0.0))
            sim.setAgentMaxSpeed(1, 1e6)
            self._sims.append(sim)
        self.v_cmd = np.zeros((M, 3))

    def _decide_3d(self, t, p, v, p_T, v_T, active) -> Decision:
        v_pref = self.context.preferred_velocity(p, t)
        k = self.scale

        def s(x, i):
            return (float(x[i, 0]), float(x[i, 1]), float(x[i, 2] * k[i]))

        r = p_T - p
        out = self.v_cmd
        for i in np.flatnonzero(active):
            sim = self._sims[i]
            sim.setAgentPosition(0, (0.0, 0.0, 0.0))
            sim.setAgentPosition(1, s(r, i))
            sim.setAgentVelocity(0, s(v, i))
            sim.setAgentVelocity(1, s(v_T, i))
            sim.setAgentPrefVelocity(0, s(v_pref, i))
            sim.setAgentPrefVelocity(1, s(v_T, i))
            sim.doStep()
            new = sim.getAgentVelocity(0)
            out[i] = (new[0], new[1], new[2] / k[i])
        dev = np.sqrt(np.sum((out - v_pref) ** 2, axis=1))
        resolving = active & (dev > 1e-3 * self.context.nominal_speed)
        return Decision(resolving=resolving, velocity=out.copy())

    def decide(self, t, p, v, p_T, v_T, active) -> Decision:
        if self.three_d:
            return self._decide_3d(t, p, v, p_T, v_T, active)
        v_pref = self.context.preferred_velocity(p, t)
        r = p_T - p
        out = self.v_cmd
        for i in np.flatnonzero(active):
            sim = self._sims[i]
            sim.set_agent_position(0, (0.0, 0.0))
            sim.set_agent_position(1, (float(r[i, 0]), float(r[i, 1])))
            sim.set_agent_velocity(0, (float(v[i, 0]), float(v[i, 1])))
            sim.set_agent_velocity(1, (float(v_T[i, 0]), float(v_T[i, 1])))
            sim.set_agent_pref_velocity(0, (float(v_pref[i, 0]), float(v_pref[i, 1])))
            sim.set_agent_pref_velocity(1, (float(v_T[i, 0]), float(v_T[i, 1])))
            sim.do_step()
            new = sim.get_agent_velocity(0)
            out[i, 0] = new.x
            out[i, 1] = new.y
        dev = np.hypot(out[:, 0] - v_pref[:, 0], out[:, 1] - v_pref[:, 1])
        resolving = active & (dev > 1e-3 * self.context.nominal_speed)
        return Decision(resolving=resolving, velocity=out.copy())
