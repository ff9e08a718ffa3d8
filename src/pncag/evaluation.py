"""Large-scale evaluation: generated encounters through the batch engine, scored.

Each encounter is flown twice by :func:`pncag.sim.batch.simulate_batch`:
unmitigated (navigation only) and under PNCAG. The per-encounter metrics form
a pandas DataFrame (:func:`encounter_table`), written as Parquet by the CLI;
:func:`summarize` gives the rates with 95 % Wilson intervals and the
percentiles of the minimum separation.

Metric definitions
------------------
* ``los`` (loss of separation): minimum separation below ``R_P`` by more
  than :data:`LOS_TOLERANCE` (relative). PNCAG steers the relative path onto
  the tangent of the safety circle, so a resolved encounter grazes ``R_P``
  to within about 1e-8 ``R_P`` of discretisation error; the tolerance keeps
  that from counting as a loss.
* ``nmac``: horizontal separation below 500 ft (152.4 m). The vertical
  criterion (100 ft) joins when the model becomes 3-D.
* ``well_clear_violation``: RTCA DO-365 horizontal well clear, with
  DMOD = HMD* = 4000 ft and modified tau* = 35 s, evaluated at every sample:
  violated when the range is within DMOD, or when the aircraft are closing
  with ``tau_mod = (r^2 - DMOD^2) / (r . v_rel) <= 35 s`` and the predicted
  horizontal miss distance ``|r x v_rel| / |v_rel| <= HMD*``.
* ``arrival_delay_s``: arrival time under PNCAG minus the unmitigated one.
* ``unmitigated_miss_m``: minimum separation of the unmitigated flight.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np
import pandas as pd

from .scenarios.generator import EncounterSet, GeneratedEncounters, generate_encounters
from .sim.batch import BatchResult, check_memory, simulate_batch
from .sim.config import NavigationConfig, SimulationConfig

__all__ = [
    "LOS_TOLERANCE",
    "NMAC_DISTANCE",
    "loss_of_separation",
    "near_mid_air_collision",
    "Evaluation",
    "encounter_table",
    "summarize",
    "wilson_interval",
    "evaluate",
]

LOS_TOLERANCE = 1e-4
NMAC_DISTANCE = 152.4  # 500 ft
_Z95 = 1.959963984540054


def loss_of_separation(min_separation: np.ndarray, safety_radius) -> np.ndarray:
    """Minimum separation below ``R_P`` by more than :data:`LOS_TOLERANCE` (relative)."""
    return np.asarray(min_separation) < np.asarray(safety_radius) * (1.0 - LOS_TOLERANCE)


def near_mid_air_collision(min_separation: np.ndarray) -> np.ndarray:
    """Horizontal minimum separation below :data:`NMAC_DISTANCE` (500 ft)."""
    return np.asarray(min_separation) < NMAC_DISTANCE


def wilson_interval(successes: int, n: int, z: float = _Z95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (95 % by default)."""
    if n <= 0:
        raise ValueError(f"n: expected at least one trial, found {n}")
    p = successes / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    lo = 0.0 if successes == 0 else max(0.0, centre - half)
    hi = 1.0 if successes == n else min(1.0, centre + half)
    return lo, hi


def encounter_table(
    encounters: GeneratedEncounters, mitigated: BatchResult, unmitigated: BatchResult, safety_radius: float
) -> pd.DataFrame:
    """One row per encounter: its parameters and every metric (see the module docs)."""
    return pd.DataFrame(
        {
            "hmd_m": encounters.hmd,
            "t_cpa_s": encounters.t_cpa,
            "ownship_speed_mps": encounters.ownship_speed,
            "intruder_speed_mps": encounters.intruder_speed,
            "relative_heading_rad": encounters.relative_heading,
            "unmitigated_miss_m": unmitigated.min_separation,
            "min_separation_m": mitigated.min_separation,
            "t_min_separation_s": mitigated.t_min_separation,
            "los": loss_of_separation(mitigated.min_separation, safety_radius),
            "nmac": near_mid_air_collision(mitigated.min_separation),
            "well_clear_violation": mitigated.well_clear_violation,
            "avoidance_time_s": mitigated.avoidance_time,
            "accel_integral_mps": mitigated.accel_integral,
            "max_accel_mps2": mitigated.max_accel,
            "max_cross_track_m": mitigated.max_cross_track,
            "arrived": mitigated.arrived,
            "arrival_time_s": mitigated.arrival_time,
            "arrival_delay_s": mitigated.arrival_time - unmitigated.arrival_time,
            "nav_constant": mitigated.nav_constant,
            "avoidance_entries": mitigated.avoidance_entries,
            "steps": mitigated.steps,
        }
    )


def summarize(table: pd.DataFrame) -> dict:
    """Rates (with 95 % Wilson intervals), separation percentiles and mean effort."""
    n = len(table)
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
    out["arrival_delay_mean_s"] = float(np.nanmean(table["arrival_delay_s"])) if table["arrived"].any() else None
    out["repeat_avoidance_rate"] = float((table["avoidance_entries"] > 1).mean())
    return out


@dataclass(frozen=True)
class Evaluation:
    """Result of :func:`evaluate`: the per-encounter table, its summary and the run's cost."""

    table: pd.DataFrame
    summary: dict
    elapsed_s: float
    encounter_steps: int

    @property
    def encounter_steps_per_s(self) -> float:
        return self.encounter_steps / self.elapsed_s if self.elapsed_s > 0 else math.inf


def evaluate(
    n: int,
    seed: int,
    encounter_set: EncounterSet | str = EncounterSet.CONFLICTS,
    *,
    safety_radius: float = 1000.0,
    nav_constant: float | None = None,
    weight: float | None = None,
    accel_limit: float | None = None,
    navigation: NavigationConfig | None = None,
    simulation: SimulationConfig | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> Evaluation:
    """Generate ``n`` encounters from ``seed``, fly them unmitigated and under PNCAG, and score them.

    The memory needed is checked before anything is generated
    (:class:`pncag.sim.batch.MemoryEstimateError`). ``progress`` receives
    ``(done, total)`` in encounters over both passes (unmitigated, then
    under PNCAG).
    """
    simulation = simulation or SimulationConfig()
    n_steps = int(math.ceil(simulation.t_max / simulation.dt - 1e-9))
    check_memory(n, n_steps, extra_bytes=n * 8 * 40)
    encounters = generate_encounters(n, np.random.default_rng(seed), encounter_set, safety_radius)

    def stage(offset: int) -> Callable[[int, int], None] | None:
        if progress is None:
            return None
        return lambda done, total: progress(offset + done, 2 * total)

    t0 = time.perf_counter()
    common = dict(safety_radius=safety_radius, navigation=navigation, simulation=simulation)
    unmitigated = simulate_batch(*encounters.states(), avoidance=False, progress=stage(0), **common)
    mitigated = simulate_batch(
        *encounters.states(), nav_constant=nav_constant, weight=weight, accel_limit=accel_limit,
        progress=stage(n), **common,
    )
    elapsed = time.perf_counter() - t0
    table = encounter_table(encounters, mitigated, unmitigated, safety_radius)
    steps = int(mitigated.steps.sum() + unmitigated.steps.sum())
    return Evaluation(table=table, summary=summarize(table), elapsed_s=elapsed, encounter_steps=steps)
