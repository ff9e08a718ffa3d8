"""Closed-loop optimisation of a constant navigation constant.

The paper's optimal N (33)-(34) rests on its costate analysis; this module
measures the cost (19) on the closed-loop simulation instead, and minimises
it over a constant N. For a constant N and an unsaturated command,
``psi_rel_dot = N theta_dot`` holds exactly, so the cost of the avoidance
episode is

.. math:: J = \\int [K + (1-K) N^2] \\, |d\\theta| = (K + (1-K) N^2) \\int |\\dot\\theta| dt

with the integral taken over avoidance (``SimulationResult.theta_travel``).
Each evaluation is a simulation that stops when avoidance ends; candidate
values of N are simulated side by side (:func:`~pncag.sim.encounter.simulate_encounters`).
"""

from __future__ import annotations

import dataclasses
import math
from typing import NamedTuple

import numpy as np

from ..core.errors import InputError
from ..core.gains import check_weight, closed_form_optimum, paper_optimal_nav_constant
from ..core.supervisor import start_episode
from ..core.guidance import Mode
from ..model import Encounter, FixedGain, GuidanceConfig, NavigationConfig, SimulationConfig
from .encounter import simulate_encounter, simulate_encounters

__all__ = [
    "DirectOptimum",
    "GainComparison",
    "closed_loop_cost",
    "direct_optimal_nav_constant",
    "avoidance_start",
    "compare_optimal_gains",
]


class DirectOptimum(NamedTuple):
    """Result of :func:`direct_optimal_nav_constant`.

    Attributes
    ----------
    N : float
        Minimiser of the closed-loop cost.
    cost : float
        Closed-loop cost J at N.
    evaluations : int
        Number of closed-loop simulations.
    on_bound : bool
        True where the least cost lies on an end of the search range: the cost still falls there, so ``N``
        is the edge of the range, not a minimum.
    """

    N: float
    cost: float
    evaluations: int
    on_bound: bool = False


def _to_first_exit(simulation: SimulationConfig | None) -> SimulationConfig:
    """``simulation`` ending each run when its first avoidance episode ends."""
    return dataclasses.replace(simulation or SimulationConfig(), stop_after_avoidance=True)


def closed_loop_cost(
    encounter: Encounter,
    K: float,
    nav_constants,
    guidance: GuidanceConfig | None = None,
    navigation: NavigationConfig | None = None,
    simulation: SimulationConfig | None = None,
) -> np.ndarray:
    """Cost (19) of the first avoidance episode, measured in closed loop, for each N.

    Returns an array of the same length as ``nav_constants``; NaN where the
    encounter never enters avoidance.
    """
    K = check_weight(K)
    guidance = guidance or GuidanceConfig()
    Ns = [float(n) for n in np.atleast_1d(nav_constants)]
    configs = [dataclasses.replace(guidance, gain=FixedGain(n)) for n in Ns]
    res = simulate_encounters([encounter] * len(Ns), configs, navigation, _to_first_exit(simulation),
                              record=False)
    N = np.array(Ns)
    return np.where(res.avoidance_entries > 0, (K + (1.0 - K) * N * N) * res.theta_travel, math.nan)


def direct_optimal_nav_constant(
    encounter: Encounter,
    K: float,
    guidance: GuidanceConfig | None = None,
    navigation: NavigationConfig | None = None,
    simulation: SimulationConfig | None = None,
    *,
    bounds: tuple[float, float] = (1.05, 20.0),
    points: int = 17,
    rounds: int = 4,
) -> DirectOptimum:
    """Minimise the closed-loop cost (19) over a constant N.

    A grid of ``points`` values spanning ``bounds`` is simulated side by side;
    the bracket around the best value is then gridded again, ``rounds`` times
    in all, and a parabola through the best three points gives the answer.
    With the defaults the bracket shrinks to about 2e-3 of its first width.

    Raises
    ------
    ValueError
        If the encounter never enters avoidance (there is nothing to
        optimise).
    """
    lo, hi = (float(b) for b in bounds)
    if not 1.0 < lo < hi:
        raise InputError(f"bounds: expected 1 < low < high (eq. (10)), found {bounds!r}")
    edges = (lo, hi)
    evaluations = 0
    best_n, best_j = math.nan, math.inf
    for _ in range(rounds):
        grid = np.linspace(lo, hi, points)
        costs = closed_loop_cost(encounter, K, grid, guidance, navigation, simulation)
        evaluations += points
        if np.all(np.isnan(costs)):
            raise InputError("encounter: never enters avoidance, so there is no cost (19) to minimise")
        i = int(np.nanargmin(costs))
        best_n, best_j = float(grid[i]), float(costs[i])
        lo, hi = float(grid[max(i - 1, 0)]), float(grid[min(i + 1, points - 1)])
    if 0 < i < points - 1:
        x = grid[i - 1 : i + 2]
        j = costs[i - 1 : i + 2]
        denom = (x[0] - x[1]) * (x[0] - x[2]) * (x[1] - x[2])
        a = (x[2] * (j[1] - j[0]) + x[1] * (j[0] - j[2]) + x[0] * (j[2] - j[1])) / denom
        b = (x[2] ** 2 * (j[0] - j[1]) + x[1] ** 2 * (j[2] - j[0]) + x[0] ** 2 * (j[1] - j[2])) / denom
        if a > 0:
            vertex = -b / (2 * a)
            if x[0] <= vertex <= x[2]:
                j_v = float(closed_loop_cost(encounter, K, [vertex], guidance, navigation, simulation)[0])
                evaluations += 1
                if j_v <= best_j:
                    best_n, best_j = float(vertex), j_v
    return DirectOptimum(N=best_n, cost=best_j, evaluations=evaluations, on_bound=best_n in edges)


class AvoidanceStart(NamedTuple):
    """Geometry when avoidance first starts.

    Attributes
    ----------
    t : float
        Time [s].
    theta_0, psi_rel_0 : float
        Avoidance direction (latched tangent) and relative-velocity direction [rad].
    rel_speed, obstacle_speed, obstacle_heading : float
        ``|v_rel|`` [m/s], ``v_T`` [m/s], ``psi_T`` [rad].
    side : float
        +1 (left) or -1 (right).
    """

    t: float
    theta_0: float
    psi_rel_0: float
    rel_speed: float
    obstacle_speed: float
    obstacle_heading: float
    side: float


def avoidance_start(
    encounter: Encounter,
    guidance: GuidanceConfig | None = None,
    navigation: NavigationConfig | None = None,
    simulation: SimulationConfig | None = None,
) -> AvoidanceStart:
    """Fly the encounter in navigation mode until avoidance starts and return that geometry.

    Raises ``ValueError`` if avoidance never starts before ``t_max``.
    """
    guidance = guidance or GuidanceConfig()
    res = simulate_encounter(encounter, guidance, navigation, _to_first_exit(simulation))
    tr = res.trajectories.series(0)
    idx = np.flatnonzero(tr["mode"] == Mode.AVOIDANCE)
    if idx.size == 0:
        raise InputError(
            "encounter: the relative velocity never enters the obstacle cone, so avoidance never starts "
            "and (33)-(34) have no initial geometry"
        )
    i = int(idx[0])
    r = tr["p_T"][i] - tr["p"][i]
    v_rel = tr["v"][i] - tr["v_T"][i]
    v_T = tr["v_T"][i]
    ep = start_episode(r, v_rel, v_T, guidance.safety_radius, FixedGain())
    return AvoidanceStart(
        t=float(tr["t"][i]),
        theta_0=float(ep.theta_0[0]),
        psi_rel_0=math.atan2(v_rel[1], v_rel[0]),
        rel_speed=math.hypot(v_rel[0], v_rel[1]),
        obstacle_speed=math.hypot(v_T[0], v_T[1]),
        obstacle_heading=math.atan2(v_T[1], v_T[0]),
        side=float(ep.side[0]),
    )


class GainComparison(NamedTuple):
    """The paper's optimal N against the closed-loop one, for one encounter.

    Attributes
    ----------
    K : float
    N_paper, theta_f, mu, residual : float
        Root of (33)-(34) (see :func:`pncag.core.gains.paper_optimal_nav_constant`).
    N_direct : float
        Minimiser of the closed-loop cost (:func:`direct_optimal_nav_constant`).
    N_direct_on_bound : bool
        True where the search found no interior minimum and ``N_direct`` is the edge of its range.
    N_closed_form : float
        ``1 + 1/sqrt(1-K)``.
    cost_paper, cost_direct, cost_closed_form : float
        Closed-loop cost (19) of each.
    xi_0 : float
        Heading error at the start of avoidance [rad].
    """

    K: float
    N_paper: float
    theta_f: float
    mu: float
    residual: float
    N_direct: float
    N_closed_form: float
    cost_paper: float
    cost_direct: float
    cost_closed_form: float
    xi_0: float
    N_direct_on_bound: bool = False


def compare_optimal_gains(
    encounter: Encounter,
    K: float,
    guidance: GuidanceConfig | None = None,
    navigation: NavigationConfig | None = None,
    simulation: SimulationConfig | None = None,
) -> GainComparison:
    """N from (33)-(34), the closed-loop minimiser and the closed form, each with its closed-loop cost."""
    K = check_weight(K)
    start = avoidance_start(encounter, guidance, navigation, simulation)
    paper = paper_optimal_nav_constant(
        K, start.theta_0, start.psi_rel_0, start.rel_speed, start.obstacle_speed, start.obstacle_heading
    )
    direct = direct_optimal_nav_constant(encounter, K, guidance, navigation, simulation)
    n_cf = closed_form_optimum(K)
    cost_paper, cost_cf = closed_loop_cost(encounter, K, [paper.N, n_cf], guidance, navigation, simulation)
    return GainComparison(
        K=K,
        N_paper=paper.N,
        theta_f=paper.theta_f,
        mu=paper.mu,
        residual=paper.residual,
        N_direct=direct.N,
        N_closed_form=n_cf,
        cost_paper=float(cost_paper),
        cost_direct=direct.cost,
        cost_closed_form=float(cost_cf),
        xi_0=math.remainder(start.theta_0 - start.psi_rel_0, 2 * math.pi),
        N_direct_on_bound=direct.on_bound,
    )
