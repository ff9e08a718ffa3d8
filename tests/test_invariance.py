"""Hypothesis: the closed-loop results do not depend on the frame.

Rotating, translating or mirroring a random encounter changes no scalar
result (N, minimum separation, avoidance time) by more than 1e-6 relative.
The four copies run as one batch, which also exercises batch = loop.
"""

import math

import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from pncag.model import FixedGain, GuidanceConfig, PaperOptimalGain, SimulationConfig
from pncag.sim.encounter import simulate_encounter, simulate_encounters

from .conftest import conflicts, row

SIM = SimulationConfig(dt=0.2, t_max=400.0)
shifts = st.tuples(st.floats(-5e4, 5e4), st.floats(-5e4, 5e4))


def _scalars(res):
    s = row(res)
    return {"N": s.nav_constant, "min_separation": s.min_separation, "avoidance_time": s.avoidance_time,
            "accel_integral": s.accel_integral}


def _assert_same(a, b):
    for key, value in a.items():
        assert b[key] == pytest.approx(value, rel=1e-6, abs=1e-9), key


def _variants(enc, rot, shift):
    return [enc, enc.transformed(rotation=rot), enc.transformed(shift=shift), enc.transformed(mirror=True),
            enc.transformed(rotation=rot, shift=shift, mirror=True)]


@pytest.mark.slow
@settings(max_examples=15)
@given(conflicts(), st.floats(-math.pi, math.pi), shifts, st.floats(2.2, 6.0))
def test_fixed_gain_results_are_frame_free(enc, rot, shift, N):
    results = simulate_encounters(_variants(enc, rot, shift), GuidanceConfig(gain=FixedGain(N)), simulation=SIM)
    base = _scalars(results)
    assert results.avoidance_entries[0] >= 1
    for res in results.split()[1:]:
        _assert_same(base, _scalars(res))


@pytest.mark.slow
@settings(max_examples=12)
@given(conflicts(), st.floats(-math.pi, math.pi), shifts, st.floats(0.3, 0.95))
def test_paper_gain_results_are_frame_free(enc, rot, shift, K):
    results = simulate_encounters(_variants(enc, rot, shift), GuidanceConfig(gain=PaperOptimalGain(K)), simulation=SIM)
    base = _scalars(results)
    assert base["N"] > 1
    for res in results.split()[1:]:
        _assert_same(base, _scalars(res))


@pytest.mark.slow
@settings(max_examples=8)
@given(conflicts(), st.floats(2.2, 6.0))
def test_batch_of_one_equals_scalar_call(enc, N):
    g = GuidanceConfig(gain=FixedGain(N))
    batched = simulate_encounters([enc, enc.transformed(rotation=1.0)], [g, g], simulation=SIM).take(0)
    single = simulate_encounter(enc, g, simulation=SIM)
    assert vars(row(batched)) == vars(row(single))
