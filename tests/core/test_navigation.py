"""Navigation-mode laws."""

import math

import numpy as np
import pytest

from pncag.core.geometry import dot2, norm2
from pncag.core.navigation import NavigationLaw, navigation_command


@pytest.mark.parametrize("law, gain", [(NavigationLaw.PURSUIT, 0.2), (NavigationLaw.PN, 3.0)])
def test_turns_towards_goal_within_rate_limit(law, gain):
    p = np.zeros(2)
    v = np.array([100.0, 0.0])
    omega = math.radians(3)
    for goal, sign in (([1000.0, 1000.0], 1), ([1000.0, -1000.0], -1)):
        a, a_vec = navigation_command(p, v, np.array(goal), law, gain, omega)
        assert np.sign(a) == sign
        assert abs(a) <= 100.0 * omega + 1e-12
        assert dot2(a_vec, v) == pytest.approx(0.0, abs=1e-9)


def test_on_course_no_command():
    a, _ = navigation_command(np.zeros(2), np.array([0.0, 100.0]), np.array([0.0, 5000.0]), NavigationLaw.PURSUIT, 0.2, 0.05)
    assert a == 0.0


def test_at_goal_is_finite():
    for law in NavigationLaw:
        a, a_vec = navigation_command(np.zeros(2), np.array([50.0, 0.0]), np.zeros(2), law, 1.0, 0.05)
        assert np.isfinite(a) and np.all(np.isfinite(a_vec)) and norm2(a_vec) <= 2.5 + 1e-12


@pytest.mark.parametrize("goal, sign", [((-1000.0, 10.0), 1), ((-1000.0, -10.0), -1)])
def test_pursuit_with_the_goal_behind_turns_at_the_rate_limit_towards_it(goal, sign):
    # the heading error exceeds 90 deg: the sine form would weaken, so the law turns at the full rate
    omega = math.radians(3)
    v = np.array([100.0, 0.0])
    a, a_vec = navigation_command(np.zeros(2), v, np.array(goal), NavigationLaw.PURSUIT, 0.2, omega)
    assert a == pytest.approx(sign * 100.0 * omega, rel=1e-15)
    # the sine-form demand here would be far below the rate limit
    assert 0.2 * abs(math.sin(math.atan2(goal[1], goal[0]))) * 100.0 < 0.1 * abs(a)
