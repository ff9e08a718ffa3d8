"""The paper's Cases I-III, reproduced: simulations, figures and tables."""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Callable

from ..core.errors import InputError
from ..model import GuidanceConfig, NavigationConfig, SimulationConfig
from ..model.options import WELL_CLEAR
from ..output import summary_record, write_figure_atomic, write_tables
from ..scenarios.cases import paper_cases, paper_cases_3d
from ..scenarios.model import Scenario
from ..sim.encounter import simulate_encounter, simulate_encounters, simulate_guided
from ..sim.result import SimulationResult

__all__ = ["run_daa", "run_scenario", "run_scenarios", "reproduce",
           "scenario_weight", "write_outputs", "write_runs"]

#: The protection cylinder of a DAIDALUS replay by default: DO-365 well clear, 4,000 ft by 450 ft


def _stderr(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def run_scenario(scenario: Scenario) -> SimulationResult:
    """Simulate one scenario (:func:`pncag.sim.encounter.simulate_encounter` with its options); with several
    obstacles, PNCAG against all of them at once (:func:`pncag.sim.encounter.simulate_guided` on intruders of
    shape (1, K, D))."""
    if not scenario.others:
        return simulate_encounter(scenario.encounter, scenario.guidance, scenario.navigation, scenario.simulation)
    import numpy as np

    from ..model import ConstantVelocityIntruders

    e = scenario.encounter
    obs = [(e.obstacle_position, e.obstacle_velocity), *scenario.others]
    intruders = ConstantVelocityIntruders(np.array([[p for p, _ in obs]], dtype=float),
                                          np.array([[v for _, v in obs]], dtype=float))
    return simulate_guided([e.ownship_position], [e.ownship_velocity], [e.goal], intruders, scenario.guidance,
                           scenario.navigation, scenario.simulation)


def run_scenarios(scenarios: list[Scenario]) -> SimulationResult:
    """Simulate scenarios that share navigation and simulation options side by side: one row each."""
    nav, sim = scenarios[0].navigation, scenarios[0].simulation
    for s in scenarios[1:]:
        if s.navigation != nav or s.simulation != sim:
            raise InputError(f"scenarios: expected the navigation and simulation options of {scenarios[0].name!r} "
                             f"in every scenario, found other ones in {s.name!r}")
    return simulate_encounters([s.encounter for s in scenarios], [s.guidance for s in scenarios], nav, sim)


def run_daa(encounters, guidance: GuidanceConfig | None = None, simulation: SimulationConfig | None = None,
            navigation: NavigationConfig | None = None, method: str = "pncag") -> SimulationResult:
    """Fly ``method`` (PNCAG by default; any method of the registry that ``pncag compare`` flies) in the
    encounters of a ``.daa`` file (:func:`pncag.scenarios.daidalus.daa_encounters`), one per intruder,
    against the intruders' recorded states. ``guidance`` defaults to DO-365 well clear as the protection
    cylinder (:data:`~pncag.model.options.WELL_CLEAR`)."""
    from ..policies.registry import resolve
    from ..sim.loop import simulate

    guidance = guidance or WELL_CLEAR
    if method == "pncag":
        return simulate_guided(encounters.ownship_position, encounters.ownship_velocity, encounters.goal,
                               encounters.intruder_model, guidance, navigation, simulation)
    spec = resolve(method, "compare")
    options = spec.options(guidance)
    return simulate(spec.policy(options), encounters.ownship_position, encounters.ownship_velocity, encounters.goal,
                    encounters.intruder_model, options, navigation=navigation, simulation=simulation, record=True)


def scenario_weight(scenario: Scenario) -> float | None:
    """K of the scenario's gain, where N comes from the cost (19); None for a fixed N."""
    return getattr(scenario.guidance.gain, "weight", None)


def write_outputs(
    scenarios: list[Scenario], results: SimulationResult | list[SimulationResult], out_dir: Path,
    progress: Callable[[str], None] = _stderr,
) -> list[dict]:
    """Write ``case_<name>.png`` for each scenario, then ``results.csv`` and ``results.md``.

    ``results`` holds one row per scenario, in order: one result, or several (a 2-D and a 3-D batch) whose
    rows follow each other.
    """
    batches = [results] if isinstance(results, SimulationResult) else list(results)
    rows = [(res, i) for res in batches for i in range(len(res))]
    if len(rows) != len(scenarios):
        raise InputError(f"results: expected {len(scenarios)} rows, one per scenario, found {len(rows)}")
    entries = [(sc.name, res, i, scenario_weight(sc), sc.encounter.goal) for sc, (res, i) in zip(scenarios, rows)]
    return write_runs(entries, out_dir, progress)


def write_runs(entries, out_dir: Path, progress: Callable[[str], None] = _stderr) -> list[dict]:
    """Write ``case_<name>.png`` for each ``(name, result, row, K or None, goal)``, then ``results.csv`` and
    ``results.md``; returns one summary record per entry (:func:`pncag.output.summary_record`)."""
    import matplotlib.pyplot as plt

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    records = []
    for name, res, i, K, goal in entries:
        fig, _ = res.plot(i, title=f"PNCAG, case {name}", weight=K, goal=goal)
        path = out_dir / f"case_{name}.png"
        write_figure_atomic(fig, path)
        plt.close(fig)
        progress(f"wrote {path}")
        records.append(summary_record(name, res, i, weight=K))
    for path in write_tables(records, out_dir):
        progress(f"wrote {path}")
    return records


def reproduce(
    out_dir: Path,
    *,
    safety_radius: float | None = None,
    nav_constant: float | None = None,
    weight: float | None = None,
    dt: float | None = None,
    progress: Callable[[str], None] = _stderr,
) -> list[dict]:
    """Run Cases I-III and their 3-D variants (:func:`pncag.scenarios.cases.paper_cases_3d`) with the given
    options and write figures and tables to ``out_dir``.

    Returns one summary record per case (see :func:`pncag.output.summary_record`).
    """
    options = dict(safety_radius=safety_radius, nav_constant=nav_constant, weight=weight, dt=dt)
    flat = [s.with_options(**options) for s in paper_cases()]
    climbing = [s.with_options(**options) for s in paper_cases_3d()]
    t0 = time.perf_counter()
    progress(f"simulating cases I, II, III and their 3-D variants (dt = {flat[0].simulation.dt:g} s) ...")
    results = [run_scenarios(flat), run_scenarios(climbing)]
    progress(f"simulated in {time.perf_counter() - t0:.1f} s")
    return write_outputs(flat + climbing, results, out_dir, progress)
