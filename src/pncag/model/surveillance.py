"""Surveillance: the intruder's state as the avoidance method sees it, through a sensor and a tracker.

A :class:`Surveillance` says how reports of the intruder are made: their noise, their period and their
latency. :func:`track` draws the reports from the intruder's true trajectory and runs a Kalman filter
(:class:`filterpy.kalman.KalmanFilter`, nearly-constant-velocity model with white-noise acceleration,
:func:`filterpy.common.Q_discrete_white_noise`) over them. The result is a
:class:`~pncag.model.intruders.TrackedIntruders`: each estimate is known ``latency`` seconds after its
report and extrapolated at constant velocity until the next. Every method flies against the same
estimates.

Three kinds:

* ``perfect``: no sensor; the method sees the truth (:func:`track` returns None).
* ``adsb``: ADS-B reports of position and velocity, the intruder's own navigation solution, at 1 Hz. The
  noise comes from the navigation accuracy categories (RTCA DO-260B, section 2.2.3.2.7.2): ``NACp`` bounds
  the horizontal position error with 95 % probability (EPU: 9 -> 30 m, 8 -> 0.05 NM, 7 -> 0.1 NM, ...),
  ``NACv`` the horizontal velocity error (1 -> 10 m/s, 2 -> 3 m/s, 3 -> 1 m/s, 4 -> 0.3 m/s) and the
  vertical rate error (50, 15, 5, 1.5 ft/s). The altitude is the barometric altitude in 25 ft steps.
  A 95 % bound of a circular Gaussian error is ``2.4477 sigma`` per axis (the Rayleigh quantile), of a
  vertical one ``1.96 sigma``. The default (NACp 8, NACv 1, 0.6 s latency) is the least that DO-260B's
  DAA applications accept.
* ``radar``: an airborne radar on the ownship, measuring range, azimuth and elevation to the intruder
  (Gaussian errors, default 15 m, 1 deg, 1 deg), at 1 Hz, 0.2 s latency, up to 12 km. The filter takes
  the converted position with its covariance rotated into east-north-up. The track starts at the first
  report within range and coasts (predictions only) when the intruder leaves it; before its first
  report the intruder is placed :data:`UNSEEN_DEPTH` below the ownship, where no method sees a conflict.
  The noise is placed about the
  ownship's nominal (own-trajectory) position, since the reports are drawn before the run: an
  approximation where the ownship has left its trajectory, by an error of the order of its deviation
  times the angle noise.

The ADS-B filter's gains do not depend on the reports (linear, with the same noise for every encounter),
so :func:`track` takes them from one :class:`~filterpy.kalman.KalmanFilter` and applies them to all
encounters at once; ``tests/model/test_surveillance.py`` checks that this equals filterpy's
``batch_filter`` encounter by encounter. The radar's noise rotates with the geometry, so its gains differ
from encounter to encounter: :func:`track` evaluates filterpy's predict and update equations for every
encounter at once, report by report (:func:`_radar_filter`), and the test checks them against filterpy's
filter run encounter by encounter.

Each encounter's noise comes from its own stream, ``default_rng([seed, index, 1])``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from filterpy.common import Q_discrete_white_noise
from filterpy.kalman import KalmanFilter

from ..core.errors import InputError
from .intruders import IntruderModel, TrackedIntruders

__all__ = ["SURVEILLANCE", "Surveillance", "adsb_sigmas", "measurement_noise", "track", "track_uncertainty"]

SURVEILLANCE = ("perfect", "adsb", "radar")
_NACP_EPU = {11: 3.0, 10: 10.0, 9: 30.0, 8: 92.6, 7: 185.2, 6: 555.6, 5: 926.0, 4: 1852.0}  # m, 95 %
_NACV = {1: (10.0, 50.0), 2: (3.0, 15.0), 3: (1.0, 5.0), 4: (0.3, 1.5)}  # m/s horizontal, ft/s vertical, 95 %
_RAYLEIGH95 = math.sqrt(-2.0 * math.log(0.05))
_ALT_STEP = 25.0 * 0.3048
#: Where an intruder that no sensor has reported yet is placed: this far below the ownship [m].
UNSEEN_DEPTH = 1.0e7


@dataclass(frozen=True)
class Surveillance:
    """How the intruder is seen (see the module docs); build one with :meth:`named`."""

    kind: str = "perfect"
    period: float = 1.0
    latency: float = 0.0
    nacp: int = 8
    nacv: int = 1
    range_sigma: float = 15.0
    azimuth_sigma: float = math.radians(1.0)
    elevation_sigma: float = math.radians(1.0)
    detection_range: float = math.inf
    accel_sigma: float = 2.0

    def __post_init__(self) -> None:
        if self.kind not in SURVEILLANCE:
            raise InputError(f"surveillance: expected one of {', '.join(SURVEILLANCE)}, found {self.kind!r}")
        for name in ("period", "range_sigma", "azimuth_sigma", "elevation_sigma", "accel_sigma"):
            x = getattr(self, name)
            if not (isinstance(x, (int, float)) and math.isfinite(x) and x > 0):
                raise InputError(f"surveillance.{name}: expected a number > 0, found {x!r}")
        if not (math.isfinite(self.latency) and 0 <= self.latency <= 10):
            raise InputError(f"surveillance.latency: expected a time in [0, 10] s, found {self.latency!r}")
        if not self.detection_range > 0:
            raise InputError(f"surveillance.detection_range: expected a range > 0 m, found {self.detection_range!r}")
        if self.kind == "adsb" and (self.nacp not in _NACP_EPU or self.nacv not in _NACV):
            raise InputError(f"surveillance: expected NACp in {sorted(_NACP_EPU)} and NACv in {sorted(_NACV)}, "
                             f"found {self.nacp!r} and {self.nacv!r}")

    @classmethod
    def named(cls, kind: str) -> "Surveillance":
        """The defaults of ``kind`` (see the module docs)."""
        if kind == "adsb":
            return cls("adsb", period=1.0, latency=0.6)
        if kind == "radar":
            return cls("radar", period=1.0, latency=0.2, detection_range=12000.0)
        return cls(kind)


def adsb_sigmas(nacp: int, nacv: int) -> tuple[float, float, float, float]:
    """Per-axis standard deviations from the categories: horizontal position, altitude (the 25 ft
    quantisation), horizontal velocity, vertical rate [m, m, m/s, m/s]."""
    h_vel, v_vel_fps = _NACV[nacv]
    return (_NACP_EPU[nacp] / _RAYLEIGH95, _ALT_STEP / math.sqrt(12.0), h_vel / _RAYLEIGH95,
            v_vel_fps * 0.3048 / 1.96)


def _filter(period: float, accel_sigma: float, dim_z: int) -> KalmanFilter:
    """filterpy's nearly-constant-velocity filter, state (x, vx, y, vy, z, vz)."""
    kf = KalmanFilter(dim_x=6, dim_z=dim_z)
    F1 = np.array([[1.0, period], [0.0, 1.0]])
    kf.F = np.kron(np.eye(3), F1)
    kf.Q = Q_discrete_white_noise(dim=2, dt=period, var=accel_sigma ** 2, block_size=3, order_by_dim=False)
    return kf


def measurement_noise(s: Surveillance) -> np.ndarray:
    """ADS-B's measurement covariance, state order (x, vx, y, vy, z, vz)."""
    sp, sz, sv, svz = adsb_sigmas(s.nacp, s.nacv)
    return np.diag([sp ** 2, sv ** 2, sp ** 2, sv ** 2, sz ** 2, svz ** 2])


_ORDER = [0, 3, 1, 4, 2, 5]  # (x, y, z, vx, vy, vz) -> (x, vx, y, vy, z, vz)


def adsb_gains(s: Surveillance, reports: int) -> list[np.ndarray]:
    """The filter's gains after each report but the first (it initialises the track), from filterpy."""
    kf = _filter(s.period, s.accel_sigma, 6)
    kf.H = np.eye(6)
    kf.R = measurement_noise(s)
    kf.P = kf.R.copy()
    gains = []
    for _ in range(1, reports):
        kf.predict()
        kf.update(np.zeros(6))
        gains.append(kf.K.copy())
    return gains


def _reports(truth, s: Surveillance, duration: float):
    """The true states at the report times, in 3-D (a planar model at z = 0)."""
    K = int(math.floor(duration / s.period + 1e-9)) + 1
    times = np.arange(K) * s.period
    states = [truth.state(t) for t in times]
    P, V = np.stack([p for p, _ in states], axis=1), np.stack([v for _, v in states], axis=1)
    if P.shape[-1] == 2:
        P, V = (np.concatenate([x, np.zeros(x.shape[:-1] + (1,))], axis=-1) for x in (P, V))
    return times, P, V


def track(truth: IntruderModel, s: Surveillance, duration: float, seed: int, indices,
          ownship: IntruderModel | None = None) -> TrackedIntruders | None:
    """The tracker's estimates of ``truth`` (any intruder model, 2-D or 3-D) over ``[0, duration]`` (see
    the module docs); a planar scene is tracked at zero altitude and its estimates are planar.

    ``indices`` are the encounters' indices (their noise streams'); ``ownship`` (its nominal trajectory, as
    an intruder model) is the radar's position.
    """
    if s.kind == "perfect":
        return None
    planar = truth.state(0.0)[0].shape[-1] == 2
    times, P, V = _reports(truth, s, duration)
    M, K, _ = P.shape
    indices = np.asarray(indices, dtype=np.int64)
    gens = [np.random.default_rng([int(seed), int(i), 1]) for i in indices]
    eps = np.stack([g.standard_normal((K, 6)) for g in gens])  # (M, K, 6)
    if s.kind == "adsb":
        sp, _, sv, svz = adsb_sigmas(s.nacp, s.nacv)
        Z = np.empty((M, K, 6))
        Z[..., 0:2] = P[..., 0:2] + sp * eps[..., 0:2]
        Z[..., 2] = np.round(P[..., 2] / _ALT_STEP) * _ALT_STEP
        Z[..., 3:5] = V[..., 0:2] + sv * eps[..., 3:5]
        Z[..., 5] = V[..., 2] + svz * eps[..., 5]
        Zs = Z[..., _ORDER]
        X = np.empty((M, K, 6))
        X[:, 0] = Zs[:, 0]
        F = _filter(s.period, s.accel_sigma, 6).F
        for k, G in enumerate(adsb_gains(s, K), start=1):
            prior = X[:, k - 1] @ F.T
            X[:, k] = prior + (Zs[:, k] - prior) @ G.T
    else:
        if ownship is None:
            raise InputError("radar: expected the ownship's trajectory (the radar's position), found none")
        O = _reports(ownship, s, duration)[1]
        rel = P - O
        rng_ = np.linalg.norm(rel, axis=2)
        az = np.arctan2(rel[..., 0], rel[..., 1])
        el = np.arcsin(np.clip(rel[..., 2] / np.maximum(rng_, 1e-9), -1.0, 1.0))
        rm = rng_ + s.range_sigma * eps[..., 0]
        azm = az + s.azimuth_sigma * eps[..., 1]
        elm = el + s.elevation_sigma * eps[..., 2]
        ce, se, ca, sa = np.cos(elm), np.sin(elm), np.cos(azm), np.sin(azm)
        Zp = O + np.stack([rm * ce * sa, rm * ce * ca, rm * se], axis=-1)
        # the Jacobian of (r, az, el) -> (east, north, up) at the measurement
        J = np.empty((M, K, 3, 3))
        J[..., 0, 0], J[..., 0, 1], J[..., 0, 2] = ce * sa, rm * ce * ca, -rm * se * sa
        J[..., 1, 0], J[..., 1, 1], J[..., 1, 2] = ce * ca, -rm * ce * sa, -rm * se * ca
        J[..., 2, 0], J[..., 2, 1], J[..., 2, 2] = se, 0.0, rm * ce
        D = np.diag([s.range_sigma ** 2, s.azimuth_sigma ** 2, s.elevation_sigma ** 2])
        Rs = J @ D @ np.swapaxes(J, -1, -2)
        H = np.zeros((3, 6))
        H[0, 0] = H[1, 2] = H[2, 4] = 1.0
        seen = rng_ <= s.detection_range
        X = _radar_filter(Zp, Rs, seen, O[..., 2], s)
    axes = [0, 2] if planar else [0, 2, 4]
    return TrackedIntruders(X[..., axes], X[..., [a + 1 for a in axes]], s.period, s.latency)


def _radar_filter(Zp: np.ndarray, Rs: np.ndarray, seen: np.ndarray, own_z: np.ndarray, s: Surveillance) -> np.ndarray:
    """The radar's tracks (M, K, 6), state (x, vx, y, vy, z, vz): filterpy's ``KalmanFilter.predict`` and
    ``update`` (the Joseph form of the covariance), the same equations evaluated for every encounter at once
    report by report. Encounter ``i``'s track starts at its first report within range with the report's
    position and variances (300 m/s and 30 m/s of velocity uncertainty), and coasts (predictions only) while
    the intruder is out of range; before it starts the intruder is :data:`UNSEEN_DEPTH` below the ownship
    (``own_z``). ``Zp`` (M, K, 3) are the converted reports and ``Rs`` (M, K, 3, 3) their covariances."""
    M, K, _ = Zp.shape
    kf = _filter(s.period, s.accel_sigma, 3)
    F, Q = kf.F, kf.Q
    pos = [0, 2, 4]
    first = np.where(seen.any(axis=1), np.argmax(seen, axis=1), K)
    X = np.zeros((M, K, 6))
    X[..., 4] = own_z - UNSEEN_DEPTH
    x = np.zeros((M, 6))
    P = np.zeros((M, 6, 6))
    eye = np.eye(6)
    for k in range(K):
        start = first == k
        if start.any():
            x[start] = 0.0
            x[np.ix_(start, pos)] = Zp[start, k]
            P[start] = 0.0
            P[start, 0, 0], P[start, 2, 2], P[start, 4, 4] = Rs[start, k, 0, 0], Rs[start, k, 1, 1], Rs[start, k, 2, 2]
            P[start, 1, 1], P[start, 3, 3], P[start, 5, 5] = 300.0 ** 2, 300.0 ** 2, 30.0 ** 2
        going = first < k
        if going.any():
            xg = x[going] @ F.T  # predict
            Pg = F @ P[going] @ F.T + Q
            u = seen[going, k]  # update; out of range, the track coasts
            if u.any():
                xu, Pu, R = xg[u], Pg[u], Rs[going, k][u]
                y = Zp[going, k][u] - xu[:, pos]
                PHT = Pu[:, :, pos]
                S = PHT[:, pos, :] + R
                gain = PHT @ np.linalg.inv(S)
                xu = xu + np.einsum("nij,nj->ni", gain, y)
                KH = np.zeros((len(xu), 6, 6))
                KH[:, :, pos] = gain
                I_KH = eye - KH
                Pu = I_KH @ Pu @ np.swapaxes(I_KH, 1, 2) + gain @ R @ np.swapaxes(gain, 1, 2)
                xg[u], Pg[u] = xu, Pu
            x[going], P[going] = xg, Pg
        live = first <= k
        X[live, k] = x[live]
    return X


def track_uncertainty(s: Surveillance, reports: int = 60) -> dict:
    """The tracker's steady state, from filterpy's filter after ``reports`` reports, at the oldest an
    estimate gets (``latency + period`` after its report, extrapolated at its velocity):

    * ``sigma_h``, ``sigma_v``: the position standard deviations (horizontal per axis, vertical) [m], from
      the filter's covariance propagated without process noise;
    * ``lag_h``, ``lag_v``: the position error per unit of a constant acceleration of the intruder
      [m per m/s^2], from the filter run on a noise-free constantly accelerating track.

    Zeros for perfect surveillance. The radar's are at 5 km, ahead and level.
    """
    if s.kind == "perfect":
        return {"sigma_h": 0.0, "sigma_v": 0.0, "lag_h": 0.0, "lag_v": 0.0}

    def make():
        if s.kind == "adsb":
            kf = _filter(s.period, s.accel_sigma, 6)
            kf.H, kf.R = np.eye(6), measurement_noise(s)
            kf.P = kf.R.copy()
        else:
            kf = _filter(s.period, s.accel_sigma, 3)
            kf.H = np.zeros((3, 6))
            kf.H[0, 0] = kf.H[1, 2] = kf.H[2, 4] = 1.0
            r = 5000.0
            kf.R = np.diag([(r * s.azimuth_sigma) ** 2, s.range_sigma ** 2, (r * s.elevation_sigma) ** 2])
            kf.P = np.diag([kf.R[0, 0], 300.0 ** 2, kf.R[1, 1], 300.0 ** 2, kf.R[2, 2], 30.0 ** 2])
        return kf

    kf = make()
    kf.x = np.zeros(6)
    for k in range(1, reports):
        t = k * s.period
        x, v = 0.5 * t * t, t  # a = 1 m/s^2 on every axis
        kf.predict()
        kf.update(kf.H @ np.array([x, v, x, v, x, v]))
    tau = s.latency + s.period
    F = np.kron(np.eye(3), np.array([[1.0, tau], [0.0, 1.0]]))
    P = F @ kf.P @ F.T
    t = (reports - 1) * s.period
    ahead = F @ kf.x
    truth = 0.5 * (t + tau) ** 2
    return {"sigma_h": float(math.sqrt(max(P[0, 0], P[2, 2]))), "sigma_v": float(math.sqrt(P[4, 4])),
            "lag_h": float(abs(truth - ahead[0])), "lag_v": float(abs(truth - ahead[4]))}
