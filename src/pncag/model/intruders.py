"""How the intruders move: at constant velocity, or along recorded tracks.

The closed loop (:mod:`pncag.sim.loop`) asks an intruder model for
the positions and velocities of all ``M`` intruders at a time ``t``
(seconds from the start of the run). Two models:

* :class:`ConstantVelocityIntruders`: ``p_T(t) = p_T0 + v_T t``, the model
  PNCAG assumes;
* :class:`SampledTrajectories`: positions and velocities at whole steps of a clock (an encounter model's
  trajectories, :mod:`pncag.scenarios.model_encounters`), the cubic Hermite interpolant of both between
  them; its acceleration is linear within a step, so RK4 follows it exactly;
* :class:`TrackedIntruders`: what a tracker reports (:mod:`pncag.model.surveillance`): estimates of
  position and velocity at report times, each available after a latency, extrapolated at constant
  velocity until the next;
* :class:`OtherAircraft`: a scene of aircraft that are each other's intruders, each flying under the
  method (the multi-agent case: :func:`pncag.scenarios.geometries`);
* :class:`RecordedIntruders`: each intruder replays a recorded track (east,
  north positions against time), interpolated with a shape-preserving
  piecewise-cubic Hermite interpolant (PCHIP, :class:`scipy.interpolate.PchipInterpolator`).
  Its position and velocity are continuous and it never overshoots between
  reports. Before the first report and after the last the track is
  extended at the velocity it has there;
* :class:`AppearingIntruders`: another model whose intruders exist only from a time each (an aircraft that
  first appears in a ``.daa`` file after the ownship's first state): absent (NaN) before it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import PchipInterpolator

from ..core.errors import InputError
from .validate import check_vectors

__all__ = ["AppearingIntruders", "IntruderModel", "ConstantVelocityIntruders", "OtherAircraft", "RecordedIntruders",
           "SampledTrajectories", "TrackedIntruders"]


class IntruderModel:
    """Interface: ``state(t) -> (positions (M, 2), velocities (M, 2))`` in m and m/s.

    :meth:`step` gives the states at the four stages of one RK4 step and at its end; by default they are
    read from :meth:`state`, so a recorded track is followed exactly.
    """

    def state(self, t: float) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover - interface
        raise NotImplementedError

    def step(self, p_T: np.ndarray, v_T: np.ndarray, t: float, h: float):
        """``(stages, end)``: the (positions, velocities) at ``t, t + h/2, t + h/2, t + h``, and at ``t + h``."""
        mid = self.state(t + 0.5 * h)
        end = self.state(t + h)
        return ((p_T, v_T), mid, mid, end), end

    def __len__(self) -> int:  # pragma: no cover - interface
        raise NotImplementedError


@dataclass(frozen=True)
class ConstantVelocityIntruders(IntruderModel):
    """Intruders at ``position`` (M, D) [m] at t = 0 flying at ``velocity`` (M, D) [m/s].

    Several intruders per ownship: ``position`` and ``velocity`` of shape (M, K, D). A slot whose position
    is NaN (all its components) is absent: padding where the ownships have fewer than ``K`` intruders.
    """

    position: np.ndarray
    velocity: np.ndarray

    def __post_init__(self) -> None:
        pos = np.asarray(self.position, dtype=float)
        if pos.ndim == 3:
            vel = np.asarray(self.velocity, dtype=float)
            if pos.shape[2] not in (2, 3) or vel.shape != pos.shape:
                raise InputError(f"intruder position, intruder velocity: expected two arrays of one shape (M, K, 2) "
                                 f"or (M, K, 3), found {pos.shape} and {vel.shape}")
            absent = np.all(np.isnan(pos), axis=2)
            for name, arr in (("intruder position", pos), ("intruder velocity", vel)):
                bad = ~absent & ~np.all(np.isfinite(arr), axis=2)
                if bad.any():
                    i, k = (int(x[0]) for x in np.nonzero(bad))
                    raise InputError(f"{name}: expected finite numbers (or a position all NaN for an absent "
                                     f"intruder), found {arr[i, k].tolist()} at ownship {i}, intruder {k}")
            vel = np.where(absent[..., None], np.nan, vel)
            object.__setattr__(self, "position", pos.copy())
            object.__setattr__(self, "velocity", vel)
            return
        position = np.array(check_vectors("intruder position", self.position, dims=(2, 3)))
        object.__setattr__(self, "position", position)
        object.__setattr__(self, "velocity", np.array(check_vectors("intruder velocity", self.velocity, len(position),
                                                                   dims=(position.shape[1],))))

    def __len__(self) -> int:
        return len(self.position)

    def state(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        return self.position + self.velocity * t, self.velocity

    def step(self, p_T: np.ndarray, v_T: np.ndarray, t: float, h: float):
        """The intruder as part of the RK4 state, ``d p_T/dt = v_T``, ``d v_T/dt = 0``: the stages and the end
        of the step from ``p_T`` with the RK4 arithmetic, as the compiled engine integrates it."""
        half = p_T + 0.5 * h * v_T
        end = p_T + (h / 6.0) * (v_T + 2.0 * v_T + 2.0 * v_T + v_T)
        return ((p_T, v_T), (half, v_T), (half, v_T), (p_T + h * v_T, v_T)), (end, v_T)


class RecordedIntruders(IntruderModel):
    """Intruders replaying recorded tracks.

    Parameters
    ----------
    tracks : sequence of (times, positions)
        For each intruder, strictly increasing times [s] (at least 2) and
        east-north(-up) positions (n, 2) or (n, 3) [m]; times are on the simulation clock,
        so ``t = 0`` is the start of the run.

    Notes
    -----
    The PCHIP pieces of all tracks are stacked into one padded array, so
    that :meth:`state` evaluates every intruder at once.
    """

    def __init__(self, tracks) -> None:
        breaks, coefs = [], []
        D = None
        for i, (times, positions) in enumerate(tracks):
            times = np.asarray(times, dtype=float)
            positions = np.asarray(positions, dtype=float)
            D = positions.shape[-1] if D is None and positions.ndim == 2 else D
            if times.ndim != 1 or len(times) < 2 or positions.shape != (len(times), D) or D not in (2, 3):
                raise InputError(
                    f"track {i}: expected n >= 2 times and positions of shape (n, 2) or (n, 3), the same for "
                    f"every track, found {times.shape} and {positions.shape}"
                )
            if not (np.all(np.isfinite(times)) and np.all(np.isfinite(positions))):
                raise InputError(f"track {i}: expected finite times and positions, found NaN or inf")
            if np.any(np.diff(times) <= 0):
                raise InputError(f"track {i}: expected strictly increasing times")
            spline = PchipInterpolator(times, positions, axis=0)
            breaks.append(spline.x)
            coefs.append(spline.c)  # (4, n - 1, 2), highest power first
        if not breaks:
            raise InputError("tracks: expected at least one recorded track, found none")
        M = len(breaks)
        K = max(len(x) for x in breaks)
        self._x = np.full((M, K), np.inf)
        self._c = np.zeros((M, K - 1, 4, D))
        self._n = np.array([len(x) for x in breaks])
        for i, (x, c) in enumerate(zip(breaks, coefs)):
            self._x[i, : len(x)] = x
            self._c[i, : len(x) - 1] = np.moveaxis(c, 0, 1)
        self._start = self._x[:, 0]
        self._end = np.array([x[-1] for x in breaks])

    def __len__(self) -> int:
        return len(self._x)

    def state(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        tc = np.clip(t, self._start, self._end)
        rows = np.arange(len(self._x))
        piece = np.clip((self._x <= tc[:, None]).sum(axis=1) - 1, 0, self._n - 2)
        s = (tc - self._x[rows, piece])[:, None]
        c = self._c[rows, piece]  # (M, 4, D)
        p = ((c[:, 0] * s + c[:, 1]) * s + c[:, 2]) * s + c[:, 3]
        v = (3.0 * c[:, 0] * s + 2.0 * c[:, 1]) * s + c[:, 2]
        return p + v * (t - tc)[:, None], v


class SampledTrajectories(IntruderModel):
    """Trajectories given by positions ``p`` and velocities ``v`` (M, K, D) at times ``t0 + k * step``.

    Between two samples the path is the cubic Hermite interpolant of both ends' positions and velocities;
    before the first sample and after the last it continues at constant velocity.
    :meth:`kinematics` gives the acceleration too (linear within a step).
    """

    def __init__(self, p, v, step: float = 1.0, t0: float = 0.0) -> None:
        p = np.asarray(p, dtype=float)
        v = np.asarray(v, dtype=float)
        if p.ndim != 3 or p.shape != v.shape or p.shape[1] < 2 or p.shape[2] not in (2, 3):
            raise InputError(f"trajectories: expected positions and velocities of the same shape (M, K >= 2, 2 or 3), "
                             f"found {p.shape} and {v.shape}")
        if not (np.all(np.isfinite(p)) and np.all(np.isfinite(v))):
            raise InputError("trajectories: expected finite positions and velocities, found NaN or inf")
        if not (math.isfinite(step) and step > 0):
            raise InputError(f"trajectories: expected a step > 0 s, found {step!r}")
        self.p, self.v, self.step_s, self.t0 = p, v, float(step), float(t0)

    def __len__(self) -> int:
        return len(self.p)

    def pieces(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Every piece's cubic ``x(s) = x0 + s (m0 + s (c2 + s c3))`` in the step's fraction ``s``:
        ``(x0, m0, c2, c3)``, each (M, K - 1, D), ``m0`` the velocity times the step."""
        h = self.step_s
        p0, p1 = self.p[:, :-1], self.p[:, 1:]
        m0, m1 = h * self.v[:, :-1], h * self.v[:, 1:]
        return p0, m0, 3.0 * (p1 - p0) - 2.0 * m0 - m1, 2.0 * (p0 - p1) + m0 + m1

    def kinematics(self, t: float, within: float | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Positions, velocities and accelerations at ``t``, each (M, D).

        ``within`` picks the piece by another time: the end of an integration step takes the step's piece,
        as the acceleration jumps at a sample (the path and its velocity do not).
        """
        K = self.p.shape[1]
        h = self.step_s
        x = (t - self.t0) / h
        if x < 0.0 or x > K - 1:  # outside the samples: constant velocity from the nearer end
            j, ds = (0, x) if x < 0.0 else (K - 1, x - (K - 1))
            vel = self.v[:, j]
            return self.p[:, j] + vel * (ds * h), vel, np.zeros_like(vel)
        xk = x if within is None else (within - self.t0) / h
        k = int(min(max(math.floor(xk + 1e-9), 0), K - 2))
        s = x - k
        p0, p1 = self.p[:, k], self.p[:, k + 1]
        m0, m1 = h * self.v[:, k], h * self.v[:, k + 1]
        c2 = 3.0 * (p1 - p0) - 2.0 * m0 - m1
        c3 = 2.0 * (p0 - p1) + m0 + m1
        pos = p0 + s * (m0 + s * (c2 + s * c3))
        vel = (m0 + s * (2.0 * c2 + 3.0 * s * c3)) / h
        acc = (2.0 * c2 + 6.0 * s * c3) / (h * h)
        return pos, vel, acc

    def state(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        pos, vel, _ = self.kinematics(t)
        return pos, vel


class TrackedIntruders(IntruderModel):
    """A tracker's estimates as the avoidance method sees them.

    ``p``, ``v`` (M, K, D): the estimates at the report times ``k * period`` (k = 0 .. K-1), each known
    from ``k * period + latency`` on and extrapolated at its velocity: at time ``t`` the method sees
    ``p[k] + v[k] (t - k period)`` with the latest ``k`` known by ``t`` (the first estimate before that).
    """

    def __init__(self, p, v, period: float, latency: float = 0.0) -> None:
        p = np.asarray(p, dtype=float)
        v = np.asarray(v, dtype=float)
        if p.ndim != 3 or p.shape != v.shape or p.shape[2] not in (2, 3):
            raise InputError(f"tracks: expected estimates of the same shape (M, K, 2 or 3), found {p.shape} and "
                             f"{v.shape}")
        if not (math.isfinite(period) and period > 0 and math.isfinite(latency) and latency >= 0):
            raise InputError(f"tracks: expected a period > 0 s and a latency >= 0 s, found {period!r}, {latency!r}")
        self.p, self.v, self.period, self.latency = p, v, float(period), float(latency)

    def __len__(self) -> int:
        return len(self.p)

    def report(self, t: float) -> int:
        """The index of the latest estimate known at ``t``."""
        k = math.floor((t - self.latency) / self.period + 1e-9)
        return int(min(max(k, 0), self.p.shape[1] - 1))

    def state(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        k = self.report(t)
        return self.p[:, k] + self.v[:, k] * (t - k * self.period), self.v[:, k]


class OtherAircraft(IntruderModel):
    """A scene: the intruders of each ownship are other ownships of the same run.

    Intruder ``k`` of ownship ``i`` is ownship ``others[i, k]`` (-1: no intruder in that slot). The closed
    loop integrates every aircraft at once, so each RK4 stage sees the others' states at that stage; an
    aircraft that has arrived at its goal leaves the scene (its slots become absent, NaN).

    Parameters
    ----------
    others : array_like of int, shape (M, K)
        Default (:meth:`all_pairs`): every other aircraft.
    equipped : array_like of bool, shape (M,), optional
        The aircraft that fly the method (default all); the others only navigate, and are non-cooperative
        intruders for the rest.
    """

    def __init__(self, others, equipped=None) -> None:
        others = np.asarray(others)
        if others.ndim != 2 or not np.issubdtype(others.dtype, np.integer):
            raise InputError(f"others: expected integers of shape (M, K), found {others.dtype} of shape {others.shape}")
        M = len(others)
        if np.any((others < -1) | (others >= M)) or np.any(others == np.arange(M)[:, None]):
            raise InputError(f"others: expected indices of other aircraft in [0, {M}) (or -1), and none its own")
        self.others = others.astype(np.int64)
        fly = np.ones(M, dtype=bool) if equipped is None else np.asarray(equipped)
        if fly.shape != (M,) or fly.dtype != bool:
            raise InputError(f"equipped: expected {M} booleans, one per aircraft, found {fly.dtype} of shape "
                             f"{fly.shape}")
        self.equipped = fly.copy()

    @classmethod
    def all_pairs(cls, M: int, equipped=None) -> "OtherAircraft":
        """Each of ``M`` aircraft against the ``M - 1`` others, in index order."""
        if M < 2:
            raise InputError(f"aircraft: expected at least 2 in a scene, found {M}")
        idx = np.arange(M)
        return cls(np.array([np.delete(idx, i) for i in idx]), equipped)

    def __len__(self) -> int:
        return len(self.others)

    def gather(self, p: np.ndarray, v: np.ndarray, present: np.ndarray):
        """The intruders' positions and velocities (M, K, D) from the ownships' ``p``, ``v`` (M, D): NaN where
        the slot is empty or the aircraft is not ``present``."""
        j = np.maximum(self.others, 0)
        gone = (self.others < 0) | ~present[j]
        return np.where(gone[..., None], np.nan, p[j]), np.where(gone[..., None], np.nan, v[j])

    def state(self, t: float):  # pragma: no cover - the loop gathers instead
        raise InputError("OtherAircraft: the intruders are the loop's own aircraft; simulate() gathers them")


@dataclass(frozen=True)
class AppearingIntruders(IntruderModel):
    """The intruders of ``model``, each absent (position and velocity NaN) before its time ``start`` [s]
    (M,) and ``model``'s from then on. An absent intruder is neither avoided nor scored: the loop holds a
    single intruder's method off while it is absent and skips the pair's separation, as for an aircraft
    that has left a scene."""

    model: IntruderModel
    start: np.ndarray

    def __post_init__(self) -> None:
        start = np.asarray(self.start, dtype=float)
        if start.shape != (len(self.model),) or np.any(np.isnan(start)):
            raise InputError(f"start: expected one time per intruder ({len(self.model)}), found {start.tolist()}")
        object.__setattr__(self, "start", start)

    def __len__(self) -> int:
        return len(self.model)

    def _mask(self, t: float, p: np.ndarray, v: np.ndarray):
        absent = (t < self.start).reshape((-1,) + (1,) * (p.ndim - 1))
        return np.where(absent, np.nan, p), np.where(absent, np.nan, v)

    def state(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        return self._mask(t, *self.model.state(t))

    def step(self, p_T: np.ndarray, v_T: np.ndarray, t: float, h: float):
        """``model``'s step from its own state at ``t`` (an absent intruder has none in ``p_T``), masked at each
        stage's time."""
        stages, end = self.model.step(*self.model.state(t), t, h)
        times = (t, t + 0.5 * h, t + 0.5 * h, t + h)
        return tuple(self._mask(s, *x) for s, x in zip(times, stages)), self._mask(t + h, *end)
