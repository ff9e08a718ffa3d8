"""Point-mass model (35)-(38) with docs/paper-notes.md, note 3, and the RK4 step."""

import math

import numpy as np
import pytest

from pncag.core.dynamics import pack_state, point_mass_derivative, polar_rates, rk4_step, unpack_state
from pncag.core.geometry import norm2, perp

rng = np.random.default_rng(35)


def test_polar_rates_equal_cartesian_projection():
    v = rng.uniform(-250, 250, (500, 2))
    v_rel = rng.uniform(-300, 300, (500, 2))
    a = rng.uniform(-20, 20, 500)
    a_vec = a[:, None] * perp(v_rel) / norm2(v_rel)[:, None]
    speed = norm2(v)
    psi = np.arctan2(v[:, 1], v[:, 0])
    psi_rel = np.arctan2(v_rel[:, 1], v_rel[:, 0])
    v_dot, psi_dot = polar_rates(speed, psi, a, psi_rel)
    # d|v|/dt = a . v_hat and d psi/dt = (v x a) / |v|^2
    np.testing.assert_allclose(v_dot, np.sum(a_vec * v, axis=1) / speed, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(psi_dot, (v[:, 0] * a_vec[:, 1] - v[:, 1] * a_vec[:, 0]) / speed**2, rtol=1e-9, atol=1e-12)
    # the printed (38), psi_dot = -a cos(psi_rel - psi), is not it
    printed = -a * np.cos(psi_rel - psi)
    assert not np.allclose(printed, psi_dot, rtol=1e-3)


def test_state_round_trip_and_derivative():
    y = pack_state([1, 2], [3, 4], [5, 6], [7, 8])
    assert y.shape == (8,)
    p, v, pT, vT = unpack_state(y)
    np.testing.assert_array_equal(np.concatenate([p, v, pT, vT]), np.arange(1, 9))
    dy = point_mass_derivative(y, np.array([0.5, -0.5]))
    np.testing.assert_array_equal(dy, [3, 4, 0.5, -0.5, 7, 8, 0, 0])


def test_rk4_is_fourth_order():
    # harmonic oscillator y'' = -y from (1, 0); exact cos t
    def f(y):
        return np.array([y[1], -y[0]]), np.array([abs(y[0])])

    errors = []
    for h in (0.1, 0.05):
        y = np.array([1.0, 0.0])
        for _ in range(int(round(2.0 / h))):
            y, _ = rk4_step(f, y, h)
        errors.append(abs(y[0] - math.cos(2.0)))
    order = math.log2(errors[0] / errors[1])
    assert order == pytest.approx(4.0, abs=0.3)


def test_rk4_side_quadrature_uses_simpson_weights():
    def f(y):
        return np.array([1.0]), np.array([y[0] ** 2])  # y = t, so q integrates t^2

    _, q = rk4_step(f, np.array([0.0]), 3.0)
    assert q[0] == pytest.approx(9.0, rel=1e-12)
