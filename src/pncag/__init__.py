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
* :mod:`pncag.evaluation`, :mod:`pncag.comparison`, :mod:`pncag.report`,
  :mod:`pncag.plots`, :mod:`pncag.reproduce`, :mod:`pncag.cli` - scoring,
  outputs and the command line; :mod:`pncag.integrations` - BlueSky.
"""

__version__ = "0.1.0"

from .core.gains import closed_form_optimum, paper_optimal_nav_constant
from .core.guidance import Mode, pncag_command
from .core.navigation import NavigationLaw
from .scenarios.cases import paper_case, paper_cases
from .scenarios.files import ScenarioError, load_scenario
from .scenarios.model import Scenario
from .model import (
    DirectOptimalGain,
    Encounter,
    FixedGain,
    GuidanceConfig,
    NavigationConfig,
    PaperOptimalGain,
    SimulationConfig,
)
from .sim.encounter import simulate_encounter, simulate_encounters
from .sim.loop import simulate
from .sim.result import SimulationResult, Trajectories
from .sim.tuning import compare_optimal_gains, direct_optimal_nav_constant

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
