"""NASA DAIDALUS's guidance flown in the closed loop: the ``daidalus`` method.

Each ownship has a DAIDALUS object (:class:`pncag.daidalus.Daidalus`; DO-365B without sensor
uncertainty mitigation by default, or any ``.conf`` file). Every ``period`` seconds (1 s: DAIDALUS's rate in
the field) the policy gives it the ownship and every intruder it perceives (all the traffic, in a scene of
several) and reads the alert levels. From an alert at the corrective level or above it resolves:

* the *target* is DAIDALUS's own resolution (``horizontalDirectionResolution``) on the side nearer the
  current track: the edge of the nearest conflict-free band of directions, or of the recovery band when
  none is conflict-free; at the current ground speed;
* in 3-D, where the plane allows, DAIDALUS's vertical-speed resolution (``verticalSpeedResolution``) on the
  nearer side is the other candidate, and the policy flies the one reached sooner under DAIDALUS's own
  kinematics (the turn at ``turn_rate``, the change of vertical speed at ``vertical_accel`` of its
  configuration). DAIDALUS leaves that choice to the pilot; this rule is the policy's, not DAIDALUS's;
* the aircraft turns toward the target at DAIDALUS's turn rate (capped by the aircraft's acceleration
  limit, ``a / V``) and changes its vertical speed at DAIDALUS's vertical acceleration, so it flies the
  manoeuvres the bands were computed for; the loop's tracker holds the aircraft's limits.

Below the corrective level it returns: toward the way home (the preferred velocity's direction, or in a
vertical resolution its vertical speed) on the conflict-free direction nearest it, and to its route (the
navigation law, or the reference trajectory in a campaign) once the way home itself lies in a
conflict-free band: DAIDALUS's bands say the return is clear. (Leaving at the first update below the
alert would turn straight back into the conflict, and a method that waited for the way home to clear
before turning could follow an intruder on a parallel course indefinitely.) The bands are computed only
while resolving; below the alert the policy reads the alert levels alone.

**Pilot model.** ``pilot="automation"`` (the default) flies each new target at once. ``pilot="do365"``
delays it as the pilot model of DO-365's simulations: 5 s from the alert to the first manoeuvre, 3 s to
each later change (a new target, or the return), through a queue of the updates. ``PilotModel(first,
later)`` sets other delays.

**Volume.** DAIDALUS protects its configuration's well clear (DO-365: DMOD 4,000 ft, ZTHR 450 ft and the
modified tau of 35 s), which is larger than a protection cylinder of ``R_P`` = 1,000 m. ``volume=(R, H)``
gives it a cylinder instead (:meth:`~pncag.daidalus.Daidalus.set_volume`); the
``daidalus-cylinder`` method flies the command's ``R_P`` by ``H_P``, the volume every other method protects
in ``pncag compare``.

Departures from DAIDALUS: the aircraft's own turn performance caps DAIDALUS's configured turn rate; in 2-D
scenes the aircraft fly level at :data:`ALTITUDE_2D` (DAIDALUS is 3-D; its altitude bands start at 100 ft).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.errors import InputError
from .base import CommandKind, Decision, Policy

__all__ = ["ALTITUDE_2D", "DaidalusPolicy", "PilotModel"]

#: In 2-D scenes the aircraft fly level at this altitude [m]
ALTITUDE_2D = 3000.0
_TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class PilotModel:
    """Delays [s] from an update of the guidance to its flight: ``first`` for the first manoeuvre after a
    corrective alert, ``later`` for each later change (a new target, or the return to the route)."""

    first: float = 0.0
    later: float = 0.0

    def __post_init__(self) -> None:
        for name in ("first", "later"):
            x = getattr(self, name)
            if not (isinstance(x, (int, float)) and math.isfinite(x) and x >= 0):
                raise InputError(f"pilot.{name}: expected a delay >= 0 s, found {x!r}")

    @classmethod
    def named(cls, name) -> "PilotModel":
        """``automation`` (no delay) or ``do365`` (5 s to the first manoeuvre, 3 s to later changes)."""
        if isinstance(name, PilotModel):
            return name
        models = {"automation": cls(0.0, 0.0), "do365": cls(5.0, 3.0)}
        if name not in models:
            raise InputError(f"pilot: expected one of {', '.join(models)}, found {name!r}")
        return models[name]


def _wrap(a: float) -> float:
    return (a + math.pi) % _TWO_PI - math.pi


def _nearest_free(java, stem: str, x: float, circular: bool):
    """None where ``x`` lies in a conflict-free (NONE) band of DAIDALUS's ``stem`` bands, else the nearest
    point of one (nan where there is none): the return's target."""
    best, gap = math.nan, math.inf
    for k in range(int(getattr(java, f"{stem}BandsLength")())):
        if str(getattr(java, f"{stem}RegionAt")(k).toString()) != "NONE":
            continue
        iv = getattr(java, f"{stem}IntervalAt")(k)
        low, high = float(iv.low), float(iv.up)
        if low <= x <= high:
            return None
        for edge in (low, high):
            d = abs(_wrap(edge - x)) if circular else abs(edge - x)
            if d < gap:
                best, gap = edge, d
    return best


class DaidalusPolicy(Policy):
    """DAIDALUS's bands as a resolution (see the module docs).

    Parameters
    ----------
    configuration : str or Path, optional
        A DAIDALUS ``.conf`` file; default DO-365B without SUM.
    period : float
        Seconds between DAIDALUS's updates (1).
    pilot : str or PilotModel
        ``automation`` (default) or ``do365``.
    plane : str
        ``any`` (turns, or in 3-D vertical-speed changes), ``horizontal`` (turns only) or ``vertical`` (in
        3-D, vertical-speed changes only; in 2-D a plane with no vertical is the horizontal one).
    volume : (float, float), optional
        ``(radius, half_height)`` [m]: protect this cylinder in place of the configuration's well clear
        (:meth:`pncag.daidalus.Daidalus.set_volume`), as ``daidalus-cylinder`` does with the
        command's protection volume; default the configuration's (DO-365's DMOD, ZTHR and modified tau).
    """

    name = "daidalus"
    commands = CommandKind.VELOCITY
    dimensions = (2, 3)
    multi = True

    def __init__(self, configuration=None, period: float = 1.0, pilot="automation", plane: str = "any",
                 volume=None) -> None:
        if not (isinstance(period, (int, float)) and math.isfinite(period) and period > 0):
            raise InputError(f"period: expected a time > 0 s, found {period!r}")
        if plane not in ("any", "horizontal", "vertical"):
            raise InputError(f"plane: expected any, horizontal or vertical, found {plane!r}")
        self.configuration, self.period, self.plane = configuration, float(period), plane
        self.pilot = PilotModel.named(pilot)
        if volume is not None:
            try:
                radius, half_height = (float(x) for x in volume)
            except (TypeError, ValueError):
                raise InputError(f"volume: expected (radius, half_height) in m, found {volume!r}") from None
            if not all(math.isfinite(x) and x > 0 for x in (radius, half_height)):
                raise InputError(f"volume: expected two distances > 0 m, found {volume!r}")
            volume = (radius, half_height)
        self.volume = volume

    def reset(self, context) -> None:
        from ..daidalus import Daidalus

        self.ctx = context
        M = len(context)
        self._daa = [Daidalus(self.configuration) for _ in range(M)]
        if self.volume is not None:
            for daa in self._daa:
                daa.set_volume(*self.volume)
        java = self._daa[0].java if M else None
        self._turn_rate = float(java.getTurnRate()) if M else 0.0  # rad/s
        self._vertical_accel = float(java.getVerticalAcceleration()) if M else 0.0  # m/s^2
        self._corrective = self._daa[0].corrective_level() if M else 2
        self._next = np.zeros(M)
        self._resolving = np.zeros(M, dtype=bool)  # flown now
        self._alerted = np.zeros(M, dtype=bool)  # as the guidance last said, before the pilot's delay
        self._target = np.full((M, 2), np.nan)  # (direction [rad from north] or nan, vertical speed or nan)
        self._guided = np.full((M, 2), np.nan)  # the target as the guidance last said, before the pilot's delay
        self._pending: list[list] = [[] for _ in range(M)]  # (time it is flown, resolving, target)

    # -- one update of DAIDALUS for ownship i -----------------------------------------------------------
    def _update(self, i: int, t: float, p, v, p_T, v_T, home) -> tuple[bool, np.ndarray]:
        daa = self._daa[i]
        planar = p.shape[-1] == 2
        pos = (lambda x: (x[0], x[1], ALTITUDE_2D)) if planar else (lambda x: x)
        vel = (lambda x: (x[0], x[1], 0.0)) if planar else (lambda x: x)
        own_v = vel(v[i])
        daa.set_ownship(pos(p[i]), own_v, t)
        level = 0
        for k in range(p_T.shape[1]):
            if np.all(np.isfinite(p_T[i, k])):
                level = max(level, daa.alert_level(daa.add_traffic(pos(p_T[i, k]), vel(v_T[i, k]), t)))
        java = daa.java
        was = self._alerted[i]
        if level < self._corrective:
            if not was:
                return False, self._target[i]
            # the return: home where the way home is conflict-free, else toward it, on the conflict-free
            # direction (or vertical speed) nearest the way home
            # (where no direction is conflict-free, the target held so far stays)
            target = self._guided[i]
            if planar or math.isfinite(target[0]):
                psi = _nearest_free(java, "horizontalDirection", math.atan2(home[0], home[1]) % _TWO_PI, True)
                if psi is None:
                    return False, np.full(2, np.nan)
                return True, (np.array([psi, math.nan]) if math.isfinite(psi) else target.copy())
            vs = _nearest_free(java, "verticalSpeed", float(home[2]), False)
            if vs is None:
                return False, np.full(2, np.nan)
            return True, (np.array([math.nan, vs]) if math.isfinite(vs) else target.copy())
        track = math.atan2(own_v[0], own_v[1]) % _TWO_PI
        psi = vs = math.nan
        if planar or self.plane != "vertical":
            cands = [a for a in (java.horizontalDirectionResolution(right) for right in (True, False))
                     if math.isfinite(a)]
            psi = min(cands, key=lambda a: abs(_wrap(a - track))) if cands else math.nan
        if not planar and self.plane != "horizontal":
            cands = [x for x in (java.verticalSpeedResolution(up) for up in (True, False)) if math.isfinite(x)]
            vs = min(cands, key=lambda x: abs(x - own_v[2])) if cands else math.nan
        if math.isfinite(psi) and math.isfinite(vs):  # the one reached sooner under DAIDALUS's kinematics
            turn = abs(_wrap(psi - track)) / max(self._turn_rate, 1e-9)
            climb = abs(vs - own_v[2]) / max(self._vertical_accel, 1e-9)
            psi, vs = (psi, math.nan) if turn <= climb else (math.nan, vs)
        if not (math.isfinite(psi) or math.isfinite(vs)):  # no resolution at all: hold the track and climb
            psi, vs = (track, math.nan) if planar or self.plane != "vertical" else (math.nan, own_v[2])
        return True, np.array([psi, vs])

    def decide(self, t, p, v, p_T, v_T, active):
        M, D = p.shape
        if p_T.ndim == 2:
            p_T, v_T = p_T[:, None], v_T[:, None]
        due = np.flatnonzero(active & (t >= self._next - 1e-9))
        if due.size:
            home = self.ctx.preferred_velocity(p, t)
            for i in due:
                i = int(i)
                resolving, target = self._update(i, t, p, v, p_T, v_T, home[i])
                delay = self.pilot.first if resolving and not self._alerted[i] else self.pilot.later
                self._alerted[i] = resolving
                self._guided[i] = target
                self._pending[i].append((t + delay, resolving, target))
                self._next[i] = t + self.period
        for i in range(M):
            q = self._pending[i]
            while q and q[0][0] <= t + 1e-9:
                _, self._resolving[i], self._target[i] = q.pop(0)
        return Decision(resolving=self._resolving.copy(), velocity=self._command(v))

    def _command(self, v: np.ndarray) -> np.ndarray:
        """The velocity the tracker flies toward each target: a turn at the turn rate, a change of vertical
        speed at the vertical acceleration, over the tracker's time constant."""
        cmd = np.array(v, dtype=float)
        tau = self.ctx.limits.tracking_time_constant
        a_lim = self.ctx.accel_limit
        for i in np.flatnonzero(self._resolving):
            psi_t, vs_t = self._target[i]
            if math.isfinite(psi_t):
                speed = math.hypot(v[i, 0], v[i, 1])
                omega = min(self._turn_rate, a_lim[i] / speed) if speed > 0 else self._turn_rate
                track = math.atan2(v[i, 0], v[i, 1])
                psi = track + float(np.clip(_wrap(psi_t - track), -omega * tau, omega * tau))
                cmd[i, 0], cmd[i, 1] = speed * math.sin(psi), speed * math.cos(psi)
            if math.isfinite(vs_t) and v.shape[1] == 3:
                step = self._vertical_accel * tau
                cmd[i, 2] = v[i, 2] + float(np.clip(vs_t - v[i, 2], -step, step))
        return cmd
