"""Shared fixtures and the hypothesis profile.

Hypothesis runs derandomized (a fixed seed per test), so every run of the
suite draws the same examples.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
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


def engine_options(**kw) -> dict:
    """The compiled engines' ``guidance`` and ``per_encounter`` from keyword options as the tests write them:
    an array is per encounter, a number an option of :class:`~pncag.model.options.GuidanceConfig` (``nav_constant``
    a FixedGain, ``weight`` a PaperOptimalGain, an infinite ``accel_limit`` none)."""
    from pncag.core.gains import FixedGain, PaperOptimalGain
    from pncag.model.options import GuidanceConfig

    per = {k: v for k, v in kw.items() if k in ("safety_radius", "half_height", "nav_constant", "weight", "accel_limit")
           and np.ndim(v) > 0}
    scalar = {k: v for k, v in kw.items() if k not in per}
    if "nav_constant" in scalar:
        scalar["gain"] = FixedGain(scalar.pop("nav_constant"))
    if "weight" in scalar:
        scalar["gain"] = PaperOptimalGain(scalar.pop("weight"))
    if scalar.get("accel_limit") == math.inf:
        scalar["accel_limit"] = None
    return {"guidance": GuidanceConfig(**scalar), "per_encounter": per or None}


def row(result, i: int = 0) -> SimpleNamespace:
    """Encounter ``i`` of a SimulationResult as scalars, by field name (plus ``arrived``)."""
    values = {name: np.asarray(getattr(result, name))[i].item() for name in COLUMNS}
    return SimpleNamespace(**values, arrived=bool(result.arrived[i]))


@pytest.fixture(autouse=True)
def _the_fast_tier_compiles_nothing(request, monkeypatch):
    """A test not marked ``engine`` may not compile, or load from the cache, any numba kernel: the fast tier
    (``make test-fast``, ``-m "not engine and not slow"``) then never waits for the compiler. A test that
    does fails here and names itself."""
    if request.node.get_closest_marker("engine") is not None:
        return
    from numba.core import dispatcher

    def refuse(self, *args, **kwargs):
        raise AssertionError(f"{request.node.nodeid} compiles or loads the numba kernel {self.py_func.__module__}."
                             f"{self.py_func.__name__}: mark it @pytest.mark.engine (or pytestmark)")

    monkeypatch.setattr(dispatcher.Dispatcher, "_compile_for_args", refuse)
