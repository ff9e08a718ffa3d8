"""Contract of the compiled engine: it equals the reference simulator."""

import numpy as np
import pytest

from pncag.core.errors import InputError
from pncag.scenarios.cases import paper_cases
from pncag.scenarios.generator import generate_encounters
from pncag.sim.batch import MemoryEstimateError, check_memory, simulate_batch
from pncag.core.navigation import NavigationLaw
from pncag.model import Encounter, FixedGain, GuidanceConfig, NavigationConfig, PaperOptimalGain, SimulationConfig
from pncag.sim.encounter import simulate_encounter, simulate_encounters

from ..conftest import engine_options

#: compiles or runs the numba engine, the comparisons or BlueSky: left out of `make test-fast`
pytestmark = pytest.mark.engine

METRICS = (("min_separation", "min_separation"), ("avoidance_time", "avoidance_time"),
           ("accel_integral", "accel_integral"), ("max_accel", "max_accel"), ("max_cross_track", "max_cross_track"),
           ("final_speed", "final_speed"), ("t_min_separation", "t_min_separation"), ("theta_travel", "theta_travel"))


def _states(encounters):
    return [np.array([getattr(e, name) for e in encounters])
            for name in ("ownship_position", "ownship_velocity", "goal", "obstacle_position", "obstacle_velocity")]


def _assert_equal_to_reference(batch, ref, rel=1e-9):
    for b_name, r_name in METRICS:
        np.testing.assert_allclose(getattr(batch, b_name), getattr(ref, r_name), rtol=rel, atol=1e-9, err_msg=b_name)
    for name in ("avoidance_entries", "avoidance_exits", "arrived", "well_clear_violation", "steps", "gain_fallbacks"):
        np.testing.assert_array_equal(getattr(batch, name), getattr(ref, name), err_msg=name)
    np.testing.assert_allclose(batch.arrival_time, ref.arrival_time, rtol=rel, err_msg="arrival_time")
    np.testing.assert_allclose(batch.nav_constant, ref.nav_constant, rtol=rel, err_msg="nav_constant")
    np.testing.assert_allclose(batch.xi_0, ref.xi_0, rtol=rel, atol=1e-12, err_msg="xi_0")


def test_contract_on_300_random_encounters():
    rng = np.random.default_rng(300)
    gen = generate_encounters(300, rng, "mixed")
    M = len(gen)
    R_P = rng.uniform(600, 1500, M)
    N = rng.uniform(1.5, 6.0, M)
    a_lim = np.where(rng.random(M) < 0.5, np.inf, rng.uniform(1.0, 40.0, M))
    sim = SimulationConfig(dt=0.1, t_max=500.0)
    batch = simulate_batch(*gen.states(), **engine_options(safety_radius=R_P, nav_constant=N, accel_limit=a_lim), simulation=sim)
    encs = [Encounter(*(tuple(a[i]) for a in gen.states())) for i in range(M)]
    guids = [GuidanceConfig(safety_radius=R_P[i], gain=FixedGain(N[i]),
                            accel_limit=None if np.isinf(a_lim[i]) else a_lim[i]) for i in range(M)]
    refs = simulate_encounters(encs, guids, simulation=sim, record=False)
    assert np.sum(refs.avoidance_entries > 0) > 50  # the sample has conflicts
    assert np.sum(refs.avoidance_entries == 0) > 50  # and non-conflicts
    _assert_equal_to_reference(batch, refs)


def test_contract_with_pn_navigation_and_a_random_K_per_encounter():
    rng = np.random.default_rng(301)
    gen = generate_encounters(120, rng, "mixed")
    M = len(gen)
    K = rng.uniform(0.0, 0.95, M)
    sim = SimulationConfig(dt=0.1, t_max=500.0)
    nav = NavigationConfig(law=NavigationLaw.PN)
    batch = simulate_batch(*gen.states(), **engine_options(weight=K), navigation=nav, simulation=sim)
    encs = [Encounter(*(tuple(a[i]) for a in gen.states())) for i in range(M)]
    refs = simulate_encounters(encs, [GuidanceConfig(gain=PaperOptimalGain(k)) for k in K], nav, sim, record=False)
    assert np.sum(refs.avoidance_entries > 0) >= 25
    assert np.unique(np.round(refs.nav_constant[refs.avoidance_entries > 0], 6)).size >= 20  # N differs with K
    _assert_equal_to_reference(batch, refs)


@pytest.mark.parametrize("gain", [FixedGain(3.0), PaperOptimalGain(0.75)])
def test_paper_cases_equal_the_core(gain):
    cases = paper_cases()
    refs = simulate_encounters([c.encounter for c in cases], GuidanceConfig(gain=gain))
    kw = {"nav_constant": gain.nav_constant} if isinstance(gain, FixedGain) else {"weight": gain.weight}
    batch = simulate_batch(*_states([c.encounter for c in cases]), **engine_options(**kw), record=[0, 2])
    _assert_equal_to_reference(batch, refs, rel=1e-12)
    got, want = batch.trajectories.series(2), refs.trajectories.series(2)
    np.testing.assert_allclose(got["t"], want["t"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(got["p"], want["p"], rtol=1e-12, atol=1e-6)
    np.testing.assert_array_equal(got["mode"], want["mode"])
    np.testing.assert_allclose(got["accel"], want["accel"], rtol=1e-9, atol=1e-12)
    assert batch.trajectories.index.tolist() == [0, 2]  # only the asked-for subset is kept


def test_same_inputs_give_identical_results_bit_for_bit():
    gen = generate_encounters(2000, np.random.default_rng(5))
    a = simulate_batch(*gen.states())
    again = simulate_batch(*gen.states())
    # 55 tiles in one call, and 200 tiles in 4 calls: the tiling and the threads' order change nothing
    b = simulate_batch(*gen.states(), tile_size=37)
    calls = []
    c = simulate_batch(*gen.states(), tile_size=10, progress=lambda done, total: calls.append((done, total)))
    assert calls == [(640, 2000), (1280, 2000), (1920, 2000), (2000, 2000)]
    for name in ("min_separation", "t_min_separation", "accel_integral", "arrival_time", "avoidance_time",
                 "max_cross_track", "steps", "end_time", "nav_constant", "avoidance_entries"):
        for other in (again, b, c):
            np.testing.assert_array_equal(getattr(a, name), getattr(other, name), err_msg=name)


def test_bad_tile_size_is_named():
    gen = generate_encounters(3, np.random.default_rng(5))
    with pytest.raises(ValueError, match="tile_size: expected an integer >= 1, found 0"):
        simulate_batch(*gen.states(), tile_size=0)


def test_unmitigated_flight_has_no_avoidance():
    gen = generate_encounters(200, np.random.default_rng(6))
    r = simulate_batch(*gen.states(), avoidance=False)
    assert np.all(r.avoidance_entries == 0)
    np.testing.assert_allclose(r.min_separation, gen.hmd, rtol=1e-6, atol=1e-3)


@pytest.mark.parametrize(
    "change, match",
    [
        ({"ownship_position": np.ones((3, 3))}, r"ownship_velocity: expected an array of shape \(3, 3\), found shape "
                                                r"\(3, 2\)"),
        ({"ownship_position": np.zeros((3, 4))}, r"ownship_position: expected an array of shape \(M, 2\) or \(M, 3\), "
                                                 r"found shape \(3, 4\)"),
        ({"goal": np.zeros((2, 2))}, r"goal: expected an array of shape \(3, 2\), found shape \(2, 2\)"),
        ({"intruder_velocity": np.array([[1.0, 0], [np.nan, 0], [1.0, 0]])}, r"intruder_velocity: expected finite numbers, found \[nan, 0.0\] at row 1"),
        ({"ownship_velocity": np.zeros((3, 2))}, "non-zero ownship speed"),
        ({"safety_radius": -1.0}, "safety_radius: expected a safety radius R_P > 0 m, found -1"),
        ({"per_encounter": {"safety_radius": [1000.0, -1.0, 1000.0]}}, "safety_radius: expected a safety radius > 0 m"),
        ({"per_encounter": {"radius": [1000.0] * 3}}, r"per_encounter: expected arrays of safety_radius, half_height, "
                                                       r"nav_constant, weight, accel_limit, found \['radius'\]"),
        ({"nav_constant": [3.0, 1.0, 3.0]}, r"nav_constant: expected N > 1 \(convergence condition, eq. \(10\)\), found 1.0 at index 1"),
        ({"weight": 1.0}, r"weight_K: expected a cost weight K in \[0, 1\)"),
        ({"accel_limit": np.array([1.0, 2.0])}, r"accel_limit: expected a number or an array of shape \(3,\)"),
        ({"record": [7]}, r"record: expected encounter indices in \[0, 3\)"),
    ],
)
def test_bad_arrays_are_named(change, match):
    gen = generate_encounters(3, np.random.default_rng(1))
    args = dict(zip(("ownship_position", "ownship_velocity", "goal", "intruder_position", "intruder_velocity"), gen.states()))
    kwargs = {}
    for k, v in change.items():
        (args if k in args else kwargs)[k] = v
    record = kwargs.pop("record", None)
    direct = kwargs.pop("per_encounter", None)
    with pytest.raises(ValueError, match=match):
        options = engine_options(**kwargs)
        if direct is not None:
            options["per_encounter"] = direct
        simulate_batch(*args.values(), **options, record=record)


def test_memory_estimate_refuses_before_allocating():
    with pytest.raises(MemoryEstimateError, match=r"batch of 10000000000 encounters .* MiB available"):
        check_memory(10_000_000_000, 6000)


def test_no_root_of_33_34_flies_the_direct_optimum_as_the_reference_does():
    # K = 0, a tail chase with mu ~ 4 and v_rel a hair inside the cone (xi_0 ~ 1e-9): rhs(33) = 0 < N
    from tests.core.test_supervisor import NO_ROOT

    r = simulate_batch(*(np.array([x]) for x in NO_ROOT), **engine_options(weight=0.0))
    ref = simulate_encounter(Encounter(*NO_ROOT), GuidanceConfig(gain=PaperOptimalGain(0.0)))
    assert ref.gain_fallbacks[0] == r.gain_fallbacks[0] == 1
    assert r.nav_constant[0] == ref.nav_constant[0] == 2.0  # 1 + 1/sqrt(1 - 0)
    np.testing.assert_allclose(r.min_separation[0], ref.min_separation[0], rtol=1e-9)


@pytest.mark.slow
def test_engine_converges_as_dt_shrinks_on_10000_encounters():
    gen = generate_encounters(10_000, np.random.default_rng(2026))
    pct = {}
    for dt in (0.1, 0.05, 0.02):
        r = simulate_batch(*gen.states(), simulation=SimulationConfig(dt=dt, t_max=600.0))
        assert r.arrived.all(), dt
        assert r.min_separation.min() >= 0.999 * 1000.0, dt
        pct[dt] = np.percentile(r.min_separation, [1, 5, 50])
    for dt in (0.05, 0.02):
        np.testing.assert_allclose(pct[dt], pct[0.1], rtol=1e-3)
    # the finer step grazes R_P more closely
    assert abs(pct[0.02][0] - 1000.0) < abs(pct[0.1][0] - 1000.0)


@pytest.mark.parametrize("terms, found", [
    (dict(resolution_margin=1.05), "resolution_margin 1.05"), (dict(time_constant=3.0), "time_constant 3"),
    (dict(side_release=0.1), "side_release 0.1"), (dict(reachable_sense=True), "reachable_sense True")])
def test_the_batch_engine_refuses_the_robust_terms(terms, found):
    """The batch engine flies the paper's law: a robust term, the larger volume of (R4) among them, is
    refused with what it flies and where the robust PNCAG flies."""
    enc = generate_encounters(4, np.random.default_rng(1))
    with pytest.raises(InputError, match=rf"expected the paper's law on the batch engine .*found .*{found}.* \(the "
                                         r"robust PNCAG flies on"):
        simulate_batch(*enc.states(), GuidanceConfig(**terms))
