"""The field's safety metrics, as NumPy functions of results and trajectories, and their intervals.

Every simulator's result is scored here; the batch engine computes the same quantities on the fly
(:mod:`pncag.sim.kernels`), and the test suite checks its streamed values against these functions.

Definitions
-----------
* **Loss of separation** (``los``): minimum separation below ``R_P`` by more than
  :data:`LOS_TOLERANCE` (relative). PNCAG steers the relative path onto the tangent of the safety
  circle, so a resolved encounter grazes ``R_P`` to within about 1e-8 ``R_P`` of discretisation
  error; the tolerance keeps that from counting as a loss.
* **NMAC** (``nmac``): horizontal separation below 500 ft (:data:`NMAC_DISTANCE`, 152.4 m) and, in 3-D,
  vertical separation below 100 ft (:data:`NMAC_HEIGHT`) at the same time: the 500 ft by 100 ft cylinder.
* **Loss of separation in 3-D**: the protection cylinder (``R_P`` horizontally, ``H_P`` vertically) entered
  by more than :data:`LOS_TOLERANCE` on both axes (:func:`cylinder_entered`).
* **DO-365 well clear** (``well_clear_violation``): RTCA DO-365 with
  ``DMOD = HMD* = 4000 ft`` and modified tau ``tau* = 35 s``, at every sample. It is violated when the
  range is within DMOD, or when the aircraft are closing with
  ``tau_mod = (r^2 - DMOD^2) / (r . v_rel) <= tau*`` and the predicted horizontal miss distance
  ``|r x v_rel| / |v_rel| <= HMD*``; in 3-D also the vertical separation within ``ZTHR = 450 ft``
  (:data:`ZTHR`; DO-365 Phase 1 has no vertical time threshold, TCOA* = 0).
* **Rates** come with 95 % Wilson score intervals (:func:`wilson_interval`, from
  :func:`scipy.stats.binomtest`).

References
----------
.. [1] RTCA DO-365, "Minimum Operational Performance Standards for Detect and Avoid Systems", 2017:
   the horizontal well-clear definition (DMOD, HMD*, modified tau).
"""

from __future__ import annotations

import numpy as np

from .core.constants import DMOD, HMD_STAR, NMAC_DISTANCE, NMAC_HEIGHT, TAU_MOD_STAR, ZTHR
from .core.errors import InputError

__all__ = [
    "DMOD",
    "HMD_STAR",
    "LOS_TOLERANCE",
    "NMAC_DISTANCE",
    "NMAC_HEIGHT",
    "TAU_MOD_STAR",
    "ZTHR",
    "DELAY_THRESHOLD_S",
    "cylinder_entered",
    "delayed_share",
    "horizontal_well_clear_violation",
    "well_clear_violation",
    "loss_of_separation",
    "sampled_min_separation",
    "near_mid_air_collision",
    "rate_with_interval",
    "summarize",
    "wilson_interval",
]

LOS_TOLERANCE = 1e-4
#: The delay [s] beyond which an encounter counts as delayed (:func:`delayed_share`), in the reports of
#: ``pncag compare`` and ``pncag campaign``: a mean delay can come from a few encounters, and this says how many
DELAY_THRESHOLD_S = 10.0


def delayed_share(delay, threshold: float = DELAY_THRESHOLD_S) -> float | None:
    """The share of the finite ``delay`` values [s] above ``threshold`` [s]; None where none is finite.

    A NaN delay (an encounter with no delay to measure, such as one that did not arrive) is left out of both
    the count and the total.
    """
    delay = np.asarray(delay, dtype=float)
    delay = delay[np.isfinite(delay)]
    return float(np.mean(delay > threshold)) if len(delay) else None


def sampled_min_separation(r) -> np.ndarray:
    """The least range at the samples of trajectories: ``min |r|`` over the sample axis [m].

    ``r`` has shape (..., n, 2) (line of sight at n samples; NaN samples, after an encounter ended, are
    skipped). The simulators find the minimum between samples too, on the cubic Hermite path of each step, so
    their ``min_separation`` is at most this, and close to it: feed either to :func:`loss_of_separation` and
    :func:`near_mid_air_collision`.
    """
    r = np.asarray(r, dtype=float)
    return np.nanmin(np.hypot(r[..., 0], r[..., 1]), axis=-1)


def loss_of_separation(min_separation, safety_radius) -> np.ndarray:
    """Minimum separation below ``R_P`` by more than :data:`LOS_TOLERANCE` (relative)."""
    return np.asarray(min_separation) < np.asarray(safety_radius) * (1.0 - LOS_TOLERANCE)


def near_mid_air_collision(min_separation) -> np.ndarray:
    """Horizontal minimum separation below :data:`NMAC_DISTANCE` (500 ft)."""
    return np.asarray(min_separation) < NMAC_DISTANCE


def horizontal_well_clear_violation(r, v_rel) -> np.ndarray:
    """DO-365 horizontal well clear violated, sample by sample (see the module docs).

    Parameters
    ----------
    r : ndarray, shape (..., 2)
        Line of sight, intruder minus ownship position [m].
    v_rel : ndarray, shape (..., 2)
        Relative velocity, ownship minus intruder [m/s] (so ``r . v_rel > 0`` is closing).

    Returns
    -------
    ndarray of bool, shape (...)
        Reduce over the sample axis with ``.any(axis=-1)`` for the per-encounter flag.
    """
    r = np.asarray(r, dtype=float)
    v_rel = np.asarray(v_rel, dtype=float)
    R2 = np.einsum("...i,...i->...", r, r)
    dot = np.einsum("...i,...i->...", r, v_rel)
    w2 = np.einsum("...i,...i->...", v_rel, v_rel)
    cross = r[..., 0] * v_rel[..., 1] - r[..., 1] * v_rel[..., 0]
    near = R2 <= DMOD * DMOD
    # tau_mod = (R^2 - DMOD^2) / (r . v_rel) <= tau*, written without the division; HMD = |r x v_rel| / |v_rel|
    closing = (dot > 0.0) & (R2 - DMOD * DMOD <= TAU_MOD_STAR * dot) & (cross * cross <= HMD_STAR**2 * w2)
    return near | closing


def well_clear_violation(r, v_rel) -> np.ndarray:
    """DO-365 well clear violated, sample by sample: :func:`horizontal_well_clear_violation` on the
    horizontal components and, for 3-vectors, the vertical separation within :data:`ZTHR`."""
    r = np.asarray(r, dtype=float)
    v_rel = np.asarray(v_rel, dtype=float)
    horizontal = horizontal_well_clear_violation(r[..., :2], v_rel[..., :2])
    if r.shape[-1] == 3:
        return horizontal & (np.abs(r[..., 2]) <= ZTHR)
    return horizontal


def cylinder_entered(horizontal, vertical, radius, half_height) -> np.ndarray:
    """Whether separations ``horizontal`` and ``vertical`` [m] lie inside the cylinder of ``radius`` and
    ``half_height``, by more than :data:`LOS_TOLERANCE` (relative) on both axes."""
    inside_h = np.asarray(horizontal) < np.asarray(radius) * (1.0 - LOS_TOLERANCE)
    return inside_h & (np.abs(np.asarray(vertical)) < np.asarray(half_height) * (1.0 - LOS_TOLERANCE))


def wilson_interval(successes: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (:meth:`scipy.stats.BinomTestResult.proportion_ci`)."""
    if n <= 0:
        raise InputError(f"n: expected at least one trial, found {n}")
    from scipy.stats import binomtest  # imported here: scipy.stats costs 20 MB, and only the summaries need it

    ci = binomtest(int(successes), int(n)).proportion_ci(confidence_level=confidence, method="wilson")
    return float(ci.low), float(ci.high)


def rate_with_interval(flags) -> tuple[float, list[float]]:
    """The rate of True in ``flags`` and its 95 % Wilson interval."""
    flags = np.asarray(flags, dtype=bool)
    k, n = int(flags.sum()), flags.size
    return k / n, list(wilson_interval(k, n))


def summarize(table) -> dict:
    """The summary of a run, under the names that ``pncag batch``, ``pncag compare`` and their JSON share.

    ``table`` is :meth:`pncag.sim.result.SimulationResult.to_pandas` (with an ``arrival_delay_s`` column
    where there is a baseline): rates with 95 % Wilson intervals (``los``, ``nmac``,
    ``well_clear_violation``), separation percentiles, means of effort, deviation, time in avoidance and
    arrival delay, the share of encounters delayed by more than :data:`DELAY_THRESHOLD_S`
    (``arrival_delayed_share``, :func:`delayed_share`), the arrival rate and the share of encounters with more
    than one avoidance episode.
    """
    n = len(table)
    if n == 0:
        raise InputError("table: expected at least one encounter, found none")
    out: dict = {"n": n}
    for key in ("los", "nmac", "well_clear_violation"):
        k = int(table[key].sum())
        out[f"{key}_rate"] = k / n
        out[f"{key}_rate_ci95"] = list(wilson_interval(k, n))
    sep = table["min_separation_m"].to_numpy()
    for q in (1, 5, 50):
        out[f"min_separation_p{q:02d}_m"] = float(np.percentile(sep, q))
    out["min_separation_min_m"] = float(sep.min())
    out["arrived_rate"] = float(table["arrived"].mean())
    out["avoidance_time_mean_s"] = float(table["avoidance_time_s"].mean())
    out["accel_integral_mean_mps"] = float(table["accel_integral_mps"].mean())
    out["max_cross_track_mean_m"] = float(table["max_cross_track_m"].mean())
    delay = table["arrival_delay_s"].to_numpy(dtype=float) if "arrival_delay_s" in table else np.full(n, np.nan)
    out["arrival_delay_mean_s"] = float(np.nanmean(delay)) if np.isfinite(delay).any() else None
    out["arrival_delayed_share"] = delayed_share(delay)
    out["repeat_avoidance_rate"] = float((table["avoidance_entries"] > 1).mean())
    return out
