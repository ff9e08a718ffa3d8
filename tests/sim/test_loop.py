"""The policy simulator: PNCAG equals the reference simulator, limits hold, batch equals loop, invariances."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pncag import GuidanceConfig, PaperOptimalGain, paper_cases, simulate_encounters
from pncag.policies import METHOD_NAMES, AircraftLimits, make_policy
from pncag.scenarios.generator import generate_encounters
from pncag.model import Encounter, SimulationConfig
from pncag.sim.loop import simulate, speed_envelope
from pncag.model import ConstantVelocityIntruders, RecordedIntruders

WIDE = AircraftLimits(accel_limit=1e6, min_speed_ratio=1e-6, max_speed_ratio=1e6)


def _arrays(encounters):
    return (np.array([e.ownship_position for e in encounters]), np.array([e.ownship_velocity for e in encounters]),
            np.array([e.goal for e in encounters]),
            (np.array([e.obstacle_position for e in encounters]), np.array([e.obstacle_velocity for e in encounters])))


def _random_encounters(n, seed, which="mixed"):
    g = generate_encounters(n, np.random.default_rng(seed), which)
    return [Encounter(*[x[i] for x in g.states()]) for i in range(n)]


@pytest.mark.slow
@pytest.mark.parametrize("gain", ["fixed", "paper"])
def test_pncag_with_wide_limits_equals_the_paper_aircraft(gain):
    # limits that never bind change nothing: the envelope and the clipping are no-ops until they act
    encounters = [c.encounter for c in paper_cases()] + _random_encounters(300 if gain == "fixed" else 60, 7)
    if gain == "fixed":
        ref = simulate_encounters(encounters, GuidanceConfig(accel_limit=1e6))
        policy = make_policy("pncag")
    else:
        ref = simulate_encounters(encounters, GuidanceConfig(gain=PaperOptimalGain(0.75), accel_limit=1e6))
        policy = make_policy("pncag-optimal", weight=0.75)
    got = simulate(policy, *_arrays(encounters), limits=WIDE)
    for name in ("min_separation", "avoidance_time", "accel_integral", "max_cross_track"):
        np.testing.assert_allclose(getattr(got, name), getattr(ref, name), rtol=1e-9, atol=1e-9, err_msg=name)
    np.testing.assert_allclose(got.arrival_time, ref.arrival_time, rtol=1e-12)
    assert got.avoidance_entries.tolist() == ref.avoidance_entries.tolist()


@pytest.mark.engine  # every method of the comparison: part of make test, not of make test-fast
@pytest.mark.parametrize("method", METHOD_NAMES)
def test_every_method_respects_the_acceleration_limit_and_the_speed_envelope(method):
    encounters = [c.encounter for c in paper_cases()] + _random_encounters(12, 3, "conflicts")
    limits = AircraftLimits(accel_limit=3.0, min_speed_ratio=0.9, max_speed_ratio=1.1)
    got = simulate(make_policy(method), *_arrays(encounters), limits=limits,
                          simulation=SimulationConfig(t_max=300.0))
    assert np.all(got.max_accel <= 3.0 * (1 + 1e-12))
    speed0 = np.hypot(*np.array([e.ownship_velocity for e in encounters]).T)
    # one RK4 step past the edge at most
    assert np.all(got.final_speed <= 1.1 * speed0 + 3.0 * 0.1 + 1e-9)
    assert np.all(got.final_speed >= 0.9 * speed0 - 3.0 * 0.1 - 1e-9)
    assert got.decisions > 0 and got.decision_time_s > 0


def test_speed_envelope_removes_only_the_leaving_component():
    v = np.array([[130.0, 0.0], [70.0, 0.0], [100.0, 0.0], [130.0, 0.0]])
    a = np.array([[2.0, 1.0], [-2.0, 1.0], [2.0, 1.0], [-2.0, 1.0]])
    out = speed_envelope(v, a, np.full(4, 70.0), np.full(4, 130.0))
    np.testing.assert_array_equal(out, [[0.0, 1.0], [0.0, 1.0], [2.0, 1.0], [-2.0, 1.0]])


@pytest.mark.engine  # every method of the comparison: part of make test, not of make test-fast
@settings(max_examples=6)
@given(st.sampled_from(["pncag", "vo", "mvp", "apf", "orca"]), st.integers(0, 10_000))
def test_batch_equals_loop(method, seed):
    encounters = _random_encounters(3, seed, "conflicts")
    sim = SimulationConfig(t_max=200.0)
    batch = simulate(make_policy(method), *_arrays(encounters), limits=AircraftLimits(), simulation=sim)
    for i, e in enumerate(encounters):
        one = simulate(make_policy(method), *_arrays([e]), limits=AircraftLimits(), simulation=sim)
        for name in ("min_separation", "accel_integral", "arrival_time", "max_cross_track"):
            np.testing.assert_allclose(getattr(one, name)[0], getattr(batch, name)[i], rtol=1e-12, atol=1e-9,
                                       err_msg=f"{method} {name} {i}")


@pytest.mark.engine  # every method of the comparison: part of make test, not of make test-fast
@settings(max_examples=8)
@given(st.sampled_from(["pncag", "pncag-robust", "vo", "mvp", "apf"]), st.floats(-math.pi, math.pi),
       st.tuples(st.floats(-5e4, 5e4), st.floats(-5e4, 5e4)), st.booleans())
def test_rotation_translation_and_mirror_invariance(method, angle, shift, mirror):
    encounters = [c.encounter for c in paper_cases()[1:]] + _random_encounters(3, 17, "conflicts")
    if mirror:
        # the paper's cases are exact collision courses (zero miss distance): MVP, as BlueSky, then pushes to a
        # fixed side of the line of sight, and PNCAG breaks a head-on tie to the right, so a mirror image turns
        # the other way with another effort; the random conflicts have no such tie
        encounters = encounters[2:]
    moved = [e.transformed(angle, shift, mirror) for e in encounters]
    sim = SimulationConfig(t_max=250.0)
    # the encounters and their images in one batch: a batch's rows are its encounters flown alone
    both = simulate(make_policy(method), *_arrays(encounters + moved), limits=AircraftLimits(), simulation=sim)
    a, b = both.take(np.arange(len(encounters))), both.take(np.arange(len(encounters), 2 * len(encounters)))
    np.testing.assert_allclose(b.min_separation, a.min_separation, rtol=1e-6, atol=1e-3)
    np.testing.assert_allclose(b.accel_integral, a.accel_integral, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(b.arrival_time, a.arrival_time, rtol=1e-9, atol=1e-6)


@pytest.mark.slow
def test_recorded_straight_track_equals_constant_velocity():
    encounters = [c.encounter for c in paper_cases()]
    p, v, goal, (pT, vT) = _arrays(encounters)
    t = np.arange(0.0, 700.0, 30.0)
    tracks = [(t, pT[i] + vT[i] * t[:, None]) for i in range(3)]
    a = simulate(make_policy("pncag"), p, v, goal, ConstantVelocityIntruders(pT, vT))
    b = simulate(make_policy("pncag"), p, v, goal, RecordedIntruders(tracks))
    np.testing.assert_allclose(b.min_separation, a.min_separation, rtol=1e-9)
    np.testing.assert_allclose(b.accel_integral, a.accel_integral, rtol=1e-9)


def test_bad_input_is_named():
    p, v, goal, intr = _arrays([c.encounter for c in paper_cases()])
    with pytest.raises(ValueError, match=r"ownship_velocity: expected an array of shape \(3, 2\)"):
        simulate(make_policy("vo"), p, v[:2], goal, intr)
    bad = goal.copy()
    bad[1, 0] = np.nan
    with pytest.raises(ValueError, match="goal: expected finite numbers.*row 1"):
        simulate(make_policy("vo"), p, v, bad, intr)
    with pytest.raises(ValueError, match="intruders: expected 3 intruders"):
        simulate(make_policy("vo"), p, v, goal, (intr[0][:2], intr[1][:2]))
    with pytest.raises(ValueError, match="speeds > 0"):
        simulate(make_policy("vo"), p, v * 0.0, goal, intr)
    with pytest.raises(ValueError, match="method: expected one of"):
        make_policy("rvo")
    with pytest.raises(ValueError, match="accel_limit"):
        AircraftLimits(accel_limit=0.0)


@pytest.mark.slow  # seconds of the NumPy loop: in make test, not in make test-fast
def test_the_loop_takes_the_volume_and_the_limits_from_the_guidance_options():
    # a GuidanceConfig's volume and limits are the keywords they replace: the same run, bit for bit
    encounters = [c.encounter for c in paper_cases()] + _random_encounters(20, 11)
    p, v, goal, intr = _arrays(encounters)
    R_P = np.random.default_rng(4).uniform(600.0, 1400.0, len(p))
    given_options = simulate(make_policy("pncag"), p, v, goal, intr, GuidanceConfig(accel_limit=15.0),
                             per_encounter={"safety_radius": R_P})
    given_limits = simulate(make_policy("pncag"), p, v, goal, intr, per_encounter={"safety_radius": R_P},
                            limits=AircraftLimits.none(15.0))
    np.testing.assert_array_equal(given_options.min_separation, given_limits.min_separation)
    np.testing.assert_array_equal(given_options.safety_radius, R_P)
    assert given_options.max_accel.max() <= 15.0 + 1e-9
    # a larger radius is steered around and scored: every encounter passes further off
    wide = simulate(make_policy("pncag"), p, v, goal, intr, GuidanceConfig(safety_radius=2000.0))
    assert np.all(wide.safety_radius == 2000.0) and np.all(wide.min_separation > 2000.0 - 1.0)


def test_the_guidance_options_are_checked_where_the_loop_takes_them():
    p, v, goal, intr = _arrays([c.encounter for c in paper_cases()])
    with pytest.raises(ValueError, match="guidance: expected a pncag.model.GuidanceConfig, found dict"):
        simulate(make_policy("pncag"), p, v, goal, intr, {"safety_radius": 900.0})
    with pytest.raises(ValueError, match=r"per_encounter: expected arrays of safety_radius, half_height.*'weight'"):
        simulate(make_policy("pncag"), p, v, goal, intr, per_encounter={"weight": np.full(3, 0.5)})
    with pytest.raises(ValueError, match="safety_radius: expected a safety radius > 0 m"):
        simulate(make_policy("pncag"), p, v, goal, intr, per_encounter={"safety_radius": [900.0, -1.0, 900.0]})
    with pytest.raises(ValueError, match="limits: expected the aircraft's limits in one place"):
        simulate(make_policy("pncag"), p, v, goal, intr, GuidanceConfig(accel_limit=5.0), limits=AircraftLimits())
    with pytest.raises(ValueError, match="half_height: expected none in a 2-D scene"):
        simulate(make_policy("pncag"), p, v, goal, intr, GuidanceConfig(half_height=150.0))


def test_a_run_ends_at_its_first_exit_on_the_loop_only():
    from pncag.sim.batch import simulate_batch

    encounters = [c.encounter for c in paper_cases()]
    p, v, goal, intr = _arrays(encounters)
    whole = simulate(make_policy("pncag"), p, v, goal, intr)
    first = simulate(make_policy("pncag"), p, v, goal, intr, simulation=SimulationConfig(stop_after_avoidance=True))
    assert np.all(first.avoidance_exits == 1) and np.all(first.end_time < whole.end_time)
    assert np.all(np.isnan(first.arrival_time)) and np.all(whole.arrived)
    with pytest.raises(ValueError, match="simulation.stop_after_avoidance: expected False on the compiled engines"):
        simulate_batch(p, v, goal, *intr, simulation=SimulationConfig(stop_after_avoidance=True))
    with pytest.raises(ValueError, match="stop_after_avoidance: expected True or False, found 'yes'"):
        SimulationConfig(stop_after_avoidance="yes")


@pytest.mark.slow  # seconds of the NumPy loop: in make test, not in make test-fast
def test_in_a_scene_only_the_equipped_aircraft_avoid():
    from pncag.model import OtherAircraft

    p = np.array([[0.0, 0.0], [0.0, 20000.0]])
    v = np.array([[0.0, 100.0], [0.0, -100.0]])  # head-on, 200 m/s closing
    goal = np.array([[0.0, 30000.0], [0.0, -10000.0]])
    both = simulate(make_policy("pncag"), p, v, goal, OtherAircraft.all_pairs(2))
    one = simulate(make_policy("pncag"), p, v, goal, OtherAircraft.all_pairs(2, equipped=np.array([True, False])))
    assert np.all(both.avoidance_entries > 0)
    assert one.avoidance_entries[0] > 0 and one.avoidance_entries[1] == 0
    assert one.accel_integral[1] == 0.0 and not one.los[0]
    with pytest.raises(ValueError, match=r"equipped: expected 2 booleans, one per aircraft, found int64 of shape \(2,\)"):
        OtherAircraft.all_pairs(2, equipped=np.array([1, 0]))
