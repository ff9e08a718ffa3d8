"""The vertical-only resolution under an aircraft's vertical limits, with and without (R8).

Flies the generated 3-D conflicts (``generate_encounters_3d``, R_P = 1000 m, H_P = 137.16 m) in the vertical
plane alone (``avoidance_plane = "vertical"``) under a transport's vertical limits (7.62 m/s, 0.25 g;
``AircraftLimits.transport``) or a small UAV's (5 m/s, 2.5 m/s^2), and prints one row per method: the losses
of the cylinder, the NMACs, the mean effort (and the part of it flown in avoidance, the rest being the
navigation law's return to the goal), the share that arrive, and the mean delay against the same encounters
flown without avoidance (docs/theory-robust.md, "(R8) A vertical sense the aircraft can fly")::

    python examples/vertical_limits.py --n 2000 --seed 2027 --limits transport
    python examples/vertical_limits.py --n 50 --seed 2027 --figure docs/figures/vertical_limits_r8.png

``--figure`` also draws the first encounter that starts within the limit and that the method enters without
(R8) but not with it.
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
SIMULATION = SimulationConfig(dt=0.1, t_max=600.0)
LIMITS = {"transport": AircraftLimits.transport, "small-uav": AircraftLimits.small_uav}
#: (row name, registry entry, options changed after the entry's own)
METHODS = (("none", "none", {}), ("pncag", "pncag", {}),
           ("pncag-robust without (R8)", "pncag-robust", {"reachable_sense": False}),
           ("pncag-robust", "pncag-robust", {}))


def run(n: int, seed: int, limits: str, figure=None) -> list[dict]:
    """One row per method of :data:`METHODS` on ``n`` conflicts of ``seed`` under ``limits``; with ``figure``
    (a path), :func:`draw` there."""
    e = generate_encounters_3d(n, np.random.default_rng(seed), "conflicts", 1000.0, HALF_HEIGHT)
    aircraft = LIMITS[limits]()
    guidance = GuidanceConfig(half_height=HALF_HEIGHT, avoidance_plane="vertical")
    beyond = np.abs(e.ownship_velocity[:, 2]) > aircraft.vertical_speed_limit
    rows, base, runs = [], None, {}
    for name, entry, changes in METHODS:
        spec = REGISTRY[entry]
        policy = spec.make(dataclasses.replace(spec.options(guidance), **changes))
        r = simulate(policy, e.ownship_position, e.ownship_velocity, e.goal,
                     ConstantVelocityIntruders(e.intruder_position, e.intruder_velocity), guidance, limits=aircraft,
                     simulation=SIMULATION, record=True)
        tr = r.trajectories
        in_avoidance = np.nansum(np.where(tr.mode == 1, np.abs(tr.accel), 0.0), axis=1) * SIMULATION.dt
        base = r if base is None else base
        runs[name] = r
        rows.append({"method": name, "encounters": n, "los": int(r.cylinder_los.sum()),
                     "los_start_beyond_limit": int(r.cylinder_los[beyond].sum()),
                     "nmac": int(r.cylinder_nmac.sum()), "effort_mps": float(np.mean(r.accel_integral)),
                     "effort_in_avoidance_mps": float(np.mean(in_avoidance)),
                     "arrived": float(np.mean(r.arrived)),
                     "delay_s": float(np.nanmean(r.arrival_time - base.arrival_time))})
    if figure is not None:
        without, robust = runs["pncag-robust without (R8)"], runs["pncag-robust"]
        shown = np.flatnonzero(without.cylinder_los & ~robust.cylinder_los & ~beyond)
        if shown.size == 0:
            raise SystemExit(f"--figure: expected an encounter within the limit that (R8) keeps clear, found none "
                             f"in {n}; take a larger --n")
        draw(without, robust, int(shown[0]), aircraft.vertical_speed_limit, figure)
    return rows


def draw(without, robust, i: int, limit: float, path) -> None:
    """Encounter ``i`` flown without and with (R8): the ownship's vertical speed against time, with the limit,
    and the intruder's altitude above the ownship against their horizontal distance, with the cylinder."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    for r, label, style in ((without, "without (R8)", "C3--"), (robust, "pncag-robust (R8)", "C0-")):
        s = r.trajectories.series(i)
        d = s["p_T"] - s["p"]
        ax1.plot(s["t"], s["v"][:, 2], style, label=label)
        ax2.plot(np.hypot(d[:, 0], d[:, 1]), d[:, 2], style, label=label)
    for sign in (1.0, -1.0):
        ax1.axhline(sign * limit, color="0.4", lw=0.8, ls=":")
    ax1.set(xlabel="t [s]", ylabel="ownship vertical speed [m/s]", title=f"encounter {i}: the limit ±{limit:g} m/s")
    ax2.add_patch(plt.Rectangle((0.0, -HALF_HEIGHT), 1000.0, 2 * HALF_HEIGHT, color="0.85", zorder=0,
                                label="the cylinder"))
    ax2.set(xlabel="horizontal distance [m]", ylabel="intruder above the ownship [m]", xlim=(0.0, 6000.0),
            ylim=(-600.0, 600.0), title="the pass")
    ax1.legend()
    ax2.legend()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=2000, help="generated conflicts (default 2000)")
    ap.add_argument("--seed", type=int, default=2027, help="seed of the generator (default 2027)")
    ap.add_argument("--limits", choices=sorted(LIMITS), default="transport", help="the aircraft's vertical limits")
    ap.add_argument("--figure", metavar="FILE.png", help="also draw one encounter that (R8) keeps clear")
    a = ap.parse_args(argv)
    if a.n < 1:
        ap.error(f"--n: expected an integer >= 1, found {a.n}")
    rows = run(a.n, a.seed, a.limits, a.figure)
    print(f"| method ({a.limits}, seed {a.seed}) | cylinder entered | of them starting past the limit | NMAC | "
          "effort [m/s] | in avoidance [m/s] | arrived | delay [s] |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows[1:]:
        print(f"| {r['method']} | {r['los']} of {r['encounters']} | {r['los_start_beyond_limit']} | {r['nmac']} | "
              f"{r['effort_mps']:.1f} | {r['effort_in_avoidance_mps']:.1f} | {r['arrived']:.1%} | "
              f"{r['delay_s']:.1f} |")


if __name__ == "__main__":
    main()
