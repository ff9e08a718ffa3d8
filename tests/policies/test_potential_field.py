"""Potential field: the repulsion is minus the gradient of Khatib's potential, and acts only within rho_0."""

import numpy as np

from pncag.policies import AircraftLimits, PolicyContext, PotentialField
from pncag.model import NavigationConfig


def _apf(R=1000.0, M=1):
    apf = PotentialField()
    apf.reset(PolicyContext(goal=np.zeros((M, 2)), safety_radius=np.full(M, R), nominal_speed=np.full(M, 100.0),
                            limits=AircraftLimits(), navigation=NavigationConfig(), dt=0.1))
    return apf


def _potential(apf, p, p_T):
    rho = np.hypot(*(p_T - p)) - apf.context.safety_radius[0]
    if rho >= apf.rho_0[0]:
        return 0.0
    return 0.5 * apf.eta[0] * (1.0 / rho - 1.0 / apf.rho_0[0]) ** 2


def test_repulsion_is_minus_the_gradient():
    apf = _apf()
    rng = np.random.default_rng(3)
    for _ in range(50):
        p_T = np.zeros(2)
        ang = rng.uniform(-np.pi, np.pi)
        dist = rng.uniform(1.2, 5.8) * 1000.0
        p = dist * np.array([np.cos(ang), np.sin(ang)])
        h = 1e-3
        grad = np.array([
            (_potential(apf, p + [h, 0], p_T) - _potential(apf, p - [h, 0], p_T)) / (2 * h),
            (_potential(apf, p + [0, h], p_T) - _potential(apf, p - [0, h], p_T)) / (2 * h),
        ])
        np.testing.assert_allclose(apf.repulsion(p[None], p_T[None])[0], -grad, rtol=1e-5, atol=1e-12)


def test_repulsion_acts_only_within_the_influence_distance_and_reaches_the_limit():
    apf = _apf()
    R, rho_0 = 1000.0, apf.rho_0[0]
    far = apf.repulsion(np.array([[-(R + rho_0 + 1.0), 0.0]]), np.zeros((1, 2)))
    assert np.all(far == 0.0)
    at = apf.repulsion(np.array([[-(R + rho_0 / 10), 0.0]]), np.zeros((1, 2)))
    np.testing.assert_allclose(at[0], [-AircraftLimits().accel_limit, 0.0], rtol=1e-12)
    d = apf.decide(0.0, np.array([[-(R + rho_0 - 1.0), 0.0]]), np.array([[100.0, 0.0]]), np.zeros((1, 2)),
                   np.zeros((1, 2)), np.ones(1, dtype=bool))
    assert d.resolving[0]
