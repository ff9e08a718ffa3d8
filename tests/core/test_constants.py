"""The field's constants are defined once (:mod:`pncag.core.constants`) and every user holds that value."""

from __future__ import annotations

import ast
import math
from pathlib import Path

import pytest

import pncag
from pncag.core import constants as C

SRC = Path(pncag.__file__).parent
#: the thresholds by value, as a hand-written literal would spell them
THRESHOLDS = {"DMOD": 1219.2, "ZTHR": 137.16, "NMAC_DISTANCE": 152.4, "NMAC_HEIGHT": 30.48, "G0": 9.80665,
              "ZONE_RADIUS": 9260.0, "ZONE_HEIGHT": 304.8}


def test_values_by_hand():
    # DO-365: 4000 ft, 450 ft, 35 s; NMAC 500 ft by 100 ft; 1 ft = 0.3048 m exactly, 1 kt = 1852/3600 m/s
    assert C.DMOD == pytest.approx(1219.2, abs=1e-12) and C.HMD_STAR == C.DMOD
    assert C.ZTHR == pytest.approx(137.16, abs=1e-12)
    assert C.NMAC_DISTANCE == pytest.approx(152.4, abs=1e-12)
    assert C.NMAC_HEIGHT == pytest.approx(30.48, abs=1e-12)
    assert C.TAU_MOD_STAR == 35.0
    assert C.KNOT == pytest.approx(0.514444444, rel=1e-9)


def test_no_module_writes_a_threshold_as_a_literal():
    """A threshold written as a number anywhere else in the package is a second copy: none may exist."""
    found = []
    for path in SRC.rglob("*.py"):
        if path.name == "constants.py" and path.parent.name == "core":
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Constant) and isinstance(node.value, float) and not isinstance(node.value, bool):
                for name, value in THRESHOLDS.items():
                    if math.isclose(node.value, value, rel_tol=0, abs_tol=1e-9):
                        found.append(f"{path.relative_to(SRC)}:{node.lineno} {name}")
    assert not found, found


@pytest.mark.parametrize("module", ["pncag.metrics", "pncag.sim.kernels", "pncag.sim.kernels3d", "pncag.sim.traffic",
                                    "pncag.scenarios.model_encounters"])
def test_users_hold_the_one_value(module):
    import importlib

    m = importlib.import_module(module)
    held = [name for name in ("DMOD", "HMD_STAR", "TAU_MOD_STAR", "ZTHR", "NMAC_DISTANCE", "NMAC_HEIGHT") if hasattr(m, name)]
    assert held, f"{module} uses no threshold"
    for name in held:
        assert getattr(m, name) is getattr(C, name), (module, name)


@pytest.mark.engine
def test_compiled_well_clear_decides_at_the_constants():
    """The compiled 3-D well-clear test switches exactly at ZTHR and DMOD, as the NumPy metric does."""
    import numpy as np

    from pncag.metrics import well_clear_violation
    from pncag.sim.kernels3d import well_clear

    up = math.nextafter(C.ZTHR, math.inf)
    out = C.DMOD * (1.0 + 1e-12)
    # a head-on geometry inside DMOD, at the vertical threshold and just above it
    assert well_clear(500.0, 0.0, C.ZTHR, -100.0, 0.0, 0.0)
    assert not well_clear(500.0, 0.0, up, -100.0, 0.0, 0.0)
    # diverging (w = -v_rel points away), at DMOD and just beyond it
    assert well_clear(C.DMOD, 0.0, 0.0, -10.0, 0.0, 0.0)
    assert not well_clear(out, 0.0, 0.0, -10.0, 0.0, 0.0)
    for r in ([500.0, 0.0, C.ZTHR], [500.0, 0.0, up], [C.DMOD, 0.0, 0.0], [out, 0.0, 0.0]):
        w = [-100.0, 0.0, 0.0] if r[0] == 500.0 else [-10.0, 0.0, 0.0]
        assert bool(well_clear(*r, *w)) == bool(well_clear_violation(np.array([r]), np.array([w]))[0])
