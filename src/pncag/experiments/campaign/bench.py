"""The campaign's throughput: each method and kind of surveillance, on the engine a campaign flies it on
and on the NumPy loop, on the same encounters in the same run (``pncag bench --campaign``).

:func:`campaign_bench` builds ``n`` encounters of the bundled model (cor_v1) as a campaign does
(:func:`pncag.experiments.campaign.fly_chunk`: the same trajectories, acceleration limits, tracks and
margins), and flies every method on the first ``loop_n`` of them (default all) on the NumPy loop
(:func:`pncag.sim.loop.simulate` with ``reference`` and ``perceived``) and, where the registry gives it one,
on all ``n`` on the engine on sampled trajectories (:func:`pncag.sim.sampled.simulate_sampled`). Each rate is
encounters per second of flying alone (the building and the tracking are timed apart, once per kind of
surveillance; the rate is the ``n`` encounters'). Before its timed run each engine method flies
:data:`WARM_UP` encounters, so that the figures
do not include numba's compilation or cache load. The machine and the thread count are named with them.

A campaign flies its engine methods together, the flight before each first acts flown once
(:func:`pncag.sim.sampled.simulate_sampled_methods`, the unequipped flight its probe). For each kind of
surveillance, ``shared`` gives the encounters per second of that (the unequipped flight and every engine
method) beside the same flights one after the other: the unequipped flight and each method alone, in the
same run.
"""

from __future__ import annotations

import time
from typing import Callable

import numpy as np

from ...core.errors import InputError
from ...model import SimulationConfig
from ...model.intruders import SampledTrajectories
from ...model.surveillance import Surveillance, track
from ...output import machine_description
from ...policies.registry import resolve
from .config import CampaignConfig, robust_margin
from .fly import _engine_run, _fly, _max_accel

__all__ = ["BENCH_METHODS", "campaign_bench"]

#: The methods of the 10^6 campaign (docs/campaign.md)
BENCH_METHODS = ("pncag", "pncag-margin", "pncag-robust", "mvp", "vo")
#: Encounters an engine method flies before it is timed (its kernels compiled or loaded from the cache)
WARM_UP = 8


def campaign_bench(methods=BENCH_METHODS, surveillance=("perfect", "adsb"), n: int = 2000, loop_n: int | None = None,
                   seed: int = 2004, progress: Callable[[str], None] | None = None) -> dict:
    """Encounters per second of each method (see the module docs).

    Returns ``rows`` (one per method and surveillance: ``engine`` (``"sampled"`` or None), ``engine_per_s``,
    ``loop_per_s``, ``speedup`` and the counts), ``shared`` (one per surveillance where a method flies on the
    engine: ``methods``, ``shared_per_s``, ``alone_per_s``, ``unequipped_per_s``, ``speedup``), ``build_per_s``,
    ``track_per_s`` (per kind), the sizes, the thread count and the machine.
    """
    from ...scenarios.encounter_model import bundled_model, read_model
    from ...scenarios.model_encounters import build_encounters
    from ...sim.sampled import simulate_sampled, simulate_sampled_methods

    say = progress or (lambda msg: None)
    loop_n = n if loop_n is None else loop_n
    if not (isinstance(loop_n, int) and isinstance(n, int) and 1 <= loop_n <= n):
        raise InputError(f"loop_n: expected a whole number of loop encounters in [1, n = {n}], found {loop_n!r}")
    cfg = CampaignConfig(model=str(bundled_model()), n=n, seed=seed, methods=tuple(methods),
                         surveillance=tuple(surveillance))
    sim = SimulationConfig(dt=cfg.dt, t_max=cfg.duration)
    model = read_model(bundled_model())
    t0 = time.perf_counter()
    enc = build_encounters(model, n, seed, duration=cfg.duration, t_ca=cfg.t_ca, prior=cfg.prior, empty=cfg.empty,
                           zero_bins=cfg.zero_bins)
    build_s = time.perf_counter() - t0
    warm = min(WARM_UP, loop_n)

    def first(k):
        """The first ``k`` encounters, their trajectories and the ownship's acceleration limits."""
        e = enc if k == n else enc.subset(np.arange(k))
        own = SampledTrajectories(e.own_p, e.own_v)
        return e, own, SampledTrajectories(e.intruder_p, e.intruder_v), np.maximum(cfg.accel_limit,
                                                                                  1.01 * _max_accel(own))

    sets = {k: first(k) for k in {n, loop_n, warm}}  # one set where the sizes are the same
    rows, track_rate, shared = [], {}, []
    for kind in cfg.surveillance:
        surv = Surveillance.named(kind)
        margin_k = robust_margin(surv, cfg.safety_radius, cfg.half_height)[0]
        t0 = time.perf_counter()
        seen = {n: track(sets[n][2], surv, cfg.duration, seed, sets[n][0].index, sets[n][1])}
        track_rate[kind] = n / (time.perf_counter() - t0)
        for k in sets.keys() - {n}:
            seen[k] = track(sets[k][2], surv, cfg.duration, seed, sets[k][0].index, sets[k][1])
        for m in cfg.methods:
            engine = resolve(m, "campaign").engine_for("campaign")
            row = {"method": m, "surveillance": kind, "engine": engine if engine != "loop" else None,
                   "n_engine": n if engine == "sampled" else 0, "n_loop": loop_n}

            def fly(k, on):
                e, own, intr, a_lim = sets[k]
                return _fly(m, cfg, e, own, intr, seen[k], a_lim, sim, margin_k, engine=on)

            if engine == "sampled":
                fly(warm, "sampled")  # compiled (or loaded from the cache) before it is timed
                say(f"{m}, {kind}: {n} encounters on the engine ...")
                t0 = time.perf_counter()
                fly(n, "sampled")
                row["engine_per_s"] = n / (time.perf_counter() - t0)
            else:
                row["engine_per_s"] = None
            say(f"{m}, {kind}: {loop_n} encounters on the NumPy loop ...")
            t0 = time.perf_counter()
            fly(loop_n, "loop")
            row["loop_per_s"] = loop_n / (time.perf_counter() - t0)
            row["speedup"] = None if row["engine_per_s"] is None else row["engine_per_s"] / row["loop_per_s"]
            rows.append(row)
        on_engine = [q for q in rows if q["surveillance"] == kind and q["engine"] == "sampled"]
        if on_engine:
            names = [q["method"] for q in on_engine]
            e, own, intr, a_lim = sets[n]
            un = dict(per_encounter={"accel_limit": a_lim}, simulation=sim)
            runs = [_engine_run(m, cfg, margin_k) for m in names]
            simulate_sampled_methods(sets[warm][1], sets[warm][2], seen[warm], runs,
                                     per_encounter={"accel_limit": sets[warm][3]}, simulation=sim,
                                     unequipped=cfg.guidance())  # compiled before it is timed
            say(f"unequipped, {kind}: {n} encounters on the engine ...")
            t0 = time.perf_counter()
            simulate_sampled(own, intr, None, guidance=cfg.guidance(), avoidance=False, **un)
            unequipped_s = time.perf_counter() - t0
            say(f"unequipped, {', '.join(names)}, {kind}: {n} encounters on the engine, together ...")
            t0 = time.perf_counter()
            simulate_sampled_methods(own, intr, seen[n], runs, unequipped=cfg.guidance(), **un)
            together = n / (time.perf_counter() - t0)
            alone = n / (unequipped_s + sum(n / q["engine_per_s"] for q in on_engine))
            shared.append({"surveillance": kind, "methods": names, "shared_per_s": together, "alone_per_s": alone,
                           "unequipped_per_s": n / unequipped_s, "speedup": together / alone})
    return {"rows": rows, "shared": shared, "build_per_s": n / build_s, "track_per_s": track_rate, "n": n,
            "loop_n": loop_n, "seed": seed, "threads": int(__import__("numba").get_num_threads()),
            "machine": machine_description()}
