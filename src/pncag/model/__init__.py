"""What a run is about: encounters, intruder models, options and their validation. No simulation here."""

from .encounter import Encounter, geometry_problems
from .intruders import (
    ConstantVelocityIntruders,
    IntruderModel,
    OtherAircraft,
    RecordedIntruders,
    SampledTrajectories,
    TrackedIntruders,
)
from .options import (
    DEFAULT_NAV_CONSTANT,
    DEFAULT_SAFETY_RADIUS,
    MAX_DT,
    MAX_STEPS,
    DirectOptimalGain,
    FixedGain,
    Gain,
    GuidanceConfig,
    NavigationConfig,
    PaperOptimalGain,
    SimulationConfig,
)
from .validate import MemoryEstimateError, available_memory, check_count, check_memory_need, check_per_encounter, check_seed, check_positive, check_vector, check_vectors

__all__ = [
    "ConstantVelocityIntruders",
    "DEFAULT_NAV_CONSTANT",
    "DEFAULT_SAFETY_RADIUS",
    "MAX_DT",
    "MAX_STEPS",
    "DirectOptimalGain",
    "Encounter",
    "FixedGain",
    "Gain",
    "GuidanceConfig",
    "IntruderModel",
    "NavigationConfig",
    "OtherAircraft",
    "PaperOptimalGain",
    "RecordedIntruders",
    "SampledTrajectories",
    "TrackedIntruders",
    "SimulationConfig",
    "MemoryEstimateError",
    "available_memory",
    "check_count",
    "geometry_problems",
    "check_memory_need",
    "check_per_encounter",
    "check_positive",
    "check_seed",
    "check_vector",
    "check_vectors",
]
