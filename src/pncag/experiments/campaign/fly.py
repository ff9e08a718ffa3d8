"""Flying a campaign: each chunk of encounters built, tracked, and flown unequipped and with every method."""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np
import pandas as pd

from ...model import SimulationConfig, check_memory_need
from ...model.intruders import SampledTrajectories
from ...model.surveillance import Surveillance, track
from ...policies.registry import resolve
from .config import Campaign, CampaignConfig, campaign_margins, memory_estimate, robust_margin


def _max_accel(tr: SampledTrajectories) -> np.ndarray:
    """The largest acceleration of each trajectory's Hermite pieces (at their ends, where it is largest)."""
    h = tr.step_s
    _, _, c2, c3 = tr.pieces()
    a0 = np.linalg.norm(2.0 * c2, axis=2) / h ** 2
    a1 = np.linalg.norm(2.0 * c2 + 6.0 * c3, axis=2) / h ** 2
    return np.maximum(a0.max(axis=1), a1.max(axis=1))


def _delay(result, own: SampledTrajectories, t_end: float) -> np.ndarray:
    p_ref, v_ref = own.state(t_end)
    speed = np.linalg.norm(v_ref, axis=1)
    behind = np.sum((p_ref - result.final_position) * v_ref, axis=1) / np.where(speed > 0, speed, 1.0)
    return behind / np.where(speed > 0, speed, np.inf)


def _options(method, cfg, margin_k):
    """A method's options in a campaign: the registry's from the campaign's, with the robust margin ``margin_k``
    for the kind of surveillance where the method takes one."""
    spec = resolve(method, "campaign")
    options = spec.options(cfg.guidance())
    return replace(options, margin=margin_k) if spec.robust else options


def _engine_run(method, cfg, margin_k):
    """A method's run on the engine, as :func:`~pncag.sim.sampled.simulate_sampled_methods` takes it."""
    spec = resolve(method, "campaign")
    return spec.sampled, _options(method, cfg, margin_k), spec.avoids


def _fly(method, cfg, enc, own, intr, perceived, a_lim, sim, margin_k, record=False, engine=None):
    """One method on a chunk, on the engine the registry gives it in a campaign: the compiled engine on
    sampled trajectories where it has one, else the NumPy loop (which records the states with ``record``).
    ``engine="loop"`` flies it on the loop whatever the registry says (the throughput benchmark's reference:
    :mod:`pncag.experiments.campaign.bench`)."""
    from ...sim.sampled import simulate_sampled

    spec = resolve(method, "campaign")
    options = _options(method, cfg, margin_k)
    if (engine or spec.engine_for("campaign")) == "sampled":
        return simulate_sampled(own, intr, perceived, guidance=options, per_encounter={"accel_limit": a_lim},
                                avoidance=spec.avoids, simulation=sim, method=spec.sampled)
    from ...policies.base import AircraftLimits
    from ...sim.loop import simulate

    return simulate(spec.policy(options), enc.own_p[:, 0], enc.own_v[:, 0], enc.own_p[:, -1], intr, options,
                    limits=AircraftLimits.none(a_lim), simulation=sim, reference=own, perceived=perceived,
                    record=True if record else None)


def fly_chunk(cfg: CampaignConfig, model, start: int, n: int, timing: dict | None = None,
              progress=None, results: list | None = None) -> pd.DataFrame:
    """Encounters ``start .. start + n - 1`` of the campaign, flown unequipped and with every method and
    surveillance: their rows of the per-encounter table. Each encounter's streams derive from the seed and
    its index alone (:mod:`pncag.scenarios.model_encounters`, :func:`pncag.model.surveillance.track`), so a
    chunk's rows are the same whatever the chunking and wherever it runs. The methods on the engine fly
    together for each kind of surveillance (:func:`~pncag.sim.sampled.simulate_sampled_methods`: the
    flight before each first acts flown once; the first kind's probe is the unequipped flight, a later
    kind's is the ``probe`` stage). ``timing`` (seconds per stage and method) is added to; ``progress(k)``
    is called with the runs just done. ``results``, a list, is given
    each run's ``(method, surveillance, SimulationResult)``, every method then flown on the NumPy loop with
    the states of every encounter recorded (for a referee of the metrics: ``tests/daidalus/test_library.py``;
    the engine's runs equal the loop's to rounding, ``tests/sim/test_sampled_engine.py``)."""
    from ...scenarios.model_encounters import build_encounters
    from ...sim.sampled import simulate_sampled, simulate_sampled_methods

    timing = {} if timing is None else timing
    cfg.load_methods()
    survs = {kind: Surveillance.named(kind) for kind in cfg.surveillance}
    sim = SimulationConfig(dt=cfg.dt, t_max=cfg.duration)
    t0 = time.perf_counter()
    enc = build_encounters(model, n, cfg.seed, first_index=start, duration=cfg.duration, t_ca=cfg.t_ca,
                           prior=cfg.prior, empty=cfg.empty, zero_bins=cfg.zero_bins)
    own = SampledTrajectories(enc.own_p, enc.own_v)
    intr = SampledTrajectories(enc.intruder_p, enc.intruder_v)
    t1 = time.perf_counter()
    timing["build"] = timing.get("build", 0.0) + t1 - t0
    a_lim = np.maximum(cfg.accel_limit, 1.01 * _max_accel(own))
    # the methods flown on the engine share the flight before each one first acts (simulate_sampled_methods);
    # the first kind of surveillance's probe is the unequipped flight
    engine = [m for m in cfg.methods if results is None and resolve(m, "campaign").engine_for("campaign") == "sampled"]
    un, base, flown = None, None, {}
    if not engine:
        un = simulate_sampled(own, intr, None, guidance=cfg.guidance(), per_encounter={"accel_limit": a_lim},
                              avoidance=False, simulation=sim)
        timing["unequipped"] = timing.get("unequipped", 0.0) + time.perf_counter() - t1
        if progress is not None:
            progress(n)
    tables = []
    for kind, surv in survs.items():
        t2 = time.perf_counter()
        perceived = track(intr, surv, cfg.duration, cfg.seed, enc.index, own)
        timing["track"] = timing.get("track", 0.0) + time.perf_counter() - t2
        margin_k = robust_margin(surv, cfg.safety_radius, cfg.half_height)[0]
        if engine:
            runs = [_engine_run(m, cfg, margin_k) for m in engine]
            shared = simulate_sampled_methods(own, intr, perceived, runs, per_encounter={"accel_limit": a_lim},
                                              simulation=sim, unequipped=cfg.guidance() if un is None else None)
            if un is None:
                un = shared.unequipped
                timing["unequipped"] = timing.get("unequipped", 0.0) + shared.probe_s
                if progress is not None:
                    progress(n)
            else:
                timing["probe"] = timing.get("probe", 0.0) + shared.probe_s
            for m, r, sec in zip(engine, shared.results, shared.seconds):
                flown[m] = r
                timing[m] = timing.get(m, 0.0) + sec
        if base is None:  # once the unequipped flight is flown
            base = pd.DataFrame({
                "encounter": enc.index, "weight": 1.0, "hmd_m": enc.hmd, "vmd_m": enc.vmd,
                "tca_is_global": enc.tca_is_global,
                "nmac_unequipped": un.nmac, "lowc_unequipped": un.well_clear_violation, "los_unequipped": un.los,
                "min_h_unequipped_m": un.min_horizontal_separation,
            })
        for method in cfg.methods:
            t3 = time.perf_counter()
            if method in flown:
                r = flown.pop(method)
            else:
                r = _fly(method, cfg, enc, own, intr, perceived, a_lim, sim, margin_k, record=results is not None,
                         engine="loop" if results is not None else None)
                timing[method] = timing.get(method, 0.0) + time.perf_counter() - t3
            if results is not None:
                results.append((method, kind, r))
            if progress is not None:
                progress(n)
            t = base.copy()
            t.insert(1, "method", method)
            t.insert(2, "surveillance", kind)
            t["nmac"] = r.nmac
            t["lowc"] = r.well_clear_violation
            t["lowc_time_s"] = r.well_clear_time
            t["los"] = r.los
            t["min_separation_m"] = r.min_separation
            t["min_horizontal_separation_m"] = r.min_horizontal_separation
            t["vertical_separation_at_min_m"] = r.vertical_separation_at_min
            t["effort_mps"] = r.accel_integral - un.accel_integral
            t["delay_s"] = _delay(r, own, cfg.duration)
            t["avoidance_time_s"] = r.avoidance_time
            t["avoidance_entries"] = r.avoidance_entries
            tables.append(t)
    return pd.concat(tables, ignore_index=True)


def run_campaign(cfg: CampaignConfig, progress=None, model=None) -> Campaign:
    """Fly the campaign in this process, chunk by chunk (:func:`fly_chunk`; see the module docs).
    ``progress(runs_done, runs_total)`` is called after each method of each chunk, counting (encounter,
    method, surveillance) runs and the unequipped ones. ``model`` is ``cfg.model`` already read
    (:func:`~pncag.scenarios.encounter_model.read_model`), if it is."""
    from ...scenarios.encounter_model import read_model

    start_time = time.perf_counter()
    check_memory_need("campaign", memory_estimate(cfg),
                      "give a smaller --chunk, or fewer encounters, methods or surveillance kinds")
    model = read_model(cfg.model) if model is None else model
    survs = {kind: Surveillance.named(kind) for kind in cfg.surveillance}
    margins = campaign_margins(cfg)
    timing = {"build": 0.0, "track": 0.0, "unequipped": 0.0, **{m: 0.0 for m in cfg.methods}}
    total = cfg.n * (len(cfg.methods) * len(survs) + 1)
    done = [0]

    def step(k: int) -> None:
        done[0] += k
        if progress is not None:
            progress(done[0], total)

    tables = [fly_chunk(cfg, model, start, min(cfg.chunk, cfg.n - start), timing, step)
              for start in range(0, cfg.n, cfg.chunk)]
    table = pd.concat(tables, ignore_index=True)
    return Campaign(config=cfg, table=table, throughput=throughput(cfg, timing), margins=margins,
                    elapsed_s=time.perf_counter() - start_time)


def throughput(cfg: CampaignConfig, timing: dict) -> dict:
    """Seconds and encounters per second of each stage and method (``timing``: seconds summed over chunks)."""
    per_kind = {**{m: len(cfg.surveillance) for m in cfg.methods},
                "probe": len(cfg.surveillance) - 1}
    runs = {k: cfg.n * per_kind.get(k, 1) for k in timing}
    return {"seconds": {k: round(v, 3) for k, v in timing.items()},
            "encounters_per_s": {k: (round(runs[k] / v, 1) if v > 0 else None) for k, v in timing.items()}}
