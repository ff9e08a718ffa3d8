"""The field's safety ratios: the risk ratio, the loss-of-well-clear ratio, and induced risk, with intervals.

On a set of encounters flown twice, unequipped (no avoidance) and equipped (with the method), each with
an event flag (NMAC, or loss of DO-365 well clear):

* the **risk ratio** is ``P(NMAC | equipped) / P(NMAC | unequipped)`` (RTCA DO-365, Appendix L; the LoWC
  ratio is the same with well-clear losses), estimated by the ratio of the (weighted) counts;
* **induced risk** counts the encounters with an event equipped and none unequipped: what the system
  causes, reported on its own. Its complement, *resolved*, counts those with an event unequipped and none
  equipped.

The 95 % interval of a ratio, :func:`ratio_interval`:

* unweighted (every weight equal): the ratio of two exact Clopper-Pearson intervals at 97.5 % each,
  ``[lo_e / hi_u, hi_e / lo_u]``. By Bonferroni's inequality it covers the true ratio with probability
  at least 95 % whatever the dependence between the two counts (they are paired: the same encounters).
  It is conservative, and it stays informative when the equipped count is 0 (its lower end is 0, its
  upper end finite), where a bootstrap interval collapses to a point;
* weighted: the percentile interval of a paired bootstrap over the encounters
  (:func:`scipy.stats.bootstrap`, 9,999 resamples, seeded), with a note that it collapses where the
  equipped count is 0.

``tests/test_risk.py`` checks the coverage on simulated paired data.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .core.errors import InputError

__all__ = ["RatioEstimate", "event_ratio", "ratio_interval", "clopper_pearson", "count_interval"]


@dataclass(frozen=True)
class RatioEstimate:
    """A ratio of event rates, equipped over unequipped, with its 95 % interval and the counts."""

    value: float
    ci95: tuple[float, float]
    method: str
    events_equipped: float
    events_unequipped: float
    induced: float
    resolved: float
    encounters: int

    def as_dict(self, prefix: str) -> dict:
        def clean(x):
            return None if not math.isfinite(x) else float(x)
        return {prefix: clean(self.value), f"{prefix}_ci95": [clean(self.ci95[0]), clean(self.ci95[1])]}


def clopper_pearson(k: int, n: int, confidence: float) -> tuple[float, float]:
    """The exact (Clopper-Pearson) interval of a binomial proportion, :meth:`scipy.stats.BinomTestResult.proportion_ci`."""
    from scipy.stats import binomtest

    ci = binomtest(int(k), int(n)).proportion_ci(confidence_level=confidence, method="exact")
    return float(ci.low), float(ci.high)


def _flags(name, x, n=None):
    x = np.asarray(x)
    if x.ndim != 1 or (n is not None and len(x) != n):
        raise InputError(f"{name}: expected one flag per encounter ({n if n is not None else 'n'}), found shape {x.shape}")
    return x.astype(bool)


def count_interval(events_equipped: int, events_unequipped: int, n: int) -> tuple[tuple[float, float], str]:
    """The unweighted interval of :func:`ratio_interval` from the counts alone (of ``n`` encounters)."""
    if events_unequipped == 0:
        return (math.nan, math.nan), "none: no event unequipped"
    lo_e, hi_e = clopper_pearson(events_equipped, n, 0.975)
    lo_u, hi_u = clopper_pearson(events_unequipped, n, 0.975)
    return (lo_e / hi_u, hi_e / lo_u if lo_u > 0 else math.inf), "Clopper-Pearson 97.5 % each (Bonferroni)"


def ratio_interval(equipped, unequipped, weights=None, seed: int = 0) -> tuple[tuple[float, float], str]:
    """The 95 % interval of ``rate(equipped) / rate(unequipped)`` (see the module docs) and its method."""
    e = _flags("equipped", equipped)
    u = _flags("unequipped", unequipped, len(e))
    n = len(e)
    if weights is None or np.all(np.asarray(weights) == np.asarray(weights).flat[0]):
        return count_interval(int(e.sum()), int(u.sum()), n)
    import warnings

    from scipy.stats import bootstrap

    w = np.asarray(weights, dtype=float)
    if not np.sum(w * u) > 0:
        return (math.nan, math.nan), "none: no event unequipped"
    if not np.sum(w * e) > 0:
        return (0.0, 0.0), "paired bootstrap, percentile (collapsed: no event equipped)"

    def stat(ee, uu, ww, axis=-1):
        den = np.sum(ww * uu, axis=axis)
        return np.sum(ww * ee, axis=axis) / np.where(den > 0, den, np.nan)

    with warnings.catch_warnings():  # scipy warns of degenerate resamples; the interval says for itself
        warnings.simplefilter("ignore", RuntimeWarning)
        res = bootstrap((e.astype(float), u.astype(float), w), stat, paired=True, vectorized=True,
                        n_resamples=9999, method="percentile", random_state=np.random.default_rng(seed), batch=200)
    return (float(res.confidence_interval.low), float(res.confidence_interval.high)), "paired bootstrap, percentile"


def event_ratio(equipped, unequipped, weights=None, seed: int = 0) -> RatioEstimate:
    """The ratio of the event rates (risk ratio for NMAC flags, LoWC ratio for well-clear flags)."""
    e = _flags("equipped", equipped)
    u = _flags("unequipped", unequipped, len(e))
    w = np.ones(len(e)) if weights is None else np.asarray(weights, dtype=float)
    if w.shape != e.shape or not np.all(np.isfinite(w)) or np.any(w < 0):
        raise InputError(f"weights: expected one finite weight >= 0 per encounter, found shape {w.shape}")
    we, wu = float(np.sum(w * e)), float(np.sum(w * u))
    ci, how = ratio_interval(e, u, weights, seed)
    return RatioEstimate(value=we / wu if wu > 0 else math.nan, ci95=ci, method=how, events_equipped=we,
                         events_unequipped=wu, induced=float(np.sum(w * (e & ~u))),
                         resolved=float(np.sum(w * (u & ~e))), encounters=len(e))
