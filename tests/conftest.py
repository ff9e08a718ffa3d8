"""Shared fixtures and the hypothesis profile.

Hypothesis runs derandomized (a fixed seed per test), so every run of the
suite draws the same examples.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

from pncag.model import Encounter
from pncag.sim.result import COLUMNS

settings.register_profile(
    "pncag",
    derandomize=True,
    deadline=None,
    max_examples=25,
    suppress_health_check=[HealthCheck.too_slow],
    print_blob=True,
)
settings.load_profile("pncag")


def conflict_encounter(miss: float, t_cpa: float, own_speed: float, own_heading: float,
                       obs_speed: float, rel_heading: float, side: float = 1.0) -> Encounter:
    """An encounter whose unmitigated closest approach is ``miss`` [m] at ``t_cpa`` [s].

    The ownship starts at the origin, flying ``own_heading``; the obstacle
    flies ``obs_speed`` at ``own_heading + rel_heading``. The goal lies on
    the ownship's course, twice as far as its position at ``t_cpa``.
    """
    v = own_speed * np.array([math.cos(own_heading), math.sin(own_heading)])
    hT = own_heading + rel_heading
    vT = obs_speed * np.array([math.cos(hT), math.sin(hT)])
    v_rel = v - vT
    w = float(np.hypot(*v_rel))
    n = np.array([-v_rel[1], v_rel[0]]) / w
    # obstacle relative position at t_cpa is miss * n (perpendicular to v_rel)
    r0 = side * miss * n + v_rel * t_cpa
    goal = 2.0 * t_cpa * v
    return Encounter((0.0, 0.0), tuple(v), tuple(goal), tuple(r0), tuple(vT))


@st.composite
def conflicts(draw, max_miss_ratio: float = 0.9, safety_radius: float = 1000.0):
    """Random conflicts: miss distance below R_P, closest approach 40-90 s ahead."""
    own_speed = draw(st.floats(60.0, 250.0))
    obs_speed = draw(st.floats(0.0, 200.0))
    rel_heading = draw(st.floats(-math.pi, math.pi))
    # keep |v_rel| well away from 0 (otherwise there is no conflict)
    v = np.array([own_speed, 0.0])
    vT = obs_speed * np.array([math.cos(rel_heading), math.sin(rel_heading)])
    if np.hypot(*(v - vT)) < 40.0:
        rel_heading = math.pi
    miss = draw(st.floats(0.05, max_miss_ratio)) * safety_radius
    t_cpa = draw(st.floats(40.0, 90.0))
    heading = draw(st.floats(-math.pi, math.pi))
    side = draw(st.sampled_from([1.0, -1.0]))
    return conflict_encounter(miss, t_cpa, own_speed, heading, obs_speed, rel_heading, side)


def row(result, i: int = 0) -> SimpleNamespace:
    """Encounter ``i`` of a SimulationResult as scalars, by field name (plus ``arrived``)."""
    values = {name: np.asarray(getattr(result, name))[i].item() for name in COLUMNS}
    return SimpleNamespace(**values, arrived=bool(result.arrived[i]))


#: modules whose tests compile or run the numba engine, the comparisons or BlueSky: left out of `make test-fast`
_ENGINE_MODULES = ("sim/test_batch.py", "sim/test_kernels.py", "test_evaluation.py", "test_comparison.py",
                   "integrations/")


def pytest_collection_modifyitems(config, items):
    import pytest

    for item in items:
        path = item.path.as_posix()
        if any(f"tests/{m}" in path for m in _ENGINE_MODULES):
            item.add_marker(pytest.mark.engine)
