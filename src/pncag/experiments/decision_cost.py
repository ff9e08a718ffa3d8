"""Benchmark: what one decision of each method costs, in the NumPy closed loop, on the same encounters.

Every method flies the same generated conflicts (2-D, and 3-D around the DO-365 cylinder of ``DMOD`` by
``ZTHR``) in :func:`pncag.sim.loop.simulate`, with the policy's ``decide`` timed. A *decision* is one
ownship's evaluation of its method: for the methods that decide at every step (PNCAG and the baselines)
each active encounter at each call; for ``daidalus``, each update of DAIDALUS (every ``period``, 1 s), since
between updates it only steers toward the target it holds. The figures:

* ``us_per_decision``: seconds inside ``decide`` per decision, in microseconds;
* ``us_per_flight_second``: seconds inside ``decide`` per simulated second of one encounter (the cost of
  guidance per second of flight, whatever the method's rate), in microseconds;
* ``vs_pncag``: both as a ratio against ``pncag`` flown in the same command on the same encounters.

The loop decides for all ``M`` encounters in one vectorised call, so PNCAG's cost per decision falls as
``M`` grows; DAIDALUS's is one Java call sequence per ownship and does not. The compiled engines
(``pncag bench``) decide faster still; this benchmark compares the methods on one simulator.
"""

from __future__ import annotations

import time
from typing import Callable

import numpy as np

from ..core.constants import DMOD, ZTHR
from ..core.errors import InputError
from ..model import GuidanceConfig, SimulationConfig
from ..output import machine_description
from ..policies.registry import resolve
from ..scenarios.generator import generate_encounters, generate_encounters_3d
from ..sim.loop import simulate

__all__ = ["decision_cost"]


def _timed(policy):
    """Wrap ``policy.decide`` (and DAIDALUS's update) to count decisions and the seconds inside them."""
    tally = {"s": 0.0, "decisions": 0, "updates": 0}
    decide = policy.decide
    update = getattr(policy, "_update", None)

    def timed_decide(t, p, v, p_T, v_T, active):
        t0 = time.perf_counter()
        out = decide(t, p, v, p_T, v_T, active)
        tally["s"] += time.perf_counter() - t0
        tally["decisions"] += int(np.count_nonzero(active))
        return out

    def counted_update(*args, **kwargs):
        tally["updates"] += 1
        return update(*args, **kwargs)

    policy.decide = timed_decide
    if update is not None:
        policy._update = counted_update
    return tally


def decision_cost(methods=("pncag", "mvp", "vo", "daidalus"), n: int = 40, seed: int = 2004,
                  progress: Callable[[str], None] | None = None) -> dict:
    """Fly ``methods`` on ``n`` generated conflicts in 2-D and ``n`` in 3-D; return the cost of a decision.

    Returns ``{"machine", "n", "rows": [{"method", "dimension", "decisions", "flight_s", "guidance_s",
    "us_per_decision", "us_per_flight_second", "decision_vs_pncag", "flight_second_vs_pncag"}]}``.
    """
    say = progress or (lambda msg: None)
    if n < 1:
        raise InputError(f"--n: expected at least 1 encounter, found {n}")
    names = list(dict.fromkeys(["pncag", *methods]))
    specs = [resolve(m, "compare") for m in names]
    simulation = SimulationConfig(dt=0.1, t_max=300.0)
    sets = {
        2: (generate_encounters(n, np.random.default_rng(seed)).states(), GuidanceConfig(safety_radius=DMOD)),
        3: (generate_encounters_3d(n, np.random.default_rng(seed), "conflicts", DMOD, ZTHR).states(),
            GuidanceConfig(safety_radius=DMOD, half_height=ZTHR)),
    }
    rows = []
    for dim, (states, options) in sets.items():
        for spec in specs:
            if dim not in spec.dimensions:
                continue
            say(f"decision cost: {spec.name}, {n} encounters in {dim}-D ...")
            policy = spec.policy(options)
            tally = _timed(policy)
            res = simulate(policy, *states[:3], tuple(states[3:]), options, simulation=simulation)
            decisions = tally["updates"] or tally["decisions"]
            flight_s = float(res.steps.sum()) * simulation.dt
            rows.append({"method": spec.name, "dimension": dim, "decisions": decisions, "flight_s": flight_s,
                         "guidance_s": tally["s"], "us_per_decision": 1e6 * tally["s"] / max(decisions, 1),
                         "us_per_flight_second": 1e6 * tally["s"] / flight_s})
    for r in rows:
        ref = next(q for q in rows if q["method"] == "pncag" and q["dimension"] == r["dimension"])
        r["decision_vs_pncag"] = r["us_per_decision"] / ref["us_per_decision"]
        r["flight_second_vs_pncag"] = r["us_per_flight_second"] / ref["us_per_flight_second"]
    return {"machine": machine_description(), "n": n, "rows": rows}
