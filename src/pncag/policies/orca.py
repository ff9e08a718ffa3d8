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
from .base import CommandKind, Decision, Policy, fill_absent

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
    multi = True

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
        self._sims = None  # built at the first decision, when the number of intruders is known
        self.v_cmd = np.zeros((len(context), context.goal.shape[1]))

    def _build(self, K: int) -> None:
        """One RVO2 simulator per ownship: agent 0 the ownship, agents 1..K its intruders."""
        context = self.context
        M = len(context)
        self._sims = []
        if self.three_d:
            try:
                from rvo23d import PyRVOSimulator
            except ImportError as exc:  # pragma: no cover - in the orca extra
                raise ImportError("method 'orca' in 3-D needs RVO2-3D: pip install 'pncag[orca]'") from exc
            R = np.broadcast_to(np.asarray(context.safety_radius, dtype=float), (M,))
            H = R if context.half_height is None else np.broadcast_to(np.asarray(context.half_height, dtype=float), (M,))
            self.scale = R / H
            k = 1.0 if context.half_height is None else CYLINDER_MARGIN
            for i in range(M):
                sim = PyRVOSimulator(float(context.dt), 1e7, K, self.time_horizon, 0.5 * k * float(R[i]),
                                     float(context.max_speed[i]))
                for a in range(K + 1):
                    sim.addAgent((0.0, 0.0, 0.0))
                for a in range(1, K + 1):
                    sim.setAgentMaxSpeed(a, 1e6)
                self._sims.append(sim)
            return
        from pyrvo import RVOSimulator, Vector2

        for i in range(M):
            radius = 0.5 * float(context.safety_radius[i])
            vmax = float(context.max_speed[i])
            sim = RVOSimulator(float(context.dt), 1e7, K, self.time_horizon, self.time_horizon, radius, vmax,
                               Vector2(0.0, 0.0))
            for a in range(K + 1):
                sim.add_agent((0.0, 0.0))
            for a in range(1, K + 1):
                sim.set_agent_max_speed(a, 1e6)
            self._sims.append(sim)

    def decide(self, t, p, v, p_T, v_T, active) -> Decision:
        """Each ownship's simulator is set to the scene relative to it (intruders at their velocities, which
        are also their preferred ones) and stepped once; its new velocity is the command. Absent intruders
        are put far away."""
        if p_T.ndim == 2:
            p_T, v_T = p_T[:, None], v_T[:, None]
        p_T, v_T, _ = fill_absent(p, v, p_T, v_T)
        K = p_T.shape[1]
        if self._sims is None:
            self._build(K)
        v_pref = self.context.preferred_velocity(p, t)
        r = p_T - p[:, None]
        out = self.v_cmd
        if self.three_d:
            k = self.scale

            def s(x, i):
                return (float(x[0]), float(x[1]), float(x[2] * k[i]))

            for i in np.flatnonzero(active):
                sim = self._sims[i]
                sim.setAgentPosition(0, (0.0, 0.0, 0.0))
                sim.setAgentVelocity(0, s(v[i], i))
                sim.setAgentPrefVelocity(0, s(v_pref[i], i))
                for a in range(K):
                    sim.setAgentPosition(a + 1, s(r[i, a], i))
                    sim.setAgentVelocity(a + 1, s(v_T[i, a], i))
                    sim.setAgentPrefVelocity(a + 1, s(v_T[i, a], i))
                sim.doStep()
                new = sim.getAgentVelocity(0)
                out[i] = (new[0], new[1], new[2] / k[i])
            dev = np.sqrt(np.sum((out - v_pref) ** 2, axis=1))
        else:
            for i in np.flatnonzero(active):
                sim = self._sims[i]
                sim.set_agent_position(0, (0.0, 0.0))
                sim.set_agent_velocity(0, (float(v[i, 0]), float(v[i, 1])))
                sim.set_agent_pref_velocity(0, (float(v_pref[i, 0]), float(v_pref[i, 1])))
                for a in range(K):
                    sim.set_agent_position(a + 1, (float(r[i, a, 0]), float(r[i, a, 1])))
                    sim.set_agent_velocity(a + 1, (float(v_T[i, a, 0]), float(v_T[i, a, 1])))
                    sim.set_agent_pref_velocity(a + 1, (float(v_T[i, a, 0]), float(v_T[i, a, 1])))
                sim.do_step()
                new = sim.get_agent_velocity(0)
                out[i, 0] = new.x
                out[i, 1] = new.y
            dev = np.hypot(out[:, 0] - v_pref[:, 0], out[:, 1] - v_pref[:, 1])
        resolving = active & (dev > 1e-3 * self.context.nominal_speed)
        return Decision(resolving=resolving, velocity=out.copy())
