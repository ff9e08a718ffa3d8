"""BlueSky plugin: PNCAG as a conflict-resolution method (``RESO PNCAG``).

Registering it with BlueSky 1.1.1 (``pip install pncag[bluesky]``):

* BlueSky 1.1.1 finds plugins in its own package and in the ``plugins``
  folder of its working directory (``~/bluesky/plugins`` by default, or
  ``<workdir>/plugins``); its ``plugin_path`` setting is not used. Copy
  this file there, e.g. as ``pncag_reso.py``:
  ``python -c "import pncag.integrations.bluesky_plugin as m; print(m.__file__)"``
  prints where it is;
* load it with the stack command ``PLUGINS LOAD PNCAG``, or at start-up by
  adding ``'pncag'`` to ``enabled_plugins`` in BlueSky's settings file;
* select it with ``RESO PNCAG`` (after ``ASAS ON``). Use
  ``CDMETHOD CSTATEBASED``: in 1.1.1 the default ``STATEBASED`` detection
  computes wrong bearings for about half of all pairs (its compiled
  ``kwikqdrdist_matrix`` fills the transposed entry without adding 180 deg).

``pncag bluesky SCENARIO.scn`` does all of this itself.

Semantics
---------
* Each aircraft in conflict runs horizontal PNCAG against all of its pairs
  at once (:func:`pncag.core.multi.choose_avoidance`): the target is the
  intruder it would reach first, with the nearer tangent (``rule="nearer"``:
  in BlueSky every aircraft runs the method, and the nearer side is the one
  both aircraft of a pair pick alike); decisions where that tangent enters
  another pair's cone are counted in :attr:`PNCAG.fallbacks`. The target is
  kept while BlueSky flags its pair, or while it flags none of the
  aircraft's pairs and the pair is still being resolved, and chosen again
  among the current pairs when neither holds. The pairs an aircraft resolves
  are BlueSky's conflict pairs and the pairs it is still resolving (``resopairs``, until conditions 1-3 hold
  for them; see Resume): once PNCAG has pushed a pair's predicted miss past
  ``rpz``, BlueSky's detection drops the pair, and the aircraft keeps flying
  the law against it instead of BlueSky's route track, which would turn it
  back into the pair's zone. ``RESO PNCAG3D`` acts on the most urgent
  intruder of BlueSky's conflict pairs only.
* ``RESO PNCAGROBUST`` is ``RESO PNCAG`` with the robust PNCAG's (R1) and (R2)
  (:func:`pncag.core.robust.robust_command`, at the ``pncag-robust`` entry's
  time constant) and (R3) on the kept target
  (:func:`pncag.core.robust.released_side`, at the entry's ``side_release``;
  docs/theory-robust.md). BlueSky's own look-ahead and zone margin stand for
  its look-ahead and margin; its (R4), the entry's ``resolution_margin``,
  replaces ``resofach`` where it is larger. Of (R5), the graze acts where a
  target is chosen (the entry's ``graze_tolerance``); the reachable side does
  not arise, since the nearer side is always taken. (R6): where the nearer
  tangent of a new target enters another pair's cone (a fallback), the
  aircraft flies the velocity nearest its own outside the union of the cones
  of every aircraft within the zone's height whose closest approach or
  entry into the zone is within BlueSky's look-ahead
  (:func:`pncag.policies.velocity_obstacle.velocity_obstacle_choice_multi`,
  the target pair's zone, the performance limits as the band) until it
  chooses a target again without a fallback or resumes.
* ``R_P`` is BlueSky's protected-zone radius with its resolution margin,
  ``rpz * resofach`` (the larger ``rpz`` of the pair).
* Every ``asas_dt``, :meth:`PNCAG.resolve` evaluates the PN acceleration
  :func:`pncag.core.guidance.pncag_command` (eq. (1), normal to ``v_rel``)
  in a local flat-earth east-north frame around the ownship, and commands
  the velocity ``v + a asas_dt``: its track and ground speed, the speed
  capped to the aircraft's performance limits ``[vmin, vmax]`` (calibrated
  airspeeds, converted to true airspeed at the aircraft's altitude; BlueSky's
  MVP compares its ground speed with them directly). BlueSky's
  autopilot then turns and accelerates towards it within its own limits.
  Altitude and vertical speed are left as they are. The tangent (left or
  right) is chosen when an aircraft starts resolving and kept until it
  resumes navigation.
* **Resume.** BlueSky's own ``resumenav`` resumes once the pair is past its
  closest approach and outside the zone. PNCAG resumes when the sufficient
  conditions 1-3 of the paper hold for every intruder it was resolving
  against (:func:`pncag.core.guidance.avoidance_complete`: ``R_T >= R_P``,
  ``v_rel`` outside the cone and the intruder behind), so
  :meth:`PNCAG.resumenav` overrides it; the aircraft then flies direct to
  its next active waypoint, as in BlueSky.
"""

from __future__ import annotations

import math

import numpy as np

import bluesky as bs
from bluesky.tools.aero import vcas2tas
from bluesky.traffic.asas import ConflictResolution

# absolute imports: BlueSky imports this file as bluesky.plugins.<name>
import pymap3d

from pncag.core.gains import FixedGain
from pncag.core.guidance import avoidance_complete
from pncag.core.guidance3d import ProtectionVolume, avoidance_complete3, from_sphere, pncag_command3, to_sphere
from pncag.core.multi import choose_avoidance
from pncag.core.robust import released_side, robust_command
from pncag.core.supervisor import conflict_gate, start_episode
from pncag.policies.velocity_obstacle import velocity_obstacle_choice_multi
from pncag.sim.kernels_traffic import MAX_NEIGHBOURS

__all__ = ["init_plugin", "PNCAG", "PNCAG3D", "PNCAGROBUST", "NAV_CONSTANT"]

#: Seconds of climb or descent ahead at which PNCAG3D sets BlueSky's altitude target, refreshed every
#: ``asas_dt``; it is the commanded vertical speed that matters, as in BlueSky's MVP.
ALTITUDE_LEAD = 120.0

#: Navigation constant N used inside BlueSky (the library's default).
NAV_CONSTANT = 3.0


def init_plugin():
    """BlueSky plugin entry point."""
    config = {"plugin_name": "PNCAG", "plugin_type": "sim"}
    return config


def _relative(ownship, intruder, i: np.ndarray, j: np.ndarray):
    """Line of sight r (east, north) [m] in the ownship's local ENU frame (WGS-84, pymap3d), v_rel = v_own -
    v_intruder and the intruder's velocity v_T [m/s]."""
    zero = np.zeros(len(i))
    east, north, _ = pymap3d.geodetic2enu(intruder.lat[j], intruder.lon[j], zero, ownship.lat[i], ownship.lon[i], zero)
    r = np.stack([east, north], axis=-1)
    v_T = np.stack([intruder.gseast[j], intruder.gsnorth[j]], axis=-1)
    v_rel = np.stack([ownship.gseast[i], ownship.gsnorth[i]], axis=-1) - v_T
    return r, v_rel, v_T


def _relative3(ownship, intruder, i: np.ndarray, j: np.ndarray):
    """As :func:`_relative`, in 3-D: east and north in the ownship's local ENU frame, up as the altitude
    difference; velocities with their vertical speeds."""
    r, v_rel, v_T = _relative(ownship, intruder, i, j)
    up = intruder.alt[j] - ownship.alt[i]
    v_T = np.column_stack([v_T, intruder.vs[j]])
    v_rel = np.column_stack([v_rel, ownship.vs[i] - intruder.vs[j]])
    return np.column_stack([r, up]), v_rel, v_T


def _track_and_speed(ownship, own, accel, dt):
    """Track [deg] and true airspeed [m/s] of the velocity ``v + a dt`` of aircraft ``own``, the speed
    within the performance limits."""
    v_east = ownship.gseast[own] + accel[:, 0] * dt
    v_north = ownship.gsnorth[own] + accel[:, 1] * dt
    trk = np.degrees(np.arctan2(v_east, v_north)) % 360.0
    # the performance limits are calibrated airspeeds; compare like with like (no wind: gs = tas)
    v_lo = vcas2tas(ownship.perf.vmin[own], ownship.alt[own])
    v_hi = vcas2tas(ownship.perf.vmax[own], ownship.alt[own])
    return trk, np.clip(np.hypot(v_east, v_north), v_lo, np.maximum(v_hi, v_lo))


def _most_urgent(conf, ownship):
    """Each ownship in conflict and its most urgent intruder: smallest tcpa, then smallest distance."""
    index = {acid: k for k, acid in enumerate(ownship.id)}  # one O(n) pass, not an O(n) search per pair
    idx = np.array([(index.get(a, -1), index.get(b, -1)) for a, b in conf.confpairs], dtype=int).reshape(-1, 2)
    keep = (idx[:, 0] >= 0) & (idx[:, 1] >= 0)
    idx = idx[keep]
    order = np.lexsort((np.asarray(conf.dist)[keep], np.asarray(conf.tcpa)[keep], idx[:, 0]))
    first = np.r_[True, idx[order[1:], 0] != idx[order[:-1], 0]]
    return idx[order[first], 0], idx[order[first], 1]


class PNCAG(ConflictResolution):
    """Proportional-navigation collision avoidance guidance (Han & Bang, 2004) for BlueSky."""

    #: (R1), (R2), (R3), (R4), (R5)'s graze and (R6) of the robust PNCAG (:class:`PNCAGROBUST`); the paper's law
    #: here
    time_constant = math.inf
    one_sided = False
    side_release = math.inf
    resolution_margin = 1.0
    graze_tolerance = 0.0
    union_fallback = False
    #: Whether :meth:`resolve` keeps resolving the pairs of ``resopairs`` that BlueSky's detection no longer
    #: flags (the horizontal law; not :class:`PNCAG3D`)
    keep_resolving_pairs = True

    def __init__(self):
        super().__init__()
        self.gain = FixedGain(NAV_CONSTANT)
        # latched episode of each resolving aircraft, by callsign: (side +1 left / -1 right, N), from the
        # supervisor. Not a traffic array: BlueSky 1.1.1 resizes every traffic array of a subclass twice
        # when it is created with traffic present.
        self.episode = {}
        #: (R6): the callsigns whose choice fell back, flying the velocity outside the union of their pairs' cones
        self.union = set()
        #: Choices where the nearer tangent of the target entered another conflict pair's cone
        self.fallbacks = 0

    def reset(self):
        super().reset()
        self.episode.clear()
        self.union.clear()
        self.fallbacks = 0

    def update(self, conf, ownship, intruder):
        """BlueSky's step of the resolution: :meth:`resolve`, then :meth:`resumenav`. BlueSky 1.1.1 calls
        ``resolve`` only while it detects some conflict pair; here it is called while an aircraft is still
        resolving a pair too, so that its commands are not left as they were when the last pair dropped out."""
        if conf.confpairs or (self.keep_resolving_pairs and self.resopairs):
            self.trk, self.tas, self.vs, self.alt = self.resolve(conf, ownship, intruder)
        self.resumenav(conf, ownship, intruder)

    def _pairs(self, conf) -> list:
        """The (ownship, intruder) callsign pairs to resolve: BlueSky's conflict pairs, then the pairs still
        being resolved that it no longer flags (see the module docs)."""
        pairs = list(conf.confpairs)
        if self.keep_resolving_pairs:
            known = set(pairs)
            pairs += sorted(p for p in self.resopairs if p not in known)
        return pairs

    def _zone(self, conf, i, j):
        return np.maximum(conf.rpz[i], conf.rpz[j]) * max(self.resofach, self.resolution_margin)

    def resolve(self, conf, ownship, intruder):
        """Track and speed commands for every aircraft (used where ``self.active``): PNCAG against all of
        each aircraft's conflict pairs (see the module docs)."""
        trk = np.array(ownship.ap.trk, dtype=float)
        tas = np.array(ownship.ap.tas, dtype=float)
        pairs = self._pairs(conf)
        if not pairs:
            return trk, tas, ownship.ap.vs, ownship.ap.alt
        index = {acid: k for k, acid in enumerate(ownship.id)}
        idx = np.array([(index.get(a, -1), index.get(b, -1)) for a, b in pairs], dtype=int).reshape(-1, 2)
        idx = idx[(idx[:, 0] >= 0) & (idx[:, 1] >= 0)]
        if len(idx) == 0:
            return trk, tas, ownship.ap.vs, ownship.ap.alt
        own, slot_of = np.unique(idx[:, 0], return_inverse=True)
        K = int(np.bincount(slot_of).max())
        others = -np.ones((len(own), K), dtype=int)
        fill = np.zeros(len(own), dtype=int)
        for (i, j), m in zip(idx, slot_of):
            others[m, fill[m]] = j
            fill[m] += 1
        present = others >= 0
        jj = np.where(present, others, 0)
        ii = np.repeat(own[:, None], K, axis=1)
        r, _, v_T = _relative(ownship, intruder, ii.ravel(), jj.ravel())
        r, v_T = r.reshape(len(own), K, 2), v_T.reshape(len(own), K, 2)
        v = np.stack([ownship.gseast[own], ownship.gsnorth[own]], axis=1)
        R = self._zone(conf, ii.ravel(), jj.ravel()).reshape(len(own), K)
        target = np.full(len(own), -1)
        flagged = set(conf.confpairs)
        in_conflict = {a for a, _ in flagged}
        for m, i in enumerate(own):
            # a running episode keeps its target while BlueSky flags that pair, or while it flags none of the
            # aircraft's pairs and the pair is still being resolved; a newly flagged pair is chosen among all
            acid = ownship.id[i]
            ep = self.episode.get(acid)
            if ep is not None and ep[0] in index and index[ep[0]] in others[m] \
                    and ((acid, ep[0]) in flagged or acid not in in_conflict):
                target[m] = int(np.flatnonzero(others[m] == index[ep[0]])[0])
        new = target < 0
        if new.any():
            c = choose_avoidance(r[new], v[new], v_T[new], R[new], present[new], rule="nearer",
                                 graze=self.graze_tolerance)
            slots = np.where(c.index >= 0, c.index, 0)
            rows = np.flatnonzero(new)
            target[new] = slots
            w = v[new] - v_T[rows, slots]
            ep = start_episode(r[rows, slots], w, v_T[rows, slots], R[rows, slots], self.gain, side=c.side)
            self.fallbacks += int(np.sum(c.fallback))
            for m, s, n, fb in zip(rows, ep.side, ep.nav_constant, c.fallback):
                acid = ownship.id[own[m]]
                self.episode[acid] = (ownship.id[others[m, target[m]]], float(s), float(n))
                if fb and self.union_fallback:
                    self.union.add(acid)
                else:
                    self.union.discard(acid)
        rows = np.arange(len(own))
        side = np.array([self.episode[ownship.id[i]][1] for i in own])
        N = np.array([self.episode[ownship.id[i]][2] for i in own])
        rt, vTt = r[rows, target], v_T[rows, target]
        # (R3): a running episode's side follows the geometry (every side here was the nearer one when chosen,
        # by the nearer rule, so every side may be released)
        if self.side_release < math.inf and (~new).any():
            released = np.where(new, side, released_side(rt, v - vTt, side, self.side_release * R[rows, target]))
            for m in np.flatnonzero(released != side):
                acid = ownship.id[own[m]]
                self.episode[acid] = (self.episode[acid][0], float(released[m]), self.episode[acid][2])
            side = released
        dt = float(bs.settings.asas_dt)
        cmd = robust_command(rt, v - vTt, R[rows, target], N, side, dt, None, self.time_constant, self.one_sided)
        trk[own], tas[own] = _track_and_speed(ownship, own, cmd.accel_vec, dt)
        flying = np.array([ownship.id[i] in self.union for i in own], dtype=bool)
        if flying.any():  # (R6): the velocity nearest the aircraft's own outside the union of the known cones
            u = np.flatnonzero(flying)
            lo = vcas2tas(ownship.perf.vmin[own[u]], ownship.alt[own[u]])
            hi = np.maximum(vcas2tas(ownship.perf.vmax[own[u]], ownship.alt[own[u]]), lo)
            pT, vT = self._known(conf, ownship, intruder, own[u], v[u], R[u, target[u]])
            v_cmd, _ = velocity_obstacle_choice_multi(np.zeros((len(u), 2)), pT, vT, v[u], R[u, target[u]], lo, hi)
            trk[own[u]] = np.degrees(np.arctan2(v_cmd[:, 0], v_cmd[:, 1])) % 360.0
            tas[own[u]] = np.clip(np.hypot(v_cmd[:, 0], v_cmd[:, 1]), lo, hi)
        return trk, tas, ownship.ap.vs, ownship.ap.alt

    def _known(self, conf, ownship, intruder, own, v, R):
        """(R6)'s intruders of the aircraft ``own``: every other aircraft within the zone's height
        (``hpz * resofacv``, level), closing, whose closest approach or entry into the zone of ``R`` is within
        BlueSky's look-ahead (:func:`pncag.core.supervisor.conflict_gate`; the largest of those aircraft's),
        the nearest :data:`~pncag.sim.kernels_traffic.MAX_NEIGHBOURS` of them: not only the conflict pairs, so
        that the union's velocity does not turn into an aircraft that is not in conflict yet. Returns the lines
        of sight and the velocities, (len(own), K, 2), NaN in the unused slots."""
        n = len(ownship.id)
        i = np.repeat(own, n)
        j = np.tile(np.arange(n), len(own))
        r, _, v_T = _relative(ownship, intruder, i, j)
        alt = np.asarray(intruder.alt, dtype=float)
        high = np.maximum(conf.hpz[i], conf.hpz[j]) * self.resofacv
        seen = (i != j) & (np.abs(alt[j] - np.asarray(ownship.alt, dtype=float)[i]) < high)
        w = np.repeat(v, n, axis=0) - v_T
        seen &= conflict_gate(r, w, look_ahead=float(np.max(conf.dtlookahead[own])), radius=np.repeat(R, n))
        seen &= np.sum(r * w, axis=1) > 0.0  # closing: a receding aircraft's cone lies behind
        seen = seen.reshape(len(own), n)
        # the nearest MAX_NEIGHBOURS, as the traffic engine keeps (the choice's cost grows as K^3)
        rng = np.where(seen, np.hypot(r[:, 0], r[:, 1]).reshape(len(own), n), np.inf)
        K = max(1, min(MAX_NEIGHBOURS, int(seen.sum(axis=1).max())))
        order = np.sort(np.argsort(rng, axis=1, kind="stable")[:, :K], axis=1)  # in index order
        rows = np.arange(len(own))[:, None]
        keep = seen[rows, order]
        r, v_T = r.reshape(len(own), n, 2)[rows, order], v_T.reshape(len(own), n, 2)[rows, order]
        return np.where(keep[..., None], r, np.nan), np.where(keep[..., None], v_T, np.nan)

    def _complete(self, conf, ownship, intruder, i, j):
        """Conditions 1-3 of the paper for the pairs ``(i, j)``."""
        r, v_rel, _ = _relative(ownship, intruder, i, j)
        return avoidance_complete(r, v_rel, self._zone(conf, i, j))

    def resumenav(self, conf, ownship, intruder):
        """Resume navigation once conditions 1-3 hold against every intruder (see the module docs).

        All pairs are evaluated at once, with one callsign index per call, so
        the cost grows with pairs + aircraft (BlueSky's own resumenav looks
        every pair up in the callsign list: pairs x aircraft).
        """
        self.resopairs.update(conf.confpairs)
        if not self.resopairs:
            return
        index = {acid: k for k, acid in enumerate(ownship.id)}
        pairs = list(self.resopairs)
        ij = np.array([(index.get(a, -1), index.get(b, -1)) for a, b in pairs], dtype=int).reshape(-1, 2)
        i, j = ij[:, 0], ij[:, 1]
        both = (i >= 0) & (j >= 0)
        complete = np.ones(len(pairs), dtype=bool)
        if both.any():
            complete[both] = self._complete(conf, ownship, intruder, i[both], j[both])
        still = {}
        for k in range(len(pairs)):
            if i[k] < 0:
                continue
            still[i[k]] = still.get(i[k], False) or not complete[k]
        for own_i, active in still.items():
            self.active[own_i] = active
            if not active:
                self.episode.pop(ownship.id[own_i], None)
                self.union.discard(ownship.id[own_i])
                route = bs.traf.ap.route[own_i]
                iwp = route.findact(own_i)
                if iwp != -1:
                    route.direct(own_i, route.wpname[iwp])
        self.resopairs -= {p for p, done in zip(pairs, complete | (i < 0)) if done}


class PNCAG3D(PNCAG):
    """PNCAG in 3-D for BlueSky (``RESO PNCAG3D``): the law around BlueSky's own cylinder, ``rpz`` by
    ``hpz`` (times ``resofach`` and ``resofacv``), through the ellipsoid that contains it
    (:mod:`pncag.core.guidance3d`). It commands track, ground speed and vertical speed (``|v_z|`` capped at
    the aircraft's ``vsmax``: in BlueSky 1.1.1's OpenAP model ``vsmin`` is the least climb rate, and
    clipping to ``[vsmin, vsmax]``, as BlueSky's MVP does, forces a climb) with an altitude target :data:`ALTITUDE_LEAD` seconds ahead at that
    rate; it resumes when conditions 1-3 hold in the ellipsoid's frame for every intruder, as
    :meth:`PNCAG.resumenav` does."""

    keep_resolving_pairs = False

    def _volume(self, conf, i, j):
        R = np.maximum(conf.rpz[i], conf.rpz[j]) * self.resofach
        H = np.maximum(conf.hpz[i], conf.hpz[j]) * self.resofacv
        return ProtectionVolume(R, H)

    def resolve(self, conf, ownship, intruder):
        trk = np.array(ownship.ap.trk, dtype=float)
        tas = np.array(ownship.ap.tas, dtype=float)
        vs = np.array(ownship.ap.vs, dtype=float)
        alt = np.array(ownship.ap.alt, dtype=float)
        if not conf.confpairs:
            return trk, tas, vs, alt
        own, intr = _most_urgent(conf, ownship)
        r, v_rel, v_T = _relative3(ownship, intruder, own, intr)
        vol = self._volume(conf, own, intr)
        new = np.array([ownship.id[i] not in self.episode for i in own], dtype=bool)
        if new.any():
            sub = ProtectionVolume(vol.radius[new], vol.half_height[new], vol.margin)
            ep = start_episode(r[new], v_rel[new], v_T[new], vol.radius[new], self.gain, sub)
            for i, n, normal in zip(own[new], ep.nav_constant, ep.normal):
                self.episode[ownship.id[i]] = (float(n), normal)
        N = np.array([self.episode[ownship.id[i]][0] for i in own])
        normal = np.array([self.episode[ownship.id[i]][1] for i in own])
        dt = float(bs.settings.asas_dt)
        cmd = pncag_command3(to_sphere(r, vol), to_sphere(v_rel, vol), vol.sphere_radius, N, normal, dt=dt)
        a = from_sphere(cmd.accel_vec, vol)
        trk[own], tas[own] = _track_and_speed(ownship, own, a, dt)
        # OpenAP's vsmin is the least climb rate (positive), not a descent limit: cap |v_z| at vsmax both ways
        vs_max = np.abs(ownship.perf.vsmax[own])
        vs_cmd = np.clip(ownship.vs[own] + a[:, 2] * dt, -vs_max, vs_max)
        vs[own] = vs_cmd
        alt[own] = ownship.alt[own] + vs_cmd * ALTITUDE_LEAD
        return trk, tas, vs, alt

    def _complete(self, conf, ownship, intruder, i, j):
        """Conditions 1-3 in the ellipsoid's frame."""
        r, v_rel, _ = _relative3(ownship, intruder, i, j)
        vol = self._volume(conf, i, j)
        return avoidance_complete3(to_sphere(r, vol), to_sphere(v_rel, vol), vol.sphere_radius)


class PNCAGROBUST(PNCAG):
    """The robust PNCAG for BlueSky (``RESO PNCAGROBUST``): :class:`PNCAG` with the (R1), (R2), (R3), (R4),
    (R5)'s graze and (R6) of the ``pncag-robust`` entry of the table of methods (docs/theory-robust.md). Its
    sides are chosen by the nearer rule, as the traffic engine's by default, so (R7), which acts on a far
    side only, never acts here."""

    def __init__(self):
        super().__init__()
        from pncag.policies.registry import resolve

        options = resolve("pncag-robust").options()
        self.time_constant = float(options.time_constant)
        self.one_sided = bool(options.one_sided)
        self.side_release = float(options.side_release)
        self.resolution_margin = float(options.resolution_margin)
        self.graze_tolerance = float(options.graze_tolerance)
        self.union_fallback = bool(options.union_fallback)
