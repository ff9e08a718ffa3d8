"""Contract of the compiled 3-D engine: it equals the NumPy closed loop, kernel by kernel and run by run."""

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from pncag.core.gains import FixedGain, PaperOptimalGain
from pncag.core.geometry import segment_min_distance
from pncag.core.guidance3d import (ProtectionVolume, avoidance_normal, cylinder_conflict, next_mode3, pncag_command3,
                                   to_sphere)
from pncag.core.navigation import NavigationLaw, navigation_command
from pncag.core.supervisor import conflict_gate, start_episode
from pncag.metrics import well_clear_violation
from pncag.model import GuidanceConfig, NavigationConfig, SimulationConfig
from pncag.policies import PNCAGPolicy
from pncag.policies.base import AircraftLimits
from pncag.scenarios.generator import generate_encounters_3d
from pncag.sim import kernels3d as K3
from pncag.sim.batch import _simulate_3d, simulate_batch
from pncag.sim.loop import simulate

from ..conftest import engine_options

#: compiles the 3-D engine: left out of `make test-fast`
pytestmark = pytest.mark.engine

H_P = 137.16
FLOATS = ("min_separation", "t_min_separation", "avoidance_time", "accel_integral", "theta_travel", "max_accel",
          "max_avoidance_accel", "max_cross_track", "final_speed", "min_horizontal_separation",
          "vertical_separation_at_min", "end_time")
EXACT = ("avoidance_entries", "avoidance_exits", "steps", "gain_fallbacks", "well_clear_violation", "los", "nmac",
         "arrived")


def assert_equal_runs(engine, loop, rel=1e-9):
    for name in FLOATS:
        np.testing.assert_allclose(getattr(engine, name), getattr(loop, name), rtol=rel, atol=1e-9, err_msg=name)
    for name in EXACT:
        np.testing.assert_array_equal(getattr(engine, name), getattr(loop, name), err_msg=name)
    for name in ("arrival_time", "nav_constant", "xi_0"):
        np.testing.assert_allclose(getattr(engine, name), getattr(loop, name), rtol=rel, atol=1e-12, err_msg=name)


@pytest.fixture(scope="module")
def encounters():
    """300 random 3-D encounters, 150 conflicts and 150 of the mixed set (mostly misses), climbing and
    descending."""
    rng = np.random.default_rng(300)
    a = generate_encounters_3d(150, rng, "conflicts", 1000.0, H_P).states()
    b = generate_encounters_3d(150, rng, "mixed", 1000.0, H_P).states()
    return tuple(np.concatenate([x, y]) for x, y in zip(a, b))


SIM = SimulationConfig(dt=0.1, t_max=500.0)


@pytest.mark.parametrize("case", ["cylinder", "sphere", "paper gain", "horizontal, sensor and look-ahead",
                                  "vertical and look-ahead", "limits and PN navigation"])
def test_engine_equals_the_loop_on_300_random_3d_encounters(encounters, case):
    P, V, G, PT, VT = encounters
    rng = np.random.default_rng(1)
    R_P = rng.uniform(600.0, 1500.0, len(P))
    loop_kw, engine_kw, policy = dict(half_height=H_P), dict(half_height=H_P), PNCAGPolicy()
    limits, navigation = None, None
    if case == "sphere":
        loop_kw, engine_kw = {}, {}
    elif case == "paper gain":
        policy = PNCAGPolicy(PaperOptimalGain(0.6))
        engine_kw["weight"] = 0.6
    elif case == "horizontal, sensor and look-ahead":
        policy = PNCAGPolicy(plane="horizontal", detection_range=9000.0, look_ahead=50.0)
        engine_kw.update(avoidance_plane="horizontal", detection_range=9000.0, look_ahead=50.0)
    elif case == "vertical and look-ahead":
        policy = PNCAGPolicy(plane="vertical", look_ahead=60.0)
        engine_kw.update(avoidance_plane="vertical", look_ahead=60.0)
    elif case == "limits and PN navigation":
        a_lim = np.where(rng.random(len(P)) < 0.5, np.inf, rng.uniform(2.0, 30.0, len(P)))
        limits = AircraftLimits(accel_limit=tuple(a_lim), min_speed_ratio=0.0, max_speed_ratio=math.inf,
                                vertical_speed_limit=7.62, vertical_accel_limit=2.5)
        navigation = NavigationConfig(law=NavigationLaw.PN, gain=3.0)
        engine_kw.update(accel_limit=a_lim, vertical_speed_limit=7.62, vertical_accel_limit=2.5)
    loop = simulate(policy, P, V, G, (PT, VT), per_encounter=dict(safety_radius=R_P, **loop_kw), limits=limits,
                    navigation=navigation, simulation=SIM)
    engine = simulate_batch(P, V, G, PT, VT, **engine_options(safety_radius=R_P, **engine_kw), navigation=navigation, simulation=SIM)
    assert (loop.avoidance_entries > 0).sum() > 50 and (loop.avoidance_entries == 0).sum() > 50
    assert engine.dimensions == 3
    assert_equal_runs(engine, loop)


def test_fast_path_equals_the_exact_path(encounters):
    """Pass B (the vectorised fast path) against pass C alone (the reference's arithmetic)."""
    P, V, G, PT, VT = encounters
    M = len(P)
    args = (P, V, G, PT, VT, np.full(M, 1000.0), np.full(M, 3.0), np.full(M, np.nan), np.full(M, np.inf),
            np.array([], dtype=np.int64), NavigationConfig(), SIM, True, (math.inf, math.inf), H_P, None, "any",
            math.inf, math.inf, None)
    fast = _simulate_3d(*args)
    exact = _simulate_3d(*args, exact_only=True)
    assert_equal_runs(fast, exact, rel=1e-10)


def test_recorded_trajectories_are_the_loops(encounters):
    P, V, G, PT, VT = (a[:20] for a in encounters)
    loop = simulate(PNCAGPolicy(), P, V, G, (PT, VT), guidance=GuidanceConfig(half_height=H_P), simulation=SIM, record=[3, 11])
    engine = simulate_batch(P, V, G, PT, VT, **engine_options(half_height=H_P), simulation=SIM, record=[3, 11])
    for i in (3, 11):
        a, b = engine.trajectories.series(i), loop.trajectories.series(i)
        for key in ("t", "p", "v", "p_T", "v_T", "accel"):
            np.testing.assert_allclose(a[key], b[key], rtol=1e-9, atol=1e-9, err_msg=key)
        np.testing.assert_array_equal(a["mode"], b["mode"])


def test_batch_equals_each_encounter_alone(encounters):
    """Tiles, their order and the other encounters of a batch do not change an encounter's result."""
    P, V, G, PT, VT = (a[:40] for a in encounters)
    batch = simulate_batch(P, V, G, PT, VT, **engine_options(half_height=H_P), simulation=SIM)
    for i in (0, 7, 39):
        one = simulate_batch(P[i:i + 1], V[i:i + 1], G[i:i + 1], PT[i:i + 1], VT[i:i + 1], **engine_options(half_height=H_P), simulation=SIM)
        for name in FLOATS + ("arrival_time",):
            assert np.array_equal(getattr(one, name), getattr(batch, name)[i:i + 1], equal_nan=True), name


def test_3d_options_are_refused_in_a_planar_batch():
    with pytest.raises(ValueError, match="half_height: expected it only in a 3-D batch"):
        simulate_batch([[0, 0]], [[0, 100]], [[0, 5000]], [[0, 3000]], [[0, -100]], **engine_options(half_height=100.0))
    with pytest.raises(ValueError, match="weight: expected none with avoidance_plane='vertical'"):
        simulate_batch([[0, 0, 0]], [[0, 100, 0]], [[0, 5000, 0]], [[0, 3000, 0]], [[0, -100, 0]], **engine_options(avoidance_plane="vertical", weight=0.5))
    with pytest.raises(ValueError, match="avoidance_plane: expected one of any, horizontal, vertical"):
        simulate_batch([[0, 0, 0]], [[0, 100, 0]], [[0, 5000, 0]], [[0, 3000, 0]], [[0, -100, 0]], **engine_options(avoidance_plane="vertical-ish"))
    with pytest.raises(ValueError, match="detection_range: expected a range > 0 m"):
        simulate_batch([[0, 0, 0]], [[0, 100, 0]], [[0, 5000, 0]], [[0, 3000, 0]], [[0, -100, 0]], **engine_options(detection_range=-1.0))
    with pytest.raises(ValueError, match=r"goal: expected an array of shape \(1, 3\)"):
        simulate_batch([[0, 0, 0]], [[0, 100, 0]], [[0, 5000]], [[0, 3000, 0]], [[0, -100, 0]])


def test_planar_engine_has_the_sensor_gate_of_the_loop():
    from pncag.scenarios.generator import generate_encounters

    g = generate_encounters(200, np.random.default_rng(5), "mixed").states()
    for kw in (dict(detection_range=6000.0), dict(look_ahead=30.0)):
        engine = simulate_batch(*g, **engine_options(**kw), simulation=SIM)
        loop = simulate(PNCAGPolicy(**kw), *g[:3], (g[3], g[4]), guidance=GuidanceConfig(safety_radius=1000.0), simulation=SIM)
        open_ = simulate_batch(*g, simulation=SIM)
        assert not np.array_equal(engine.avoidance_time, open_.avoidance_time)  # the gate acts
        for name in ("min_separation", "avoidance_time", "accel_integral"):
            np.testing.assert_allclose(getattr(engine, name), getattr(loop, name), rtol=1e-9, err_msg=name)
        np.testing.assert_array_equal(engine.avoidance_entries, loop.avoidance_entries)


# ---- kernel by kernel against pncag.core ----

vec = st.tuples(*[st.floats(-5000, 5000, allow_nan=False)] * 3)
vel = st.tuples(*[st.floats(-300, 300, allow_nan=False)] * 3)


@settings(max_examples=200, deadline=None)
@given(p=vec, v=vel, g=vec, pn=st.booleans())
def test_navigation_kernel_is_the_core_law(p, v, g, pn):
    law = NavigationLaw.PN if pn else NavigationLaw.PURSUIT
    ref = navigation_command(np.array([p]), np.array([v]), np.array([g]), law, 3.0 if pn else 0.4,
                             math.radians(3.0), 5.0)[1][0]
    got = K3.navigation3(*p, *v, *g, pn, 3.0 if pn else 0.4, math.radians(3.0), 5.0)
    np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-12)


@settings(max_examples=200, deadline=None)
@given(r=vec, w=vel, latched=st.sampled_from([(0.0, 0.0, -1.0), (0.0, 0.0, 1.0), (0.6, 0.0, 0.8)]),
       tie=st.booleans())
def test_pn_kernel_is_the_core_law(r, w, latched, tie):
    assume(math.dist(r, (0, 0, 0)) > 1.0 and math.dist(w, (0, 0, 0)) > 0.1)  # not at the intruder, moving
    if tie:  # v_rel along r: the tie rule
        w = tuple(-0.05 * x for x in r)
    ref = pncag_command3(np.array([r]), np.array([w]), 1000.0, 3.0, np.array([latched]), 0.1, 4.0)
    ax, ay, az, td = K3.pncag3(*r, *w, 1000.0, 3.0, *latched, 0.1, 4.0, math.inf, False)
    np.testing.assert_allclose([ax, ay, az], ref.accel_vec[0], rtol=1e-12, atol=1e-12)
    assert td == pytest.approx(float(ref.theta_dot[0]), rel=1e-12, abs=1e-15)
    n = K3.avoidance_normal(*r, *w, *latched, True)
    np.testing.assert_allclose(n, avoidance_normal(np.array([r]), np.array([w]), np.array([latched]))[0],
                               rtol=1e-12, atol=1e-12)


@settings(max_examples=200, deadline=None)
@given(r=vec, w=vel, mode=st.sampled_from([0, 1]), R=st.floats(100.0, 3000.0), D=st.floats(1000.0, 9000.0),
       T=st.floats(5.0, 100.0))
def test_mode_gate_and_conflict_kernels_are_the_supervisors(r, w, mode, R, D, T):
    r_, w_ = np.array([r]), np.array([w])
    gate = bool(conflict_gate(r_, w_, D, T)[0])
    assert K3.gate(*r, *w, *r, D, T, 0.0) == gate
    assert K3.gate(*r, *w, *r, D, T, R) == bool(conflict_gate(r_, w_, D, T, radius=R)[0])
    assert K3.next_mode(mode, *r, *w, R, gate) == int(next_mode3(np.array([mode]), r_, w_, R, gate)[0])
    assert K3.cylinder_conflict(*r, *w, R, 0.2 * R) == bool(cylinder_conflict(r_, w_, R, 0.2 * R)[0])
    assert K3.well_clear(*r, *w) == bool(well_clear_violation(r_, w_)[0])


@settings(max_examples=200, deadline=None)
@given(x0=vec, d0=vel, x1=vec, d1=vel, planar=st.booleans())
def test_segment_kernel_is_the_cores(x0, d0, x1, d1, planar):
    if planar:
        x0, d0, x1, d1 = ((a[0], a[1], 0.0) for a in (x0, d0, x1, d1))
    k = 2 if planar else 3
    ref_d, ref_s = segment_min_distance(*(np.array([a[:k]]) for a in (x0, d0, x1, d1)), 0.1)
    d, s = K3.segment_min(*x0, *d0, *x1, *d1, 0.1)
    assert d == pytest.approx(float(ref_d[0]), rel=1e-12, abs=1e-12)
    assert s == pytest.approx(float(ref_s[0]), rel=1e-12, abs=1e-12)


@settings(max_examples=100, deadline=None)
@given(r=vec, w=vel, vT=vel, K=st.sampled_from([math.nan, 0.3, 0.8]))
def test_episode_kernel_is_the_supervisors(r, w, vT, K):
    assume(math.dist(r, (0, 0, 0)) > 1500.0 and math.dist(w, (0, 0, 0)) > 1.0)  # an episode's start
    vol = ProtectionVolume(1000.0, H_P)
    rs, ws, ts = (to_sphere(np.array([x]), vol)[0] for x in (r, w, vT))
    gain = FixedGain(3.0) if math.isnan(K) else PaperOptimalGain(K)
    ep = start_episode(np.array([r]), np.array([w]), np.array([vT]), 1000.0, gain, vol)
    n = K3.avoidance_normal(*rs, *ws, 0.0, 0.0, 0.0, False)
    np.testing.assert_allclose(n, ep.normal[0], rtol=1e-12, atol=1e-12)
    N, xi0 = K3.plane_gain(K, *rs, *ws, *ts, *n, float(vol.sphere_radius))
    assert xi0 == pytest.approx(float(ep.xi_0[0]), rel=1e-9, abs=1e-12)
    if not math.isnan(K):
        assert (N if not math.isnan(N) else 1.0 + 1.0 / math.sqrt(1.0 - K)) == pytest.approx(
            float(ep.nav_constant[0]), rel=1e-9)


@settings(max_examples=200, deadline=None)
@given(r=vec, w=vel, H=st.floats(30.0, 500.0), sense=st.sampled_from([1.0, -1.0]), floor=st.sampled_from([0.0, 0.3]))
def test_vertical_kernels_are_the_cores(r, w, H, sense, floor):
    from pncag.core.guidance3d import vertical_command, vertical_deficit, vertical_sense

    r_, w_ = np.array([r]), np.array([w])
    d, t = vertical_deficit(r_, w_, 1000.0, H, sense, floor)
    kd, kt = K3.vertical_deficit(*r, *w, 1000.0, H, sense, floor)
    assert kd == pytest.approx(float(d[0]), rel=1e-12, abs=1e-12) and kt == pytest.approx(float(t[0]), rel=1e-12)
    assert K3.vertical_sense(*r, *w, 1000.0, H, floor) == float(vertical_sense(r_, w_, 1000.0, H, floor)[0])
    a_z, _ = K3.vertical_accel(*r, *w, 1000.0, H, 3.0, sense, 0.1, 4.0)
    assert a_z == pytest.approx(float(vertical_command(r_, w_, 1000.0, H, 3.0, sense, 0.1, 4.0).accel_z[0]),
                                rel=1e-12, abs=1e-12)


def test_kernel_constants_are_the_cores():
    from pncag import metrics
    from pncag.core import geometry, guidance

    from pncag.core import guidance3d

    assert K3.TIE_TOLERANCE == geometry.TIE_TOLERANCE and K3.LENGTH_GUARD == guidance.LENGTH_GUARD
    assert K3.TIME_GUARD == guidance3d.TIME_GUARD
    for name in ("DMOD", "HMD_STAR", "TAU_MOD_STAR", "ZTHR", "NMAC_DISTANCE", "NMAC_HEIGHT", "LOS_TOLERANCE"):
        assert getattr(K3, name) == getattr(metrics, name), name
    from pncag.core.guidance3d import AVOIDANCE_PLANES

    assert [AVOIDANCE_PLANES[c] for c in (K3.PLANE_ANY, K3.PLANE_HORIZONTAL, K3.PLANE_VERTICAL)] == [
        "any", "horizontal", "vertical"]


@pytest.mark.slow
@pytest.mark.parametrize("half_height", [H_P, None], ids=["DO-365 cylinder", "sphere"])
def test_100000_generated_3d_conflicts_never_enter_the_protection_volume(half_height):
    """The issue's acceptance run, on the engine: no acceleration limit, perfect knowledge."""
    from pncag.experiments.evaluation import fly_3d_conflicts

    out = fly_3d_conflicts(100_000, 2026, half_height)
    # every one a conflict unless avoided, but for those whose miss lies within the LoS tolerance (1e-4
    # relative) of the volume's surface
    assert out["unmitigated_los"] > 99_900
    assert out["los"] == 0, out


def test_the_generated_loop_is_up_to_date():
    """The parallel loop of the 3-D engine is written by tools/generate_kernels3d.py from one template."""
    import runpy
    from pathlib import Path

    tool = runpy.run_path(str(Path(__file__).resolve().parents[2] / "tools" / "generate_kernels3d.py"))
    assert tool["main"](["--check"]) == 0
    text = tool["KERNELS"].read_text()
    assert tool["generated"](text) == text
    # the two copies of the lane body differ only in the law they evaluate
    body = text[text.index(tool["MARKER"]):]
    assert body.count("= _accel_avoidance(") == 4 and body.count("= _accel_navigation(") == 4
