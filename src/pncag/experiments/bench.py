"""Benchmark: the same encounters through three simulators.

(a) the compiled batch engine (:func:`pncag.sim.batch.simulate_batch`), on planar encounters and on 3-D ones
    (:func:`~pncag.scenarios.generator.generate_encounters_3d`: the same horizontal draws with climbs, descents
    and a vertical miss, around the DO-365 cylinder of 1,000 m by ``ZTHR``), with their ratio;
(b) the NumPy closed loop with PNCAG (:func:`pncag.sim.encounter.simulate_encounter`, one encounter at a time)
    in a Python loop, on a subset;
(d) on encounters of the bundled encounter model (manoeuvring intruders, ADS-B tracks), the engine on sampled
    trajectories (:func:`pncag.sim.sampled.simulate_sampled`) against the NumPy loop with the same
    ``reference`` and ``perceived`` (side by side), in encounters per second;
(c) a straightforward per-encounter :func:`scipy.integrate.solve_ivp`
    simulation of the same model, as a user might write it: the law from
    :mod:`pncag.core` inside the right-hand side, the mode switched there,
    RK45 with ``max_step = dt`` and an arrival event, on a smaller subset.

One encounter-step is one integration step of one unfinished encounter at
``dt = 0.1 s``; for (c), which chooses its own steps, an encounter counts the
steps the engine took for it. Speeds are reported as encounter-steps per
second, with their ratios, in one process on one machine.
"""

from __future__ import annotations

import math
import resource
import time
from dataclasses import replace
from typing import Callable

import numpy as np
from scipy.integrate import solve_ivp

from ..core.constants import DMOD, G0, ZTHR
from ..core.errors import InputError
from ..core.gains import FixedGain
from ..core.guidance import pncag_command
from ..core.supervisor import start_episode, transition
from ..core.navigation import navigation_command
from ..output import machine_description
from ..policies import PNCAGPolicy
from ..scenarios.generator import generate_encounters, generate_encounters_3d
from ..sim.loop import simulate
from ..sim.batch import compile_engine, simulate_batch
from ..model import Encounter, GuidanceConfig, NavigationConfig, SimulationConfig
from ..sim.encounter import simulate_encounter

__all__ = ["run_benchmark", "solve_ivp_encounter", "machine_description"]


def solve_ivp_encounter(enc: Encounter, safety_radius: float, nav_constant: float, simulation: SimulationConfig,
                        navigation: NavigationConfig) -> float:
    """Fly one encounter with ``solve_ivp``; returns the final time reached."""
    goal = np.asarray(enc.goal)
    state = {"mode": np.zeros(1, dtype=np.int8), "side": -1.0}
    gain = FixedGain(nav_constant)

    def rhs(t, y):
        p, v, p_T = y[0:2], y[2:4], y[4:6]
        v_T = np.asarray(enc.obstacle_velocity)
        r, v_rel = p_T - p, v - v_T
        mode, entering, _ = transition(state["mode"], r[None], v_rel[None], safety_radius)
        if entering[0]:
            state["side"] = float(start_episode(r, v_rel, v_T, safety_radius, gain).side[0])
        state["mode"] = mode
        if mode[0] == 1:
            a_vec = pncag_command(r, v_rel, safety_radius, nav_constant, state["side"], simulation.dt).accel_vec
        else:
            _, a_vec = navigation_command(p, v, goal, navigation.law, navigation.gain, navigation.max_turn_rate)
        return np.concatenate([v, a_vec, v_T])

    def arrived(t, y):
        return math.hypot(y[0] - goal[0], y[1] - goal[1]) - navigation.goal_tolerance

    arrived.terminal = True
    y0 = np.concatenate([enc.ownship_position, enc.ownship_velocity, enc.obstacle_position])
    sol = solve_ivp(rhs, (0.0, simulation.t_max), y0, method="RK45", max_step=simulation.dt, events=arrived,
                    rtol=1e-6, atol=1e-3)
    return float(sol.t[-1])


#: runs of each engine; the faster of each is reported
ENGINE_REPEATS = 2


def _sampled_benchmark(n: int, loop_n: int, seed: int) -> dict:
    """(d): PNCAG on ``n`` encounters of cor_v1 seen through ADS-B, on the engine and (the first ``loop_n``)
    on the NumPy loop; both fly 90 s at dt = 0.1 s."""
    from ..model.intruders import SampledTrajectories
    from ..model.surveillance import Surveillance, track
    from ..policies.base import AircraftLimits
    from ..scenarios.encounter_model import bundled_model, read_model
    from ..scenarios.model_encounters import build_encounters
    from ..sim.sampled import simulate_sampled

    enc = build_encounters(read_model(bundled_model()), n, seed)
    own, intr = SampledTrajectories(enc.own_p, enc.own_v), SampledTrajectories(enc.intruder_p, enc.intruder_v)
    seen = track(intr, Surveillance.named("adsb"), 90.0, seed, enc.index, own)
    sim = SimulationConfig(dt=0.1, t_max=90.0)
    a_lim = 0.25 * G0
    cylinder = GuidanceConfig(safety_radius=DMOD, half_height=ZTHR)
    t0 = time.perf_counter()
    simulate_sampled(own, intr, seen, guidance=replace(cylinder, accel_limit=a_lim), simulation=sim)
    engine_s = time.perf_counter() - t0
    sub = enc.subset(np.arange(loop_n))
    own_s, intr_s = SampledTrajectories(sub.own_p, sub.own_v), SampledTrajectories(sub.intruder_p, sub.intruder_v)
    seen_s = type(seen)(seen.p[:loop_n], seen.v[:loop_n], seen.period, seen.latency)
    t0 = time.perf_counter()
    simulate(PNCAGPolicy(), sub.own_p[:, 0], sub.own_v[:, 0], sub.own_p[:, -1], intr_s, cylinder,
             limits=AircraftLimits.none(a_lim), simulation=sim, reference=own_s, perceived=seen_s)
    loop_s = time.perf_counter() - t0
    engine_rate, loop_rate = n / engine_s, loop_n / loop_s
    return {"model_engine_encounters_per_s": engine_rate, "model_loop_encounters_per_s": loop_rate,
            "speedup_model_vs_loop": engine_rate / loop_rate, "n_model_engine": n, "n_model_loop": loop_n}


def _peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def run_benchmark(
    n: int = 100_000,
    seed: int = 2004,
    loop_subset: int = 20,
    ivp_subset: int = 3,
    progress: Callable[[str], None] | None = None,
) -> dict:
    """Run (a), (b) and (c) on the same generated conflicts; return the figures.

    Keys: ``engine_steps_per_s``, ``loop_steps_per_s``, ``solve_ivp_steps_per_s``,
    ``speedup_vs_solve_ivp``, ``speedup_vs_loop``; in 3-D ``engine_3d_steps_per_s``, ``engine_3d_vs_2d`` (the
    ratio of the two engines' rates in this run), ``loop_3d_steps_per_s``, ``speedup_3d_vs_loop`` and
    ``engine_3d_los`` (protection volumes entered); on the encounter model ``model_engine_encounters_per_s``,
    ``model_loop_encounters_per_s`` and ``speedup_model_vs_loop``; ``peak_rss_mb``, plus the sizes,
    the compile (or cache-load) time and the machine.
    """
    say = progress or (lambda msg: None)
    if n < max(loop_subset, ivp_subset):
        raise InputError(f"--n: expected at least {max(loop_subset, ivp_subset)} encounters, found {n}")
    simulation = SimulationConfig(dt=0.1, t_max=600.0)
    navigation = NavigationConfig()
    gen = generate_encounters(n, np.random.default_rng(seed))
    states = gen.states()

    say("compiling (or loading the cached) engine ...")
    compile_s = compile_engine()
    states3 = generate_encounters_3d(n, np.random.default_rng(seed), "conflicts", 1000.0, ZTHR).states()
    # the 2-D and the 3-D engine alternately, twice each; each keeps its faster run, so that a pause of the
    # shared machine during one run does not decide their ratio
    engine_s = engine3_s = math.inf
    for rep in range(ENGINE_REPEATS):
        say(f"engine: {n} encounters (run {rep + 1} of {ENGINE_REPEATS}) ...")
        t0 = time.perf_counter()
        res = simulate_batch(*states, simulation=simulation, navigation=navigation)
        engine_s = min(engine_s, time.perf_counter() - t0)
        say(f"engine in 3-D: {n} encounters (run {rep + 1} of {ENGINE_REPEATS}) ...")
        t0 = time.perf_counter()
        res3 = simulate_batch(*states3, GuidanceConfig(half_height=ZTHR), simulation=simulation, navigation=navigation)
        engine3_s = min(engine3_s, time.perf_counter() - t0)
    engine_steps = int(res.steps.sum())
    engine3_steps = int(res3.steps.sum())

    def encounter(i: int) -> Encounter:
        return Encounter(*(tuple(a[i]) for a in states))

    say(f"NumPy closed loop in 3-D, side by side: {loop_subset} encounters ...")
    t0 = time.perf_counter()
    loop3 = simulate(PNCAGPolicy(), *(a[:loop_subset] for a in states3[:3]),
                     tuple(a[:loop_subset] for a in states3[3:]), GuidanceConfig(half_height=ZTHR),
                     simulation=simulation,
                     navigation=navigation)
    loop3_s = time.perf_counter() - t0
    loop3_rate = int(loop3.steps.sum()) / loop3_s

    say(f"NumPy closed loop, one encounter at a time: {loop_subset} encounters ...")
    t0 = time.perf_counter()
    loop_steps = 0
    for i in range(loop_subset):
        r = simulate_encounter(encounter(i), simulation=simulation, navigation=navigation, record=False)
        loop_steps += int(r.steps[0])
    loop_s = time.perf_counter() - t0

    say(f"solve_ivp: {ivp_subset} encounters ...")
    t0 = time.perf_counter()
    for i in range(ivp_subset):
        solve_ivp_encounter(encounter(i), 1000.0, 3.0, simulation, navigation)
    ivp_s = time.perf_counter() - t0
    ivp_steps = int(res.steps[:ivp_subset].sum())

    model_n = min(n, 20_000)
    model_loop_n = max(2, min(500, model_n // 20))
    say(f"encounter model: {model_n} encounters on the engine, {model_loop_n} on the NumPy loop ...")
    sampled = _sampled_benchmark(model_n, model_loop_n, seed)

    engine_rate = engine_steps / engine_s
    engine3_rate = engine3_steps / engine3_s
    loop_rate = loop_steps / loop_s
    ivp_rate = ivp_steps / ivp_s
    return {
        "engine_steps_per_s": engine_rate,
        "loop_steps_per_s": loop_rate,
        "solve_ivp_steps_per_s": ivp_rate,
        "speedup_vs_solve_ivp": engine_rate / ivp_rate,
        "speedup_vs_loop": engine_rate / loop_rate,
        "engine_3d_steps_per_s": engine3_rate,
        "engine_3d_vs_2d": engine3_rate / engine_rate,
        "loop_3d_steps_per_s": loop3_rate,
        "speedup_3d_vs_loop": engine3_rate / loop3_rate,
        "engine_3d_los": int(res3.los.sum()),
        **sampled,
        "peak_rss_mb": _peak_rss_mb(),
        "n_engine": n,
        "n_loop": loop_subset,
        "n_solve_ivp": ivp_subset,
        "engine_s": engine_s,
        "compile_or_load_s": compile_s,
        "threads": int(__import__("numba").get_num_threads()),
        "machine": machine_description(),
    }
