"""The engine on sampled trajectories (pncag.sim.sampled) against the NumPy loop, and the law against
manoeuvring intruders."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pncag.core.errors import InputError
from pncag.core.gains import FixedGain, PaperOptimalGain
from pncag.core.navigation import TRACK_OMEGA, track_command
from pncag.model import GuidanceConfig, SampledTrajectories, SimulationConfig, TrackedIntruders
from pncag.model.surveillance import Surveillance, track
from pncag.policies.base import AircraftLimits, clip_norm, vertical_limits
from pncag.policies.mvp import ModifiedVoltagePotential
from pncag.policies.potential_field import PotentialField
from pncag.policies.velocity_obstacle import VelocityObstacle
from pncag.policies.pncag_law import PNCAGPolicy
from pncag.scenarios.encounter_model import bundled_model, read_model
from pncag.scenarios.model_encounters import build_encounters
from pncag.sim import kernels_sampled as KS
from pncag.sim.loop import simulate
from pncag.sim.sampled import simulate_sampled

from ..conftest import engine_options

pytestmark = pytest.mark.engine

SIM = SimulationConfig(dt=0.1, t_max=90.0)
FLOATS = ("min_separation", "t_min_separation", "avoidance_time", "accel_integral", "max_accel", "max_avoidance_accel",
          "max_cross_track", "final_speed", "theta_travel", "min_horizontal_separation", "vertical_separation_at_min",
          "final_position", "nav_constant", "end_time", "well_clear_time")
COUNTS = ("avoidance_entries", "avoidance_exits", "steps", "gain_fallbacks", "cylinder_los", "cylinder_nmac",
          "well_clear_violation")


@pytest.fixture(scope="module")
def encounters():
    e = build_encounters(read_model(bundled_model()), 400, 21)
    return e.subset(np.argsort(e.hmd)[:50])  # the closest: most are conflicts


def _compare(r, L):
    for f in FLOATS:
        a, b = np.asarray(getattr(r, f), float), np.asarray(getattr(L, f), float)
        assert np.array_equal(np.isnan(a), np.isnan(b)), f
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9, equal_nan=True, err_msg=f)
    for f in COUNTS:
        np.testing.assert_array_equal(getattr(r, f), getattr(L, f), err_msg=f)


CONFIGS = {
    "cylinder, N = 3, perfect": (dict(half_height=137.16), lambda: PNCAGPolicy(FixedGain(3.0)), None),
    "cylinder, the paper's N, ADS-B": (dict(half_height=137.16, weight=0.75),
                                      lambda: PNCAGPolicy(PaperOptimalGain(0.75)), "adsb"),
    "cylinder, margin, radar": (dict(half_height=137.16, margin=1.6), lambda: PNCAGPolicy(margin=1.6), "radar"),
    "sphere, perfect": (dict(), lambda: PNCAGPolicy(), None),
    "horizontal plane, ADS-B": (dict(half_height=137.16, avoidance_plane="horizontal"),
                                lambda: PNCAGPolicy(plane="horizontal"), "adsb"),
    "vertical plane, perfect": (dict(half_height=137.16, avoidance_plane="vertical", nav_constant=4.0),
                                lambda: PNCAGPolicy(FixedGain(4.0), plane="vertical"), None),
    # the robust PNCAG's (R1) and (R2) (pncag.core.robust), each alone and together, and its look-ahead
    "robust: (R1), ADS-B": (dict(half_height=137.16, time_constant=3.0),
                            lambda: PNCAGPolicy(time_constant=3.0), "adsb"),
    "robust: (R2), radar": (dict(half_height=137.16, one_sided=True), lambda: PNCAGPolicy(one_sided=True), "radar"),
    "robust: all, margin, look-ahead, ADS-B": (
        dict(half_height=137.16, margin=1.6, time_constant=2.0, one_sided=True, look_ahead=40.0),
        lambda: PNCAGPolicy(margin=1.6, time_constant=2.0, one_sided=True, look_ahead=40.0), "adsb"),
    "robust: horizontal plane, ADS-B": (dict(half_height=137.16, avoidance_plane="horizontal", time_constant=3.0,
                                             one_sided=True),
                                        lambda: PNCAGPolicy(plane="horizontal", time_constant=3.0, one_sided=True),
                                        "adsb"),
    # (R3), the side released, in 3-D and in the horizontal plane
    "robust: (R3) with the rest, ADS-B": (
        dict(half_height=137.16, margin=1.6, time_constant=3.0, one_sided=True, side_release=0.1),
        lambda: PNCAGPolicy(margin=1.6, time_constant=3.0, one_sided=True, side_release=0.1), "adsb"),
    "robust: (R3) alone, horizontal plane, radar": (
        dict(half_height=137.16, avoidance_plane="horizontal", side_release=0.0),
        lambda: PNCAGPolicy(plane="horizontal", side_release=0.0), "radar"),
    # (R4), the law around a larger volume: alone around the sphere, and with the rest around the cylinder
    "robust: (R4) alone, sphere, perfect": (dict(resolution_margin=1.08),
                                            lambda: PNCAGPolicy(resolution_margin=1.08), None),
    "robust: (R4) with the rest, ADS-B": (
        dict(half_height=137.16, margin=1.6, time_constant=3.0, one_sided=True, side_release=0.1,
             look_ahead=120.0, resolution_margin=1.05),
        lambda: PNCAGPolicy(margin=1.6, time_constant=3.0, one_sided=True, side_release=0.1, look_ahead=120.0,
                            resolution_margin=1.05), "adsb"),
    # (R8), the sense the vertical-speed limit lets the aircraft fly, in the vertical plane
    "robust: (R8), vertical plane, perfect": (
        dict(half_height=137.16, avoidance_plane="vertical", reachable_sense=True, vertical_speed_limit=3.0,
             vertical_accel_limit=2.0),
        lambda: PNCAGPolicy(plane="vertical", reachable_sense=True), None),
    "robust: (R8) with the rest, vertical plane, ADS-B": (
        dict(half_height=137.16, avoidance_plane="vertical", reachable_sense=True, time_constant=3.0, one_sided=True,
             side_release=0.1, look_ahead=120.0, vertical_speed_limit=3.0, vertical_accel_limit=2.0),
        lambda: PNCAGPolicy(plane="vertical", reachable_sense=True, time_constant=3.0, one_sided=True,
                            side_release=0.1, look_ahead=120.0), "adsb"),
}


@pytest.mark.parametrize("name", list(CONFIGS))
def test_the_engine_equals_the_loop(encounters, name):
    kw, policy, surv = CONFIGS[name]
    e = encounters
    own, intr = SampledTrajectories(e.own_p, e.own_v), SampledTrajectories(e.intruder_p, e.intruder_v)
    perceived = None if surv is None else track(intr, Surveillance.named(surv), 90.0, 2, e.index, own)
    a_lim = 3.0
    r = simulate_sampled(own, intr, perceived, **engine_options(accel_limit=a_lim, safety_radius=1219.2, **kw), simulation=SIM)
    H = kw.get("half_height")
    limits = AircraftLimits.none(a_lim, kw.get("vertical_speed_limit", math.inf),
                                 kw.get("vertical_accel_limit", math.inf))
    L = simulate(policy(), e.own_p[:, 0], e.own_v[:, 0], e.own_p[:, -1], intr, GuidanceConfig(safety_radius=1219.2, half_height=H),
                 limits=limits, simulation=SIM, reference=own, perceived=perceived)
    _compare(r, L)
    assert r.avoidance_entries.sum() > 10  # the configuration resolved conflicts


@pytest.mark.parametrize("name, term, off", [(n, "side_release", math.inf) for n in CONFIGS if "(R3)" in n]
                         + [(n, "resolution_margin", 1.0) for n in CONFIGS if "(R4)" in n]
                         + [(n, "reachable_sense", False) for n in CONFIGS if "(R8)" in n])
def test_the_robust_terms_act_on_these_encounters(encounters, name, term, off):
    """The cases of (R3), (R4) and (R8) above compare flights in which the term acts: without it, some encounter
    flies otherwise."""
    kw, _, surv = CONFIGS[name]
    e = encounters
    own, intr = SampledTrajectories(e.own_p, e.own_v), SampledTrajectories(e.intruder_p, e.intruder_v)
    perceived = None if surv is None else track(intr, Surveillance.named(surv), 90.0, 2, e.index, own)
    runs = [simulate_sampled(own, intr, perceived, **engine_options(accel_limit=3.0, safety_radius=1219.2, **k),
                             simulation=SIM) for k in (kw, {**kw, term: off})]
    assert np.sum(runs[0].min_separation != runs[1].min_separation) >= 1


def test_the_engine_refuses_a_larger_volume_in_one_plane(encounters):
    """(R4) flies on the engine in the plane "any" alone; elsewhere the message says where it does fly."""
    e = encounters
    own, intr = SampledTrajectories(e.own_p, e.own_v), SampledTrajectories(e.intruder_p, e.intruder_v)
    with pytest.raises(InputError, match=r"resolution_margin: expected 1 with avoidance_plane 'horizontal' .*"
                                         r"found 1.05"):
        simulate_sampled(own, intr, None, **engine_options(half_height=137.16, avoidance_plane="horizontal",
                                                           resolution_margin=1.05), simulation=SIM)


BASELINES = {"mvp": ModifiedVoltagePotential, "vo": VelocityObstacle, "apf": PotentialField}


@pytest.mark.parametrize("method", list(BASELINES))
@pytest.mark.parametrize("surv, H", [(None, 137.16), ("adsb", 137.16), ("radar", 137.16), ("adsb", None)])
def test_a_baseline_on_the_engine_equals_the_loop(encounters, method, surv, H):
    """MVP, VO and the potential field (``method``): their decisions, their commands (velocity commands
    flown through the tracker; the field's repulsion on the tracking law) and every metric, as the loop
    flies their policies, around a cylinder or a sphere."""
    e = encounters
    own, intr = SampledTrajectories(e.own_p, e.own_v), SampledTrajectories(e.intruder_p, e.intruder_v)
    perceived = None if surv is None else track(intr, Surveillance.named(surv), 90.0, 2, e.index, own)
    kw = {} if H is None else dict(half_height=H)
    r = simulate_sampled(own, intr, perceived, **engine_options(accel_limit=3.0, safety_radius=1219.2, **kw),
                         simulation=SIM, method=method)
    L = simulate(BASELINES[method](), e.own_p[:, 0], e.own_v[:, 0], e.own_p[:, -1], intr,
                 GuidanceConfig(safety_radius=1219.2, half_height=H), limits=AircraftLimits.none(3.0), simulation=SIM,
                 reference=own, perceived=perceived)
    _compare(r, L)
    assert r.policy == method and r.avoidance_entries.sum() > 10
    assert np.isnan(r.nav_constant).all() and not r.theta_travel.any()


def test_the_engine_refuses_a_method_it_does_not_fly(encounters):
    e = encounters
    own, intr = SampledTrajectories(e.own_p, e.own_v), SampledTrajectories(e.intruder_p, e.intruder_v)
    with pytest.raises(InputError, match="method: expected one of pncag, mvp, vo, apf, found 'orca'"):
        simulate_sampled(own, intr, None, **engine_options(half_height=137.16), simulation=SIM, method="orca")


def test_unequipped_both_aircraft_fly_their_trajectories(encounters):
    e = encounters
    own, intr = SampledTrajectories(e.own_p, e.own_v), SampledTrajectories(e.intruder_p, e.intruder_v)
    r = simulate_sampled(own, intr, None, **engine_options(accel_limit=np.inf, half_height=137.16), avoidance=False, simulation=SIM)
    np.testing.assert_allclose(r.final_position, e.own_p[:, -1], atol=1e-6)
    assert r.avoidance_time.sum() == 0.0
    # its least horizontal separation is at most the sampled hmd, and equal where t_ca is the closest
    assert np.all(r.min_horizontal_separation <= e.hmd + 1e-6)
    glob = e.tca_is_global
    np.testing.assert_allclose(r.min_horizontal_separation[glob], e.hmd[glob], rtol=1e-6, atol=1e-3)


def test_the_plane_follows_a_manoeuvring_intruder():
    """Six cor_v1 encounters (seed 1) that PNCAG turned into NMACs while each episode kept its first plane's
    normal: the intruder's manoeuvres swung the miss direction past 90 degrees and the law crossed the cone.
    With the normal following the geometry step by step none of them is an NMAC."""
    e = build_encounters(read_model(bundled_model()), 1500, 1).subset([0, 306, 763, 1204, 1426, 1491])
    own, intr = SampledTrajectories(e.own_p, e.own_v), SampledTrajectories(e.intruder_p, e.intruder_v)
    un = simulate_sampled(own, intr, None, **engine_options(half_height=137.16), avoidance=False, simulation=SIM)
    r = simulate_sampled(own, intr, None, **engine_options(accel_limit=0.25 * 9.80665, half_height=137.16), simulation=SIM)
    assert not un.nmac.any()
    assert not r.nmac.any()
    assert (r.avoidance_entries > 0).all()


@settings(max_examples=25, deadline=None)
@given(t=st.floats(-3.0, 95.0), i=st.integers(0, 4))
def test_the_kernels_mirror_the_intruder_models(encounters, t, i):
    e = encounters
    tr = SampledTrajectories(e.intruder_p[:5], e.intruder_v[:5])
    got = KS.hermite(tr.p, tr.v, i, t, 1.0, t - 0.05)
    p, v, a = tr.kinematics(t, within=t - 0.05)
    np.testing.assert_allclose(got, np.concatenate([p[i], v[i], a[i]]), rtol=1e-12, atol=1e-9)
    tk = TrackedIntruders(e.intruder_p[:5, ::2], e.intruder_v[:5, ::2], period=2.0, latency=0.6)
    got = KS.tracked(tk.p, tk.v, i, t, 2.0, 0.6)
    p, v = tk.state(t)
    np.testing.assert_allclose(got, np.concatenate([p[i], v[i]]), rtol=1e-12, atol=1e-9)


@settings(max_examples=40, deadline=None)
@given(x=st.lists(st.floats(-200.0, 200.0), min_size=15, max_size=15), a_lim=st.floats(0.5, 20.0),
       vz_lim=st.sampled_from([math.inf, 5.0]))
def test_the_tracking_law_mirrors_the_loop(x, a_lim, vz_lim):
    p, v, rp, rv, ra = (np.array(x[3 * k: 3 * k + 3])[None, :] for k in range(5))
    limits = AircraftLimits.none(a_lim) if math.isinf(vz_lim) else AircraftLimits(
        accel_limit=a_lim, min_speed_ratio=0.0, max_speed_ratio=math.inf, vertical_speed_limit=vz_lim,
        vertical_accel_limit=2.0)
    want = vertical_limits(v, clip_norm(track_command(p, v, rp, rv, ra), a_lim), limits)[0]
    got = KS.track_accel(*p[0], *v[0], *rp[0], *rv[0], *ra[0], TRACK_OMEGA, a_lim, limits.vertical_speed_limit,
                         limits.vertical_accel_limit)
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)


@settings(max_examples=6, deadline=None)
@given(shift=st.tuples(st.floats(-5e4, 5e4), st.floats(-5e4, 5e4), st.floats(-3e3, 3e3)),
       rows=st.lists(st.integers(0, 49), min_size=1, max_size=8, unique=True))
def test_a_batch_equals_its_rows_and_a_translation_changes_nothing(encounters, shift, rows):
    e = encounters
    own, intr = SampledTrajectories(e.own_p, e.own_v), SampledTrajectories(e.intruder_p, e.intruder_v)
    whole = simulate_sampled(own, intr, None, **engine_options(accel_limit=3.0, half_height=137.16), simulation=SIM)
    c = np.array(shift)
    sub = e.subset(rows)
    moved = simulate_sampled(SampledTrajectories(sub.own_p + c, sub.own_v), SampledTrajectories(sub.intruder_p + c, sub.intruder_v), None, **engine_options(accel_limit=3.0, half_height=137.16), simulation=SIM)
    np.testing.assert_array_equal(moved.avoidance_entries, whole.avoidance_entries[rows])
    np.testing.assert_allclose(moved.min_separation, whole.min_separation[rows], rtol=1e-6, atol=1e-3)
    np.testing.assert_allclose(moved.accel_integral, whole.accel_integral[rows], rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(moved.final_position - c, whole.final_position[rows], rtol=1e-9, atol=1e-4)


@settings(max_examples=6, deadline=None)
@given(angle=st.floats(-math.pi, math.pi), mirror=st.booleans(),
       rows=st.lists(st.integers(0, 49), min_size=1, max_size=6, unique=True), robust=st.booleans())
def test_a_rotation_about_the_vertical_or_a_mirror_changes_nothing(encounters, angle, mirror, rows, robust):
    """The law is frame-free: turning every trajectory about the vertical axis, or mirroring it in a
    vertical plane, turns the run with it (away from the exact ties, which the right-turn rule breaks)."""
    e = encounters.subset(rows)
    c, s = math.cos(angle), math.sin(angle)
    T = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    if mirror:
        T = T @ np.diag([-1.0, 1.0, 1.0])

    def fly(P1, V1, P2, V2):
        # the robust PNCAG's (R1), (R2), (R3) and (R4)
        terms = dict(time_constant=3.0, one_sided=True, side_release=0.1, resolution_margin=1.05) if robust else {}
        return simulate_sampled(SampledTrajectories(P1, V1), SampledTrajectories(P2, V2), None,
                                **engine_options(accel_limit=3.0, half_height=137.16, **terms), simulation=SIM)

    base = fly(e.own_p, e.own_v, e.intruder_p, e.intruder_v)
    moved = fly(e.own_p @ T.T, e.own_v @ T.T, e.intruder_p @ T.T, e.intruder_v @ T.T)
    np.testing.assert_array_equal(moved.avoidance_entries, base.avoidance_entries)
    np.testing.assert_array_equal(moved.nmac, base.nmac)
    np.testing.assert_allclose(moved.min_separation, base.min_separation, rtol=1e-6, atol=1e-3)
    np.testing.assert_allclose(moved.accel_integral, base.accel_integral, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(moved.final_position, base.final_position @ T.T, rtol=1e-9, atol=1e-3)
