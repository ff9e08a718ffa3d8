"""The campaign's statistics: the ratios with their intervals per method and surveillance, and where PNCAG
falls short."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ...metrics import DELAY_THRESHOLD_S, delayed_share
from ...risk import event_ratio
from ...policies.registry import flies_pncag

__all__ = ["DELAY_PERCENTILES", "DELAY_THRESHOLD_S", "JSON_KEYS", "shortfalls", "summarize_campaign"]

#: the keys of each method's object in ``pncag campaign --json``
JSON_KEYS = ("method", "surveillance", "encounters", "nmac_unequipped", "nmac_equipped", "risk_ratio",
             "risk_ratio_ci95", "lowc_ratio", "lowc_ratio_ci95", "induced_nmac", "effort_mean")
#: the percentiles of the delay each record carries (``delay_percentiles_s``), for the delay figure
DELAY_PERCENTILES = tuple(range(101))
# DELAY_THRESHOLD_S, the delay [s] beyond which an encounter counts in ``delayed_share``, is
# pncag.metrics's: the same in ``pncag compare``


def summarize_campaign(table: pd.DataFrame, seed: int = 0) -> list[dict]:
    """One record per method (and surveillance): the counts, the ratios with their 95 % intervals, induced
    NMACs, the effort and the delay: its mean, its percentiles (:data:`DELAY_PERCENTILES`, linear between
    order statistics) and the share of encounters delayed by more than :data:`DELAY_THRESHOLD_S` (a mean
    delay can come from a few encounters). The keys of :data:`JSON_KEYS` first. A ``weight`` column weights the
    ratios (the model's samples all weigh 1; a table re-weighted by the user keeps its weights, and its
    intervals become a paired bootstrap's, :mod:`pncag.risk`); the counts are unweighted."""
    out = []
    for (method, surveillance), g in table.groupby(["method", "surveillance"], sort=False):
        w = g["weight"].to_numpy() if "weight" in g else None
        rr = event_ratio(g["nmac"].to_numpy(), g["nmac_unequipped"].to_numpy(), weights=w, seed=seed)
        lr = event_ratio(g["lowc"].to_numpy(), g["lowc_unequipped"].to_numpy(), weights=w, seed=seed)
        delay = g["delay_s"].to_numpy(dtype=float)
        rec = {"method": method, "surveillance": surveillance, "encounters": int(len(g)),
               "nmac_unequipped": int(g["nmac_unequipped"].sum()), "nmac_equipped": int(g["nmac"].sum()),
               **rr.as_dict("risk_ratio"), **lr.as_dict("lowc_ratio"), "induced_nmac": int(rr.induced),
               "effort_mean": float(g["effort_mps"].mean())}
        rec.update({
            "resolved_nmac": int(rr.resolved), "lowc_unequipped": int(g["lowc_unequipped"].sum()),
            "lowc_equipped": int(g["lowc"].sum()), "induced_lowc": int(lr.induced),
            "los_equipped": int(g["los"].sum()), "los_unequipped": int(g["los_unequipped"].sum()),
            "effort_ci95": _mean_ci(g["effort_mps"].to_numpy()),
            "delay_mean_s": float(g["delay_s"].mean()), "delay_ci95": _mean_ci(delay),
            **_delay_distribution(delay),
            "alerted": float((g["avoidance_entries"] > 0).mean()), "interval": rr.method,
        })
        out.append(rec)
    return out


def _delay_distribution(delay: np.ndarray) -> dict:
    """``delay_percentiles_s`` and ``delayed_share`` of a group's delays (NaN ones left out; None for none)."""
    delay = delay[np.isfinite(delay)]
    if not len(delay):
        return {"delay_percentiles_s": None, "delayed_share": None}
    return {"delay_percentiles_s": [float(q) for q in np.percentile(delay, DELAY_PERCENTILES)],
            "delayed_share": delayed_share(delay)}


def _mean_ci(x: np.ndarray) -> list[float]:
    """The mean's 95 % interval (Student's t, :func:`scipy.stats.t`)."""
    from scipy import stats

    x = np.asarray(x, dtype=float)
    if len(x) < 2:
        return [math.nan, math.nan]
    half = stats.t.ppf(0.975, len(x) - 1) * x.std(ddof=1) / math.sqrt(len(x))
    return [float(x.mean() - half), float(x.mean() + half)]


def shortfalls(summary: list[dict]) -> list[str]:
    """Where a method that is not PNCAG does better than each PNCAG (the built-in ones and a method file's
    variants of them, :func:`pncag.policies.registry.flies_pncag`), surveillance by surveillance:
    a lower risk ratio or LoWC ratio, fewer induced NMACs or losses of well clear, fewer losses of the
    protection cylinder (point estimates), or a lower mean effort or delay, or fewer encounters delayed by more
    than :data:`DELAY_THRESHOLD_S`, by more than 1 %."""
    out = []
    for surv in dict.fromkeys(r["surveillance"] for r in summary):
        rows = [r for r in summary if r["surveillance"] == surv]
        ours = [r for r in rows if flies_pncag(r["method"])]
        others = [r for r in rows if not flies_pncag(r["method"])]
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
                if o.get("delayed_share") is not None and p.get("delayed_share") is not None \
                        and o["delayed_share"] < 0.99 * p["delayed_share"]:
                    out.append(f"{o['method']} delays fewer encounters by more than {DELAY_THRESHOLD_S:g} s than "
                               f"{p['method']} with {surv} surveillance: {100.0 * o['delayed_share']:.1f} % against "
                               f"{100.0 * p['delayed_share']:.1f} %.")
    return out
