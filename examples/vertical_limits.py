"""The vertical-only resolution under an aircraft's vertical limits, with and without (R8).

Flies the generated 3-D conflicts (``generate_encounters_3d``, R_P = 1000 m, H_P = 137.16 m) in the vertical
plane alone (``avoidance_plane = "vertical"``) under a transport's vertical limits (7.62 m/s, 0.25 g;
``AircraftLimits.transport``) or a small UAV's (5 m/s, 2.5 m/s^2), and prints one row per method: the losses
of the cylinder, the NMACs, the mean effort (and the part of it flown in avoidance, the rest being the
navigation law's return to the goal), the share that arrive, and the mean delay against the same encounters
flown without avoidance (docs/theory-robust.md, "(R8) A vertical sense the aircraft can fly")::

    python examples/vertical_limits.py --n 2000 --seed 2027 --limits transport
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np

from pncag.model.intruders import ConstantVelocityIntruders
from pncag.model.options import GuidanceConfig, SimulationConfig
from pncag.policies.base import AircraftLimits
from pncag.policies.registry import REGISTRY
from pncag.scenarios.generator import generate_encounters_3d
from pncag.sim.loop import simulate

HALF_HEIGHT = 137.16
LIMITS = {"transport": AircraftLimits.transport, "small-uav": AircraftLimits.small_uav}
#: (row name, registry entry, options changed after the entry's own)
METHODS = (("none", "none", {}), ("pncag", "pncag", {}),
           ("pncag-robust without (R8)", "pncag-robust", {"reachable_sense": False}),
           ("pncag-robust", "pncag-robust", {}))


def run(n: int, seed: int, limits: str) -> list[dict]:
    """One row per method of :data:`METHODS` on ``n`` conflicts of ``seed`` under ``limits``."""
    e = generate_encounters_3d(n, np.random.default_rng(seed), "conflicts", 1000.0, HALF_HEIGHT)
    aircraft = LIMITS[limits]()
    guidance = GuidanceConfig(half_height=HALF_HEIGHT, avoidance_plane="vertical")
    beyond = np.abs(e.ownship_velocity[:, 2]) > aircraft.vertical_speed_limit
    rows, base = [], None
    for name, entry, changes in METHODS:
        spec = REGISTRY[entry]
        policy = spec.make(dataclasses.replace(spec.options(guidance), **changes))
        r = simulate(policy, e.ownship_position, e.ownship_velocity, e.goal,
                     ConstantVelocityIntruders(e.intruder_position, e.intruder_velocity), guidance, limits=aircraft,
                     simulation=SimulationConfig(dt=0.1, t_max=600.0), record=True)
        tr = r.trajectories
        in_avoidance = np.nansum(np.where(tr.mode == 1, np.abs(tr.accel), 0.0), axis=1) * 0.1
        base = r if base is None else base
        rows.append({"method": name, "encounters": n, "los": int(r.cylinder_los.sum()),
                     "los_start_beyond_limit": int(r.cylinder_los[beyond].sum()),
                     "nmac": int(r.cylinder_nmac.sum()), "effort_mps": float(np.mean(r.accel_integral)),
                     "effort_in_avoidance_mps": float(np.mean(in_avoidance)),
                     "arrived": float(np.mean(r.arrived)),
                     "delay_s": float(np.nanmean(r.arrival_time - base.arrival_time))})
    return rows


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=2000, help="generated conflicts (default 2000)")
    ap.add_argument("--seed", type=int, default=2027, help="seed of the generator (default 2027)")
    ap.add_argument("--limits", choices=sorted(LIMITS), default="transport", help="the aircraft's vertical limits")
    a = ap.parse_args(argv)
    if a.n < 1:
        ap.error(f"--n: expected an integer >= 1, found {a.n}")
    rows = run(a.n, a.seed, a.limits)
    print(f"| method ({a.limits}, seed {a.seed}) | cylinder entered | of them starting past the limit | NMAC | "
          "effort [m/s] | in avoidance [m/s] | arrived | delay [s] |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows[1:]:
        print(f"| {r['method']} | {r['los']} of {r['encounters']} | {r['los_start_beyond_limit']} | {r['nmac']} | "
              f"{r['effort_mps']:.1f} | {r['effort_in_avoidance_mps']:.1f} | {r['arrived']:.1%} | "
              f"{r['delay_s']:.1f} |")


if __name__ == "__main__":
    main()
