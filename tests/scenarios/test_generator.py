"""Seeded encounter generator."""

import numpy as np
import pytest

from pncag.core.geometry import closest_approach
from pncag.scenarios.generator import generate_encounters


def test_reproducible_for_a_seed():
    a = generate_encounters(500, np.random.default_rng(42), "mixed")
    b = generate_encounters(500, np.random.default_rng(42), "mixed")
    c = generate_encounters(500, np.random.default_rng(43), "mixed")
    for x, y in zip(a.states(), b.states()):
        np.testing.assert_array_equal(x, y)
    assert not np.array_equal(a.intruder_position, c.intruder_position)


@pytest.mark.parametrize("name, hmd_max", [("conflicts", 1000.0), ("mixed", 4000.0)])
def test_unmitigated_closest_approach_matches_parameters(name, hmd_max):
    g = generate_encounters(2000, np.random.default_rng(1), name)
    r = g.intruder_position - g.ownship_position
    t_cpa, d_cpa = closest_approach(r, g.ownship_velocity - g.intruder_velocity)
    np.testing.assert_allclose(t_cpa, g.t_cpa, rtol=1e-9)
    np.testing.assert_allclose(d_cpa, g.hmd, rtol=1e-9, atol=1e-6)
    assert g.hmd.max() < hmd_max and g.hmd.max() > 0.9 * hmd_max
    assert np.all(np.hypot(*r.T) >= 2000.0)
    # the ownship heads for its goal
    d = g.goal - g.ownship_position
    np.testing.assert_allclose(g.ownship_velocity[:, 0] * d[:, 1] - g.ownship_velocity[:, 1] * d[:, 0], 0.0, atol=1e-6)
    if name == "conflicts":
        assert np.all(g.hmd < 1000.0)
    else:
        assert 0.15 < np.mean(g.hmd < 1000.0) < 0.35


@pytest.mark.parametrize("args, match", [((0,), "n: expected a whole number of encounters >= 1, found 0"),
                                         ((5, "chaos"), "encounter_set: expected one of conflicts, mixed")])
def test_bad_arguments(args, match):
    n, *rest = args
    with pytest.raises(ValueError, match=match):
        generate_encounters(n, np.random.default_rng(0), *rest)
