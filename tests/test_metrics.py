"""The summary of a run (:func:`pncag.metrics.summarize`): the share of encounters delayed by more than 10 s."""

import numpy as np
import pandas as pd
import pytest

from pncag.metrics import DELAY_THRESHOLD_S, delayed_share, summarize


def test_the_delayed_share_counts_finite_delays_above_the_threshold():
    # of the five finite delays, 10.5 s and 30 s are above 10 s; exactly 10 s is not; NaN is left out
    assert DELAY_THRESHOLD_S == 10.0
    assert delayed_share([0.0, 5.0, 10.0, 10.5, 30.0, np.nan]) == pytest.approx(2 / 5)
    assert delayed_share([-20.0, 9.99]) == 0.0
    assert delayed_share([np.nan, np.inf]) is None and delayed_share([]) is None
    assert delayed_share([1.0, 3.0], threshold=2.0) == 0.5


def _table(delays):
    n = len(delays)
    return pd.DataFrame({
        "los": np.zeros(n, bool), "nmac": np.zeros(n, bool), "well_clear_violation": np.zeros(n, bool),
        "min_separation_m": np.full(n, 1200.0), "arrived": np.ones(n, bool), "avoidance_time_s": np.zeros(n),
        "accel_integral_mps": np.zeros(n), "max_cross_track_m": np.zeros(n), "avoidance_entries": np.ones(n, int),
        "arrival_delay_s": delays,
    })


def test_the_summary_gives_the_share_beside_the_mean():
    """One encounter 200 s behind moves the mean by 20 s and the share by a tenth: 10 encounters, nine on
    time."""
    s = summarize(_table(np.r_[np.zeros(9), 200.0]))
    assert s["arrival_delay_mean_s"] == pytest.approx(20.0)
    assert s["arrival_delayed_share"] == pytest.approx(0.1)
    # without a baseline there is no delay, and no share
    s = summarize(_table(np.full(4, np.nan)))
    assert s["arrival_delay_mean_s"] is None and s["arrival_delayed_share"] is None
