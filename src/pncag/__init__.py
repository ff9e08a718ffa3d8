"""pncag: proportional-navigation collision avoidance guidance (Han & Bang, 2004).

Layers, bottom up:

* :mod:`pncag.core` - pure numerical core: geometry, guidance law, gains,
  the supervisor (Table 1), navigation, dynamics (SI units, radians, batched NumPy arrays);
* :mod:`pncag.policies` - avoidance methods behind one interface: PNCAG
  and the baselines (VO, ORCA, MVP, potential field);
* :mod:`pncag.model` - what a run is about: encounters, intruder models,
  options and their validation;
* :mod:`pncag.sim` - the encounter simulator, the closed-loop gain
  optimiser, the batched engine and the policy simulator;
* :mod:`pncag.scenarios` - the paper's cases, TOML scenario files, the
  encounter generator and recorded ADS-B tracks;
* :mod:`pncag.experiments` - the experiments: the paper's reproduction, the comparison, the evaluation,
  the campaign on an encounter model (and its Dask runner), traffic, benchmarks;
* :mod:`pncag.output` - what they write: atomic files, tables, figures, animations;
* :mod:`pncag.cli` - the command line, which parses and calls; :mod:`pncag.integrations` - BlueSky.

The folders and what each holds: docs/layout.md.
"""

__version__ = "0.1.0"

import importlib

#: The public names and the modules they come from, imported when first used (PEP 562): ``import pncag``
#: stays light, so the command line starts quickly and a Ctrl-C during its start is its own to handle.
_LAZY = {
    "closed_form_optimum": ".core.gains",
    "paper_optimal_nav_constant": ".core.gains",
    "Mode": ".core.guidance",
    "pncag_command": ".core.guidance",
    "NavigationLaw": ".core.navigation",
    "paper_case": ".scenarios.cases",
    "paper_cases": ".scenarios.cases",
    "ScenarioError": ".scenarios.files",
    "load_scenario": ".scenarios.files",
    "Scenario": ".scenarios.model",
    "DirectOptimalGain": ".model",
    "Encounter": ".model",
    "FixedGain": ".model",
    "GuidanceConfig": ".model",
    "NavigationConfig": ".model",
    "PaperOptimalGain": ".model",
    "SimulationConfig": ".model",
    "simulate_encounter": ".sim.encounter",
    "simulate_encounters": ".sim.encounter",
    "simulate": ".sim.loop",
    "SimulationResult": ".sim.result",
    "Trajectories": ".sim.result",
    "compare_optimal_gains": ".sim.tuning",
    "direct_optimal_nav_constant": ".sim.tuning",
}


def __getattr__(name: str):
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name], __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'pncag' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_LAZY))


__all__ = [
    "__version__",
    "DirectOptimalGain",
    "Encounter",
    "FixedGain",
    "GuidanceConfig",
    "Mode",
    "NavigationConfig",
    "NavigationLaw",
    "PaperOptimalGain",
    "Scenario",
    "ScenarioError",
    "SimulationConfig",
    "SimulationResult",
    "Trajectories",
    "closed_form_optimum",
    "compare_optimal_gains",
    "direct_optimal_nav_constant",
    "load_scenario",
    "paper_case",
    "paper_cases",
    "paper_optimal_nav_constant",
    "pncag_command",
    "simulate",
    "simulate_encounter",
    "simulate_encounters",
]
