"""ORCA through the RVO2 library: its velocity satisfies the ORCA constraint the library reports."""

import numpy as np

from pncag.policies import ORCA, AircraftLimits, PolicyContext
from pncag.model import NavigationConfig


def _context(goal, speed, R=1000.0):
    M = len(goal)
    return PolicyContext(goal=goal, safety_radius=np.full(M, R), nominal_speed=speed, limits=AircraftLimits(),
                         navigation=NavigationConfig(), dt=0.1)


def test_orca_velocity_lies_on_the_permitted_side_of_its_half_plane():
    rng = np.random.default_rng(1)
    M = 60
    speed = rng.uniform(60, 200, M)
    heading = rng.uniform(-np.pi, np.pi, M)
    v = speed[:, None] * np.stack([np.cos(heading), np.sin(heading)], axis=1)
    p = np.zeros((M, 2))
    goal = v * 200.0
    t_c = rng.uniform(40, 100, M)
    miss = rng.uniform(-600, 600, M)
    hT = heading + rng.uniform(0.5, np.pi, M)
    v_T = rng.uniform(60, 200, M)[:, None] * np.stack([np.cos(hT), np.sin(hT)], axis=1)
    w = v - v_T
    n = np.stack([-w[:, 1], w[:, 0]], axis=1) / np.hypot(w[:, 0], w[:, 1])[:, None]
    p_T = w * t_c[:, None] + miss[:, None] * n
    orca = ORCA()
    orca.reset(_context(goal, speed))
    d = orca.decide(0.0, p, v, p_T, v_T, np.ones(M, dtype=bool))
    assert d.resolving.mean() > 0.5
    checked = 0
    for i in range(M):
        sim = orca._sims[i]
        for k in range(sim.get_agent_num_orca_lines(0)):
            # pyrvo returns a line as (direction, point)
            direction, point = (np.array(x, dtype=float) for x in sim.get_agent_orca_line(0, k))
            assert abs(np.hypot(*direction) - 1.0) < 1e-5
            rel = d.velocity[i] - point
            # RVO2: the permitted half plane lies to the left of the directed line (float32 tolerance)
            assert direction[0] * rel[1] - direction[1] * rel[0] >= -1e-3 * speed[i]
            checked += 1
        assert np.hypot(*d.velocity[i]) <= 1.3 * speed[i] * (1 + 1e-5)
    assert checked > 20


def test_orca_keeps_the_preferred_velocity_without_conflict():
    M = 3
    speed = np.full(M, 100.0)
    v = np.tile([100.0, 0.0], (M, 1))
    goal = np.tile([20_000.0, 0.0], (M, 1))
    p_T = np.array([[0.0, 30_000.0], [-20_000.0, 5_000.0], [10_000.0, -9_000.0]])
    v_T = np.array([[0.0, 100.0], [-100.0, 0.0], [0.0, -50.0]])
    orca = ORCA()
    orca.reset(_context(goal, speed))
    d = orca.decide(0.0, np.zeros((M, 2)), v, p_T, v_T, np.ones(M, dtype=bool))
    assert not d.resolving.any()
    np.testing.assert_allclose(d.velocity, v, atol=1e-3)
