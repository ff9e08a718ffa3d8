"""What a run is about: encounters, intruder models, options and their validation. No simulation here."""

from .encounter import Encounter
from ..model.intruders import ConstantVelocityIntruders, IntruderModel, RecordedIntruders
from .options import (
    DEFAULT_NAV_CONSTANT,
    DEFAULT_SAFETY_RADIUS,
    DirectOptimalGain,
    FixedGain,
    Gain,
    GuidanceConfig,
    NavigationConfig,
    PaperOptimalGain,
    SimulationConfig,
)
from .validate import check_count, check_per_encounter, check_positive, check_vector, check_vectors

__all__ = [
    "ConstantVelocityIntruders",
    "DEFAULT_NAV_CONSTANT",
    "DEFAULT_SAFETY_RADIUS",
    "DirectOptimalGain",
    "Encounter",
    "FixedGain",
    "Gain",
    "GuidanceConfig",
    "IntruderModel",
    "NavigationConfig",
    "PaperOptimalGain",
    "RecordedIntruders",
    "SimulationConfig",
    "check_count",
    "check_per_encounter",
    "check_positive",
    "check_vector",
    "check_vectors",
]
