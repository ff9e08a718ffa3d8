"""Large-scale evaluation: generated encounters through the batch engine, scored.

Each encounter is flown twice by :func:`pncag.sim.batch.simulate_batch`:
unmitigated (navigation only) and under PNCAG. The per-encounter metrics form
a pandas DataFrame (:func:`encounter_table`), written as Parquet by the CLI;
:func:`pncag.metrics.summarize` gives the rates with 95 % Wilson intervals and the
percentiles of the minimum separation.

Metric definitions
------------------
* ``los``, ``nmac``, ``well_clear_violation``: as in :mod:`pncag.metrics`.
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

from ..scenarios.generator import EncounterSet, GeneratedEncounters, check_generator_options, generate_encounters
from ..sim.batch import check_memory, compile_engine, simulate_batch
from ..sim.result import SimulationResult
from ..metrics import loss_of_separation, near_mid_air_collision, summarize
from ..model import GuidanceConfig, NavigationConfig, SimulationConfig, check_count, check_seed
from ..model.options import DEFAULT_SAFETY_RADIUS

__all__ = [
    "Evaluation",
    "check_evaluation",
    "fly_3d_conflicts",
    "encounter_table",
    "evaluate",
]

def encounter_table(
    encounters: GeneratedEncounters, mitigated: SimulationResult, unmitigated: SimulationResult, safety_radius: float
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


def check_evaluation(n, encounter_set, safety_radius, simulation: SimulationConfig | None = None,
                     names=("n", "encounter_set", "safety_radius")) -> None:
    """Raise an InputError (naming the option, by ``names``) unless :func:`evaluate` can run with these: the
    generator's options and the memory of both passes. Nothing is drawn or compiled."""
    simulation = simulation or SimulationConfig()
    n, _, _ = check_generator_options(n, encounter_set, safety_radius, names)
    n_steps = int(math.ceil(simulation.t_max / simulation.dt - 1e-9))
    check_memory(n, n_steps, extra_bytes=n * 8 * 40)


def evaluate(
    n: int,
    seed: int,
    encounter_set: EncounterSet | str = EncounterSet.CONFLICTS,
    *,
    guidance: GuidanceConfig | None = None,
    avoidance: bool = True,
    navigation: NavigationConfig | None = None,
    simulation: SimulationConfig | None = None,
    progress: Callable[[int, int], None] | None = None,
    notes: Callable[[str], None] | None = None,
) -> Evaluation:
    """Generate ``n`` encounters from ``seed``, fly them unmitigated and under PNCAG with the guidance
    options ``guidance`` (default the paper's: R_P = 1000 m, N = 3) on the compiled engine, and score them
    (``avoidance=False``: the second pass unmitigated too, the method ``none``).

    The memory needed is checked before anything is generated
    (:class:`pncag.sim.batch.MemoryEstimateError`). ``progress`` receives
    ``(done, total)`` in encounters over both passes (unmitigated, then
    under PNCAG); ``notes`` a line once the encounters are drawn and the planar engine compiled (or loaded
    from numba's cache), with the seconds that took: a draw that fails costs no compile.
    """
    simulation = simulation or SimulationConfig()
    guidance = guidance or GuidanceConfig()
    safety_radius = guidance.safety_radius
    check_evaluation(n, encounter_set, safety_radius, simulation)
    encounters = generate_encounters(n, np.random.default_rng(check_seed("seed", seed)), encounter_set, safety_radius)
    if notes is not None:
        notes(f"engine compiled or loaded from its cache in {compile_engine(('planar',)):.2f} s")

    def stage(offset: int) -> Callable[[int, int], None] | None:
        if progress is None:
            return None
        return lambda done, total: progress(offset + done, 2 * total)

    t0 = time.perf_counter()
    common = dict(navigation=navigation, simulation=simulation)
    unmitigated = simulate_batch(*encounters.states(), GuidanceConfig(safety_radius=safety_radius), avoidance=False,
                                 progress=stage(0), **common)
    mitigated = simulate_batch(*encounters.states(), guidance, avoidance=avoidance, progress=stage(n), **common)
    elapsed = time.perf_counter() - t0
    table = encounter_table(encounters, mitigated, unmitigated, safety_radius)
    steps = int(mitigated.steps.sum() + unmitigated.steps.sum())
    return Evaluation(table=table, summary=summarize(table), elapsed_s=elapsed, encounter_steps=steps)


def fly_3d_conflicts(
    n: int,
    seed: int,
    half_height: float | None = None,
    *,
    safety_radius: float = DEFAULT_SAFETY_RADIUS,
    chunk: int = 100_000,
    engine: bool = True,
    progress: Callable[[int, int], None] | None = None,
) -> dict:
    """Fly ``n`` generated 3-D conflicts (:func:`~pncag.scenarios.generator.generate_encounters_3d`) under
    PNCAG with no acceleration limit, ``chunk`` at a time, on the compiled engine (or, ``engine=False``, in
    the NumPy loop); the counts of the run.

    ``half_height`` is ``H_P`` of the protection cylinder (None: the sphere of ``safety_radius``). Returns
    ``n``, ``los`` (the protection volume entered), ``nmac``, ``arrived``, the least 3-D range and the least
    horizontal separation [m], and the unmitigated LoS count of the same encounters.
    """
    from ..policies import PNCAGPolicy
    from ..scenarios.generator import generate_encounters_3d
    from ..sim.batch import simulate_batch
    from ..sim.loop import simulate

    n = check_count("n", n)
    chunk = check_count("chunk", chunk)
    g = generate_encounters_3d(n, np.random.default_rng(check_seed("seed", seed)), "conflicts", safety_radius,
                               half_height)
    P, V, G, PT, VT = g.states()
    out = dict(n=n, los=0, nmac=0, arrived=0, unmitigated_los=0, min_range_m=math.inf,
               min_horizontal_separation_m=math.inf)
    for lo in range(0, n, chunk):
        s = slice(lo, min(lo + chunk, n))
        options = GuidanceConfig(safety_radius=safety_radius, half_height=half_height)
        if engine:
            r = simulate_batch(P[s], V[s], G[s], PT[s], VT[s], options)
            u = simulate_batch(P[s], V[s], G[s], PT[s], VT[s], options, avoidance=False)
        else:
            r = simulate(PNCAGPolicy(), P[s], V[s], G[s], (PT[s], VT[s]), options)
            # unmitigated: a sensor that sees nothing
            u = simulate(PNCAGPolicy(detection_range=1.0), P[s], V[s], G[s], (PT[s], VT[s]), options)
        out["los"] += int(r.los.sum())
        out["nmac"] += int(r.nmac.sum())
        out["arrived"] += int(r.arrived.sum())
        out["unmitigated_los"] += int(u.los.sum())
        out["min_range_m"] = min(out["min_range_m"], float(r.min_separation.min()))
        out["min_horizontal_separation_m"] = min(out["min_horizontal_separation_m"],
                                                 float(r.min_horizontal_separation.min()))
        if progress is not None:
            progress(s.stop, n)
    return out
