"""Convergence bound (10), the paper's optimum (33)-(34) and the closed-form optimum."""

import math

import pytest
from hypothesis import assume, given
from hypothesis import strategies as st
from scipy.optimize import minimize_scalar

from pncag.core.gains import (
    ConvergenceError,
    NoOptimalGainError,
    check_nav_constant,
    check_weight,
    closed_form_optimum,
    constant_gain_cost,
    paper_optimal_nav_constant,
    paper_residual,
)

angles = st.floats(-math.pi, math.pi)


@pytest.mark.parametrize("N", [1.0, 0.5, -2.0, float("nan")])
def test_nav_constant_at_or_below_one_cites_eq10(N):
    with pytest.raises(ConvergenceError, match=r"N > 1 .*eq\. \(10\)"):
        check_nav_constant(N)


@pytest.mark.parametrize("K", [1.0, -0.1, 1.5, float("inf")])
def test_weight_outside_unit_interval_rejected(K):
    with pytest.raises(ValueError, match=r"K in \[0, 1\)"):
        check_weight(K)


@given(st.floats(0.0, 0.99), st.floats(1e-3, 1.2), angles)
def test_closed_form_minimises_constant_gain_cost(K, xi0, _):
    res = minimize_scalar(lambda n: constant_gain_cost(K, n, xi0), bounds=(1.0001, 200), method="bounded",
                          options={"xatol": 1e-10})
    assert res.x == pytest.approx(closed_form_optimum(K), rel=1e-5)


@given(st.floats(0.0, 0.95), angles, st.floats(-0.5, 0.5), st.floats(50, 400), st.floats(0, 300), angles)
def test_residual_below_1e10_at_returned_root(K, theta0, xi0, w, vT, psiT):
    try:
        opt = paper_optimal_nav_constant(K, theta0, theta0 - xi0, w, vT, psiT)
    except NoOptimalGainError:
        assume(False)
    assert opt.N > 1
    assert abs(paper_residual(opt.N, K, theta0, theta0 - xi0, w, vT, psiT)) < 1e-10
    assert opt.residual < 1e-10


@given(st.floats(0.0, 0.99), angles, st.floats(-0.5, 0.5), st.floats(50, 400))
def test_mu_zero_gives_closed_form(K, theta0, xi0, w):
    # a stationary obstacle has v_T = 0, hence mu = 0
    opt = paper_optimal_nav_constant(K, theta0, theta0 - xi0, w, 0.0, 0.3)
    assert opt.mu == 0.0
    assert opt.N == pytest.approx(1 + 1 / math.sqrt(1 - K), rel=1e-12)


@given(st.floats(0.05, 0.95), angles, st.floats(-0.5, 0.5), st.floats(100, 400), st.floats(0, 300), angles, angles)
def test_paper_optimum_is_rotation_invariant(K, theta0, xi0, w, vT, psiT, rot):
    try:
        a = paper_optimal_nav_constant(K, theta0, theta0 - xi0, w, vT, psiT)
    except NoOptimalGainError:
        assume(False)
    b = paper_optimal_nav_constant(K, theta0 + rot, theta0 - xi0 + rot, w, vT, psiT + rot)
    assert b.N == pytest.approx(a.N, rel=1e-9)


def test_wrap_around_is_handled():
    # theta_0 just below pi, psi_rel_0 just above -pi: xi_0 is -0.02, not 2 pi - 0.02
    a = paper_optimal_nav_constant(0.75, math.pi - 0.01, -math.pi + 0.01, 300.0, 100.0, 1.0)
    b = paper_optimal_nav_constant(0.75, -0.01, 0.01, 300.0, 100.0, 1.0 - math.pi)
    assert a.N == pytest.approx(b.N, rel=1e-12)


def test_no_root_raises_clear_error():
    # K = 0 and mu ~ 0.8 over all N: rhs(33) = 2 (1 - mu) < 1 < N, no root
    with pytest.raises(NoOptimalGainError, match=r"no root with N > 1"):
        paper_optimal_nav_constant(0.0, 0.3, 0.3 - 1e-9, 250.0, 200.0, 0.3)


def test_paper_value_depends_on_mu_while_closed_form_does_not():
    K = 0.75
    with_obstacle = paper_optimal_nav_constant(K, 0.0, 0.05, 300.0, 100.0, math.pi)
    assert with_obstacle.mu < 0
    assert with_obstacle.N > closed_form_optimum(K) + 0.1
