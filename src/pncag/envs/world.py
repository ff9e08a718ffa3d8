"""The environments' world: ``M`` ownships flying held commands among their intruders, step by step.

It is the closed loop of :func:`pncag.sim.loop.simulate` with ``SimulationConfig(command_hold=True)``, cut at
the decision: the command of a step is given from outside (the agent's action, in m/s^2), held over the
four RK4 stages, and flown as the loop flies every method's command at each stage (saturated at the
acceleration limit, the along-track part removed at the edges of the speed band, the vertical limits in
3-D). The intruders move as their :class:`~pncag.model.IntruderModel` says, with its RK4 stages; the
observation sees them through ``perceived`` (a tracker's estimates) where given.

One step returns, per encounter, what the reward and the ends of an episode need: the distance to the goal
gained, the arrival on the cubic Hermite path of the step (as the loop's), a near mid-air collision or a
loss of separation during the step (2-D: the minimum range on the step's path; 3-D: the cylinders at the
step's horizontal closest point and at its end, as the loop scores them), DO-365 well clear at the step's
end, and ``integral |a| dt`` with the RK4 weights.
"""

from __future__ import annotations

import numpy as np

from ..core.geometry import norm, segment_min_distance
from ..metrics import NMAC_DISTANCE, NMAC_HEIGHT, cylinder_entered, loss_of_separation, well_clear_violation
from ..model.intruders import IntruderModel
from ..policies.base import AircraftLimits, clip_norm, vertical_limits
from ..policies.observation import observe
from ..sim.loop import speed_envelope, step_closest_approach

__all__ = ["World", "held_rk4"]


def _expand(x: np.ndarray) -> np.ndarray:
    return x if x.ndim == 3 else x[:, None, :]


def held_rk4(p: np.ndarray, v: np.ndarray, a_cmd: np.ndarray, h: float, limit):
    """RK4 on ``dp/dt = v``, ``dv/dt = limit(v, a_cmd)`` over ``h``, the command held (the loop's
    arithmetic, :func:`pncag.sim.loop.simulate`): ``(p1, v1, integral |a| dt)``."""
    a1 = limit(v, a_cmd)  # the stages' positions are not needed: the held command does not depend on them
    v2 = v + 0.5 * h * a1
    a2 = limit(v2, a_cmd)
    v3 = v + 0.5 * h * a2
    a3 = limit(v3, a_cmd)
    v4 = v + h * a3
    a4 = limit(v4, a_cmd)
    w = h / 6.0
    p1 = p + w * (v + 2.0 * v2 + 2.0 * v3 + v4)
    v1 = v + w * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
    return p1, v1, w * (norm(a1) + 2.0 * norm(a2) + 2.0 * norm(a3) + norm(a4))


class World:
    """``M`` encounters from their initial states (see the module docs).

    Parameters
    ----------
    p, v, goal : (M, D) ownship position [m], velocity [m/s] (speed > 0) and goal [m].
    intruders : IntruderModel of ``M`` encounters (one or ``K`` intruders each).
    perceived : IntruderModel or None
        What the observation sees (default: ``intruders``).
    limits : AircraftLimits
    safety_radius, half_height : the protection volume (``half_height`` None: 2-D, or a sphere).
    goal_tolerance : float [m]
    slots, order : the observation's intruder slots and their order.
    """

    def __init__(self, p, v, goal, intruders: IntruderModel, perceived: IntruderModel | None, limits: AircraftLimits,
                 safety_radius: float, half_height: float | None, goal_tolerance: float, slots: int,
                 order: str = "identity") -> None:
        self.p, self.v, self.goal = (np.array(x, dtype=float) for x in (p, v, goal))
        self.intruders, self.perceived = intruders, perceived
        self.limits = limits
        self.R_P, self.H_P = float(safety_radius), half_height
        self.goal_tolerance = float(goal_tolerance)
        self.slots, self.order = slots, order
        speed0 = norm(self.v)
        self.speed0 = speed0
        self.v_lo, self.v_hi = limits.min_speed_ratio * speed0, limits.max_speed_ratio * speed0
        self.envelope = limits.min_speed_ratio > 0.0 or np.isfinite(limits.max_speed_ratio)
        self.a_max = float(limits.accel_limit)
        self.t = 0.0
        self.pT_raw, self.vT_raw = intruders.state(0.0)
        self.pS_raw, self.vS_raw = (self.pT_raw, self.vT_raw) if perceived is None else perceived.state(0.0)
        M = len(self.p)
        self.arrival = np.full(M, np.nan)
        self.min_sep = np.full((M, _expand(self.pT_raw).shape[1]), np.inf)

    @property
    def intruder_state(self) -> tuple[np.ndarray, np.ndarray]:
        """The intruders' true positions and velocities now, (M, K, D)."""
        return _expand(self.pT_raw), _expand(self.vT_raw)

    def observation(self) -> np.ndarray:
        """The observations (M, n) now (:func:`pncag.policies.observation.observe`)."""
        return observe(self.p, self.v, self.goal, _expand(self.pS_raw), _expand(self.vS_raw), self.slots, self.order)

    def limit(self, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        """The command ``a`` as the aircraft flies it at velocity ``v``."""
        a = clip_norm(a, self.a_max)
        a = speed_envelope(v, a, self.v_lo, self.v_hi) if self.envelope else a
        return vertical_limits(v, a, self.limits)

    def step(self, a_cmd: np.ndarray, h: float) -> dict:
        """Fly the commands ``a_cmd`` (M, D) [m/s^2] for ``h`` seconds; the step's outcomes (module docs)."""
        p, v, t = self.p, self.v, self.t
        pT, vT = _expand(self.pT_raw), _expand(self.vT_raw)
        _, end = self.intruders.step(self.pT_raw, self.vT_raw, t, h)
        if self.perceived is not None:
            _, (self.pS_raw, self.vS_raw) = self.perceived.step(self.pS_raw, self.vS_raw, t, h)
        p1, v1, effort = held_rk4(p, v, a_cmd, h, self.limit)
        self.pT_raw, self.vT_raw = end
        if self.perceived is None:
            self.pS_raw, self.vS_raw = end
        pT1, vT1 = _expand(end[0]), _expand(end[1])
        on = np.isfinite(pT[..., 0]) & np.isfinite(pT1[..., 0])
        fresh = np.isnan(self.arrival)
        active = np.ones(len(p), dtype=bool)
        before = self.min_sep.copy()
        step_min = np.full_like(self.min_sep, np.inf)
        step_min, _, self.arrival = step_closest_approach(
            active, t, h, (p, v, pT, vT), (p1, v1, pT1, vT1), self.goal, self.goal_tolerance, step_min,
            np.zeros_like(step_min), self.arrival, present=on)
        self.min_sep = np.minimum(before, step_min)
        if p.shape[1] == 2:
            nmac = np.any(step_min < NMAC_DISTANCE, axis=1)
            los = np.any(loss_of_separation(step_min, self.R_P), axis=1)
        else:
            r0, r1 = pT - p[:, None], pT1 - p1[:, None]
            m0, m1 = h * (vT - v[:, None]), h * (vT1 - v1[:, None])
            d_h, frac = segment_min_distance(r0[..., :2], m0[..., :2] / h, r1[..., :2], m1[..., :2] / h, h)
            s = frac[..., None]
            c2 = 3.0 * (r1[..., 2:] - r0[..., 2:]) - 2.0 * m0[..., 2:] - m1[..., 2:]
            c3 = 2.0 * (r0[..., 2:] - r1[..., 2:]) + m0[..., 2:] + m1[..., 2:]
            dz = (r0[..., 2:] + s * (m0[..., 2:] + s * (c2 + s * c3)))[..., 0]
            H = self.R_P if self.H_P is None else self.H_P
            nmac = np.zeros(len(p), dtype=bool)
            los = np.zeros(len(p), dtype=bool)
            for hor, ver in ((d_h, dz), (norm(r1[..., :2]), r1[..., 2])):
                nmac |= np.any(on & cylinder_entered(hor, ver, NMAC_DISTANCE, NMAC_HEIGHT), axis=1)
                if self.H_P is not None:
                    los |= np.any(on & cylinder_entered(hor, ver, self.R_P, H), axis=1)
            if self.H_P is None:
                los = np.any(loss_of_separation(step_min, self.R_P), axis=1)
        r_end = pT1 - p1[:, None]
        present_end = np.all(np.isfinite(r_end), axis=2)
        wc = np.any(present_end & well_clear_violation(np.where(present_end[..., None], r_end, 1e12),
                                                       v1[:, None] - np.where(present_end[..., None], vT1, 0.0)),
                    axis=1)
        gained = norm(self.goal - p) - norm(self.goal - p1)
        self.p, self.v, self.t = p1, v1, t + h
        return dict(arrived=fresh & ~np.isnan(self.arrival), nmac=nmac, los=los, well_clear=wc, effort=effort,
                    gained=gained)
