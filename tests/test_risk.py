"""The risk ratio, the LoWC ratio and their intervals (pncag.risk)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pncag.core.errors import InputError
from pncag.risk import event_ratio, ratio_interval


def _paired(rng, n, p_u, keep, induce):
    """Paired flags: unequipped events at rate p_u; equipped: an unequipped event kept with probability
    keep, and an event induced with probability induce where there was none. True ratio:
    (p_u keep + (1 - p_u) induce) / p_u."""
    u = rng.random(n) < p_u
    e = np.where(u, rng.random(n) < keep, rng.random(n) < induce)
    return e, u


@pytest.mark.slow
def test_the_interval_covers_the_true_ratio_at_least_95_percent():
    """400 simulated campaigns (seeded); the Bonferroni interval is conservative, so its coverage must
    reach 95 % less three binomial standard errors (0.933), the threshold fixed before the run."""
    rng = np.random.default_rng(2024)
    p_u, keep, induce, n = 0.01, 0.2, 0.0005, 4000
    true = (p_u * keep + (1 - p_u) * induce) / p_u
    covered = 0
    reps = 400
    for _ in range(reps):
        e, u = _paired(rng, n, p_u, keep, induce)
        if not u.any():
            continue
        (lo, hi), _ = ratio_interval(e, u)
        covered += lo <= true <= hi
    assert covered / reps >= 0.95 - 3 * math.sqrt(0.95 * 0.05 / reps)


def test_the_counts_and_the_point_estimate():
    u = np.array([1, 1, 1, 1, 0, 0, 0, 0, 0, 0], bool)
    e = np.array([1, 0, 0, 0, 1, 1, 0, 0, 0, 0], bool)
    r = event_ratio(e, u)
    assert r.value == pytest.approx(3 / 4)
    assert r.induced == 2 and r.resolved == 3 and r.events_equipped == 3 and r.events_unequipped == 4
    lo, hi = r.ci95
    assert 0 <= lo < 0.75 < hi


def test_no_equipped_event_still_has_a_finite_upper_end():
    u = np.zeros(10000, bool)
    u[:50] = True
    r = event_ratio(np.zeros(10000, bool), u)
    assert r.value == 0.0 and r.ci95[0] == 0.0 and 0.0 < r.ci95[1] < 0.2


def test_weights_enter_the_ratio_and_the_bootstrap():
    rng = np.random.default_rng(5)
    e, u = _paired(rng, 3000, 0.05, 0.3, 0.002)
    w = rng.uniform(0.5, 2.0, 3000)
    r = event_ratio(e, u, weights=w, seed=1)
    assert r.value == pytest.approx(np.sum(w * e) / np.sum(w * u))
    assert r.method.startswith("paired bootstrap")
    assert r.ci95[0] < r.value < r.ci95[1]
    # equal weights are the unweighted estimate, with the exact interval
    same = event_ratio(e, u, weights=np.full(3000, 2.0))
    plain = event_ratio(e, u)
    assert same.value == plain.value and same.ci95 == plain.ci95


def test_no_unequipped_event_has_no_ratio_and_bad_flags_are_named():
    r = event_ratio(np.array([True, False]), np.array([False, False]))
    assert math.isnan(r.value) and all(math.isnan(x) for x in r.ci95)
    with pytest.raises(InputError, match="unequipped: expected one flag per encounter"):
        event_ratio(np.zeros(3, bool), np.zeros(4, bool))
    with pytest.raises(InputError, match="weights: expected one finite weight >= 0"):
        event_ratio(np.zeros(3, bool), np.ones(3, bool), weights=[1.0, -1.0, 1.0])
