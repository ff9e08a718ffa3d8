"""One result type for every simulator: per-encounter arrays, optional trajectories.

:func:`pncag.sim.loop.simulate` (the NumPy closed loop, any policy), :func:`pncag.sim.encounter.simulate_encounters`
(PNCAG in it, from :class:`~pncag.model.GuidanceConfig`) and :func:`pncag.sim.batch.simulate_batch` (the
compiled engine) all return a :class:`SimulationResult`. A batch of one is still a batch: every field is an
array over the encounters.

The summary names of :data:`COLUMNS` are the ones that ``pncag batch``, ``pncag compare``, the reports
and the JSON outputs use.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace

import numpy as np

from ..core.geometry import avoidance_angle, avoidance_side
from ..core.guidance import Mode
from ..metrics import loss_of_separation, near_mid_air_collision

__all__ = ["COLUMNS", "COLUMNS_3D", "SimulationResult", "Trajectories"]

#: attribute -> column of :meth:`SimulationResult.to_pandas` (SI units in the suffix)
COLUMNS = {
    "min_separation": "min_separation_m",
    "t_min_separation": "t_min_separation_s",
    "avoidance_time": "avoidance_time_s",
    "avoidance_entries": "avoidance_entries",
    "avoidance_exits": "avoidance_exits",
    "accel_integral": "accel_integral_mps",
    "max_accel": "max_accel_mps2",
    "max_avoidance_accel": "max_avoidance_accel_mps2",
    "max_cross_track": "max_cross_track_m",
    "arrival_time": "arrival_time_s",
    "final_speed": "final_speed_mps",
    "nav_constant": "nav_constant",
    "xi_0": "xi_0_rad",
    "theta_travel": "theta_travel_rad",
    "gain_fallbacks": "gain_fallbacks",
    "well_clear_violation": "well_clear_violation",
    "steps": "steps",
    "end_time": "end_time_s",
}

#: attribute -> column of the 3-D results, added to :data:`COLUMNS` where a run is 3-D
COLUMNS_3D = {
    "half_height": "half_height_m",
    "min_horizontal_separation": "min_horizontal_separation_m",
    "vertical_separation_at_min": "vertical_separation_at_min_m",
}


@dataclass(frozen=True)
class Trajectories:
    """Sampled time series of some encounters of a run.

    Attributes
    ----------
    index : ndarray of int, shape (k,)
        Which encounters of the run (rows of the result) these are.
    t : ndarray, shape (n,)
        Sample times [s], shared.
    state : ndarray, shape (k, n, 8) or (k, n, 12)
        ``[p, v, p_T, v_T]`` at each sample (:mod:`pncag.core.dynamics`), 2 or 3 components each; NaN after
        an encounter ended.
    mode : ndarray of int8, shape (k, n)
        :class:`~pncag.core.guidance.Mode` from each sample on (avoidance = the policy is resolving).
    accel : ndarray, shape (k, n)
        Commanded acceleration [m/s^2]: in 2-D its signed component along the counter-clockwise normal of
        ``v_rel`` in avoidance, of ``v`` in navigation; in 3-D the size of its component normal to them.
    samples : ndarray of int, shape (k,)
        Number of valid samples of each.
    intruders : ndarray, shape (k, n, K, 2 D), or None
        With several intruders: ``[p_T, v_T]`` of every one (NaN where absent); ``state`` holds the first.
    """

    index: np.ndarray
    t: np.ndarray
    state: np.ndarray
    mode: np.ndarray
    accel: np.ndarray
    samples: np.ndarray
    intruders: np.ndarray | None = None

    def row(self, i: int) -> int:
        """The row of encounter ``i`` of the run, or a KeyError naming it."""
        hits = np.flatnonzero(self.index == i)
        if hits.size == 0:
            raise KeyError(f"encounter {i} was not recorded (recorded: {self.index.tolist()})")
        return int(hits[0])

    def series(self, i: int) -> dict[str, np.ndarray]:
        """The valid samples of encounter ``i``: ``t``, ``p``, ``v``, ``p_T``, ``v_T``, ``mode``, ``accel``."""
        j = self.row(i)
        n = int(self.samples[j])
        y = self.state[j, :n]
        D = self.dimensions
        return {"t": self.t[:n], "p": y[:, 0:D], "v": y[:, D:2 * D], "p_T": y[:, 2 * D:3 * D],
                "v_T": y[:, 3 * D:4 * D], "mode": self.mode[j, :n], "accel": self.accel[j, :n]}

    @property
    def dimensions(self) -> int:
        """2 or 3: the state holds ``[p, v, p_T, v_T]`` of that many components each."""
        return self.state.shape[-1] // 4

    def theta(self, i: int, safety_radius: float) -> np.ndarray:
        """Direction of the collision avoidance vector at each sample [rad]: the tangent latched at the start
        of each avoidance episode, the nearer one outside avoidance."""
        s = self.series(i)
        r, v_rel = s["p_T"] - s["p"], s["v"] - s["v_T"]
        nearer = avoidance_side(r, v_rel)
        side = nearer.copy()
        avoid = s["mode"] == Mode.AVOIDANCE
        for k in range(len(side)):
            if avoid[k] and k > 0 and avoid[k - 1]:
                side[k] = side[k - 1]
        return avoidance_angle(r, safety_radius, side)


@dataclass(frozen=True)
class SimulationResult:
    """Per-encounter results of one run (arrays of shape (M,)), SI units.

    Attributes
    ----------
    policy : str
        The method that flew the run.
    safety_radius : ndarray
        ``R_P`` [m].
    min_separation, t_min_separation : ndarray
        Minimum range [m], on the cubic Hermite path between samples, and its time [s].
    avoidance_time : ndarray
        Time in avoidance (the policy resolving) [s].
    avoidance_entries, avoidance_exits : ndarray of int
    accel_integral : ndarray
        ``integral |a| dt`` [m/s], with the RK4 weights.
    max_accel, max_avoidance_accel : ndarray
        Largest ``|a|`` at the samples [m/s^2], in either mode and in avoidance only (0 without avoidance).
    max_cross_track : ndarray
        Largest distance from the straight line start-goal at the samples [m].
    arrival_time : ndarray
        When the ownship passed closest to its goal, within tolerance [s]; NaN where it did not arrive.
    final_speed : ndarray
        [m/s].
    nav_constant : ndarray
        PNCAG: N of the first avoidance episode; NaN without avoidance or for other methods.
    xi_0 : ndarray
        PNCAG: heading error ``theta - psi_rel`` at the first entry into avoidance [rad]; NaN otherwise.
    theta_travel : ndarray
        PNCAG: ``integral |theta_dot| dt`` over avoidance [rad]; the cost (19) of a constant N is
        ``(K + (1-K) N^2) theta_travel``. 0 for other methods.
    gain_fallbacks : ndarray of int
        PNCAG with the paper's gain: episodes in which (33)-(34) had no root and the direct optimum was
        flown (:mod:`pncag.core.supervisor`).
    well_clear_violation : ndarray of bool
        DO-365 horizontal well clear violated at some sample (:func:`pncag.metrics.horizontal_well_clear_violation`).
    steps : ndarray of int
        Integration steps taken.
    end_time : ndarray
        Time of the last sample [s].
    decisions : int
        (encounter, step) decisions the policy made; ``decision_time_s`` the wall time spent inside it (NaN
        for the compiled engine, whose law is not timed apart).
    trajectories : Trajectories or None
        The recorded encounters, when asked for.
    half_height, min_horizontal_separation, vertical_separation_at_min : ndarray or None
        In 3-D: ``H_P`` of the protection cylinder [m] (the sphere's radius ``R_P`` where none was given),
        the least horizontal separation [m] and the vertical separation at that time [m]; ``min_separation``
        is then the 3-D range. None in 2-D.
    final_position : ndarray, shape (M, D), or None
        The ownship's position at the end of each run [m] (the NumPy loop and the engine on sampled
        trajectories give it).
    cylinder_los, cylinder_nmac : ndarray of bool or None
        In 3-D: the protection cylinder (``R_P``, ``H_P``) and the NMAC cylinder (500 ft, 100 ft) entered
        (:func:`pncag.metrics.cylinder_entered`), at each step's horizontal closest point and its ends;
        :attr:`los` and :attr:`nmac` are these. None in 2-D.
    pair_min_separation, pair_los, pair_nmac : ndarray, shape (M, K), or None
        With several intruders per ownship (:func:`pncag.sim.loop.simulate` with ``K`` intruders, or a scene
        of aircraft, :class:`~pncag.model.intruders.OtherAircraft`): the minimum range to each intruder [m]
        and whether its protection volume (circle or cylinder) and the NMAC volume were entered. The
        per-ownship fields are over all intruders (the least range, any loss). None with one intruder.
    well_clear_time : ndarray, shape (M,), or None
        The time [s] of the first sample in violation of well clear (NaN for none), where the engine
        records it (the NumPy loop and the sampled engine).
    multi_fallbacks : ndarray of int, shape (M,), or None
        PNCAG against several intruders: decisions at which no avoidance direction cleared every cone and
        the fallback of :func:`pncag.core.multi.choose_avoidance` was flown.
    """

    policy: str
    safety_radius: np.ndarray
    min_separation: np.ndarray
    t_min_separation: np.ndarray
    avoidance_time: np.ndarray
    avoidance_entries: np.ndarray
    avoidance_exits: np.ndarray
    accel_integral: np.ndarray
    max_accel: np.ndarray
    max_avoidance_accel: np.ndarray
    max_cross_track: np.ndarray
    arrival_time: np.ndarray
    final_speed: np.ndarray
    nav_constant: np.ndarray
    xi_0: np.ndarray
    theta_travel: np.ndarray
    gain_fallbacks: np.ndarray
    well_clear_violation: np.ndarray
    steps: np.ndarray
    end_time: np.ndarray
    decisions: int = 0
    decision_time_s: float = math.nan
    trajectories: Trajectories | None = field(default=None, repr=False)
    half_height: np.ndarray | None = None
    min_horizontal_separation: np.ndarray | None = None
    vertical_separation_at_min: np.ndarray | None = None
    cylinder_los: np.ndarray | None = None
    cylinder_nmac: np.ndarray | None = None
    final_position: np.ndarray | None = None
    pair_min_separation: np.ndarray | None = None
    pair_los: np.ndarray | None = None
    pair_nmac: np.ndarray | None = None
    multi_fallbacks: np.ndarray | None = None
    well_clear_time: np.ndarray | None = None

    @property
    def dimensions(self) -> int:
        """2 for a planar run, 3 for a run in three dimensions."""
        return 2 if self.min_horizontal_separation is None else 3

    def __len__(self) -> int:
        return len(self.min_separation)

    @property
    def arrived(self) -> np.ndarray:
        """Whether each encounter reached its goal."""
        return ~np.isnan(self.arrival_time)

    @property
    def los(self) -> np.ndarray:
        """Loss of separation: the circle (2-D, :func:`pncag.metrics.loss_of_separation`) or the cylinder
        (3-D, :attr:`cylinder_los`) entered."""
        if self.cylinder_los is not None:
            return np.asarray(self.cylinder_los, dtype=bool)
        return loss_of_separation(self.min_separation, self.safety_radius)

    @property
    def nmac(self) -> np.ndarray:
        """NMAC: horizontal (2-D, :func:`pncag.metrics.near_mid_air_collision`) or the 500 ft by 100 ft
        cylinder (3-D, :attr:`cylinder_nmac`)."""
        if self.cylinder_nmac is not None:
            return np.asarray(self.cylinder_nmac, dtype=bool)
        return near_mid_air_collision(self.min_separation)

    @property
    def time_per_decision_s(self) -> float:
        return self.decision_time_s / self.decisions if self.decisions else math.nan

    def take(self, indices) -> "SimulationResult":
        """The encounters ``indices`` (ints, in that order) as a result of their own, with their trajectories."""
        idx = np.atleast_1d(np.asarray(indices, dtype=int))
        arrays = {f.name: np.asarray(getattr(self, f.name))[idx] for f in fields(self)
                  if f.name not in ("policy", "decisions", "decision_time_s", "trajectories")
                  and getattr(self, f.name) is not None}
        tr = self.trajectories
        if tr is not None:
            rows = [(k, tr.row(int(i))) for k, i in enumerate(idx) if int(i) in set(tr.index.tolist())]
            j = np.array([r for _, r in rows], dtype=int)
            tr = Trajectories(index=np.array([k for k, _ in rows], dtype=int), t=tr.t, state=tr.state[j],
                              mode=tr.mode[j], accel=tr.accel[j], samples=tr.samples[j],
                              intruders=None if tr.intruders is None else tr.intruders[j]) if rows else None
        return replace(self, trajectories=tr, **arrays)

    def split(self) -> list["SimulationResult"]:
        """One result of one encounter for each encounter."""
        return [self.take(i) for i in range(len(self))]

    def to_pandas(self):
        """One row per encounter, with the columns of :data:`COLUMNS` plus ``arrived``, ``los`` and ``nmac``."""
        import pandas as pd

        data = {col: np.asarray(getattr(self, attr)) for attr, col in COLUMNS.items()}
        data.update(safety_radius_m=self.safety_radius, arrived=self.arrived, los=self.los, nmac=self.nmac)
        if self.dimensions == 3:
            data.update({col: np.asarray(getattr(self, attr)) for attr, col in COLUMNS_3D.items()})
        return pd.DataFrame(data)

    def record(self, i: int = 0) -> dict:
        """Encounter ``i`` as a flat dict of plain Python values under the :data:`COLUMNS` names (NaN as None)."""
        out = {}
        for attr, col in COLUMNS.items():
            x = np.asarray(getattr(self, attr))[i].item()
            out[col] = None if isinstance(x, float) and not math.isfinite(x) else x
        out.update(safety_radius_m=float(self.safety_radius[i]), arrived=bool(self.arrived[i]))
        if self.dimensions == 3:
            for attr, col in COLUMNS_3D.items():
                out[col] = np.asarray(getattr(self, attr))[i].item()
        return out

    def plot(self, i: int = 0, title: str | None = None, weight: float | None = None, goal=None):
        """The figure of encounter ``i`` (:func:`pncag.output.figures.plot_encounter`, in 3-D
        :func:`pncag.output.figures.plot_encounter_3d`); it must be recorded."""
        from ..output.figures import plot_encounter, plot_encounter_3d

        draw = plot_encounter_3d if self.dimensions == 3 else plot_encounter
        return draw(self, i, title=title, weight=weight, goal=goal)
