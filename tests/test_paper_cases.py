"""Acceptance: the paper's Cases I-III (Tables 2-3), convergence in dt, and the optimal N."""

import math

import pytest

from pncag.core.gains import closed_form_optimum
from pncag.experiments.reproduce import run_scenario, run_scenarios
from pncag.scenarios.cases import CASE_NAMES, paper_case, paper_cases
from pncag.sim.tuning import compare_optimal_gains

from .conftest import row

R_P = 1000.0


def _check_case(res):
    s = row(res)
    assert 0.999 * R_P <= s.min_separation <= 1.01 * R_P
    assert s.avoidance_entries == 1 and s.avoidance_exits == 1
    assert s.arrived


@pytest.mark.slow
def test_cases_with_default_N():
    for res in run_scenarios(paper_cases()).split():
        _check_case(res)
        assert res.nav_constant[0] == 3.0


@pytest.mark.slow
def test_cases_with_paper_optimal_N():
    results = run_scenarios([c.with_options(weight=0.75) for c in paper_cases()])
    for res in results.split():
        _check_case(res)
        assert res.nav_constant[0] > closed_form_optimum(0.75)


def test_case_I_obstacle_flies_east_and_cases_meet_at_0_10km():
    # docs/paper-notes.md, note 4: the aircraft meet at (0, 10) km if nobody manoeuvres
    for name in CASE_NAMES:
        e = paper_case(name).encounter
        t = 10_000.0 / e.ownship_velocity[1]
        x = e.obstacle_position[0] + e.obstacle_velocity[0] * t
        y = e.obstacle_position[1] + e.obstacle_velocity[1] * t
        assert math.hypot(x, y - 10_000.0) < 50.0, name
    assert paper_case("I").encounter.obstacle_velocity == pytest.approx((100.0, 0.0), abs=1e-12)


@pytest.mark.slow
def test_head_on_cases_turn_right():
    # Cases I and III put v_rel on the LOS: the tie is broken to the right (docs/paper-notes.md, note 10)
    for name in ("I", "III"):
        res = run_scenario(paper_case(name))
        assert res.xi_0[0] < 0  # clockwise tangent
        i = int(res.t_min_separation[0] / 0.1)
        assert res.trajectories.series(0)["p"][i, 0] > 0  # passes east of the collision point


@pytest.mark.slow
def test_results_converge_as_dt_shrinks():
    seps = {}
    for dt in (0.1, 0.05, 0.01):
        for res, name in zip(run_scenarios([c.with_options(dt=dt) for c in paper_cases()]).split(), CASE_NAMES):
            assert res.arrived[0], (name, dt)
            assert res.avoidance_exits[0] == 1, (name, dt)
            seps.setdefault(name, []).append(res.min_separation[0])
    for name, values in seps.items():
        assert (max(values) - min(values)) / min(values) < 1e-3, (name, values)


@pytest.mark.slow
def test_optimal_gain_comparison_on_case_II():
    g = compare_optimal_gains(paper_case("II").encounter, 0.75)
    assert g.residual < 1e-10
    # the closed-loop minimiser lands on the mu-free closed form ...
    assert g.N_direct == pytest.approx(g.N_closed_form, abs=0.02)
    # ... and costs no more in closed loop than the paper's N
    assert g.cost_direct <= g.cost_paper
    assert g.cost_closed_form <= g.cost_paper
    assert g.N_paper > g.N_direct + 0.3


@pytest.mark.slow
@pytest.mark.parametrize("name", CASE_NAMES)
def test_paper_gain_of_each_case_solves_33_34_as_printed(name):
    # N and theta_f solved jointly from the printed equations by scipy's fsolve (a method independent of
    # the library's bracketing and Brent refinement): (33) N = 1 - mu + sqrt(K/(1-K) + (1-mu)^2), with
    # mu = v_T cos(theta_f - psi_T) / v_rel, and (34) theta_f = (N theta_0 - psi_rel) / (N - 1)
    from scipy.optimize import fsolve

    from pncag.sim.tuning import avoidance_start

    K = 0.75
    case = paper_case(name).with_options(weight=K)
    start = avoidance_start(case.encounter, case.guidance, case.navigation, case.simulation)
    theta_0 = start.theta_0
    psi_rel = theta_0 - math.remainder(theta_0 - start.psi_rel_0, 2 * math.pi)  # on theta_0's branch

    def equations(x):
        N, theta_f = x
        mu = start.obstacle_speed * math.cos(theta_f - start.obstacle_heading) / start.rel_speed
        return [N - (1 - mu + math.sqrt(K / (1 - K) + (1 - mu) ** 2)), theta_f * (N - 1) - (N * theta_0 - psi_rel)]

    N_ind, theta_f = fsolve(equations, [closed_form_optimum(K), theta_0], xtol=1e-12)
    assert max(abs(e) for e in equations([N_ind, theta_f])) < 1e-10
    simulated = run_scenario(case).nav_constant[0]
    assert simulated == pytest.approx(N_ind, rel=1e-9)
