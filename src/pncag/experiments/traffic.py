"""The traffic experiments: the same traffic flown by the traffic engine and by BlueSky, side by side, and the
engine's cost per step against BlueSky's (``pncag traffic-bench``). What they write and draw:
:mod:`pncag.output.traffic`.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Callable

from ..core.constants import ZONE_HEIGHT, ZONE_RADIUS
from ..core.constants import NMAC_DISTANCE, NMAC_HEIGHT
from ..sim.traffic import Traffic, TrafficConfig, simulate_traffic

__all__ = ["BENCH_KEYS", "SIDE_BY_SIDE_KEYS", "bench_traffic", "side_by_side"]

#: Keys of each row of ``pncag traffic-bench --json``
BENCH_KEYS = ("aircraft", "engine", "step_s", "realtime_factor")
#: Keys of each row of the side-by-side comparison with BlueSky
SIDE_BY_SIDE_KEYS = ("simulator", "method", "aircraft", "conflict_pairs", "los_pairs", "nmac_pairs", "min_separation_m",
                     "mean_path_stretch")


def side_by_side(traffic: Traffic, duration: float, config: TrafficConfig, bluesky: bool = True,
                 progress: Callable[[str], None] | None = None, method: str = "pncag") -> list[dict]:
    """The same traffic through the traffic engine (``method``, an entry of the table of methods, then MVP and
    no resolution) and, with ``bluesky``, BlueSky 1.1.1 (``RESO MVP`` and ``method``'s resolution with the
    plugin, CStateBased detection, the same zone): one row each, with :data:`SIDE_BY_SIDE_KEYS`, named by the
    table's names. BlueSky's minimum separation is its pairs' least great-circle distance sampled every
    ``asas_dt``, whatever their vertical separation (``pncag bluesky``'s), its NMAC pairs those below 500 ft
    with less than 100 ft vertically at that least distance."""
    import dataclasses
    import tempfile

    from ..policies.registry import REGISTRY, resolve

    spec = resolve(method, "traffic")
    engine = list(dict.fromkeys([spec.name, "mvp", "none"]))
    rows = []
    for name in engine:
        if progress:
            progress(f"traffic engine, {name} ...")
        r = simulate_traffic(traffic, dataclasses.replace(config, method=REGISTRY[name].traffic), duration=duration)
        s = r.summary()
        rows.append({"simulator": "pncag traffic", "method": "off" if name == "none" else name, "aircraft": s["aircraft"],
                     **{k: s[k] for k in SIDE_BY_SIDE_KEYS[3:]}, "wall_s": r.wall_s})
    if not bluesky:
        return rows
    from ..integrations.bluesky_runner import run_scenario
    from ..scenarios.traffic import write_scn

    resos = [m for m in dict.fromkeys(["mvp", spec.name]) if REGISTRY[m].bluesky not in (None, "OFF")]
    with tempfile.TemporaryDirectory(prefix="pncag-side-by-side-") as folder:
        for name in resos:
            reso = REGISTRY[name].bluesky
            path = Path(folder) / f"traffic_{reso}.scn"
            path.write_text(write_scn(traffic, reso, zone_radius=config.safety_radius, zone_height=config.half_height))
            if progress:
                progress(f"BlueSky, RESO {reso} ...")
            t0 = time.perf_counter()
            res = run_scenario(path, reso, duration=duration)
            nmac = sum(1 for key, d in res.min_separation_per_pair_m.items()
                       if d < NMAC_DISTANCE and res_vertical(res, key) < NMAC_HEIGHT)
            rows.append({"simulator": "BlueSky 1.1.1", "method": name, "aircraft": len(traffic),
                         "conflict_pairs": res.conflicts, "los_pairs": res.los, "nmac_pairs": nmac,
                         "min_separation_m": res.min_separation_m, "mean_path_stretch": res.path_stretch,
                         "wall_s": time.perf_counter() - t0})
    return rows


def res_vertical(res, key) -> float:
    """The vertical separation of a BlueSky pair at its least distance [m] (inf where not recorded)."""
    return res.vertical_separation_per_pair_m.get(key, math.inf)


def bench_traffic(sizes=(500, 1000, 2000, 5000, 10000, 20000), bluesky_sizes=(500, 2000, 5000), seed: int = 1,
                  duration: float = 120.0, bluesky_steps: int = 3, progress: Callable[[str], None] | None = None,
                  methods=("pncag", "mvp")) -> list[dict]:
    """The cost of one detection-and-resolution step and the real-time factor, per size and engine, with
    BlueSky 1.1.1 (CStateBased + MVP) timed in the same run on the same traffic
    (:func:`pncag.integrations.bluesky_runner.detection_step_time`); ``speedup_vs_bluesky`` where both ran."""
    from ..scenarios.traffic import generate_traffic
    from ..sim.traffic import _warm

    _warm()
    rows = []
    blue = {}
    for n in sorted(set(bluesky_sizes)):
        from ..integrations.bluesky_runner import detection_step_time
        from ..scenarios.traffic import write_scn

        traffic = generate_traffic(int(n), seed)
        if progress:
            progress(f"BlueSky 1.1.1, {n} aircraft, {bluesky_steps} detection steps ...")
        text = write_scn(traffic, "MVP", zone_radius=ZONE_RADIUS, zone_height=ZONE_HEIGHT)
        step_s, factor = detection_step_time(text, "MVP", bluesky_steps)
        blue[int(n)] = step_s
        rows.append({"aircraft": int(n), "engine": "bluesky-mvp", "step_s": step_s, "realtime_factor": factor})
    for n in sorted(set(sizes)):
        traffic = generate_traffic(int(n), seed)
        for m in methods:
            if progress:
                progress(f"traffic engine, {m}, {n} aircraft, {duration:g} s ...")
            r = simulate_traffic(traffic, TrafficConfig(method=m), duration=duration)
            step_s = r.detect_wall_s / max(r.detections, 1)
            row = {"aircraft": int(n), "engine": f"pncag-traffic-{m}", "step_s": step_s,
                   "realtime_factor": r.simulated_s / r.wall_s, "wall_step_s": r.wall_s / max(r.steps, 1)}
            if int(n) in blue:
                row["speedup_vs_bluesky"] = blue[int(n)] / step_s
            rows.append(row)
    return rows


