"""The loop's held command (``SimulationConfig.command_hold``) by hand, its refusal by the compiled engines, and
the speed band on every row of a batch."""

from __future__ import annotations

import numpy as np
import pytest

from pncag.core.errors import InputError
from pncag.model import GuidanceConfig, SimulationConfig
from pncag.policies.base import AircraftLimits, CommandKind, Decision, Policy
from pncag.policies.registry import resolve
from pncag.sim.batch import simulate_batch
from pncag.sim.loop import simulate


class ConstantVelocity(Policy):
    """Always resolving, commanding (90, 30) m/s: the tracker's ``a = (v_cmd - v) / tau``."""

    name = "constant-velocity"
    commands = CommandKind.VELOCITY

    def decide(self, t, p, v, p_T, v_T, active):
        return Decision(resolving=np.ones(len(p), dtype=bool), velocity=np.tile([90.0, 30.0], (len(p), 1)))


def _one_step(hold: bool) -> np.ndarray:
    res = simulate(ConstantVelocity(), [[0.0, 0.0]], [[100.0, 0.0]], [[50000.0, 0.0]],
                   ([[0.0, 90000.0]], [[0.0, 10.0]]), limits=AircraftLimits(accel_limit=np.inf),
                   simulation=SimulationConfig(dt=1.0, t_max=10.0, command_hold=hold), record=True)
    return res.trajectories.state[0, 1, 2:4]


def test_the_held_tracker_command_and_the_stage_by_stage_one_by_hand():
    """One step of 1 s, tau = 2 s, from v0 = (100, 0) towards (90, 30): held, ``v1 = v0 + h (v_cmd - v0) /
    tau`` exactly; stage by stage, RK4 of ``dv/dt = (v_cmd - v) / tau``, ``v0 + (v_cmd - v0) (x - x^2/2 +
    x^3/6 - x^4/24)`` with ``x = h / tau``."""
    dv = np.array([-10.0, 30.0])
    x = 0.5
    assert _one_step(True) == pytest.approx(np.array([100.0, 0.0]) + x * dv, abs=1e-12)
    assert _one_step(False) == pytest.approx(np.array([100.0, 0.0]) + (x - x**2 / 2 + x**3 / 6 - x**4 / 24) * dv,
                                             abs=1e-12)


def test_the_compiled_engines_refuse_the_hold():
    with pytest.raises(InputError, match="simulation.command_hold: expected False on the compiled engines"):
        simulate_batch(np.zeros((1, 2)), [[100.0, 0.0]], [[20000.0, 0.0]], [[10000.0, 0.0]], [[-100.0, 0.0]],
                       simulation=SimulationConfig(command_hold=True))
    with pytest.raises(InputError, match="command_hold: expected True or False, found 'yes'"):
        SimulationConfig(command_hold="yes")


def test_the_speed_band_holds_for_a_row_that_navigates_whatever_the_others_do():
    """A turn held over a step has an along-track part at the later stages (it speeds the aircraft up by
    ``sqrt(1 + (a h / v)^2)``). With a band topped at the initial speed, the row that only navigates keeps
    within it, and flies the same alone as beside a row that resolves."""
    limits = AircraftLimits(max_speed_ratio=1.0)
    p = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
    v = [[100.0, 0.0, 0.0], [100.0, 0.0, 0.0]]
    goal = [[4000.0, 0.0, 3000.0], [20000.0, 0.0, 0.0]]
    # row 0: no conflict (the intruder far off); row 1: a head-on conflict that VO resolves
    pT, vT = [[0.0, 80000.0, 0.0], [8000.0, 0.0, 0.0]], [[0.0, 10.0, 0.0], [-100.0, 0.0, 0.0]]
    g = GuidanceConfig(half_height=150.0)
    run = dict(limits=limits, simulation=SimulationConfig(dt=1.0, t_max=60.0, command_hold=True), record=True)
    both = simulate(resolve("vo").policy(g), p, v, goal, (pT, vT), g, **run)
    alone = simulate(resolve("vo").policy(g), p[:1], v[:1], goal[:1], (pT[:1], vT[:1]), g, **run)
    assert both.avoidance_time[1] > 0.0 and both.avoidance_time[0] == 0.0
    a, b = alone.trajectories.state[0], both.trajectories.state[0]
    n = min(len(a), len(b))
    assert np.nanmax(np.abs(a[:n] - b[:n])) < 1e-9
    speed = np.linalg.norm(a[:n, 3:6], axis=1)
    # within a step, the first stage's turn (at right angles) still adds (a h)^2 / 2 v: 5.2^2 / 200 m/s
    assert np.nanmax(speed) <= 100.0 + 0.14
    assert np.nanmax(speed) > 99.0  # it flew at the top of its band
