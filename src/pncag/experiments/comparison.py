"""PNCAG against the baselines on the same encounters, scored the same way.

:func:`run_comparison` flies every method of :mod:`pncag.policies` with
:func:`pncag.sim.loop.simulate` (same aircraft, same limits) on
three encounter sets:

* ``generated``: the seeded generator of :mod:`pncag.scenarios.generator`
  (``conflicts`` by default: every encounter needs avoidance);
* ``cases``: the paper's Cases I-III, with trajectories kept for the
  overlays;
* ``recorded``: ownships on collision courses with recorded ADS-B tracks
  (:mod:`pncag.scenarios.adsb`; the bundled air-tanker fixture by default);
* ``geometries``: the standard multi-aircraft geometries of :mod:`pncag.scenarios.geometries`, every
  aircraft flying the method against all the others (one scene, :class:`~pncag.model.intruders.OtherAircraft`);
  the methods that take several intruders only there (``pncag-nearer``,
  :attr:`~pncag.policies.registry.MethodSpec.several_only`) fly in these sets and the next;
* ``multi``: one ownship against ``MULTI_K`` non-cooperative intruders at constant velocity
  (:func:`~pncag.scenarios.geometries.k_intruder_encounters`).

The metrics are those of :mod:`pncag.experiments.evaluation`: loss of separation
(below ``R_P`` by more than the relative tolerance
:data:`~pncag.metrics.LOS_TOLERANCE`), NMAC (below 152.4 m), minimum
separation percentiles, ``integral |a| dt`` (effort), maximum cross-track
deviation, and the arrival delay against the same encounter flown without
avoidance (``none``). The compute time per decision is the wall time spent
inside the policy divided by the number of (encounter, step) decisions; the
vectorised methods share the cost of one call across all encounters, ORCA
calls the RVO2 library once per encounter.

:func:`write_report` writes ``report.md`` with the tables, the figures and
a list of every metric on which some method beats PNCAG.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd

from ..core.errors import InputError
from ..model.validate import check_count, check_seed
from ..core.gains import FixedGain
from ..metrics import DELAY_THRESHOLD_S, LOS_TOLERANCE, summarize
from ..model.options import GuidanceConfig
from ..policies import AircraftLimits
from ..policies.registry import DEFAULTS, MethodSpec, resolve
from ..output import finite_or_none, machine_description
from ..scenarios.adsb import TrackSource, recorded_encounters
from ..scenarios.cases import CASE_NAMES, paper_cases
from ..scenarios.daidalus import daa_encounters
from ..scenarios.generator import generate_encounters, generate_encounters_3d
from ..model import SimulationConfig
from ..sim.loop import simulate
from ..sim.result import SimulationResult
from ..model.intruders import ConstantVelocityIntruders
from ..model.surveillance import Surveillance, track
from ..model.options import DEFAULT_SAFETY_RADIUS

__all__ = ["JSON_KEYS", "SET_NAMES", "Comparison", "run_comparison", "summarize_flight", "json_summary", "write_report"]

SET_NAMES = ("generated", "cases", "recorded", "generated_3d", "daa", "geometries", "multi")
#: Intruders per ownship in the ``multi`` set
MULTI_K = 3
#: The sets of several intruders per ownship (flown with perfect surveillance)
MULTI_SETS = ("geometries", "multi")
#: The sets flown in 3-D, where a range says nothing of the cylinder
THREE_D_SETS = ("generated_3d", "daa")
#: The protection cylinder's half-height of the 3-D set [m] (the climbing cases' value)
HALF_HEIGHT_3D = 150.0

#: Keys of each object of ``pncag compare --json``.
JSON_KEYS = ("method", "los_rate", "nmac_rate", "min_separation_p01_m", "accel_integral_mean_mps", "arrival_delay_mean_s")


@dataclass(frozen=True)
class _EncounterSet:
    name: str
    ownship_position: np.ndarray
    ownship_velocity: np.ndarray
    goal: np.ndarray
    intruders: object
    labels: list
    record: bool = False
    half_height: float | None = None
    scene: object | None = None


@dataclass
class Comparison:
    """Result of :func:`run_comparison`.

    Attributes
    ----------
    results : dict
        ``results[set][method]`` is the :class:`~pncag.sim.result.SimulationResult`.
    summary : pandas.DataFrame
        One row per (set, method), the columns of :func:`summarize_flight`.
    table : pandas.DataFrame
        One row per (set, method, encounter) with every metric.
    settings : dict
        The arguments of the run.
    """

    results: dict
    summary: pd.DataFrame
    table: pd.DataFrame
    settings: dict
    elapsed_s: float = 0.0
    labels: dict = field(default_factory=dict)
    scene: object | None = None


def _check_methods(methods) -> tuple[MethodSpec, ...]:
    """The registry's entries of ``methods`` (names or entries), ``none`` first where it is missing: the
    baseline of the arrival delay."""
    methods = tuple(methods)
    if not methods:
        raise InputError(f"methods: expected at least one of {', '.join(DEFAULTS['compare'])}, found none")
    specs = [m if isinstance(m, MethodSpec) else resolve(m, "compare") for m in methods]
    if all(m.name != "none" for m in specs):
        specs.insert(0, resolve("none"))
    return tuple({m.name: m for m in specs}.values())


def _sets(n, seed, encounter_set, safety_radius, tracks: TrackSource, notes=None, daa=None,
          multi=False) -> list[_EncounterSet]:
    g = generate_encounters(n, np.random.default_rng(seed), encounter_set, safety_radius)
    d = None if daa is None else daa_encounters(daa)
    g3 = generate_encounters_3d(n, np.random.default_rng(seed), encounter_set, safety_radius, HALF_HEIGHT_3D)
    cases = paper_cases()
    e = [c.encounter for c in cases]
    rec_tracks = tracks.read(notes)
    try:
        rec = recorded_encounters(rec_tracks, np.random.default_rng(seed), tracks.per_track,
                                  safety_radius=safety_radius)
    except InputError as exc:  # the tracks cannot give encounters: name their file
        raise InputError(f"{tracks.file}: {exc}") from None
    return [
        _EncounterSet("generated", g.ownship_position, g.ownship_velocity, g.goal,
                      ConstantVelocityIntruders(g.intruder_position, g.intruder_velocity), list(range(n))),
        _EncounterSet(
            "cases",
            np.array([x.ownship_position for x in e]), np.array([x.ownship_velocity for x in e]),
            np.array([x.goal for x in e]),
            ConstantVelocityIntruders(np.array([x.obstacle_position for x in e]),
                                      np.array([x.obstacle_velocity for x in e])),
            list(CASE_NAMES), record=True,
        ),
        _EncounterSet("recorded", rec.ownship_position, rec.ownship_velocity, rec.goal, rec.intruders,
                      list(rec.track)),
        _EncounterSet("generated_3d", g3.ownship_position, g3.ownship_velocity, g3.goal,
                      ConstantVelocityIntruders(g3.intruder_position, g3.intruder_velocity), list(range(n)),
                      half_height=HALF_HEIGHT_3D),
    ] + ([] if d is None else [
        _EncounterSet("daa", d.ownship_position, d.ownship_velocity, d.goal, d.intruder_model,
                      [tr.name for tr in d.intruders], half_height=HALF_HEIGHT_3D),
    ]) + (_multi_sets(n, seed, safety_radius) if multi else [])


def _multi_sets(n, seed, safety_radius) -> list[_EncounterSet]:
    """The standard geometries as one scene, and ``n`` encounters of one ownship against :data:`MULTI_K`."""
    from ..scenarios.geometries import combine, k_intruder_encounters, standard_geometries

    sc = combine(standard_geometries())
    labels = []
    for g in dict.fromkeys(sc.group):
        labels += [f"{g}/{k}" for k in range(int(np.sum(sc.group == g)))]
    p, v, goal, pT, vT = k_intruder_encounters(n, MULTI_K, seed, safety_radius)
    return [
        _EncounterSet("geometries", sc.position, sc.velocity, sc.goal, sc.intruders, labels, record=True,
                      scene=sc),
        _EncounterSet("multi", p, v, goal, ConstantVelocityIntruders(pT, vT), list(range(n))),
    ]


def summarize_flight(result: SimulationResult, baseline: SimulationResult) -> dict:
    """:func:`pncag.metrics.summarize` of one run, with the arrival delay against ``baseline`` (the same
    encounters flown without avoidance) and the time per decision."""
    table = result.to_pandas()
    table["arrival_delay_s"] = result.arrival_time - baseline.arrival_time
    return {**summarize(table), "time_per_decision_us": result.time_per_decision_s * 1e6}


def run_comparison(
    n: int = 200,
    seed: int = 0,
    methods=DEFAULTS["compare"],
    *,
    encounter_set: str = "conflicts",
    guidance: GuidanceConfig | None = None,
    limits: AircraftLimits | None = None,
    tracks: TrackSource | str | Path | None = None,
    daa: str | Path | None = None,
    simulation: SimulationConfig | None = None,
    surveillance: str = "perfect",
    multi: bool = False,
    progress: Callable[[str], None] | None = None,
) -> Comparison:
    """Fly every method on the three encounter sets (see the module docs).

    ``methods``: names of the registry (:mod:`pncag.policies.registry`) or its entries, each flown on
    the loop with the guidance options it takes from ``guidance`` (default
    :class:`~pncag.model.options.GuidanceConfig`: R_P 1000 m, N = 3 for ``pncag``, K = 0.75 for
    ``pncag-optimal`` and ``pncag-direct``); the methods that take several intruders only
    (``several_only``) fly only in those sets. ``tracks`` is the recorded set's source
    (:class:`~pncag.scenarios.adsb.TrackSource`: the file, default the bundled fixture, how it is read and
    the encounters per track), or a track file read with that class's defaults. ``daa`` is a NASA DAIDALUS file whose encounters form a
    further 3-D set (:func:`~pncag.scenarios.daidalus.daa_encounters`), around the 3-D set's cylinder.
    ``surveillance`` (``perfect``, ``adsb`` or ``radar``, :mod:`pncag.model.surveillance`): what every
    method sees of the intruders, in every set; the same tracked states for every method, drawn with the
    seed. ``progress`` receives one line per run.
    """
    n = check_count("n", n)
    seed = check_seed("seed", seed)
    guidance = guidance or GuidanceConfig()
    if not isinstance(guidance.gain, FixedGain):
        raise InputError(f"guidance: expected a FixedGain (the N of pncag; pncag-optimal and pncag-direct take the "
                         f"weight K), found {guidance.gain!r}")
    safety_radius, nav_constant, weight = guidance.safety_radius, guidance.gain.nav_constant, guidance.weight
    methods = _check_methods(methods)
    limits = limits or AircraftLimits()
    simulation = simulation or SimulationConfig()
    if not isinstance(tracks, TrackSource):
        tracks = TrackSource(tracks)
    sets = _sets(n, seed, encounter_set, safety_radius, tracks, progress, daa, multi)
    surv = Surveillance.named(surveillance)
    seen = {}
    for s in sets:  # the radar sits on the ownship's nominal path: straight at its initial velocity
        if s.name in MULTI_SETS:  # several intruders: perfect surveillance (said in the report)
            seen[s.name] = None
            continue
        own = ConstantVelocityIntruders(s.ownship_position, s.ownship_velocity)
        seen[s.name] = track(s.intruders, surv, simulation.t_max, seed, np.arange(len(s.goal)), own)
    def flown_in(s) -> list[MethodSpec]:
        return [m for m in methods if s.name in MULTI_SETS or not m.several_only]

    total = sum(len(flown_in(s)) for s in sets)
    results: dict = {s.name: {} for s in sets}
    rows, tables = [], []
    t_start = time.perf_counter()
    k = 0
    planar = {}  # the methods without a 3-D form: not flown in the 3-D set, and said
    for s in sets:
        for spec in flown_in(s):
            m = spec.name
            k += 1
            policy = spec.policy(guidance)
            D = s.ownship_position.shape[1]
            if D not in spec.dimensions or D not in policy.dimensions:
                if D == 3:
                    planar[m] = tuple(d for d in spec.dimensions if d in policy.dimensions)
                if progress is not None:
                    progress(f"[{k:2d}/{total}] {s.name:9s} {m:13s} not flown: the method has no {D}-D form")
                continue
            t0 = time.perf_counter()
            res = simulate(
                policy, s.ownship_position, s.ownship_velocity, s.goal, s.intruders,
                replace(guidance, half_height=s.half_height), limits=limits, simulation=simulation,
                record=list(range(len(s.goal))) if s.record else None, perceived=seen[s.name],
            )
            results[s.name][m] = res
            if progress is not None:
                progress(f"[{k:2d}/{total}] {s.name:9s} {m:13s} {len(s.goal):6d} encounters  "
                         f"{time.perf_counter() - t0:6.1f} s")
        base = results[s.name]["none"]
        for m in results[s.name]:
            res = results[s.name][m]
            rows.append({"set": s.name, "method": m, **summarize_flight(res, base)})
            table = res.to_pandas()
            table.insert(0, "encounter", [str(x) for x in s.labels])
            table.insert(0, "method", m)
            table.insert(0, "set", s.name)
            table["arrival_delay_s"] = res.arrival_time - base.arrival_time
            tables.append(table)
    settings = {
        "n": int(n), "seed": int(seed), "methods": [m.name for m in methods], "encounter_set": str(encounter_set),
        "safety_radius_m": float(safety_radius), "nav_constant": float(nav_constant), "weight": float(weight),
        "accel_limit_mps2": limits.accel_limit, "speed_band": [limits.min_speed_ratio, limits.max_speed_ratio],
        "tracking_time_constant_s": limits.tracking_time_constant, "dt_s": simulation.dt,
        "t_max_s": simulation.t_max, "tracks": str(tracks.path if tracks.path is not None else tracks.file.name),
        "per_track": tracks.per_track, "machine": machine_description(),
        "half_height_3d_m": HALF_HEIGHT_3D, "planar_only": sorted(planar),
        "daa": None if daa is None else str(daa), "surveillance": surv.kind, "multi": bool(multi),
    }
    scene = next((s.scene for s in sets if s.name == "geometries"), None)
    return Comparison(results=results, summary=pd.DataFrame(rows), table=pd.concat(tables, ignore_index=True),
                      settings=settings, elapsed_s=time.perf_counter() - t_start,
                      labels={s.name: s.labels for s in sets}, scene=scene)


def json_summary(comparison: Comparison) -> list[dict]:
    """One object per method on the generated set: :data:`JSON_KEYS` first, then the rest of the summary
    (:func:`pncag.metrics.summarize`), the recorded-set rates and the cases' separations."""
    s = comparison.summary
    out = []
    for _, row in s[s["set"] == "generated"].iterrows():
        rec = s[(s["set"] == "recorded") & (s["method"] == row["method"])].iloc[0]
        cases = s[(s["set"] == "cases") & (s["method"] == row["method"])].iloc[0]
        obj = {k: finite_or_none(row[k]) for k in JSON_KEYS}
        # then the rest of the summary (pncag.metrics.summarize), under the names pncag batch uses
        obj.update({k: (v if isinstance(v, list) else finite_or_none(v)) for k, v in row.items()
                    if k not in obj and k != "set"})
        obj.update({
            "recorded_los_rate": rec["los_rate"], "recorded_min_separation_p01_m": rec["min_separation_p01_m"],
            "cases_min_separation_m": [float(x) for x in comparison.results["cases"][row["method"]].min_separation],
            "cases_los": int(round(cases["los_rate"] * cases["n"])),
        })
        # the 3-D set: null for a method without a 3-D form (not flown there)
        for set_name in ("generated_3d", "daa"):
            if set_name == "daa" and comparison.settings.get("daa") is None:
                continue
            three = s[(s["set"] == set_name) & (s["method"] == row["method"])]
            obj.update({f"{set_name}_{k}": (finite_or_none(three.iloc[0][k]) if len(three) else None)
                        for k in ("los_rate", "nmac_rate", "min_separation_p01_m", "accel_integral_mean_mps")})
        out.append(obj)
    return out


_BETTER = {  # metric -> (higher is better?, label, format)
    "los_rate": (False, "LoS rate", "{:.2%}"),
    "nmac_rate": (False, "NMAC rate", "{:.2%}"),
    "min_separation_p01_m": (True, "min separation p1", "{:.1f} m"),
    "accel_integral_mean_mps": (False, "mean integral |a| dt", "{:.2f} m/s"),
    "max_cross_track_mean_m": (False, "mean max deviation", "{:.0f} m"),
    "arrival_delay_mean_s": (False, "mean arrival delay", "{:.2f} s"),
    "arrival_delayed_share": (False, f"share delayed by more than {DELAY_THRESHOLD_S:g} s", "{:.1%}"),
    "time_per_decision_us": (False, "compute time per decision", "{:.2f} us"),
}
_SAFETY = ("los_rate", "nmac_rate", "min_separation_p01_m")


#: The PNCAGs whose shortfalls the report gives, each against every other method flown: the paper's law and
#: the robust PNCAG (docs/theory-robust.md)
REPORT_REFERENCES = ("pncag", "pncag-robust")


def beats_pncag(summary: pd.DataFrame, set_name: str, reference: str = "pncag", safety_radius: float = DEFAULT_SAFETY_RADIUS) -> list[str]:
    """Sentences naming each metric on which another method does better than ``reference`` on one set.

    The rules, stated in the report too:

    * rates (LoS, NMAC) by their point estimates, printed with their 95 %
      intervals and whether these overlap (a difference inside overlapping
      intervals is within the sampling noise);
    * the 1st percentile of the minimum separation only while the
      reference's is a loss of separation, and only by more than the LoS
      tolerance (separation beyond ``R_P`` buys nothing); not in a 3-D set,
      where the 3-D range says nothing of the cylinder;
    * effort, deviation, delay and the share delayed by more than
      :data:`~pncag.metrics.DELAY_THRESHOLD_S` by more than 1 %, and compute time
      by more than 20 % (timings are noisy), and only for methods whose LoS rate
      is no higher than the reference's: flying straight through is not a
      cheaper way of avoiding.
    """
    s = summary[summary["set"] == set_name].set_index("method")
    if reference not in s.index:
        return []
    ref = s.loc[reference]
    floor = safety_radius * (1.0 - LOS_TOLERANCE)
    lines = []
    for metric, (higher, label, fmt) in _BETTER.items():
        if metric not in s.columns:  # a summary written before the metric was
            continue
        r = ref[metric]
        if r is None or (isinstance(r, float) and math.isnan(r)):
            continue
        for m, row in s.iterrows():
            x = row[metric]
            if m in (reference, "none") or x is None or (isinstance(x, float) and math.isnan(x)):
                continue
            if metric not in _SAFETY and row["los_rate"] > ref["los_rate"]:
                continue
            if metric in ("los_rate", "nmac_rate"):
                better = x < r
            elif metric == "min_separation_p01_m":
                # in 3-D the range says nothing of the cylinder (a vertical miss of 200 m is clear): rates only
                better = set_name not in THREE_D_SETS and r < floor and x > r + safety_radius * LOS_TOLERANCE
            elif metric == "time_per_decision_us":
                better = x < r / 1.2
            else:
                better = x < r - 0.01 * abs(r)
            if not better:
                continue
            text = f"{m} beats {reference} on {label}: {fmt.format(x)} against {fmt.format(r)}"
            if metric in ("los_rate", "nmac_rate"):
                lo, hi = row[f"{metric}_ci95"]
                rlo, rhi = ref[f"{metric}_ci95"]
                overlap = lo <= rhi and rlo <= hi
                text += (f" (95 % intervals [{lo:.2%}, {hi:.2%}] and [{rlo:.2%}, {rhi:.2%}], which "
                         + ("overlap: the difference is within the sampling noise)" if overlap else "do not overlap)"))
            lines.append(text + ".")
    return lines


def _recorded_text(labels, source: str) -> str:
    """What the recorded set is, from the tracks it used (not from any one data set)."""
    names = sorted({str(x) for x in labels})
    shown = ", ".join(names[:6]) + (", ..." if len(names) > 6 else "")
    return (f"Each intruder replays one of {len(names)} recorded tracks of {source} ({shown}), so its velocity "
            "changes as the recorded aircraft turned and changed speed; the ownship starts on a collision "
            "course with it.")


def _fmt(x, spec):
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    return spec.format(x)


def _set_table(summary: pd.DataFrame, set_name: str) -> str:
    s = summary[summary["set"] == set_name]
    head = ("| method | LoS rate [95 % CI] | NMAC rate | min sep p1 [m] | min sep p50 [m] | mean int \\|a\\| dt [m/s] "
            f"| mean max deviation [m] | mean arrival delay [s] | delayed > {DELAY_THRESHOLD_S:g} s | arrived "
            "| time per decision [us] |\n"
            "|---|---|---|---|---|---|---|---|---|---|---|")
    lines = [head]
    for _, r in s.iterrows():
        lo, hi = r["los_rate_ci95"]
        lines.append(
            f"| {r['method']} | {r['los_rate']:.2%} [{lo:.2%}, {hi:.2%}] | {r['nmac_rate']:.2%} | "
            f"{r['min_separation_p01_m']:.1f} | {r['min_separation_p50_m']:.1f} | {r['accel_integral_mean_mps']:.2f} | "
            f"{r['max_cross_track_mean_m']:.0f} | {_fmt(r['arrival_delay_mean_s'], '{:.2f}')} | "
            f"{_fmt(r.get('arrival_delayed_share'), '{:.1%}')} | {r['arrived_rate']:.0%} | "
            f"{r['time_per_decision_us']:.2f} |"
        )
    return "\n".join(lines)


def _cases_table(comparison: Comparison) -> str:
    names = comparison.labels["cases"]
    lines = ["| method | " + " | ".join(f"Case {c} min sep [m]" for c in names) + " | " +
             " | ".join(f"Case {c} int \\|a\\| dt [m/s]" for c in names) + " |",
             "|---|" + "---|" * (2 * len(names))]
    for m, res in comparison.results["cases"].items():
        lines.append(f"| {m} | " + " | ".join(f"{x:.1f}" for x in res.min_separation) + " | " +
                     " | ".join(f"{x:.2f}" for x in res.accel_integral) + " |")
    return "\n".join(lines)


def geometry_rows(comparison: Comparison) -> list[dict]:
    """Per geometry and method: pairs that lost separation and NMAC pairs (each pair once), the least
    separation, the aircraft that arrived, the mean effort and PNCAG's fallbacks."""
    from ..scenarios.geometries import unique_pairs

    sc = comparison.scene
    once = unique_pairs(sc.others)
    rows = []
    for g in dict.fromkeys(sc.group):
        mine = sc.group == g
        for m, res in comparison.results["geometries"].items():
            fb = res.multi_fallbacks
            rows.append({"geometry": g, "method": m, "aircraft": int(mine.sum()),
                         "pairs": int((once & (sc.others >= 0))[mine].sum()),
                         "los_pairs": int((res.pair_los & once)[mine].sum()),
                         "nmac_pairs": int((res.pair_nmac & once)[mine].sum()),
                         "min_separation_m": float(res.min_separation[mine].min()),
                         "arrived": int(res.arrived[mine].sum()),
                         "effort_mean_mps": float(res.accel_integral[mine].mean()),
                         "fallbacks": None if fb is None else int(fb[mine].sum())})
    return rows


def _geometry_table(comparison: Comparison) -> str:
    lines = ["| geometry | method | pairs lost (of all) | NMAC pairs | min sep [m] | arrived | mean int \\|a\\| dt [m/s] |",
             "|---|---|---|---|---|---|---|"]
    for r in geometry_rows(comparison):
        lines.append(f"| {r['geometry']} | {r['method']} | {r['los_pairs']} of {r['pairs']} | {r['nmac_pairs']} | "
                     f"{r['min_separation_m']:.0f} | {r['arrived']} of {r['aircraft']} | {r['effort_mean_mps']:.1f} |")
    return "\n".join(lines)


def report_markdown(comparison: Comparison, figures: dict[str, str], command: str | None = None) -> str:
    """The text of ``report.md``."""
    st = comparison.settings
    n_recorded = int(comparison.summary[comparison.summary["set"] == "recorded"]["n"].iloc[0])
    parts = [
        "# PNCAG compared with other methods",
        "",
        f"Command: `{command}`" if command else "",
        "",
        f"Machine: {st['machine']}. Wall time of the run: {comparison.elapsed_s:.1f} s.",
        "",
        f"Surveillance: {st['surveillance']}"
        + ("" if st["surveillance"] == "perfect" else " (every method sees the same tracked states, "
           "pncag.model.surveillance)") + ".",
        "",
        "Every method flies the same point-mass aircraft: |a| at most "
        f"{st['accel_limit_mps2']:.2f} m/s^2, commanded speeds within {st['speed_band'][0]:g}-{st['speed_band'][1]:g} "
        f"of the initial speed, velocity commands tracked with tau = {st['tracking_time_constant_s']:g} s, "
        f"RK4 at dt = {st['dt_s']:g} s for at most {st['t_max_s']:g} s. R_P = {st['safety_radius_m']:g} m; "
        f"pncag uses N = {st['nav_constant']:g}, pncag-optimal and pncag-direct K = {st['weight']:g}. "
        "LoS: minimum separation below R_P (relative tolerance 1e-4); NMAC: below 152.4 m. "
        "The arrival delay is against the same encounter flown without avoidance (none); \"delayed > "
        f"{DELAY_THRESHOLD_S:g} s\" is the share of the encounters with a delay that are delayed by more than "
        "that, since a mean delay can come from a few encounters. "
        "The time per decision is the wall time inside the method per encounter and step.",
        "",
        f"## Generated encounters ({st['n']} {st['encounter_set']}, seed {st['seed']})",
        "",
        _set_table(comparison.summary, "generated"),
        "",
        f"## Recorded intruders ({n_recorded} encounters "
        f"against ADS-B tracks from {st['tracks']}, {st['per_track']} per track)",
        "",
        _recorded_text(comparison.labels["recorded"], st["tracks"]),
        "",
        _set_table(comparison.summary, "recorded"),
        "",
        "## The paper's Cases I-III",
        "",
        _cases_table(comparison),
        "",
        f"## Generated encounters in 3-D ({st['n']} {st['encounter_set']}, seed {st['seed']})",
        "",
        f"The same horizontal draws with vertical miss distances and climb or descent rates "
        f"(`pncag.scenarios.generator.generate_encounters_3d`), and a protection cylinder of R_P = "
        f"{st['safety_radius_m']:g} m by H_P = {st['half_height_3d_m']:g} m: LoS is the cylinder entered, NMAC "
        "the 500 ft by 100 ft cylinder, and the minimum separation the 3-D range. PNCAG steers around the "
        "ellipsoid that contains the cylinder (docs/theory-3d.md). "
        + (f"Not flown, as they have no 3-D form here: {', '.join(st['planar_only'])}."
           if st["planar_only"] else "Every method flew it."),
        "",
        _set_table(comparison.summary, "generated_3d"),
        "",
    ]
    if st.get("daa"):
        parts += [
            f"## NASA DAIDALUS encounters ({st['daa']})",
            "",
            f"The ownship of the file against each of its intruders ({', '.join(map(str, comparison.labels['daa']))}), "
            "which follow their recorded states, around the same cylinder; the methods as in the 3-D set.",
            "",
            _set_table(comparison.summary, "daa"),
            "",
        ]
    if comparison.scene is not None:
        parts += [
            "## Several aircraft: the standard geometries",
            "",
            "Every aircraft flies the method against all the others: 3, 4 and 8 converging on one point, 20 on a "
            "circle heading for the opposite side (speeds spread over +-5 %), and a head-on with a third aircraft "
            "crossing (`pncag.scenarios.geometries`). A pair counts once. `pncag` takes the side clear of the "
            "other cones, `pncag-nearer` always the nearer side (both aircraft of a pair then pick alike); "
            "MVP sums its pair resolutions, VO takes the union of cones, ORCA is multi-agent by design. "
            "Surveillance is perfect in this section and the next.",
            "",
            _geometry_table(comparison),
            "",
            f"## One ownship against {MULTI_K} intruders ({st['n']} encounters, seed {st['seed']})",
            "",
            "Each intruder flies at constant velocity and meets the ownship within R_P at a time of its own "
            "(`pncag.scenarios.geometries.k_intruder_encounters`); only the ownship avoids.",
            "",
            _set_table(comparison.summary, "multi"),
            "",
        ]
    parts += [
        "## Where another method beats PNCAG",
        "",
        "Rates are compared by their point estimates (with their 95 % intervals); the 1st percentile of the "
        "minimum separation only while PNCAG's is a loss of separation; effort, deviation, delay and the share "
        f"delayed by more than {DELAY_THRESHOLD_S:g} s by more than 1 % "
        "and compute time by more than 20 %, and these only for methods whose LoS rate is no higher than PNCAG's.",
        "",
    ]
    flown = set(comparison.summary["method"])
    if st["weight"] is not None and abs((1.0 + 1.0 / math.sqrt(1.0 - st["weight"])) - st["nav_constant"]) < 1e-12 \
            and {"pncag", "pncag-direct"} <= flown:
        parts += [f"pncag-direct flies N = 1 + 1/sqrt(1 - K) = {st['nav_constant']:g} for K = {st['weight']:g}, "
                  "the same N as pncag, so the two rows are the same run twice.", ""]
    references = [m for m in REPORT_REFERENCES if m in flown]
    if not references:
        parts += [f"Neither {' nor '.join(REPORT_REFERENCES)} was flown, so there is nothing to compare here.", ""]
    for reference in references:
        if len(references) > 1:
            parts += [f"### Against `{reference}`", ""]
        for set_name in ("generated", "recorded", "cases", "generated_3d") + (("daa",) if st.get("daa") else ()) + (
                MULTI_SETS if comparison.scene is not None else ()):
            in_set = comparison.summary[comparison.summary["set"] == set_name]["method"]
            if len(references) > 1 and reference not in set(in_set):
                continue
            lines = beats_pncag(comparison.summary, set_name, reference=reference, safety_radius=st["safety_radius_m"])
            parts.append(f"**{set_name}**: " + (" ".join(lines) if lines else
                                                f"no method beats {reference} on any metric."))
            parts.append("")
    parts += ["## Figures", ""]
    for title, name in figures.items():
        parts += [f"### {title}", "", f"![{title}]({name})", ""]
    return "\n".join(parts)


def write_report(comparison: Comparison, out_dir: Path, command: str | None = None) -> list[Path]:
    """Write ``report.md``, its figures (PNG) and ``encounters.parquet`` into ``out_dir``; return the paths.

    The files are written into a new folder that then replaces ``out_dir`` as a whole
    (:func:`pncag.output.write_folder_atomic`): an interrupted run leaves the earlier report and its figures
    together, as they were.
    """
    from ..output.figures import plot_case_overlay, plot_effort_vs_separation, plot_scenes, plot_separation_distribution
    from ..output import write_figure_atomic, write_folder_atomic, write_text_atomic

    import matplotlib.pyplot as plt

    out_dir = Path(out_dir)
    R_P = comparison.settings["safety_radius_m"]
    names, figures = [], {}

    def figure(fig, folder: Path, name: str, title: str) -> None:
        write_figure_atomic(fig, folder / name)
        plt.close(fig)
        figures[title] = name
        names.append(name)

    def fill(folder: Path) -> None:
        for set_name in ("generated", "recorded"):
            fig = plot_separation_distribution(comparison.results[set_name], R_P, title=f"Minimum separation, {set_name}")
            figure(fig, folder, f"min_separation_{set_name}.png", f"Minimum separation, {set_name} encounters")
        fig = plot_effort_vs_separation(comparison.results["generated"], R_P)
        figure(fig, folder, "effort_vs_separation.png", "Effort against separation, generated encounters")
        for i, case in enumerate(comparison.labels["cases"]):
            fig = plot_case_overlay(comparison.results["cases"], i, R_P, title=f"Case {case}: every method")
            figure(fig, folder, f"case_{case}_overlay.png", f"Case {case}")
        if comparison.scene is not None:
            fig = plot_scenes(comparison.results["geometries"], comparison.scene, R_P)
            figure(fig, folder, "geometries.png", "The standard geometries: every method")
        comparison.table.to_parquet(folder / "encounters.parquet", index=False)
        names.append("encounters.parquet")
        write_text_atomic(folder / "report.md", report_markdown(comparison, figures, command))
        names.append("report.md")

    write_folder_atomic(out_dir, fill)
    return [out_dir / name for name in names]
