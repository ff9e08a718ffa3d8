"""Safety campaigns on an encounter model: every method on the same sampled encounters, unequipped and
equipped, with the field's ratios.

:func:`run_campaign` samples ``n`` encounters of a model (:mod:`pncag.scenarios.model_encounters`) in
chunks, and for each chunk

1. draws the surveillance reports and runs the tracker (:mod:`pncag.model.surveillance`), once: every
   method sees the same tracked states;
2. flies the chunk unequipped (both aircraft on their trajectories);
3. flies it equipped with each method: the PNCAG variants on the compiled engine
   (:func:`pncag.sim.sampled.simulate_sampled`), the others on the NumPy loop
   (:func:`pncag.sim.loop.simulate` with ``reference`` and ``perceived``).

The per-encounter table (one row per encounter and method) gives :func:`summarize_campaign` the risk
ratio and the LoWC ratio with their intervals (:mod:`pncag.risk`), induced NMACs and the effort.

The protection volume is DO-365's well-clear cylinder, 4,000 ft by 450 ft (``DMOD`` and ``ZTHR``). The
ownship's acceleration limit is 0.25 g, or its own trajectory's largest acceleration where that is
larger, so that unequipped it flies its trajectory exactly. Its effort is ``integral |a| dt`` equipped
minus unequipped [m/s]; its delay is how far behind its own trajectory it ends, along it, over its speed
there [s].

The methods (:data:`CAMPAIGN_METHODS`):

* ``pncag``: PNCAG at N = 3;
* ``pncag-optimal``: N from the paper's (33)-(34) at the weight K (0.75);
* ``pncag-margin``: PNCAG at N = 3 with the robust margin (:func:`robust_margin`);
* ``pncag-horizontal``: PNCAG at N = 3 resolving in the horizontal plane only (``avoidance_plane``);
* ``mvp``, ``vo``, ``orca``, ``apf``, and any ``module:Class`` policy, on the loop.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field

import numpy as np
import pandas as pd

from .core.errors import InputError
from .core.guidance3d import inflated_margin
from .metrics import DMOD, ZTHR
from .model import SimulationConfig, check_memory_need
from .model.intruders import SampledTrajectories
from .model.surveillance import SURVEILLANCE, Surveillance, track, track_uncertainty
from .risk import event_ratio
from .scenarios.encounter_model import EMPTY_RULES, PRIORS, ZERO_BIN_RULES

__all__ = ["CAMPAIGN_METHODS", "DEFAULT_METHODS", "JSON_KEYS", "Campaign", "CampaignConfig", "campaign_margins",
           "disk_estimate",
           "fly_chunk", "robust_margin", "run_campaign", "shortfalls", "summarize_campaign", "summary_table", "throughput",
           "write_campaign", "write_report"]

G0 = 9.80665
CAMPAIGN_METHODS = ("pncag", "pncag-optimal", "pncag-margin", "pncag-horizontal", "mvp", "vo", "orca", "apf")
DEFAULT_METHODS = ("pncag", "pncag-optimal", "pncag-margin", "mvp", "vo")
ENGINE_METHODS = ("pncag", "pncag-optimal", "pncag-margin", "pncag-horizontal")
#: the keys of each method's object in ``pncag campaign --json``
JSON_KEYS = ("method", "surveillance", "encounters", "nmac_unequipped", "nmac_equipped", "risk_ratio",
             "risk_ratio_ci95", "lowc_ratio", "lowc_ratio_ci95", "induced_nmac", "effort_mean")
#: intruder accelerations the robust margin covers [m/s^2]: 0.25 g horizontally, 0.1 g vertically
MANOEUVRE_H, MANOEUVRE_V = 0.25 * G0, 0.1 * G0
#: the ownship's response time the robust margin covers [s]
RESPONSE_TIME = 2.0
#: the standard deviations of the tracker's error the robust margin covers
K_SIGMA = 3.0


def robust_margin(surveillance: Surveillance, radius: float, half_height: float) -> tuple[float, float, float]:
    """The margin of ``pncag-margin``: ``(k, delta_h, delta_v)``.

    The cylinder is inflated by what the law cannot know:

    ``delta = K_SIGMA sigma + a_max (lag + RESPONSE_TIME^2 / 2)`` on each axis,

    ``sigma`` the tracker's position error and ``lag`` its error per unit of intruder acceleration, both
    at the oldest an estimate gets (:func:`~pncag.model.surveillance.track_uncertainty`), and ``a_max``
    the intruder's acceleration (:data:`MANOEUVRE_H`, :data:`MANOEUVRE_V`): how far it can move off its
    predicted path before the tracker shows it and the ownship has responded. ``k`` is the margin of the
    law's ellipsoid around the inflated cylinder (:func:`~pncag.core.guidance3d.inflated_margin`).
    """
    u = track_uncertainty(surveillance)
    d_h = K_SIGMA * u["sigma_h"] + MANOEUVRE_H * (u["lag_h"] + 0.5 * RESPONSE_TIME ** 2)
    d_v = K_SIGMA * u["sigma_v"] + MANOEUVRE_V * (u["lag_v"] + 0.5 * RESPONSE_TIME ** 2)
    return inflated_margin(radius, half_height, d_h, d_v), d_h, d_v


@dataclass(frozen=True)
class CampaignConfig:
    """What a campaign flies (see the module docs). SI units."""

    model: str
    n: int
    seed: int
    methods: tuple[str, ...] = DEFAULT_METHODS
    surveillance: tuple[str, ...] = ("perfect",)
    chunk: int = 5000
    duration: float = 90.0
    t_ca: float = 60.0
    dt: float = 0.1
    safety_radius: float = DMOD
    half_height: float = ZTHR
    accel_limit: float = 0.25 * G0
    nav_constant: float = 3.0
    weight: float = 0.75
    prior: str = "zero"
    empty: str = "first-bin"
    zero_bins: str = "zero"

    def __post_init__(self) -> None:
        if isinstance(self.n, bool) or int(self.n) != self.n or not 1 <= self.n <= 100_000_000:
            raise InputError(f"n: expected a whole number of encounters in [1, 1e8], found {self.n!r}")
        if isinstance(self.seed, bool) or int(self.seed) != self.seed or self.seed < 0:
            raise InputError(f"seed: expected a whole number >= 0, found {self.seed!r}")
        if isinstance(self.surveillance, str):
            object.__setattr__(self, "surveillance", (self.surveillance,))
        object.__setattr__(self, "methods", tuple(self.methods))
        object.__setattr__(self, "surveillance", tuple(self.surveillance))
        if not self.surveillance or len(set(self.surveillance)) != len(self.surveillance):
            raise InputError(f"surveillance: expected each of {', '.join(SURVEILLANCE)} at most once, found "
                             f"{list(self.surveillance)}")
        for kind in self.surveillance:
            if kind not in SURVEILLANCE:
                raise InputError(f"surveillance: expected one of {', '.join(SURVEILLANCE)}, found {kind!r}")
        if not self.methods:
            raise InputError("methods: expected at least one method, found none")
        if len(set(self.methods)) != len(self.methods):
            raise InputError(f"methods: expected each method once, found {list(self.methods)}")
        for m in self.methods:
            if m not in CAMPAIGN_METHODS and ":" not in m:
                raise InputError(f"methods: expected names from {', '.join(CAMPAIGN_METHODS)} or module:Class, "
                                 f"found {m!r}")
        if isinstance(self.chunk, bool) or int(self.chunk) != self.chunk or not 1 <= self.chunk <= 100_000:
            raise InputError(f"chunk: expected a whole number of encounters in [1, 100000], found {self.chunk!r}")
        if not (math.isfinite(self.duration) and self.duration == int(self.duration) and 2 <= self.duration <= 3600):
            raise InputError(f"duration: expected a whole number of seconds in [2, 3600], found {self.duration!r}")
        if not (math.isfinite(self.t_ca) and self.t_ca == int(self.t_ca) and 1 <= self.t_ca <= self.duration - 1):
            raise InputError(f"t_ca: expected a whole number of seconds in [1, duration - 1 = {self.duration - 1:g}], "
                             f"found {self.t_ca!r}")
        for name, rules in (("prior", PRIORS), ("empty", EMPTY_RULES), ("zero_bins", ZERO_BIN_RULES)):
            if getattr(self, name) not in rules:
                raise InputError(f"{name}: expected one of {', '.join(rules)}, found {getattr(self, name)!r}")
        if not (0 < self.dt <= 1.0 and abs(round(1.0 / self.dt) * self.dt - 1.0) < 1e-12):
            raise InputError(f"dt: expected a step in (0, 1] s that divides 1 s, found {self.dt!r}")
        for name in ("safety_radius", "half_height", "accel_limit"):
            x = getattr(self, name)
            if not (math.isfinite(x) and x > 0):
                raise InputError(f"{name}: expected a number > 0, found {x!r}")
        if not self.nav_constant > 1:
            raise InputError(f"nav_constant: expected N > 1 (eq. (10)), found {self.nav_constant!r}")
        if not 0 <= self.weight < 1:
            raise InputError(f"weight: expected K in [0, 1), found {self.weight!r}")


@dataclass
class Campaign:
    """A campaign's per-encounter table (one row per encounter and method), its configuration and its
    timings (``throughput``: seconds and encounters per second, per stage and method)."""

    config: CampaignConfig
    table: pd.DataFrame
    throughput: dict = field(default_factory=dict)
    margins: dict = field(default_factory=dict)
    elapsed_s: float = 0.0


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


def _fly(method, cfg, enc, own, intr, perceived, a_lim, sim, margin_k):
    from .sim.sampled import simulate_sampled

    common = dict(safety_radius=cfg.safety_radius, half_height=cfg.half_height)
    if method in ENGINE_METHODS:
        kw = dict(nav_constant=cfg.nav_constant) if method != "pncag-optimal" else dict(weight=cfg.weight)
        if method == "pncag-margin":
            kw["margin"] = margin_k
        if method == "pncag-horizontal":
            kw["avoidance_plane"] = "horizontal"
        return simulate_sampled(own, intr, perceived, accel_limit=a_lim, simulation=sim, **common, **kw)
    from .policies import make_policy
    from .policies.base import AircraftLimits
    from .sim.loop import simulate

    policy = make_policy(method, cfg.nav_constant, cfg.weight)
    return simulate(policy, enc.own_p[:, 0], enc.own_v[:, 0], enc.own_p[:, -1], intr, limits=AircraftLimits.none(a_lim),
                    simulation=sim, reference=own, perceived=perceived, **common)


def disk_estimate(cfg: CampaignConfig) -> int:
    """Bytes a campaign's folder takes: its per-encounter table as Parquet (about 120 bytes a row, one row per
    encounter, method and surveillance; 10^6 encounters of two methods took 126 MB) and its figures."""
    return int(cfg.n * len(cfg.methods) * len(cfg.surveillance) * 120 + 5e6)


def memory_estimate(cfg: CampaignConfig) -> int:
    """Bytes a campaign holds at its peak: a chunk's trajectories, tracks and random streams (about 24
    arrays of ``duration + 1`` samples of 3 doubles per encounter, and 64 doubles of stream), and the
    per-encounter table (about 200 bytes a row)."""
    per_encounter = 24 * (int(cfg.duration) + 1) * 3 * 8 + 64 * 8
    rows = cfg.n * len(cfg.methods) * len(cfg.surveillance)
    return int(min(cfg.chunk, cfg.n) * per_encounter + rows * 200)


def fly_chunk(cfg: CampaignConfig, model, start: int, n: int, timing: dict | None = None,
              progress=None) -> pd.DataFrame:
    """Encounters ``start .. start + n - 1`` of the campaign, flown unequipped and with every method and
    surveillance: their rows of the per-encounter table. Each encounter's streams derive from the seed and
    its index alone (:mod:`pncag.scenarios.model_encounters`, :func:`pncag.model.surveillance.track`), so a
    chunk's rows are the same whatever the chunking and wherever it runs. ``timing`` (seconds per stage
    and method) is added to; ``progress(k)`` is called with the runs just done."""
    from .scenarios.model_encounters import build_encounters
    from .sim.sampled import simulate_sampled

    timing = {} if timing is None else timing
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
    un = simulate_sampled(own, intr, None, avoidance=False, accel_limit=a_lim, simulation=sim,
                          safety_radius=cfg.safety_radius, half_height=cfg.half_height)
    timing["unequipped"] = timing.get("unequipped", 0.0) + time.perf_counter() - t1
    if progress is not None:
        progress(n)
    base = pd.DataFrame({
        "encounter": enc.index, "weight": 1.0, "hmd_m": enc.hmd, "vmd_m": enc.vmd,
        "tca_is_global": enc.tca_is_global,
        "nmac_unequipped": un.nmac, "lowc_unequipped": un.well_clear_violation, "los_unequipped": un.los,
        "min_h_unequipped_m": un.min_horizontal_separation,
    })
    tables = []
    for kind, surv in survs.items():
        t2 = time.perf_counter()
        perceived = track(intr, surv, cfg.duration, cfg.seed, enc.index, own)
        timing["track"] = timing.get("track", 0.0) + time.perf_counter() - t2
        margin_k = robust_margin(surv, cfg.safety_radius, cfg.half_height)[0]
        for method in cfg.methods:
            t3 = time.perf_counter()
            r = _fly(method, cfg, enc, own, intr, perceived, a_lim, sim, margin_k)
            timing[method] = timing.get(method, 0.0) + time.perf_counter() - t3
            if progress is not None:
                progress(n)
            t = base.copy()
            t.insert(1, "method", method)
            t.insert(2, "surveillance", kind)
            t["nmac"] = r.nmac
            t["lowc"] = r.well_clear_violation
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
    from .scenarios.encounter_model import read_model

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
    runs = {k: cfg.n * (len(cfg.surveillance) if k in cfg.methods else 1) for k in timing}
    return {"seconds": {k: round(v, 3) for k, v in timing.items()},
            "encounters_per_s": {k: (round(runs[k] / v, 1) if v > 0 else None) for k, v in timing.items()}}


def summarize_campaign(table: pd.DataFrame, seed: int = 0) -> list[dict]:
    """One record per method (and surveillance): the counts, the ratios with their 95 % intervals, induced
    NMACs, the effort and the delay. The keys of :data:`JSON_KEYS` first. A ``weight`` column weights the
    ratios (the model's samples all weigh 1; a table re-weighted by the user keeps its weights, and its
    intervals become a paired bootstrap's, :mod:`pncag.risk`); the counts are unweighted."""
    out = []
    for (method, surveillance), g in table.groupby(["method", "surveillance"], sort=False):
        w = g["weight"].to_numpy() if "weight" in g else None
        rr = event_ratio(g["nmac"].to_numpy(), g["nmac_unequipped"].to_numpy(), weights=w, seed=seed)
        lr = event_ratio(g["lowc"].to_numpy(), g["lowc_unequipped"].to_numpy(), weights=w, seed=seed)
        rec = {"method": method, "surveillance": surveillance, "encounters": int(len(g)),
               "nmac_unequipped": int(g["nmac_unequipped"].sum()), "nmac_equipped": int(g["nmac"].sum()),
               **rr.as_dict("risk_ratio"), **lr.as_dict("lowc_ratio"), "induced_nmac": int(rr.induced),
               "effort_mean": float(g["effort_mps"].mean())}
        rec.update({
            "resolved_nmac": int(rr.resolved), "lowc_unequipped": int(g["lowc_unequipped"].sum()),
            "lowc_equipped": int(g["lowc"].sum()), "induced_lowc": int(lr.induced),
            "los_equipped": int(g["los"].sum()), "los_unequipped": int(g["los_unequipped"].sum()),
            "effort_ci95": _mean_ci(g["effort_mps"].to_numpy()),
            "delay_mean_s": float(g["delay_s"].mean()), "delay_ci95": _mean_ci(g["delay_s"].to_numpy()),
            "alerted": float((g["avoidance_entries"] > 0).mean()), "interval": rr.method,
        })
        out.append(rec)
    return out


def _mean_ci(x: np.ndarray) -> list[float]:
    """The mean's 95 % interval (Student's t, :func:`scipy.stats.t`)."""
    from scipy import stats

    x = np.asarray(x, dtype=float)
    if len(x) < 2:
        return [math.nan, math.nan]
    half = stats.t.ppf(0.975, len(x) - 1) * x.std(ddof=1) / math.sqrt(len(x))
    return [float(x.mean() - half), float(x.mean() + half)]




def _fmt_ratio(r: dict, key: str) -> str:
    v, (lo, hi) = r[key], r[f"{key}_ci95"]
    if v is None:
        return "-"
    hi_s = "inf" if hi is None or not math.isfinite(hi) else f"{hi:.3f}"
    return f"{v:.3f} [{(lo or 0.0):.3f}, {hi_s}]"


def summary_table(summary: list[dict]) -> str:
    """The campaign's table in Markdown."""
    head = ("| method | surveillance | NMAC unequipped | NMAC equipped | risk ratio [95 % CI] | LoWC ratio [95 % CI] "
            "| induced NMAC | induced LoWC | LoS (R_P) | mean effort [m/s] [95 % CI] | mean delay [s] |\n"
            "|---|---|---|---|---|---|---|---|---|---|---|")
    rows = [head]
    for r in summary:
        e_lo, e_hi = r["effort_ci95"]
        rows.append(f"| {r['method']} | {r['surveillance']} | {r['nmac_unequipped']} | {r['nmac_equipped']} | "
                    f"{_fmt_ratio(r, 'risk_ratio')} | {_fmt_ratio(r, 'lowc_ratio')} | {r['induced_nmac']} | "
                    f"{r['induced_lowc']} | {r['los_equipped']} | {r['effort_mean']:.2f} [{e_lo:.2f}, {e_hi:.2f}] | "
                    f"{r['delay_mean_s']:.2f} |")
    return "\n".join(rows)


def shortfalls(summary: list[dict]) -> list[str]:
    """Where a method that is not PNCAG does better than each PNCAG variant, surveillance by surveillance:
    a lower risk ratio or LoWC ratio, fewer induced NMACs or losses of well clear, fewer losses of the
    protection cylinder (point estimates), or a lower mean effort or delay by more than 1 %."""
    out = []
    for surv in dict.fromkeys(r["surveillance"] for r in summary):
        rows = [r for r in summary if r["surveillance"] == surv]
        ours = [r for r in rows if r["method"].startswith("pncag")]
        others = [r for r in rows if not r["method"].startswith("pncag")]
        for p in ours:
            for o in others:
                for key, label in (("risk_ratio", "risk ratio"), ("lowc_ratio", "LoWC ratio")):
                    if p[key] is not None and o[key] is not None and o[key] < p[key]:
                        out.append(f"{o['method']} beats {p['method']} on the {label} with {surv} surveillance: "
                                   f"{o[key]:.3f} against {p[key]:.3f}.")
                if o["induced_nmac"] < p["induced_nmac"]:
                    out.append(f"{o['method']} induces fewer NMACs than {p['method']} with {surv} surveillance: "
                               f"{o['induced_nmac']} against {p['induced_nmac']}.")
                if o["effort_mean"] < 0.99 * p["effort_mean"]:
                    out.append(f"{o['method']} spends less effort than {p['method']} with {surv} surveillance: "
                               f"{o['effort_mean']:.2f} against {p['effort_mean']:.2f} m/s.")
                if o.get("induced_lowc") is not None and p.get("induced_lowc") is not None \
                        and o["induced_lowc"] < p["induced_lowc"]:
                    out.append(f"{o['method']} induces fewer losses of well clear than {p['method']} with {surv} "
                               f"surveillance: {o['induced_lowc']} against {p['induced_lowc']}.")
                if o.get("los_equipped") is not None and p.get("los_equipped") is not None \
                        and o["los_equipped"] < p["los_equipped"]:
                    out.append(f"{o['method']} loses the protection cylinder less often than {p['method']} with "
                               f"{surv} surveillance: {o['los_equipped']} against {p['los_equipped']}.")
                if o.get("delay_mean_s") is not None and p.get("delay_mean_s") is not None \
                        and o["delay_mean_s"] < 0.99 * p["delay_mean_s"]:
                    out.append(f"{o['method']} delays the ownship less than {p['method']} with {surv} surveillance: "
                               f"{o['delay_mean_s']:.2f} against {p['delay_mean_s']:.2f} s.")
    return out


def campaign_margins(cfg: CampaignConfig) -> dict:
    """The robust margin of ``pncag-margin`` for each surveillance kind of ``cfg`` (:func:`robust_margin`)."""
    return {kind: robust_margin(Surveillance.named(kind), cfg.safety_radius, cfg.half_height)
            for kind in cfg.surveillance}


def report_markdown(cfg: CampaignConfig, summary: list[dict], figures: dict[str, str], command: str | None, *,
                    margins: dict, throughput: dict, elapsed_s: float, run_lines=()) -> str:
    """The campaign's ``report.md``: the set-up, the table, where PNCAG falls short, the throughput, the
    figures; ``run_lines`` (Markdown lines) describe how it was run, after the throughput."""
    from .report import machine_description

    margin_lines = [f"- {kind}: k = {k:.4f} (the cylinder inflated by {dh:.1f} m horizontally and {dv:.1f} m "
                    f"vertically)" for kind, (k, dh, dv) in margins.items()]
    tp = throughput
    lines = [
        "# Safety campaign on an encounter model",
        "",
        f"Command: `{command}`" if command else "",
        "",
        f"Machine: {machine_description()}. Wall time: {elapsed_s:.1f} s.",
        "",
        f"Model: `{cfg.model}` (prior `{cfg.prior}`, empty configurations `{cfg.empty}`, zero bins "
        f"`{cfg.zero_bins}`). {cfg.n} encounters, seed {cfg.seed}, each "
        f"{cfg.duration:g} s with the closest approach at {cfg.t_ca:g} s, flown unequipped and equipped with "
        f"each method, RK4 at dt = {cfg.dt:g} s. Protection cylinder {cfg.safety_radius:g} m by "
        f"{cfg.half_height:g} m (DO-365's DMOD and ZTHR); NMAC: 500 ft by 100 ft; LoWC: DO-365 well clear "
        f"(DMOD, HMD*, tau_mod* 35 s, ZTHR). Acceleration limit {cfg.accel_limit:.2f} m/s^2 (or the ownship "
        f"trajectory's own largest). pncag: N = {cfg.nav_constant:g}; pncag-optimal: (33)-(34) at K = "
        f"{cfg.weight:g}.",
        "",
        "Robust margin of pncag-margin, by surveillance (`pncag.campaign.robust_margin`):",
        "",
        *margin_lines,
        "",
        "Intervals: ratios by two exact Clopper-Pearson intervals at 97.5 % combined (Bonferroni; at least "
        "95 % coverage whatever the pairing), the effort by Student's t. Induced: an event equipped in an "
        "encounter that had none unequipped.",
        "",
        summary_table(summary),
        "",
        "## Where PNCAG falls short",
        "",
        *([f"- {x}" for x in shortfalls(summary)] or ["- No other method does better on these metrics."]),
        "",
        "## Throughput",
        "",
        "Seconds of each stage summed over the chunks (over the workers, on Dask).",
        "",
        "| stage | seconds | encounters per second |",
        "|---|---|---|",
        *[f"| {k} | {tp['seconds'][k]:.1f} | {tp['encounters_per_s'][k]} |" for k in tp.get("seconds", {})],
        "",
        *run_lines,
        "## Figures",
        "",
    ]
    for title, name in figures.items():
        lines += [f"### {title}", "", f"![{title}]({name})", ""]
    return "\n".join(lines)


def write_report(folder, cfg: CampaignConfig, summary: list[dict], separation: pd.DataFrame, *, margins: dict,
                 throughput: dict, elapsed_s: float, command: str | None, running: list[dict] | None = None,
                 run_lines=(), extra: dict | None = None) -> list[str]:
    """Write the figures, ``summary.json`` and ``report.md`` of a campaign into ``folder``, each file
    atomically; returns their names. ``separation``: the rows of the encounters that were NMACs unequipped
    (for the separation figure); ``running``: the running estimate of the risk ratio
    (:class:`pncag.distributed.RunningSummary`'s history), drawn against the encounters flown; ``extra``
    is added to ``summary.json``."""
    import json
    from pathlib import Path

    import matplotlib.pyplot as plt

    from .plots import plot_campaign_effort, plot_campaign_ratios, plot_campaign_separation, plot_running_risk
    from .report import finite_or_none, write_figure_atomic, write_text_atomic

    folder = Path(folder)
    names, figures = [], {}
    plots = [(lambda: plot_campaign_ratios(summary)[0], "ratios.png", "Risk and LoWC ratios"),
             (lambda: plot_campaign_effort(summary)[0], "effort.png", "Effort against LoWC ratio"),
             (lambda: plot_campaign_separation(separation)[0], "separation_nmac.png",
              "Least horizontal separation in the unequipped NMACs")]
    if running:
        plots.append((lambda: plot_running_risk(running), "running_risk.png",
                      "The running estimate of the risk ratio against the encounters flown"))
    for fn, name, title in plots:
        fig = fn()
        write_figure_atomic(fig, folder / name)
        plt.close(fig)
        figures[title] = name
        names.append(name)
    payload = {"config": asdict(cfg), "margins": margins, "throughput": throughput, "elapsed_s": elapsed_s,
               "methods": summary, **(extra or {})}
    if running:
        payload["running"] = running
    write_text_atomic(folder / "summary.json", json.dumps(finite_or_none(payload), indent=2, allow_nan=False,
                                                          default=str))
    names.append("summary.json")
    write_text_atomic(folder / "report.md", report_markdown(cfg, summary, figures, command, margins=margins,
                                                            throughput=throughput, elapsed_s=elapsed_s,
                                                            run_lines=run_lines))
    names.append("report.md")
    return names


def write_campaign(campaign: Campaign, out_dir, command: str | None = None) -> tuple[list, list[dict]]:
    """Write ``results.parquet`` (per encounter, method and surveillance), ``summary.json``, ``report.md``
    and its figures into ``out_dir``, swapped in whole (:func:`pncag.report.write_folder_atomic`). Returns
    the files written and the summary (:func:`summarize_campaign`)."""
    from pathlib import Path

    from .report import write_folder_atomic

    out_dir = Path(out_dir)
    summary = summarize_campaign(campaign.table, seed=campaign.config.seed)
    names = []

    def fill(folder):
        campaign.table.to_parquet(folder / "results.parquet", index=False)
        names.append("results.parquet")
        separation = campaign.table[campaign.table["nmac_unequipped"]]
        names.extend(write_report(folder, campaign.config, summary, separation, margins=campaign.margins,
                                  throughput=campaign.throughput, elapsed_s=campaign.elapsed_s, command=command))

    write_folder_atomic(out_dir, fill)
    return [out_dir / n for n in names], summary
