"""The traffic engine: N aircraft at once, each on its route of waypoints, each avoiding the others.

:func:`simulate_traffic` flies a :class:`Traffic` (positions, velocities, routes, creation times) under
one method, ``pncag`` (PNCAG against every intruder in its sensor's range, the closed loop's
multi-intruder law in the horizontal plane), ``mvp`` (BlueSky's Modified Voltage Potential, summed over
the pairs), ``daidalus`` and its variants (NASA DAIDALUS's guidance, decided in Python at each detection by
:class:`~pncag.policies.daidalus.DaidalusPolicy` and flown as a velocity command, by turns) or ``off``. It
is compiled with numba (:mod:`pncag.sim.kernels_traffic`) and flies the closed
loop of :func:`pncag.sim.loop.simulate` with the others as intruders
(:class:`~pncag.model.intruders.OtherAircraft`), with these differences, each for scale:

* **Detection every ``detect_every`` seconds** (default 1 s), integration at ``dt``. At each detection
  the aircraft are bucketed in a uniform grid whose cell is the sensor range, and each one's neighbours
  are those of the 3 x 3 cells around it within the range (at most :data:`MAX_NEIGHBOURS`, the nearest):
  the cost per step grows as N, not N^2. Between detections the decisions hold, the commands are
  evaluated at every RK4 stage against the target's state at that stage, as in the loop.
* **Routes.** Each aircraft flies the navigation law to its current waypoint; within ``waypoint_radius``
  of an intermediate one it turns to the next, and it leaves the traffic once it passes within the
  navigation's goal tolerance of its last one (the loop's arrival).
* **Creation times.** An aircraft exists from its creation time on (BlueSky's ``CRE`` at a time).
* **Metrics per pair** of aircraft that came near each other: in conflict at some
  detection (the cylinder entered within the look-ahead on the straight paths, BlueSky's state-based
  detection, whatever the method), the least horizontal separation while within the cylinder's height,
  and the protection and NMAC cylinders entered (the loop's 3-D bookkeeping); **per aircraft**: flown
  distance, path stretch, delay (arrival against the route flown at the initial speed), time resolving,
  and PNCAG's fallbacks.

With the detection every step and a sensor range that holds every aircraft, two aircraft (one equipped,
one flying straight) are the loop's single encounter, and a scene equals the loop's scene
(``tests/sim/test_traffic.py``). Each aircraft's decision reads the state at the start of the step and
writes only its own entries, so the results do not depend on the number of threads.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import pandas as pd
from numba import njit, prange

from ..core.constants import NMAC_DISTANCE, NMAC_HEIGHT, ZONE_HEIGHT, ZONE_RADIUS
from ..core.errors import InputError
from ..model import NavigationConfig
from ..model.validate import check_positive, check_resolution_margin
from ..policies.base import AircraftLimits
from .kernels3d import segment_min
from .kernels_traffic import (MAX_NEIGHBOURS, MAX_PARTNERS, METHOD_MVP, METHOD_OFF, METHOD_PNCAG, METHOD_VELOCITY,
                              all_pairs_neighbours,
                              build_grid, decide_all, grid_neighbours, pair_conflicts, pair_step, stage)

__all__ = ["check_traffic_run", "MAX_AIRCRAFT", "MAX_DT", "MAX_STEPS", "METHODS", "MIN_DT", "Traffic", "TrafficConfig", "TrafficResult", "TRAFFIC_JSON_KEYS", "simulate_traffic"]

METHODS = {"off": METHOD_OFF, "pncag": METHOD_PNCAG, "pncag-robust": METHOD_PNCAG, "mvp": METHOD_MVP,
           "daidalus": METHOD_VELOCITY,
           "daidalus-pilot": METHOD_VELOCITY, "daidalus-cylinder": METHOD_VELOCITY}
#: The traffic engine's step [s]: at least 10 ms (a finer step gives nothing the dynamics need, and a
#: runaway number of steps) and at most 5 s (the turn of a manoeuvre lasts a few seconds)
MIN_DT, MAX_DT = 0.01, 5.0
#: The most steps one run takes (duration / dt), and the most aircraft
MAX_STEPS = 2_000_000
MAX_AIRCRAFT = 100_000
#: Keys of ``pncag traffic --json``
TRAFFIC_JSON_KEYS = ("aircraft", "conflict_pairs", "los_pairs", "nmac_pairs", "min_separation_m",
                     "mean_path_stretch", "simulated_s", "wall_s", "realtime_factor")
#: Pairs are recorded once in conflict, or within this many safety radii within the cylinder's height
_RECORD_RANGE = 3.0


def _reduce(rec: np.ndarray) -> np.ndarray:
    """Pair records ``(i, j, min, los, nmac, conflict)`` reduced to one row per pair (min, then any)."""
    key = rec[:, 0] * 4294967296.0 + rec[:, 1]
    order = np.lexsort((rec[:, 2], key))
    rec, key = rec[order], key[order]
    first = np.concatenate([[True], key[1:] != key[:-1]])
    starts = np.flatnonzero(first)
    out = rec[starts].copy()  # the least separation comes first within a pair
    for col in (3, 4, 5):
        out[:, col] = np.maximum.reduceat(rec[:, col], starts)
    return out


@dataclass(frozen=True)
class Traffic:
    """Aircraft to fly: SI units, x east, y north, z up.

    Attributes
    ----------
    position, velocity : ndarray, shape (N, 3)
        At creation [m, m/s].
    waypoints : ndarray, shape (N, W, 3)
        Each aircraft's route, padded with NaN after its ``n_waypoints``.
    n_waypoints : ndarray of int, shape (N,)
        At least 1.
    created : ndarray, shape (N,)
        Creation times [s] (0: at the start).
    equipped : ndarray of bool, shape (N,)
        Whether the aircraft runs the method.
    names : list of str
    """

    position: np.ndarray
    velocity: np.ndarray
    waypoints: np.ndarray
    n_waypoints: np.ndarray
    created: np.ndarray
    equipped: np.ndarray
    names: list = field(default_factory=list)

    def __post_init__(self) -> None:
        p = np.asarray(self.position, dtype=float)
        N = len(p)
        if p.ndim != 2 or p.shape[1] != 3 or N == 0:
            raise InputError(f"position: expected an array of shape (N, 3) with N >= 1, found {p.shape}")
        v = np.asarray(self.velocity, dtype=float)
        wp = np.asarray(self.waypoints, dtype=float)
        n = np.asarray(self.n_waypoints, dtype=np.int64)
        if v.shape != p.shape:
            raise InputError(f"velocity: expected shape {p.shape}, found {v.shape}")
        if wp.ndim != 3 or wp.shape[0] != N or wp.shape[2] != 3:
            raise InputError(f"waypoints: expected shape ({N}, W, 3), found {wp.shape}")
        if n.shape != (N,) or np.any(n < 1) or np.any(n > wp.shape[1]):
            raise InputError(f"n_waypoints: expected {N} counts in [1, {wp.shape[1]}], found {n.tolist()[:5]}...")
        for name, arr in (("position", p), ("velocity", v)):
            bad = ~np.all(np.isfinite(arr), axis=1)
            if bad.any():
                i = int(np.flatnonzero(bad)[0])
                raise InputError(f"{name}: expected finite numbers, found {arr[i].tolist()} for aircraft {i}")
        speed = np.linalg.norm(v, axis=1)
        if np.any(speed <= 0):
            raise InputError(f"velocity: expected speeds > 0, found 0 for aircraft {int(np.argmin(speed))}")
        used = np.arange(wp.shape[1])[None, :] < n[:, None]
        if not np.all(np.isfinite(wp[used])):
            raise InputError("waypoints: expected finite numbers for every waypoint of a route")
        names = list(self.names) if len(self.names) else [f"AC{i:05d}" for i in range(N)]
        if len(names) != N:
            raise InputError(f"names: expected {N}, found {len(names)}")
        object.__setattr__(self, "position", p)
        object.__setattr__(self, "velocity", v)
        object.__setattr__(self, "waypoints", wp)
        object.__setattr__(self, "n_waypoints", n)
        object.__setattr__(self, "created", np.broadcast_to(np.asarray(self.created, dtype=float), (N,)).copy())
        object.__setattr__(self, "equipped", np.broadcast_to(np.asarray(self.equipped, dtype=bool), (N,)).copy())
        object.__setattr__(self, "names", names)

    def __len__(self) -> int:
        return len(self.position)

    @property
    def route_length(self) -> np.ndarray:
        """Each route's length from the creation point through its waypoints [m]."""
        pts = np.concatenate([self.position[:, None], self.waypoints], axis=1)
        legs = np.linalg.norm(np.diff(pts, axis=1), axis=2)
        used = np.arange(self.waypoints.shape[1])[None, :] < self.n_waypoints[:, None]
        return np.where(used, np.nan_to_num(legs), 0.0).sum(axis=1)


@dataclass(frozen=True)
class TrafficConfig:
    """How to fly a :class:`Traffic` (defaults: BlueSky's protected zone of 5 NM by 1,000 ft and its
    300 s look-ahead, a 100 km sensor, 1 s steps).

    Attributes
    ----------
    method : {"pncag", "pncag-robust", "mvp", "off", "daidalus", "daidalus-pilot", "daidalus-cylinder"}
        ``pncag-robust`` flies the registry entry's (R1) to (R7) (:func:`_pncag_terms`) with this
        configuration's look-ahead, and the larger of this configuration's resolution margin and (R4).
    safety_radius, half_height : float
        The protection cylinder [m].
    sensor_range : float
        Horizontal range [m] within which an aircraft sees another (also the grid's cell).
    look_ahead : float
        Conflicts are those within this many seconds [s].
    dt, detect_every : float
        Integration step and detection interval [s]; ``detect_every`` a whole number of steps.
    nav_constant : float
        PNCAG's N.
    side_rule : {"clear", "nearer"}
        PNCAG's side against several intruders (:func:`pncag.core.multi.choose_avoidance`). Default
        ``"nearer"``: in traffic every aircraft runs the law, and the nearer side is the one both aircraft
        of a pair pick alike (docs/traffic.md measures both).
    limits : AircraftLimits
        Acceleration limit, speed band and the velocity tracker's time constant.
    navigation : NavigationConfig
        The law to the waypoints (pursuit only here) and the arrival tolerance.
    waypoint_radius : float
        Distance [m] at which an intermediate waypoint counts as passed.
    resolution_margin : float
        The methods resolve against the cylinder's radius times this (BlueSky's ``resofach``, 1.05 by
        default for every method), or times the method's own (R4) where that is larger
        (:attr:`pncag.model.options.GuidanceConfig.resolution_margin` of its entry); the metrics use the
        cylinder itself. 1 flies the paper's law, which grazes ``R_P``.
    neighbours : {"grid", "all-pairs"}
        How neighbours are found (all-pairs: the O(N^2) reference).
    max_neighbours : int
    """

    method: str = "pncag"
    safety_radius: float = ZONE_RADIUS
    half_height: float = ZONE_HEIGHT
    sensor_range: float = 100000.0
    look_ahead: float = 300.0
    dt: float = 1.0
    detect_every: float = 1.0
    nav_constant: float = 3.0
    side_rule: str = "nearer"
    limits: AircraftLimits = field(default_factory=AircraftLimits)
    navigation: NavigationConfig = field(default_factory=NavigationConfig)
    waypoint_radius: float = 2000.0
    resolution_margin: float = 1.05
    neighbours: str = "grid"
    max_neighbours: int = MAX_NEIGHBOURS

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise InputError(f"method: expected one of {', '.join(METHODS)}, found {self.method!r}")
        for name in ("safety_radius", "half_height", "sensor_range", "dt", "detect_every", "waypoint_radius"):
            check_positive(name, getattr(self, name))
        if not MIN_DT <= self.dt <= MAX_DT:
            raise InputError(f"dt: expected a step in [{MIN_DT:g}, {MAX_DT:g}] s (the detection runs every second, "
                             f"or every step where dt does not divide it), found {self.dt:g}")
        if not self.look_ahead > 0:  # inf: any conflict ahead, the paper's
            raise InputError(f"look_ahead: expected a time > 0 s (inf for any), found {self.look_ahead!r}")
        if not self.nav_constant > 1:
            raise InputError(f"nav_constant: expected N > 1 (eq. (10)), found {self.nav_constant!r}")
        if self.side_rule not in ("clear", "nearer"):
            raise InputError(f"side_rule: expected 'clear' or 'nearer', found {self.side_rule!r}")
        if self.neighbours not in ("grid", "all-pairs"):
            raise InputError(f"neighbours: expected 'grid' or 'all-pairs', found {self.neighbours!r}")
        ratio = self.detect_every / self.dt
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise InputError(f"detect_every: expected a whole number of steps of dt = {self.dt:g} s, found "
                             f"{self.detect_every:g} s")
        object.__setattr__(self, "resolution_margin", check_resolution_margin(self.resolution_margin))
        if self.sensor_range < self.safety_radius:
            raise InputError(f"sensor_range: expected at least the safety radius ({self.safety_radius:g} m), "
                             f"found {self.sensor_range:g} m")
        if self.navigation.law.value != "pursuit":
            raise InputError("navigation.law: expected 'pursuit' in the traffic engine, found "
                             f"{self.navigation.law.value!r}")
        if not 1 <= int(self.max_neighbours) <= 256:
            raise InputError(f"max_neighbours: expected 1 to 256, found {self.max_neighbours!r}")


@dataclass
class TrafficResult:
    """What :func:`simulate_traffic` measured.

    Attributes
    ----------
    pairs : pandas.DataFrame
        One row per pair ``(i, j)``, ``i < j``, that was in conflict or came within three safety radii
        within the cylinder's height: ``conflict``, ``los``, ``nmac`` (bool) and ``min_separation_m`` (the
        least horizontal separation within the cylinder's height; inf if never).
    aircraft : pandas.DataFrame
        One row per aircraft: ``name``, ``equipped``, ``created_s``, ``arrived_s`` (NaN if not),
        ``flown_m``, ``route_m``, ``path_stretch`` (flown over the route's length where it arrived; over the
        straight distance from its first to its last position elsewhere, as ``pncag bluesky`` measures it),
        ``delay_s``, ``resolving_s``, ``fallbacks``.
    simulated_s, wall_s : float
        Simulated time and wall time of the run [s] (compilation excluded).
    steps : int
    tracks : ndarray, shape (T, N, 3), float32, or None
        Positions every ``record_every`` seconds (NaN where an aircraft does not exist).
    track_times : ndarray, shape (T,)
    detect_wall_s : float
        Wall time of the detection and decision steps alone [s].
    """

    pairs: pd.DataFrame
    aircraft: pd.DataFrame
    simulated_s: float
    wall_s: float
    steps: int
    config: TrafficConfig
    tracks: np.ndarray | None = None
    track_times: np.ndarray | None = None
    detect_wall_s: float = 0.0
    detections: int = 0

    def summary(self) -> dict:
        """The object of ``pncag traffic --json`` (:data:`TRAFFIC_JSON_KEYS` first)."""
        pairs = self.pairs
        finite = np.isfinite(pairs["min_separation_m"]) if len(pairs) else np.zeros(0, dtype=bool)
        stretch = self.aircraft["path_stretch"].to_numpy(dtype=float)
        out = {
            "aircraft": int(len(self.aircraft)),
            "conflict_pairs": int(pairs["conflict"].sum()) if len(pairs) else 0,
            "los_pairs": int(pairs["los"].sum()) if len(pairs) else 0,
            "nmac_pairs": int(pairs["nmac"].sum()) if len(pairs) else 0,
            "min_separation_m": float(pairs["min_separation_m"][finite].min()) if finite.any() else None,
            "mean_path_stretch": float(np.nanmean(stretch)) if np.isfinite(stretch).any() else None,
            "simulated_s": float(self.simulated_s),
            "wall_s": float(self.wall_s),
            "realtime_factor": float(self.simulated_s / self.wall_s) if self.wall_s > 0 else None,
        }
        out.update(method=self.config.method, arrived=int(np.isfinite(self.aircraft["arrived_s"]).sum()),
                   mean_delay_s=_nanmean(self.aircraft["delay_s"]),
                   fallbacks=int(self.aircraft["fallbacks"].sum()),
                   detection_step_s=self.detect_wall_s / self.detections if self.detections else None)
        return out


def _nanmean(s) -> float | None:
    x = np.asarray(s, dtype=float)
    return float(np.nanmean(x)) if np.isfinite(x).any() else None


@njit(cache=True, parallel=True)
def _rk4_end(S, k1v, k1a, k2v, k2a, k3v, k3a, k4v, k4a, h, alive, out, a_int):
    """The end of an RK4 step ((35)-(38) in Cartesian form, as the loop) and ``integral |a| dt``."""
    w = h / 6.0
    for i in prange(S.shape[0]):
        if not alive[i]:
            for c in range(6):
                out[i, c] = S[i, c]
            continue
        for c in range(3):
            out[i, c] = S[i, c] + w * (k1v[i, c] + 2.0 * k2v[i, c] + 2.0 * k3v[i, c] + k4v[i, c])
            out[i, 3 + c] = S[i, 3 + c] + w * (k1a[i, c] + 2.0 * k2a[i, c] + 2.0 * k3a[i, c] + k4a[i, c])
        n1 = math.sqrt(k1a[i, 0] ** 2 + k1a[i, 1] ** 2 + k1a[i, 2] ** 2)
        n2 = math.sqrt(k2a[i, 0] ** 2 + k2a[i, 1] ** 2 + k2a[i, 2] ** 2)
        n3 = math.sqrt(k3a[i, 0] ** 2 + k3a[i, 1] ** 2 + k3a[i, 2] ** 2)
        n4 = math.sqrt(k4a[i, 0] ** 2 + k4a[i, 1] ** 2 + k4a[i, 2] ** 2)
        a_int[i] += w * (n1 + 2.0 * n2 + 2.0 * n3 + n4)


@njit(cache=True, parallel=True)
def _route_step(S0, S1, h, t, alive, wp, n_wp, wp_i, goal, tol, wp_radius, arrived_t, flown):
    """Waypoints passed and arrivals in one step: the least distance to the current waypoint on the step's
    Hermite path (the loop's arrival test); flown distance (the chord)."""
    for i in prange(S0.shape[0]):
        if not alive[i]:
            continue
        dx, dy, dz = S1[i, 0] - S0[i, 0], S1[i, 1] - S0[i, 1], S1[i, 2] - S0[i, 2]
        flown[i] += math.sqrt(dx * dx + dy * dy + dz * dz)
        k = wp_i[i]
        last = k == n_wp[i] - 1
        gx, gy, gz = wp[i, k, 0], wp[i, k, 1], wp[i, k, 2]
        d, f = segment_min(S0[i, 0] - gx, S0[i, 1] - gy, S0[i, 2] - gz, S0[i, 3], S0[i, 4], S0[i, 5],
                           S1[i, 0] - gx, S1[i, 1] - gy, S1[i, 2] - gz, S1[i, 3], S1[i, 4], S1[i, 5], h)
        if last:
            if d <= tol:
                arrived_t[i] = t + f * h
        elif d <= wp_radius:
            wp_i[i] = k + 1
            goal[i, 0], goal[i, 1], goal[i, 2] = wp[i, k + 1, 0], wp[i, k + 1, 1], wp[i, k + 1, 2]


def _python_policy(c: TrafficConfig, goal: np.ndarray, speed0: np.ndarray, R_res: float):
    """The NumPy policy of a method the engine decides in Python (DAIDALUS's, from the table of methods),
    reset for the traffic: its preferred velocity is toward each aircraft's current waypoint (``goal``, which
    the route updates in place), at its initial speed. ``daidalus-cylinder`` resolves against the cylinder
    times the resolution margin (``R_res``, and the height times the same), ``daidalus`` and
    ``daidalus-pilot`` against DO-365 well clear.

    It turns only, as PNCAG does in this engine. With vertical resolutions, two aircraft at one level both
    take the same sense (the nearer of up and down is up for both) and climb together: on 50 aircraft
    (seed 1) that lost 4 of 10 conflict pairs that turns alone keep.
    """
    from ..model.options import GuidanceConfig
    from ..policies.base import PolicyContext
    from ..policies.registry import resolve

    N = len(goal)
    H_res = c.half_height * c.resolution_margin
    policy = resolve(c.method).policy(GuidanceConfig(safety_radius=R_res, half_height=H_res,
                                                     avoidance_plane="horizontal"))
    policy.reset(PolicyContext(goal=goal, safety_radius=np.full(N, R_res), nominal_speed=speed0, limits=c.limits,
                               navigation=c.navigation, dt=c.dt, half_height=np.full(N, H_res)))
    return policy


def _pncag_terms(c: TrafficConfig) -> tuple[float, bool, float, float, float, bool, bool, float]:
    """``(time_constant, one_sided, side_release, resolution_margin, graze_tolerance, reachable_side,
    union_fallback, yield_rate)`` of the PNCAG the engine flies (:data:`pncag.model.options.ROBUST_TERMS` but
    ``reachable_sense``, (R8), which acts in the vertical plane only): the robust PNCAG's (R1) to (R7) from its
    entry in the table of methods (:mod:`pncag.policies.registry`), the paper's (inf, False, inf, 1, 0, False,
    False, inf) otherwise."""
    if c.method != "pncag-robust":
        return math.inf, False, math.inf, 1.0, 0.0, False, False, math.inf
    from ..policies.registry import resolve

    options = resolve(c.method).options()
    return (float(options.time_constant), bool(options.one_sided), float(options.side_release),
            float(options.resolution_margin), float(options.graze_tolerance), bool(options.reachable_side),
            bool(options.union_fallback), float(options.yield_rate))


def _decide_policy(policy, t: float, S: np.ndarray, active: np.ndarray, nb: np.ndarray, nb_n: np.ndarray,
                   vcmd: np.ndarray, resolving: np.ndarray) -> None:
    """One detection's decisions by a NumPy policy: each active aircraft against its neighbours (NaN in the
    unused slots, which the policy skips); the velocity command goes to ``vcmd``, held to the next detection
    and tracked as MVP's is."""
    N, kmax = nb.shape
    p, v = S[:, :3].copy(), S[:, 3:].copy()
    p_T = np.full((N, kmax, 3), np.nan)
    v_T = np.full((N, kmax, 3), np.nan)
    ii, kk = np.nonzero(np.arange(kmax)[None, :] < nb_n[:, None])
    p_T[ii, kk] = p[nb[ii, kk]]
    v_T[ii, kk] = v[nb[ii, kk]]
    decision = policy.decide(t, p, v, p_T, v_T, active)
    resolving[:] = decision.resolving & active
    vcmd[:] = np.where(resolving[:, None], decision.velocity, v)


def _warm() -> None:
    """Compile every kernel on two aircraft (numba caches them on disk)."""
    tr = Traffic(np.array([[0.0, 0.0, 0.0], [20000.0, 0.0, 0.0]]), np.array([[100.0, 0.0, 0.0], [-100.0, 0.0, 0.0]]),
                 np.array([[[40000.0, 0.0, 0.0]], [[-20000.0, 0.0, 0.0]]]), np.array([1, 1]), 0.0, True)
    for m in ("pncag", "mvp"):
        simulate_traffic(tr, TrafficConfig(method=m, safety_radius=1000.0, sensor_range=30000.0), duration=3.0)


def check_traffic_run(aircraft: int, duration: float, dt: float) -> None:
    """The bounds of one run, checked before it starts: at most :data:`MAX_AIRCRAFT` aircraft and
    :data:`MAX_STEPS` steps of ``dt``."""
    check_positive("duration", duration)
    if aircraft > MAX_AIRCRAFT:
        raise InputError(f"aircraft: expected at most {MAX_AIRCRAFT:,} aircraft in one run, found {aircraft:,}")
    steps = duration / dt
    if steps > MAX_STEPS:
        raise InputError(f"duration: expected at most {MAX_STEPS:,} steps of dt = {dt:g} s "
                         f"({MAX_STEPS * dt:,.0f} s), found {duration:g} s ({steps:.3g} steps)")


def simulate_traffic(traffic: Traffic, config: TrafficConfig | None = None, *, duration: float = 3600.0,
                     progress: Callable[[float, float], None] | None = None, record_every: float | None = None,
                     threads: int | None = None) -> TrafficResult:
    """Fly ``traffic`` for ``duration`` seconds, or until every aircraft has arrived (see the module docs).

    ``progress(t, duration)`` is called every simulated minute; ``record_every`` [s] keeps the positions
    for the plan view and the animation; ``threads`` sets numba's thread count for the run.
    """
    config = config or TrafficConfig()
    check_traffic_run(len(traffic), duration, config.dt)
    if threads is not None:
        import numba

        previous = numba.get_num_threads()
        numba.set_num_threads(int(threads))
        try:
            return simulate_traffic(traffic, config, duration=duration, progress=progress, record_every=record_every)
        finally:
            numba.set_num_threads(previous)
    N = len(traffic)
    c = config
    lim = c.limits
    dt = c.dt
    n_steps = int(math.ceil(duration / dt - 1e-9))
    every = int(round(c.detect_every / dt))
    method = METHODS[c.method]
    a_lim = float(lim.accel_limit) if np.ndim(lim.accel_limit) == 0 else None
    if a_lim is None:
        raise InputError("limits.accel_limit: expected one number for the traffic, found one per aircraft")
    nav = c.navigation
    nav_gain = 0.2 if nav.gain is None else float(nav.gain)
    envelope = lim.min_speed_ratio > 0.0 or math.isfinite(lim.max_speed_ratio)
    speed0 = np.linalg.norm(traffic.velocity, axis=1)
    v_min = lim.min_speed_ratio * speed0
    v_max = lim.max_speed_ratio * speed0

    S = np.zeros((N, 6))
    S[:, :3] = traffic.position
    S[:, 3:] = traffic.velocity
    S1 = S.copy()
    alive = np.zeros(N, dtype=bool)
    exists = np.zeros(N, dtype=bool)  # created, not yet arrived
    gone = np.zeros(N, dtype=bool)
    wp = np.nan_to_num(traffic.waypoints)
    wp_i = np.zeros(N, dtype=np.int64)
    goal = wp[:, 0].copy()
    arrived_t = np.full(N, np.nan)
    flown = np.zeros(N)
    a_int = np.zeros(N)
    resolving_s = np.zeros(N)
    mode = np.zeros(N, dtype=np.int8)
    target = -np.ones(N, dtype=np.int64)
    side = -np.ones(N)
    chose_nearer = np.ones(N, dtype=np.bool_)  # (R3) releases only a side chosen as the target's nearer
    fallbacks = np.zeros(N, dtype=np.int64)
    union = np.zeros(N, dtype=np.bool_)  # (R6): the PNCAG aircraft that fly the velocity outside the union
    partners = -np.ones((N, MAX_PARTNERS), dtype=np.int64)
    vcmd = traffic.velocity.copy()
    last_vx, last_vy = traffic.velocity[:, 0].copy(), traffic.velocity[:, 1].copy()  # (R7): at the last decision
    resolving = np.zeros(N, dtype=bool)
    kmax = int(c.max_neighbours)
    nb = np.zeros((N, kmax), dtype=np.int64)
    nb_d = np.zeros((N, kmax))
    nb_n = np.zeros(N, dtype=np.int64)
    slot_min = np.full((N, kmax), np.inf)
    slot_los = np.zeros((N, kmax), dtype=bool)
    slot_nmac = np.zeros((N, kmax), dtype=bool)
    slot_conflict = np.zeros((N, kmax), dtype=bool)
    stage_p = [np.zeros((N, 3)) for _ in range(4)]
    stage_v = [np.zeros((N, 3)) for _ in range(4)]
    stage_a = [np.zeros((N, 3)) for _ in range(4)]
    mask = (1 << max(4, int(math.ceil(math.log2(2 * N))))) - 1
    records = []  # per detection interval: (i, j, min, los, nmac, conflict)
    tracks, track_times = [], []
    rec_every = None if record_every is None else max(1, int(round(record_every / dt)))
    nearer = c.side_rule == "nearer"
    tau, one_sided, side_release, law_margin, graze, reachable, union_on, yield_rate = _pncag_terms(c)
    # what the methods resolve against: the configuration's factor, or the method's (R4) where it is larger;
    # the metrics use R_P
    R_res = c.safety_radius * max(c.resolution_margin, law_margin)
    detect_wall = 0.0
    detections = 0
    python_policy = _python_policy(c, goal, speed0, R_res) if method == METHOD_VELOCITY else None
    law_terms = (tau, one_sided)  # (R1) and (R2), in the command
    release = side_release * R_res  # (R3), in the decision
    accel = float(c.limits.accel_limit) if reachable else math.inf  # (R5), in the decision

    def flush():
        """The finished interval's pair records of the current neighbour lists, then cleared."""
        used = np.arange(kmax)[None, :] < nb_n[:, None]
        interesting = used & ((slot_min < _RECORD_RANGE * c.safety_radius) | slot_conflict | slot_los)
        if interesting.any():
            ii, kk = np.nonzero(interesting)
            jj = nb[ii, kk]
            records.append(np.stack([np.minimum(ii, jj), np.maximum(ii, jj), slot_min[ii, kk], slot_los[ii, kk],
                                     slot_nmac[ii, kk], slot_conflict[ii, kk]], axis=1))
            if len(records) >= 256:  # reduce as the run goes: one row per pair
                records[:] = [_reduce(np.concatenate(records))]
        slot_min.fill(np.inf)
        slot_los.fill(False)
        slot_nmac.fill(False)
        slot_conflict.fill(False)

    t0_wall = time.perf_counter()
    t = 0.0
    steps = 0
    for k in range(n_steps):
        born = (~exists) & (~gone) & (traffic.created <= t + 1e-9)
        if born.any():
            exists |= born
        alive = exists & ~gone
        if k % every == 0:
            flush()
            td = time.perf_counter()
            px, py, pz = S[:, 0].copy(), S[:, 1].copy(), S[:, 2].copy()
            vx, vy, vz = S[:, 3].copy(), S[:, 4].copy(), S[:, 5].copy()
            if c.neighbours == "grid":
                start, order, cx, cy = build_grid(px, py, alive, c.sensor_range, mask)
                grid_neighbours(px, py, alive, start, order, cx, cy, mask, c.sensor_range, nb, nb_d, nb_n)
            else:
                all_pairs_neighbours(px, py, alive, c.sensor_range, nb, nb_d, nb_n)
            if method == METHOD_VELOCITY:
                _decide_policy(python_policy, t, S, alive & traffic.equipped, nb, nb_n, vcmd, resolving)
            else:
                decide_all(method, px, py, pz, vx, vy, vz, alive, traffic.equipped, nb, nb_n, mode, target, side,
                           chose_nearer, fallbacks, partners, vcmd, resolving, R_res, c.half_height, c.sensor_range,
                           c.look_ahead, nearer, release, graze, accel, union, union_on, goal, speed0, v_min, v_max,
                           last_vx, last_vy, every * dt, yield_rate)
                last_vx[:], last_vy[:] = vx, vy
            pair_conflicts(px, py, pz, vx, vy, vz, alive, nb, nb_n, c.safety_radius, c.half_height,
                           c.look_ahead, slot_conflict)
            detect_wall += time.perf_counter() - td
            detections += 1
        if rec_every is not None and k % rec_every == 0:
            tracks.append(np.where(alive[:, None], S[:, :3], np.nan).astype(np.float32))
            track_times.append(t)
        h = min(dt, duration - t)
        # RK4: every aircraft's stage, then the accelerations there
        zero = np.zeros((N, 3))
        common = (alive, resolving, method, target, side, goal, R_res, c.nav_constant, dt, vcmd,
                  lim.tracking_time_constant, a_lim, envelope, v_min, v_max, nav_gain, nav.max_turn_rate, law_terms,
                  union)
        V0 = S[:, 3:]
        stage(S, zero, zero, 0.0, h, stage_p[0], stage_v[0], stage_a[0], *common)
        stage(S, V0, stage_a[0], 0.5, h, stage_p[1], stage_v[1], stage_a[1], *common)
        stage(S, stage_v[1], stage_a[1], 0.5, h, stage_p[2], stage_v[2], stage_a[2], *common)
        stage(S, stage_v[2], stage_a[2], 1.0, h, stage_p[3], stage_v[3], stage_a[3], *common)
        _rk4_end(S, V0, stage_a[0], stage_v[1], stage_a[1], stage_v[2], stage_a[2], stage_v[3], stage_a[3], h,
                 alive, S1, a_int)
        resolving_s += np.where(alive & resolving, h, 0.0)
        pair_step(S, S1, alive, nb, nb_n, h, c.safety_radius, c.half_height, NMAC_DISTANCE, NMAC_HEIGHT, slot_min, slot_los,
                  slot_nmac)
        _route_step(S, S1, h, t, alive, wp, traffic.n_waypoints, wp_i, goal, nav.goal_tolerance, c.waypoint_radius,
                    arrived_t, flown)
        S, S1 = S1, S
        gone |= alive & np.isfinite(arrived_t)
        t += h
        steps += 1
        if progress is not None and (k + 1) % max(1, int(round(60.0 / dt))) == 0:
            progress(t, duration)
        if exists.all() and gone.all():
            break
    flush()
    wall = time.perf_counter() - t0_wall
    if records:
        rec = _reduce(np.concatenate(records))
        pairs = pd.DataFrame({"i": rec[:, 0].astype(np.int64), "j": rec[:, 1].astype(np.int64),
                              "min_separation_m": rec[:, 2], "conflict": rec[:, 5] > 0, "los": rec[:, 3] > 0,
                              "nmac": rec[:, 4] > 0})
    else:
        pairs = pd.DataFrame({"i": np.zeros(0, np.int64), "j": np.zeros(0, np.int64), "min_separation_m": [],
                              "conflict": np.zeros(0, bool), "los": np.zeros(0, bool), "nmac": np.zeros(0, bool)})
    route = traffic.route_length
    arrived = np.isfinite(arrived_t)
    straight = np.where(exists, np.linalg.norm(S[:, :3] - traffic.position, axis=1), np.nan)
    nominal = route / speed0
    aircraft = pd.DataFrame({
        "name": traffic.names, "equipped": traffic.equipped, "created_s": traffic.created, "arrived_s": arrived_t,
        "flown_m": flown, "route_m": route,
        "path_stretch": np.where(arrived, flown / np.where(route > 0, route, 1.0),
                                 np.where(straight > 1.0, flown / np.maximum(straight, 1.0), np.nan)),
        "delay_s": np.where(arrived, arrived_t - traffic.created - nominal, np.nan),
        "resolving_s": resolving_s, "accel_integral_mps": a_int, "fallbacks": fallbacks,
    })
    return TrafficResult(pairs=pairs, aircraft=aircraft, simulated_s=t, wall_s=wall, steps=steps, config=config,
                         tracks=np.stack(tracks) if tracks else None,
                         track_times=np.asarray(track_times) if tracks else None,
                         detect_wall_s=detect_wall, detections=detections)
