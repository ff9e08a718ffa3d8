"""Surveillance and tracking (pncag.model.surveillance)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from filterpy.kalman import KalmanFilter

from pncag.core.errors import InputError
from pncag.model import SampledTrajectories, TrackedIntruders
from pncag.model.surveillance import (UNSEEN_DEPTH, Surveillance, _filter, adsb_sigmas, measurement_noise, track,
                                      track_uncertainty)


def _straight(M, K=91, seed=0):
    rng = np.random.default_rng(seed)
    p0 = rng.uniform(-5000, 5000, (M, 3))
    v = rng.uniform(-150, 150, (M, 3)) * np.array([1, 1, 0.05])
    t = np.arange(K, dtype=float)
    P = p0[:, None] + v[:, None] * t[None, :, None]
    return SampledTrajectories(P, np.repeat(v[:, None], K, axis=1))


def test_the_shared_gains_equal_filterpy_encounter_by_encounter():
    """The ADS-B track, with filterpy's gains applied to every encounter at once, equals filterpy's own
    batch_filter run on each encounter's reports."""
    truth = _straight(8)
    s = Surveillance.named("adsb")
    tr = track(truth, s, 90.0, 4, np.arange(8))
    # the reports, drawn again the way track() draws them
    sp, _, sv, svz = adsb_sigmas(s.nacp, s.nacv)
    order = [0, 3, 1, 4, 2, 5]
    for i in range(8):
        eps = np.random.default_rng([4, i, 1]).standard_normal((91, 6))
        P, V = truth.p[i], truth.v[i]
        Z = np.empty((91, 6))
        Z[:, 0:2] = P[:, 0:2] + sp * eps[:, 0:2]
        Z[:, 2] = np.round(P[:, 2] / (25 * 0.3048)) * (25 * 0.3048)
        Z[:, 3:5] = V[:, 0:2] + sv * eps[:, 3:5]
        Z[:, 5] = V[:, 2] + svz * eps[:, 5]
        Z = Z[:, order]
        kf = _filter(1.0, s.accel_sigma, 6)
        kf.H, kf.R = np.eye(6), measurement_noise(s)
        kf.P = kf.R.copy()
        kf.x = Z[0].copy()
        means, _, _, _ = kf.batch_filter(list(Z[1:]))
        X = np.concatenate([Z[:1], means.reshape(90, 6)])
        np.testing.assert_allclose(tr.p[i], X[:, [0, 2, 4]], rtol=1e-10, atol=1e-8)
        np.testing.assert_allclose(tr.v[i], X[:, [1, 3, 5]], rtol=1e-10, atol=1e-8)
    assert isinstance(KalmanFilter, type)


def _radar_by_filterpy(truth, own, s, seed):
    """The radar's tracks from filterpy's filter, encounter by encounter: the reports drawn again the way
    track() draws them, the track started at the first report within range and coasted out of it."""
    M, K = truth.p.shape[:2]
    out = np.empty((M, K, 6))
    H = np.zeros((3, 6))
    H[0, 0] = H[1, 2] = H[2, 4] = 1.0
    for i in range(M):
        eps = np.random.default_rng([seed, i, 1]).standard_normal((K, 6))
        O = own.p[i]
        rel = truth.p[i] - O
        rng_ = np.linalg.norm(rel, axis=1)
        az, el = np.arctan2(rel[:, 0], rel[:, 1]), np.arcsin(rel[:, 2] / rng_)
        rm, azm, elm = rng_ + s.range_sigma * eps[:, 0], az + s.azimuth_sigma * eps[:, 1], el + s.elevation_sigma * eps[:, 2]
        for k in range(K):
            out[i, k] = [0, 0, 0, 0, O[k, 2] - UNSEEN_DEPTH, 0]
        kf = None
        for k in range(K):
            z = O[k] + rm[k] * np.array([np.cos(elm[k]) * np.sin(azm[k]), np.cos(elm[k]) * np.cos(azm[k]), np.sin(elm[k])])
            ce, se, ca, sa, r = np.cos(elm[k]), np.sin(elm[k]), np.cos(azm[k]), np.sin(azm[k]), rm[k]
            J = np.array([[ce * sa, r * ce * ca, -r * se * sa], [ce * ca, -r * ce * sa, -r * se * ca], [se, 0.0, r * ce]])
            R = J @ np.diag([s.range_sigma ** 2, s.azimuth_sigma ** 2, s.elevation_sigma ** 2]) @ J.T
            inside = rng_[k] <= s.detection_range
            if kf is None and inside:
                kf = _filter(s.period, s.accel_sigma, 3)
                kf.H = H
                kf.x = np.array([z[0], 0.0, z[1], 0.0, z[2], 0.0])
                kf.P = np.diag([R[0, 0], 300.0 ** 2, R[1, 1], 300.0 ** 2, R[2, 2], 30.0 ** 2])
            elif kf is not None:
                kf.predict()
                if inside:
                    kf.update(z, R=R)
            if kf is not None:
                out[i, k] = kf.x
    return out


def test_the_batched_radar_tracker_equals_filterpy_encounter_by_encounter():
    """Twelve intruders that start out of the radar's range, enter it, and some leave it again (the track
    coasts); the batched filter's tracks equal filterpy's, run on each encounter's reports."""
    K = 91
    t = np.arange(K, dtype=float)
    rng = np.random.default_rng(5)
    own_v = np.tile([0.0, 120.0, 0.0], (12, 1))
    own = SampledTrajectories(own_v[:, None] * t[None, :, None], np.repeat(own_v[:, None], K, axis=1))
    start = np.column_stack([rng.uniform(-16e3, 16e3, 12), rng.uniform(-4e3, 20e3, 12), rng.uniform(-900, 900, 12)])
    v = np.column_stack([rng.uniform(-250, 250, 12), rng.uniform(-250, 250, 12), rng.uniform(-10, 10, 12)])
    truth = SampledTrajectories(start[:, None] + v[:, None] * t[None, :, None], np.repeat(v[:, None], K, axis=1))
    s = Surveillance.named("radar")
    tr = track(truth, s, 90.0, 6, np.arange(12), own)
    want = _radar_by_filterpy(truth, own, s, 6)
    np.testing.assert_allclose(tr.p, want[..., [0, 2, 4]], rtol=1e-9, atol=1e-6)
    np.testing.assert_allclose(tr.v, want[..., [1, 3, 5]], rtol=1e-9, atol=1e-6)
    rng_ = np.linalg.norm(truth.p - own.p, axis=2)
    inside = rng_ <= s.detection_range
    late = inside.any(axis=1) & ~inside[:, 0]
    left = np.array([row.any() and not row[np.flatnonzero(row)[0]:].all() for row in inside])
    assert late.sum() >= 3 and left.sum() >= 1 and (~inside.any(axis=1)).sum() >= 1  # every branch is flown


def test_the_track_is_unbiased_and_better_than_one_report():
    M = 3000
    truth = _straight(M, seed=1)
    s = Surveillance.named("adsb")
    tr = track(truth, s, 90.0, 9, np.arange(M))
    err = tr.p[:, 60] - truth.p[:, 60]
    sp = adsb_sigmas(s.nacp, s.nacv)[0]
    for axis in (0, 1):
        e = err[:, axis]
        assert abs(e.mean()) < 4.0 * e.std() / math.sqrt(M)  # no bias, at 4 standard errors
        assert e.std() < 0.7 * sp  # the filter beats a single report
    # the altitude reports are in 25 ft steps, and the filter smooths them: well within one step
    assert np.abs(err[:, 2]).max() < 25 * 0.3048


def test_streams_depend_on_the_encounter_index_alone():
    truth = _straight(10, seed=2)
    s = Surveillance.named("adsb")
    whole = track(truth, s, 90.0, 3, np.arange(10))
    part = track(SampledTrajectories(truth.p[4:], truth.v[4:]), s, 90.0, 3, np.arange(4, 10))
    np.testing.assert_array_equal(part.p, whole.p[4:])
    assert track(truth, Surveillance("perfect"), 90.0, 3, np.arange(10)) is None


def test_the_radar_sees_only_within_its_range_and_its_error_grows_with_range():
    K = 91
    t = np.arange(K, dtype=float)
    own_p = np.zeros((2, K, 3))
    own = SampledTrajectories(own_p, np.zeros((2, K, 3)))
    # two intruders closing from 20 km and 8 km at 100 m/s
    P = np.stack([np.stack([20000.0 - 100 * t, 0 * t, 0 * t], 1), np.stack([8000.0 - 50 * t, 0 * t, 0 * t], 1)])
    V = np.stack([np.tile([-100.0, 0, 0], (K, 1)), np.tile([-50.0, 0, 0], (K, 1))])
    truth = SampledTrajectories(P, V)
    s = Surveillance.named("radar")
    tr = track(truth, s, 90.0, 0, np.arange(2), own)
    first = int(np.ceil((20000.0 - s.detection_range) / 100.0))
    assert np.all(tr.p[0, :first, 2] == -UNSEEN_DEPTH)
    assert np.all(np.abs(tr.p[0, first + 5:, 0] - P[0, first + 5:, 0]) < 200.0)
    assert np.abs(tr.p[1] - P[1]).max() < 300.0
    with pytest.raises(InputError, match="radar: expected the ownship's trajectory"):
        track(truth, s, 90.0, 0, np.arange(2))


def test_a_report_is_seen_after_its_latency_and_extrapolated():
    p = np.zeros((1, 3, 3))
    v = np.zeros((1, 3, 3))
    p[0, :, 0] = [0.0, 100.0, 200.0]
    v[0, :, 0] = [10.0, 20.0, 30.0]
    tr = TrackedIntruders(p, v, period=1.0, latency=0.5)
    assert tr.report(0.3) == 0 and tr.report(1.49) == 0 and tr.report(1.5) == 1 and tr.report(9.0) == 2
    pos, vel = tr.state(1.7)
    assert pos[0, 0] == pytest.approx(100.0 + 20.0 * 0.7) and vel[0, 0] == 20.0


def test_the_uncertainty_grows_with_worse_categories():
    good = track_uncertainty(Surveillance("adsb", latency=0.6, nacp=10, nacv=3))
    bad = track_uncertainty(Surveillance("adsb", latency=0.6, nacp=7, nacv=1))
    assert 0 < good["sigma_h"] < bad["sigma_h"]
    assert track_uncertainty(Surveillance("perfect")) == {"sigma_h": 0.0, "sigma_v": 0.0, "lag_h": 0.0, "lag_v": 0.0}


@pytest.mark.parametrize("kw, fragment", [
    (dict(kind="lidar"), "surveillance: expected one of perfect, adsb, radar, found 'lidar'"),
    (dict(kind="adsb", nacp=3), "expected NACp in"),
    (dict(kind="adsb", latency=-1.0), "surveillance.latency: expected a time in [0, 10] s"),
    (dict(kind="radar", range_sigma=math.nan), "surveillance.range_sigma: expected a number > 0"),
])
def test_bad_surveillance_is_named(kw, fragment):
    with pytest.raises(InputError, match=fragment.replace("[", r"\[").replace("]", r"\]")):
        Surveillance(**kw)
