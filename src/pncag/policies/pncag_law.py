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

**Several intruders** (``p_T`` of shape (M, K, D): a run with ``K`` intruders per ownship, or a scene
of aircraft). Every known intruder (present, and within the detection range) has its cone; the pair
transition of Table 1 is evaluated for each. Avoidance starts when any cone holds the relative velocity
(within the gate); :func:`pncag.core.multi.choose_avoidance` picks the target, the most urgent of
those, and its side (in 3-D the generator) clear of the other cones, or the fallback that penetrates them
least (counted in ``multi_fallbacks``). The command is the single law's against the target. The target
is chosen again when it is resolved (conditions 1-3 hold against it), leaves the scene, or the running
plan (the ownship's velocity once on the target's tangent) enters the cone of another known intruder in
conflict. Avoidance ends when the target is resolved and no known intruder's cone holds the relative
velocity within the gate (conditions 1-2 against every other). With a finite look-ahead the target is
also resolved once its closest approach is more than the look-ahead away, outside its circle: the
look-ahead closes an episode as it opens one (without it, two aircraft that both avoid can end up flying
side by side with a small relative velocity, never passing and never leaving avoidance). It does
not wait for condition 3 against an intruder that is not in conflict: that would hold avoidance as long
as any aircraft is ahead, which in traffic is always. With ``union_fallback`` ((R6)), a choice that falls
back flies the velocity nearest the ownship's own outside the union of the known cones
(:meth:`PNCAGPolicy._union_velocity`), held over the step and tracked, until a target is chosen without a
fallback; that episode ends only once the preferred velocity clears every known cone. With one intruder
(``K = 1``) every decision is the single law's, bit for bit.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ..core.errors import InputError
from ..core.gains import DirectOptimalGain, FixedGain, Gain, PaperOptimalGain
from ..core.guidance import Mode
from ..core.guidance3d import (AVOIDANCE_PLANES, CYLINDER_MARGIN, ProtectionVolume, avoidance_direction3,
                               avoidance_normal, cylinder_conflict,
                               from_sphere,
                               norm3, to_sphere, vertical_command, vertical_complete,
                               vertical_conflict, vertical_sense)
from ..core.geometry import avoidance_direction, avoidance_side, norm
from ..core.multi import SIDE_RULES, choose_avoidance, penetration
from ..core.robust import (reachable_sense, released_normal, released_side, robust_command, robust_command3,
                           yielded_side)
from ..core.supervisor import conflict_gate, start_episode, transition
from ..model.validate import check_at_least_zero, check_graze_tolerance, check_positive, check_resolution_margin
from .base import ABSENT_DISTANCE, CommandKind, Decision, Policy, clip_norm, fill_absent
from .velocity_obstacle import velocity_obstacle_choice_multi

__all__ = ["PNCAGPolicy"]

_AVOID = int(Mode.AVOIDANCE)
_NAMES = {FixedGain: "pncag", PaperOptimalGain: "pncag-optimal", DirectOptimalGain: "pncag-direct"}


class PNCAGPolicy(Policy):
    """PNCAG with a fixed, paper-optimal or directly optimal navigation constant, in 2-D or 3-D.

    Parameters
    ----------
    gain : FixedGain, PaperOptimalGain or DirectOptimalGain, or a list of them
        The navigation constant (default ``FixedGain(3)``), for all encounters or one per encounter.
    detection_range : float
        Range [m] within which the intruder is seen; avoidance starts only there (default: any range,
        the paper's).
    look_ahead : float
        Avoidance starts only for a conflict whose straight-line closest approach is at most this many
        seconds ahead (default: any, the paper's).
    margin : float, optional
        In 3-D, ``k`` of the ellipsoid the law steers around (:class:`~pncag.core.guidance3d.ProtectionVolume`):
        default :data:`~pncag.core.guidance3d.CYLINDER_MARGIN` for a cylinder (the context's
        ``half_height``), 1 for a sphere.
    plane : {"any", "horizontal", "vertical"}
        In 3-D, ``"horizontal"`` confines the resolution to the horizontal plane: a conflict of the
        cylinder (:func:`~pncag.core.guidance3d.cylinder_conflict`; of the sphere's radius and half-height
        ``R_P`` without a cylinder) starts it, and the planar law flies the horizontal components around
        the circle of ``R_P``, without a vertical command. ``"vertical"`` confines it to the vertical: the
        same conflict starts it, heading and ground speed are held, and PN in its zero-effort-miss form
        flies the ownship over or under the cylinder of ``R_P`` and ``k H_P``
        (:func:`~pncag.core.guidance3d.vertical_command`, the sense latched at the start, ``k`` the
        margin); it ends once the horizontal closest approach has passed. It takes a fixed or a directly
        optimal N: (33)-(34) are the planar law's.
    side_rule : {"clear", "nearer"}
        Several intruders: the side of the target's tangent (:func:`~pncag.core.multi.choose_avoidance`):
        ``"clear"`` (default) the one clear of the other cones, the nearer where both are; ``"nearer"``
        always the nearer, the single law's, which both aircraft of a pair that run the law pick alike
        (docs/theory.md, "Several intruders": where every aircraft avoids, a side chosen for the other
        cones can make the two aircraft of a pair turn their relative velocity in opposite senses).
    time_constant : float
        ``tau`` [s] of (R1) (:func:`~pncag.core.robust.robust_command`): the heading error's time constant
        is at most ``tau``; ``inf`` (default) is the paper's law. Not in the vertical plane, whose law is PN
        on the zero-effort miss.
    one_sided : bool
        (R2) (:mod:`pncag.core.robust`): command only while the relative velocity is inside the cone;
        default False, the paper's law. Not in the vertical plane.
    side_release : float
        ``rho`` of (R3) (:func:`~pncag.core.robust.released_side`): a running episode takes the other side
        (in 3-D, the other side of its plane) once the relative velocity lies there with a straight-line
        miss of at least ``rho`` times the law's radius; ``inf`` (default) latches the side for the
        episode, the paper's law. Against several intruders it acts on the target's side while the target
        is kept, and only where that side was the target's nearer one when chosen: a far side that the side
        rule took to clear the other cones is kept. Not in the vertical plane, whose sense is latched.
    resolution_margin : float
        The law resolves against the context's volume scaled by this factor in [1, 2]: ``R_P`` and ``H_P``
        times it, in the conflict test, the law, its gain and (R3). 1 (default) is the paper's law, which
        grazes ``R_P``; a larger volume keeps the law's graze off the volume the metrics judge
        (docs/theory-robust.md, "(R4)").
    graze_tolerance : float
        ``epsilon`` of (R5)'s graze against several intruders (:func:`~pncag.core.multi.choose_avoidance`):
        an intruder whose straight-line miss falls short of the law's radius by at most ``epsilon`` times it
        is not the most urgent while another is deeper in conflict. 0 (default): every conflict counts.
    reachable_side : bool
        (R5)'s reachable side against several intruders (:func:`~pncag.core.multi.choose_avoidance`): the
        side rule takes the target's far side only where turning the relative velocity onto it at the
        acceleration limit ends before the target's circle. False (default): every side is reachable.
    union_fallback : bool
        (R6) against several intruders (docs/theory-robust.md, "(R6)"): where the choice is a fallback (no
        side of the target's tangent clears the other known cones), the ownship flies the velocity nearest
        its own outside the union of the known cones and within the speed band
        (:func:`~pncag.policies.velocity_obstacle.velocity_obstacle_choice_multi`, ``v_pref`` the ownship's
        velocity, the law's radius), chosen at each decision and tracked with the aircraft's time constant,
        until a target is chosen again without a fallback or the episode ends; such an episode ends only
        once the preferred velocity (straight at the goal) clears every known cone, as VO's does. False
        (default): the fallback flies the law against its target.
    yield_rate : float
        ``omega_y`` [rad/s] of (R7) against several intruders (:func:`~pncag.core.robust.yielded_side`): an
        episode on its target's far side takes the other side once the target's acceleration, from its
        velocity at the last decision, rotates the relative velocity against the episode's side faster than
        this. ``inf`` (default) is the paper's law. In the plane only (with several intruders in 3-D, the
        horizontal plane).
    reachable_sense : bool
        (R8) in the vertical plane (:func:`~pncag.core.robust.reachable_sense`): the sense latched at the start
        is the one whose climb or descent the aircraft's vertical-speed limit (the context's
        :class:`~pncag.policies.base.AircraftLimits`) lets PN fly, where only one is. False (default): the
        sense that needs the smaller change, whatever the limit. Without a vertical-speed limit both are
        the same.

    Attributes
    ----------
    fallbacks : int
        Episodes of the last run in which (33)-(34) had no root and the
        direct optimum was flown (``PaperOptimalGain`` only).
    """

    commands = CommandKind.ACCELERATION
    dimensions = (2, 3)
    multi = True

    def __init__(self, gain: Gain | list[Gain] | None = None, *, detection_range: float = math.inf,
                 look_ahead: float = math.inf, margin: float | None = None, plane: str = "any",
                 side_rule: str = "clear", time_constant: float = math.inf, one_sided: bool = False,
                 side_release: float = math.inf, resolution_margin: float = 1.0, graze_tolerance: float = 0.0,
                 reachable_side: bool = False, union_fallback: bool = False, yield_rate: float = math.inf,
                 reachable_sense: bool = False):
        gain = FixedGain() if gain is None else gain
        gains = list(gain) if isinstance(gain, (list, tuple)) else [gain]
        for g in gains:
            if type(g) not in _NAMES:
                raise TypeError(
                    f"gain: expected FixedGain, PaperOptimalGain or DirectOptimalGain, found {type(g).__name__}"
                )
        self.gain = gain
        self.name = _NAMES[type(gains[0])] if len({type(g) for g in gains}) == 1 else "pncag-mixed"
        self.detection_range = check_positive("detection_range", detection_range, "a range > 0 m (inf for any)") \
            if not math.isinf(detection_range) else math.inf
        self.look_ahead = check_positive("look_ahead", look_ahead, "a time > 0 s (inf for any)") \
            if not math.isinf(look_ahead) else math.inf
        if margin is not None:
            check_positive("margin", margin, "a margin k > 0")
        self.margin = margin
        if plane not in AVOIDANCE_PLANES:
            raise InputError(f"plane: expected one of {', '.join(AVOIDANCE_PLANES)}, found {plane!r}")
        self.plane = plane
        if side_rule not in SIDE_RULES:
            raise InputError(f"side_rule: expected one of {', '.join(SIDE_RULES)}, found {side_rule!r}")
        self.side_rule = side_rule
        self.time_constant = check_positive("time_constant", time_constant, "a time tau > 0 s (inf for the paper's law)") \
            if not math.isinf(time_constant) else math.inf
        if not isinstance(one_sided, (bool, np.bool_)):
            raise InputError(f"one_sided: expected True or False, found {one_sided!r}")
        self.one_sided = bool(one_sided)
        self.side_release = check_at_least_zero("side_release", side_release,
                                                "a fraction rho >= 0 of the law's radius (inf for the paper's law)")
        self.resolution_margin = check_resolution_margin(resolution_margin)
        self.graze_tolerance = check_graze_tolerance(graze_tolerance)
        if not isinstance(reachable_side, (bool, np.bool_)):
            raise InputError(f"reachable_side: expected True or False, found {reachable_side!r}")
        self.reachable_side = bool(reachable_side)
        if not isinstance(union_fallback, (bool, np.bool_)):
            raise InputError(f"union_fallback: expected True or False, found {union_fallback!r}")
        self.union_fallback = bool(union_fallback)
        self.yield_rate = check_at_least_zero("yield_rate", yield_rate,
                                              "a rate omega_y >= 0 rad/s (inf for the paper's law)")
        if not isinstance(reachable_sense, (bool, np.bool_)):
            raise InputError(f"reachable_sense: expected True or False, found {reachable_sense!r}")
        self.reachable_sense = bool(reachable_sense)

    def __repr__(self) -> str:
        return f"PNCAGPolicy({self.gain!r})"

    def reset(self, context) -> None:
        if self.resolution_margin != 1.0:  # the law's volume, scaled (R4); the metrics judge the context's own
            f = self.resolution_margin
            context = replace(context, safety_radius=f * np.asarray(context.safety_radius, dtype=float),
                              half_height=None if context.half_height is None
                              else f * np.asarray(context.half_height, dtype=float))
        super().reset(context)
        M = len(context)
        self.mode = np.zeros(M, dtype=np.int8)
        self.side = -np.ones(M)
        self._chose_nearer = np.ones(M, dtype=bool)  # whether each episode's side was its target's nearer one
        self.normal = np.tile([0.0, 0.0, -1.0], (M, 1))
        self.N = np.full(M, np.nan)
        self.first_N = np.full(M, np.nan)
        self.xi_0 = np.full(M, np.nan)
        self.episode_fallbacks = np.zeros(M, dtype=int)
        self.target = -np.ones(M, dtype=int)
        self.multi_fallbacks = np.zeros(M, dtype=int)
        self.multi_run = False
        self.union = np.zeros(M, dtype=bool)  # (R6): the rows that fly the union's velocity
        self.union_velocity = np.zeros((M, 3 if context.goal.shape[1] == 3 else 2))
        self.union_steps = np.zeros(M, dtype=int)
        self._last_v_T = None  # (R7): the intruders' velocities at the last decision
        if isinstance(self.gain, (list, tuple)) and len(self.gain) != M:
            raise InputError(f"gain: expected one gain or {M}, one per encounter, found {len(self.gain)}")
        if self.plane == "vertical":
            gains = list(self.gain) if isinstance(self.gain, (list, tuple)) else [self.gain] * M
            if any(isinstance(g, PaperOptimalGain) for g in gains):
                raise InputError("gain: expected FixedGain or DirectOptimalGain with plane='vertical' "
                                 "((33)-(34) are the planar law's), found PaperOptimalGain")
            self.N_fixed = np.array([g.nav_constant for g in gains], dtype=float)
        H = context.half_height
        R = context.safety_radius
        if H is None:
            self.volume = ProtectionVolume.sphere(R)
        else:
            self.volume = ProtectionVolume(R, H, CYLINDER_MARGIN if self.margin is None else self.margin)

    def _vertical_height(self):
        """The half-height the vertical law aims at: ``k H_P`` (``k`` the margin; ``H_P = R_P`` for a sphere)."""
        return np.asarray(self.volume.margin, dtype=float) * np.asarray(self.volume.half_height, dtype=float)

    def _decide_vertical(self, r, v_rel, v_z, active):
        R_P = self.context.safety_radius
        H = self._vertical_height()
        seen = conflict_gate(r, v_rel, self.detection_range, self.look_ahead)
        enter = vertical_conflict(r, v_rel, R_P, H) & seen
        leave = vertical_complete(r, v_rel, R_P)
        new_mode = np.where(active, np.where(self.mode == _AVOID, ~leave, enter), self.mode == _AVOID)
        new_mode = new_mode.astype(np.int8)
        entering = (new_mode == _AVOID) & (self.mode != _AVOID)
        if entering.any():
            idx = np.flatnonzero(entering)
            Hb = np.broadcast_to(H, entering.shape)[idx]
            Rb = np.broadcast_to(R_P, entering.shape)[idx]
            t_floor = self.context.dt * self.N_fixed[idx]
            v_max = self.context.limits.vertical_speed_limit
            if self.reachable_sense and math.isfinite(v_max):  # (R8)
                self.side[idx] = reachable_sense(r[idx], v_rel[idx], Rb, Hb, v_z[idx], v_max, self.N_fixed[idx],
                                                 t_floor)
            else:
                self.side[idx] = vertical_sense(r[idx], v_rel[idx], Rb, Hb, t_floor)
            self.N[idx] = self.N_fixed[idx]
            fresh = np.isnan(self.first_N[idx])
            self.first_N[idx[fresh]] = self.N_fixed[idx[fresh]]
        self.mode = new_mode
        return Decision(resolving=new_mode == _AVOID)

    def _released_normal(self, rs, ws) -> np.ndarray:
        """The episodes' plane normals after (R3), on ``rs``, ``ws`` in the sphere's frame (the latched ones
        where ``side_release`` is inf)."""
        if self.side_release == math.inf:
            return self.normal
        return released_normal(rs, ws, self.normal, self.side_release * self.volume.sphere_radius)

    def _planar(self, x: np.ndarray) -> bool:
        return x.shape[-1] == 2 or self.plane == "horizontal"

    def _start(self, idx, r, v_rel, v_T, side=None):
        """Start (or restart on a new target) the episodes of rows ``idx`` on the given geometry (idx, D)."""
        gains = [self.gain[i] for i in idx] if isinstance(self.gain, (list, tuple)) else self.gain
        R_idx = np.broadcast_to(self.context.safety_radius, (len(self.mode),))[idx]
        volume = None
        if r.shape[-1] == 3:
            M = len(self.mode)
            volume = ProtectionVolume(R_idx, np.broadcast_to(self.volume.half_height, (M,))[idx],
                                      np.broadcast_to(self.volume.margin, (M,))[idx])
        ep = start_episode(r, v_rel, v_T, R_idx, gains, volume, side=side)
        self.side[idx] = ep.side
        # the side rule's choice against several intruders: in the plane a tangent, in 3-D +1 for the
        # nearer plane (pncag.core.multi.choose_avoidance); the single law's is always the nearer
        if side is None:
            self._chose_nearer[idx] = True
        elif r.shape[-1] == 2:
            self._chose_nearer[idx] = np.asarray(side) == avoidance_side(r, v_rel)
        else:
            self._chose_nearer[idx] = np.asarray(side) > 0
        if ep.normal is not None:
            self.normal[idx] = ep.normal
        self.N[idx] = ep.nav_constant
        self.episode_fallbacks[idx] += ep.fallback
        fresh = np.isnan(self.first_N[idx])
        self.first_N[idx[fresh]] = ep.nav_constant[fresh]
        self.xi_0[idx[fresh]] = ep.xi_0[fresh]

    def _decide_multi(self, p, v, p_T, v_T, active) -> Decision:
        M, K, D = p_T.shape
        if D == 3 and self.plane == "vertical":
            raise InputError("plane: expected 'any' or 'horizontal' with several intruders (the vertical law "
                             "resolves one), found 'vertical'")
        self.multi_run = True
        p_T, v_T, present = fill_absent(p, v, p_T, v_T)
        r = p_T - p[:, None]
        v_rel = v[:, None] - v_T
        R_P = np.broadcast_to(self.context.safety_radius, (M,))
        flat = lambda x: x.reshape(M * K, *x.shape[2:])  # noqa: E731
        Rf = np.repeat(R_P, K)
        gate = dict(detection_range=self.detection_range, look_ahead=self.look_ahead)
        planar = self._planar(r)
        if D == 3 and planar:
            H = np.repeat(np.broadcast_to(self.volume.half_height, (M,)), K)
            may = cylinder_conflict(flat(r), flat(v_rel), Rf, H)
            rp, wp, vTp, vp = r[..., :2], v_rel[..., :2], v_T[..., :2], v[:, :2]
            volume = None
        else:
            may = True
            rp, wp, vTp, vp = r, v_rel, v_T, v
            volume = None if D == 2 else ProtectionVolume(
                Rf, np.repeat(np.broadcast_to(self.volume.half_height, (M,)), K),
                np.repeat(np.broadcast_to(self.volume.margin, (M,)), K))
        nav = np.zeros(M * K, dtype=np.int8)
        _, enter, _ = transition(nav, flat(rp), flat(wp), Rf, True, volume=volume, may_enter=may, **gate)
        _, _, leave = transition(nav + _AVOID, flat(rp), flat(wp), Rf, True, volume=volume, **gate)
        enter = enter.reshape(M, K) & present
        leave = leave.reshape(M, K) | ~present
        # the choice, in the sphere's frame in 3-D (any plane)
        if D == 3 and not planar:
            vol = self.volume
            pairs = ProtectionVolume(*(np.asarray(f, dtype=float).reshape(-1, 1) if np.ndim(f) else f for f in vol))
            cr, cvT, cv = to_sphere(rp, pairs), to_sphere(vTp, pairs), to_sphere(vp, vol)
            cR = np.broadcast_to(np.asarray(pairs.sphere_radius, dtype=float), (M, K))
        else:
            cr, cv, cvT, cR = rp, vp, vTp, np.broadcast_to(R_P[:, None], (M, K))
        cw = cv[:, None] - cvT
        known = present & conflict_gate(cr, cw, r_real=rp, radius=cR, **gate)  # the range the transition gates on
        if D == 3 and planar:  # in the horizontal plane, only the intruders whose cylinder is in conflict
            known &= np.asarray(may).reshape(M, K)
        rows = np.arange(M)
        j = np.maximum(self.target, 0)
        avoiding = (self.mode == _AVOID) & active
        resolved = leave[rows, j]
        if math.isfinite(self.look_ahead):  # the look-ahead closes an episode as it opens one
            wj = cw[rows, j]
            w2 = np.sum(wj * wj, axis=1)
            far_off = np.sum(cr[rows, j] * wj, axis=1) > self.look_ahead * w2
            resolved = resolved | (far_off & (norm(cr[rows, j]) >= cR[rows, j]))
        # the running plan: the ownship's velocity once on the target's tangent; it must clear every other
        # cone that holds the relative velocity now, or the target is chosen again
        if D == 2 or planar:
            u = avoidance_direction(cr[rows, j], cR[rows, j], self.side)
        else:
            u = avoidance_direction3(cr[rows, j], cR[rows, j], self.normal)
        plan = cvT[rows, j] + norm(cw[rows, j])[:, None] * u
        others = enter & (np.arange(K)[None, :] != j[:, None])
        blocked = (np.where(others, penetration(cr, plan[:, None] - cvT, cR), 0.0) > 0.0).any(axis=1)
        lost = avoiding & (resolved | blocked)
        exit_ = avoiding & resolved & ~enter.any(axis=1)
        if self.union.any():  # (R6) ends only once the preferred velocity clears every known cone
            pref = self.context.preferred_velocity(p)
            pref = pref[:, :2] if planar else (pref if D == 2 else to_sphere(pref, self.volume))
            held = (known & (penetration(cr, pref[:, None] - cvT, cR) > 0.0)).any(axis=1)
            exit_ &= ~(self.union & held)
        choose = active & enter.any(axis=1) & ((self.mode != _AVOID) | (lost & ~exit_))
        if choose.any():
            idx = np.flatnonzero(choose)
            a_lim = np.broadcast_to(self.context.accel_limit, (M,))[idx] if self.reachable_side else None
            c = choose_avoidance(cr[idx], cv[idx], cvT[idx], cR[idx], known[idx], rule=self.side_rule,
                                 graze=self.graze_tolerance, accel_limit=a_lim)
            jj = np.where(c.index >= 0, c.index, np.argmax(enter[idx], axis=1))
            same = avoiding[idx] & ~resolved[idx] & (jj == self.target[idx])  # the same target: its side is kept
            choose[idx[same]] = False
            idx, jj, side, fb = idx[~same], jj[~same], c.side[~same], c.fallback[~same]
            if len(idx):
                self.multi_fallbacks[idx] += fb
                self.union[idx] = fb & self.union_fallback
                self.target[idx] = jj
                self._start(idx, rp[idx, jj], wp[idx, jj], vTp[idx, jj], side=side)
        keep = avoiding & ~exit_ & ~choose
        if keep.any():
            jk = np.maximum(self.target, 0)
            # (R3) releases only a side that was the nearer one when its target was chosen: a far side
            # that the side rule took to clear the other cones is kept
            releasable = keep & self._chose_nearer
            if D == 3 and not planar:
                rs, ws = to_sphere(r[rows, jk], self.volume), to_sphere(v_rel[rows, jk], self.volume)
                latched = np.where(releasable[:, None], self._released_normal(rs, ws), self.normal)
                n = avoidance_normal(rs, ws, latched)
                self.normal = np.where(keep[:, None], n, self.normal)
            elif self.side_release < math.inf:
                side = released_side(rp[rows, jk], wp[rows, jk], self.side, self.side_release * R_P)
                self.side = np.where(releasable, side, self.side)
            if (D == 2 or planar) and self.yield_rate < math.inf and self._last_v_T is not None:
                # (R7): a far side yields to the target's own turn
                a_T = (vTp[rows, jk] - self._last_v_T[rows, jk]) / self.context.dt
                side, nearer = yielded_side(wp[rows, jk], a_T, self.side, self._chose_nearer, self.yield_rate)
                self.side = np.where(keep, side, self.side)
                self._chose_nearer = np.where(keep, nearer, self._chose_nearer)
        if self.yield_rate < math.inf:  # (R7)'s only reader
            self._last_v_T = vTp.copy()
        new_mode = np.where(active, np.where(choose | keep, _AVOID, 0), self.mode).astype(np.int8)
        self.target = np.where(new_mode == _AVOID, self.target, -1)
        self.mode = new_mode
        self.union &= new_mode == _AVOID
        if self.union.any():
            self._union_velocity(p, v, p_T, v_T, known, planar)
        return Decision(resolving=new_mode == _AVOID)

    def _union_velocity(self, p, v, p_T, v_T, known, planar) -> None:
        """(R6): for the rows of ``union``, the velocity nearest the ownship's own outside the union of the known
        intruders' cones of the law's radius, within the speed band (in 3-D outside the plane: around VO's
        ellipsoid of the cylinder), held over the step."""
        u = np.flatnonzero(self.union)
        ctx = self.context
        M = len(self.mode)
        D = p.shape[1]
        d = 2 if planar else D
        pT = np.where(known[u][..., None], p_T[u, :, :d], np.nan)
        band = [np.broadcast_to(np.asarray(x, dtype=float), (M,))[u] for x in (ctx.safety_radius, ctx.min_speed,
                                                                              ctx.max_speed)]
        H = None if (planar or ctx.half_height is None) else np.broadcast_to(ctx.half_height, (M,))[u]
        vel, _ = velocity_obstacle_choice_multi(p[u, :d], pT, v_T[u, :, :d], v[u, :d], *band, half_height=H)
        self.union_velocity[u] = 0.0
        self.union_velocity[u, :d] = vel
        if d < D:  # in the horizontal plane the vertical is held
            self.union_velocity[u, d:] = v[u, d:]
        self.union_steps[u] += 1

    def decide(self, t, p, v, p_T, v_T, active) -> Decision:
        if p_T.ndim == 3:
            return self._decide_multi(p, v, p_T, v_T, active)
        r = p_T - p
        v_rel = v - v_T
        R_P = self.context.safety_radius
        gate = dict(detection_range=self.detection_range, look_ahead=self.look_ahead)
        if r.shape[1] == 3 and self.plane == "vertical":
            return self._decide_vertical(r, v_rel, v[:, 2], active)
        if r.shape[1] == 3 and self.plane == "horizontal":
            # a conflict of the cylinder starts it; the planar law resolves it in the horizontal plane
            conflict = cylinder_conflict(r, v_rel, R_P, self.volume.half_height)
            new_mode, entering, _ = transition(self.mode, r[:, :2], v_rel[:, :2], R_P, active, may_enter=conflict,
                                               **gate)
            r, v_rel, v_T = r[:, :2], v_rel[:, :2], v_T[:, :2]
        else:
            new_mode, entering, _ = transition(self.mode, r, v_rel, R_P, active, volume=self.volume, **gate)
        going = (self.mode == _AVOID) & (new_mode == _AVOID)
        if r.shape[1] == 3 and going.any():
            # the plane of a running episode follows the geometry: its normal is r x v_rel now, on the side
            # of the last step's normal (pncag.core.guidance3d.avoidance_normal), or on the other side
            # where (R3) releases it
            rs, ws = to_sphere(r, self.volume), to_sphere(v_rel, self.volume)
            n = avoidance_normal(rs, ws, self._released_normal(rs, ws))
            self.normal = np.where(going[:, None], n, self.normal)
        elif going.any() and self.side_release < math.inf:  # (R3) in the plane
            side = released_side(r, v_rel, self.side, self.side_release * np.asarray(R_P, dtype=float))
            self.side = np.where(going, side, self.side)
        if entering.any():
            idx = np.flatnonzero(entering)
            self._start(idx, r[idx], v_rel[idx], v_T[idx])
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
        N = np.where(avoid, self.N, 2.0)
        ctx = self.context
        if p_T.ndim == 3:  # against the target; an absent one (it left the scene this step): no command
            j = np.maximum(self.target, 0)
            rows = np.arange(len(p))
            p_T, v_T = p_T[rows, j], v_T[rows, j]
            gone = ~np.all(np.isfinite(p_T), axis=1)
            avoid = avoid & ~gone
            p_T = np.where(gone[:, None], p + ABSENT_DISTANCE, p_T)
            v_T = np.where(gone[:, None], v, v_T)
            a, rate = self.command(p, v, p_T, v_T, a_nav)
            a, rate = np.where(avoid[:, None], a, 0.0), np.where(avoid, rate, 0.0)
            if self.union.any():  # (R6): the union's velocity, tracked; the law's line-of-sight rate is not flown
                tau = self.context.limits.tracking_time_constant
                u = self.union & (self.mode == _AVOID)
                a = np.where(u[:, None], (self.union_velocity - v) / tau, a)
                rate = np.where(u, 0.0, rate)
            return a, rate
        r, v_rel = p_T - p, v - v_T
        if r.shape[1] == 3 and self.plane == "vertical":
            cmd = vertical_command(r, v_rel, ctx.safety_radius, self._vertical_height(), N, self.side, ctx.dt,
                                   ctx.accel_limit)
            a = np.zeros_like(r)
            a[:, 2] = cmd.accel_z
            w = norm3(v_rel)
            # the rate of the aim point's line of sight, as |a| = N |v_rel| theta_dot
            rate = np.abs(cmd.accel_z) / (N * np.where(w > 0.0, w, 1.0))
            return a, np.where(avoid, rate, 0.0)
        if self._planar(r):
            cmd = robust_command(r[:, :2], v_rel[:, :2], ctx.safety_radius, N, self.side, ctx.dt, ctx.accel_limit,
                                 self.time_constant, self.one_sided)
            a = cmd.accel_vec
            if r.shape[1] == 3:
                a = np.concatenate([a, np.zeros((len(a), 1))], axis=1)
            return a, np.where(avoid, np.abs(cmd.theta_dot), 0.0)
        vol = self.volume
        sphere = np.all(np.asarray(vol.half_height) == np.asarray(vol.radius))
        # in the sphere's frame; an ellipsoid maps the command back, and |a| is saturated there
        cmd = robust_command3(to_sphere(r, vol), to_sphere(v_rel, vol), vol.sphere_radius, N, self.normal, ctx.dt,
                              ctx.accel_limit if sphere else None, self.time_constant, self.one_sided)
        a = cmd.accel_vec if sphere else clip_norm(from_sphere(cmd.accel_vec, vol), ctx.accel_limit)
        return a, np.where(avoid, np.abs(cmd.theta_dot), 0.0)

    def summary(self) -> dict[str, np.ndarray]:
        out = {"nav_constant": self.first_N, "xi_0": self.xi_0, "gain_fallbacks": self.episode_fallbacks}
        if self.multi_run:
            out["multi_fallbacks"] = self.multi_fallbacks
        return out
