"""Contract of the compiled engine: it equals the reference simulator."""

import numpy as np
import pytest

from pncag.scenarios.cases import paper_cases
from pncag.scenarios.generator import generate_encounters
from pncag.sim.batch import MemoryEstimateError, check_memory, simulate_batch
from pncag.model import Encounter, FixedGain, GuidanceConfig, PaperOptimalGain, SimulationConfig
from pncag.sim.encounter import simulate_encounter, simulate_encounters

METRICS = (("min_separation", "min_separation"), ("avoidance_time", "avoidance_time"),
           ("accel_integral", "accel_integral"), ("max_accel", "max_accel"), ("max_cross_track", "max_cross_track"),
           ("final_speed", "final_speed"), ("t_min_separation", "t_min_separation"), ("theta_travel", "theta_travel"))


def _states(encounters):
    return [np.array([getattr(e, name) for e in encounters])
            for name in ("ownship_position", "ownship_velocity", "goal", "obstacle_position", "obstacle_velocity")]


def _assert_equal_to_reference(batch, refs, rel=1e-9):
    for i, ref in enumerate(refs):
        s = ref.summary
        for b_name, r_name in METRICS:
            assert getattr(batch, b_name)[i] == pytest.approx(getattr(s, r_name), rel=rel, abs=1e-9), (i, b_name)
        assert batch.avoidance_entries[i] == s.avoidance_entries and batch.avoidance_exits[i] == s.avoidance_exits
        assert batch.arrived[i] == s.arrived
        if s.arrived:
            assert batch.arrival_time[i] == pytest.approx(s.arrival_time, rel=rel)
        if s.nav_constant is None:
            assert np.isnan(batch.nav_constant[i])
        else:
            assert batch.nav_constant[i] == pytest.approx(s.nav_constant, rel=rel)


def test_contract_on_300_random_encounters():
    rng = np.random.default_rng(300)
    gen = generate_encounters(300, rng, "mixed")
    M = len(gen)
    R_P = rng.uniform(600, 1500, M)
    N = rng.uniform(1.5, 6.0, M)
    a_lim = np.where(rng.random(M) < 0.5, np.inf, rng.uniform(1.0, 40.0, M))
    sim = SimulationConfig(dt=0.1, t_max=500.0)
    batch = simulate_batch(*gen.states(), safety_radius=R_P, nav_constant=N, accel_limit=a_lim, simulation=sim)
    encs = [Encounter(*(tuple(a[i]) for a in gen.states())) for i in range(M)]
    guids = [GuidanceConfig(safety_radius=R_P[i], gain=FixedGain(N[i]),
                            accel_limit=None if np.isinf(a_lim[i]) else a_lim[i]) for i in range(M)]
    refs = simulate_encounters(encs, guids, simulation=sim)
    assert sum(r.summary.avoidance_entries > 0 for r in refs) > 50  # the sample has conflicts
    assert sum(r.summary.avoidance_entries == 0 for r in refs) > 50  # and non-conflicts
    _assert_equal_to_reference(batch, refs)


@pytest.mark.parametrize("gain", [FixedGain(3.0), PaperOptimalGain(0.75)])
def test_paper_cases_equal_the_core(gain):
    cases = paper_cases()
    refs = simulate_encounters([c.encounter for c in cases], GuidanceConfig(gain=gain))
    kw = {"nav_constant": gain.nav_constant} if isinstance(gain, FixedGain) else {"weight": gain.weight}
    batch = simulate_batch(*_states([c.encounter for c in cases]), record=[0, 2], **kw)
    _assert_equal_to_reference(batch, refs, rel=1e-12)
    traj = batch.trajectories[2]
    np.testing.assert_allclose(traj["t"], refs[2].t, rtol=0, atol=1e-9)
    np.testing.assert_allclose(traj["state"][:, 0:2], refs[2].ownship_position, rtol=1e-12, atol=1e-6)
    np.testing.assert_array_equal(traj["mode"], refs[2].mode)
    assert 1 not in batch.trajectories  # only the asked-for subset is kept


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
        ({"ownship_position": np.zeros((3, 3))}, r"ownship_position: expected an array of shape \(M, 2\), found shape \(3, 3\)"),
        ({"goal": np.zeros((2, 2))}, r"goal: expected an array of shape \(3, 2\), found shape \(2, 2\)"),
        ({"intruder_velocity": np.array([[1.0, 0], [np.nan, 0], [1.0, 0]])}, r"intruder_velocity: expected finite numbers, found \[nan, 0.0\] at row 1"),
        ({"ownship_velocity": np.zeros((3, 2))}, "non-zero ownship speed"),
        ({"safety_radius": -1.0}, "safety_radius: expected a safety radius > 0 m"),
        ({"nav_constant": [3.0, 1.0, 3.0]}, r"nav_constant: expected N > 1 \(convergence condition, eq. \(10\)\), found 1.0 at index 1"),
        ({"weight": 1.0}, r"weight: expected K in \[0, 1\)"),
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
    with pytest.raises(ValueError, match=match):
        simulate_batch(*args.values(), **kwargs)


def test_memory_estimate_refuses_before_allocating():
    with pytest.raises(MemoryEstimateError, match=r"batch of 10000000000 encounters .* MiB available"):
        check_memory(10_000_000_000, 6000)


def test_no_root_of_33_34_flies_the_direct_optimum_as_the_reference_does():
    # K = 0, a tail chase with mu ~ 4 and v_rel a hair inside the cone (xi_0 ~ 1e-9): rhs(33) = 0 < N
    from tests.core.test_supervisor import NO_ROOT

    r = simulate_batch(*(np.array([x]) for x in NO_ROOT), weight=0.0)
    ref = simulate_encounter(Encounter(*NO_ROOT), GuidanceConfig(gain=PaperOptimalGain(0.0)))
    assert ref.summary.gain_fallbacks == 1
    assert r.nav_constant[0] == ref.summary.nav_constant == 2.0  # 1 + 1/sqrt(1 - 0)
    np.testing.assert_allclose(r.min_separation[0], ref.summary.min_separation, rtol=1e-9)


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
