"""Safety campaigns on an encounter model: every method on the same sampled encounters, unequipped and
equipped, with the field's ratios.

:func:`run_campaign` samples ``n`` encounters of a model (:mod:`pncag.scenarios.model_encounters`) in
chunks, and for each chunk

1. draws the surveillance reports and runs the tracker (:mod:`pncag.model.surveillance`), once: every
   method sees the same tracked states;
2. flies the chunk unequipped (both aircraft on their trajectories);
3. flies it equipped with each method, on the engine the method registry gives it
   (:mod:`pncag.policies.registry`): the compiled engine on sampled trajectories
   (:func:`pncag.sim.sampled.simulate_sampled`) where the method has one, else the NumPy loop
   (:func:`pncag.sim.loop.simulate` with ``reference`` and ``perceived``).

The per-encounter table (one row per encounter and method) gives :func:`summarize_campaign` the risk
ratio and the LoWC ratio with their intervals (:mod:`pncag.risk`), induced NMACs and the effort.

The protection volume is DO-365's well-clear cylinder, 4,000 ft by 450 ft (``DMOD`` and ``ZTHR``). The
ownship's acceleration limit is 0.25 g, or its own trajectory's largest acceleration where that is
larger, so that unequipped it flies its trajectory exactly. Its effort is ``integral |a| dt`` equipped
minus unequipped [m/s]; its delay is how far behind its own trajectory it ends, along it, over its speed
there [s].

The methods are the registry's (``pncag methods --command campaign``): by default ``pncag`` (N = 3),
``pncag-optimal`` ((33)-(34) at K = 0.75), ``pncag-margin`` (the robust margin of its surveillance,
:func:`robust_margin`), ``mvp`` and ``vo``; any other that the loop flies, and users' methods.

The modules: :mod:`~pncag.experiments.campaign.config` (what a campaign flies),
:mod:`~pncag.experiments.campaign.fly` (flying it in this process), :mod:`~pncag.experiments.campaign.stats`
(the ratios), :mod:`~pncag.experiments.campaign.report` (its folder) and
:mod:`~pncag.experiments.campaign.runner` (on Dask, resumable).
"""

from .config import (DEFAULT_METHODS, K_SIGMA, MANOEUVRE_H, MANOEUVRE_V, RESPONSE_TIME, Campaign, CampaignConfig,
                     campaign_margins, disk_estimate, memory_estimate, robust_margin)
from .fly import fly_chunk, run_campaign, throughput
from .report import report_markdown, summary_table, write_campaign, write_report
from .stats import JSON_KEYS, shortfalls, summarize_campaign

__all__ = ["DEFAULT_METHODS", "JSON_KEYS", "K_SIGMA", "MANOEUVRE_H", "MANOEUVRE_V", "RESPONSE_TIME", "Campaign",
           "CampaignConfig", "campaign_margins", "disk_estimate", "fly_chunk", "memory_estimate", "report_markdown",
           "robust_margin", "run_campaign", "shortfalls", "summarize_campaign", "summary_table", "throughput",
           "write_campaign", "write_report"]
