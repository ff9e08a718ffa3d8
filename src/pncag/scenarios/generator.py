"""Seeded random encounters, parametrised by the unmitigated closest approach.

Each encounter is built backwards from where the aircraft would pass if
neither manoeuvred: the horizontal miss distance (HMD), the time to closest
approach, the intruder's speed and the relative heading. Default
distributions (all independent, uniform):

============================  ==========================================
ownship speed                 60 - 250 m/s
ownship heading               -pi - pi (irrelevant by rotation invariance)
time to closest approach      60 - 120 s
intruder speed                50 - 250 m/s
relative heading              -pi - pi (intruder minus ownship heading)
HMD, set ``conflicts``        0 - R_P (every encounter needs avoidance)
HMD, set ``mixed``            0 - 4 R_P (about a quarter are conflicts)
side of the miss              left or right, equally likely
============================  ==========================================

The ownship starts at the origin heading for its goal, which lies on its
course twice as far as its position at the closest approach. Draws that
would start within 2 R_P of each other (a slow relative speed) are drawn
again. The same seed gives the same encounters.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import numpy as np
from ..core.errors import InputError
from ..model.validate import check_count, check_memory_need
from ..model.options import DEFAULT_SAFETY_RADIUS

__all__ = ["EncounterSet", "GeneratedEncounters", "check_generator_options", "generate_encounters",
           "generate_encounters_3d"]


class EncounterSet(str, Enum):
    """Which encounters to draw."""

    CONFLICTS = "conflicts"
    MIXED = "mixed"


_HMD_SPAN = {EncounterSet.CONFLICTS: 1.0, EncounterSet.MIXED: 4.0}
#: Encounters that start closer than 2 R_P are drawn again, at most this many times.
MAX_REDRAWS = 100
#: Half the longest start range the draws allow (120 s to closest approach at 250 + 250 m/s): no encounter can
#: start 2 R_P apart for a larger R_P.
_MAX_SAFETY_RADIUS = 0.5 * 120.0 * 500.0


@dataclass(frozen=True)
class GeneratedEncounters:
    """Arrays of shape (n, 2), or (n, 3) from :func:`generate_encounters_3d`, for the states and (n,) for the
    parameters (``vmd`` and the vertical speeds in 3-D only)."""

    ownship_position: np.ndarray
    ownship_velocity: np.ndarray
    goal: np.ndarray
    intruder_position: np.ndarray
    intruder_velocity: np.ndarray
    hmd: np.ndarray
    t_cpa: np.ndarray
    ownship_speed: np.ndarray
    intruder_speed: np.ndarray
    relative_heading: np.ndarray
    vmd: np.ndarray | None = None
    ownship_vertical_speed: np.ndarray | None = None
    intruder_vertical_speed: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.hmd)

    def states(self) -> tuple[np.ndarray, ...]:
        """``(ownship_position, ownship_velocity, goal, intruder_position, intruder_velocity)``."""
        return (self.ownship_position, self.ownship_velocity, self.goal, self.intruder_position, self.intruder_velocity)


def _draw(rng: np.random.Generator, n: int, hmd_max: float):
    v = rng.uniform(60.0, 250.0, n)
    psi = rng.uniform(-np.pi, np.pi, n)
    t_cpa = rng.uniform(60.0, 120.0, n)
    vT = rng.uniform(50.0, 250.0, n)
    rel = rng.uniform(-np.pi, np.pi, n)
    hmd = rng.uniform(0.0, hmd_max, n)
    side = np.where(rng.random(n) < 0.5, -1.0, 1.0)
    return v, psi, t_cpa, vT, rel, hmd, side


def check_generator_options(n, encounter_set, safety_radius, names=("n", "encounter_set", "safety_radius")):
    """``(n, encounter_set, safety_radius)`` checked as :func:`generate_encounters` needs them, with an
    InputError naming the bad one (``names``: how the caller calls them), before anything is drawn."""
    n = check_count(names[0], n)
    try:
        encounter_set = EncounterSet(encounter_set)
    except ValueError:
        valid = ", ".join(s.value for s in EncounterSet)
        raise InputError(f"{names[1]}: expected one of {valid}, found {encounter_set!r}") from None
    if not np.isfinite(safety_radius) or safety_radius <= 0:
        raise InputError(f"{names[2]}: expected a number > 0 m, found {safety_radius!r}")
    if safety_radius >= _MAX_SAFETY_RADIUS:
        raise InputError(f"{names[2]}: expected R_P below {_MAX_SAFETY_RADIUS / 1000:g} km, so that encounters "
                         f"closing within 120 s can start 2 R_P apart, found {safety_radius:g} m")
    # the arrays of the draw, and their redraws: about 30 doubles per encounter
    check_memory_need(f"{n} generated encounters", n * 30 * 8, "generate fewer encounters")
    return n, encounter_set, float(safety_radius)


def generate_encounters(
    n: int,
    rng: np.random.Generator,
    encounter_set: EncounterSet | str = EncounterSet.CONFLICTS,
    safety_radius: float = DEFAULT_SAFETY_RADIUS,
) -> GeneratedEncounters:
    """Draw ``n`` encounters (see the module docs for the distributions).

    Parameters
    ----------
    n : int
        Number of encounters, >= 1.
    rng : numpy.random.Generator
        Source of randomness, e.g. ``numpy.random.default_rng(seed)``.
    encounter_set : EncounterSet or str
    safety_radius : float
        ``R_P`` [m]; it scales the miss distances.
    """
    if not isinstance(rng, np.random.Generator):
        raise TypeError(f"rng: expected a numpy.random.Generator, found {type(rng).__name__}")
    n, encounter_set, safety_radius = check_generator_options(n, encounter_set, safety_radius)
    hmd_max = _HMD_SPAN[encounter_set] * safety_radius
    cols = list(_draw(rng, n, hmd_max))
    for _ in range(MAX_REDRAWS + 1):
        v, psi, t_cpa, vT, rel, hmd, side = cols
        own_v = np.stack([v * np.cos(psi), v * np.sin(psi)], axis=1)
        int_v = np.stack([vT * np.cos(psi + rel), vT * np.sin(psi + rel)], axis=1)
        w = own_v - int_v
        speed_rel = np.hypot(w[:, 0], w[:, 1])
        start_range = np.hypot(speed_rel * t_cpa, hmd)
        redo = start_range < 2.0 * safety_radius
        if not redo.any():
            break
        fresh = _draw(rng, int(redo.sum()), hmd_max)
        for col, new in zip(cols, fresh):
            col[redo] = new
    else:
        raise InputError(
            f"safety_radius: expected a radius at which encounters start at least 2 R_P apart (closest approach "
            f"60-120 s ahead at the generator's speeds; R_P well below {_MAX_SAFETY_RADIUS / 1000:g} km), found "
            f"{safety_radius:g} m: after {MAX_REDRAWS} redraws {int(redo.sum())} of {n} encounters still start closer"
        )
    unit_n = np.stack([-w[:, 1], w[:, 0]], axis=1) / speed_rel[:, None]
    # intruder relative position at t_cpa is side * hmd * n, perpendicular to v_rel
    r0 = (side * hmd)[:, None] * unit_n + w * t_cpa[:, None]
    return GeneratedEncounters(
        ownship_position=np.zeros((n, 2)),
        ownship_velocity=own_v,
        goal=2.0 * t_cpa[:, None] * own_v,
        intruder_position=r0,
        intruder_velocity=int_v,
        hmd=hmd,
        t_cpa=t_cpa,
        ownship_speed=v,
        intruder_speed=vT,
        relative_heading=rel,
    )


#: Largest vertical speed of the 3-D draws [m/s]: 2,000 fpm, a brisk climb or descent of a transport.
MAX_VERTICAL_SPEED = 10.16


def generate_encounters_3d(
    n: int,
    rng: np.random.Generator,
    encounter_set: EncounterSet | str = EncounterSet.CONFLICTS,
    safety_radius: float = DEFAULT_SAFETY_RADIUS,
    half_height: float | None = None,
) -> GeneratedEncounters:
    """Seeded random encounters in 3-D (z up): the planar draws of :func:`generate_encounters`, then, for
    each, a vertical miss distance at the horizontal closest approach and a climb or descent rate of each
    aircraft.

    ============================  ==========================================
    vertical miss distance (VMD)  set ``conflicts``: -H_P - H_P (a sphere: within ``sqrt(R_P^2 - HMD^2)``);
                                  ``mixed``: -4 H_P - 4 H_P
    vertical speeds               -10.16 - 10.16 m/s (2,000 fpm), each aircraft
    ============================  ==========================================

    ``half_height`` is ``H_P`` [m] (default ``R_P``, a sphere). The ownship starts at the origin, the intruder
    where it must be for a straight-line encounter with that HMD and VMD, and the goal lies on the ownship's
    3-D course twice as far as its position at the closest approach. In a ``conflicts`` set every encounter
    enters the protection volume (the cylinder of ``R_P`` and ``H_P``, or the sphere of ``R_P``) unless
    avoided. The planar draws come first, from the same
    ``rng``, so the horizontal geometry is the one the same seed gives in 2-D.
    """
    g = generate_encounters(n, rng, encounter_set, safety_radius)
    H = float(safety_radius if half_height is None else half_height)
    if not (np.isfinite(H) and H > 0):
        raise InputError(f"half_height: expected a number > 0 m, found {half_height!r}")
    encounter_set = EncounterSet(encounter_set)
    span = _HMD_SPAN[encounter_set] * H
    if half_height is None and encounter_set is EncounterSet.CONFLICTS:
        # a sphere: the miss at the horizontal closest approach within R_P in 3-D
        span = np.sqrt(np.maximum(safety_radius**2 - g.hmd**2, 0.0))
    vmd = rng.uniform(-1.0, 1.0, n) * span
    vz = rng.uniform(-MAX_VERTICAL_SPEED, MAX_VERTICAL_SPEED, n)
    vzT = rng.uniform(-MAX_VERTICAL_SPEED, MAX_VERTICAL_SPEED, n)
    own_v = np.column_stack([g.ownship_velocity, vz])
    int_v = np.column_stack([g.intruder_velocity, vzT])
    # the intruder is vmd above the ownship at t_cpa: z_T(0) = vmd - (vz_T - vz) t_cpa
    z0 = vmd - (vzT - vz) * g.t_cpa
    return GeneratedEncounters(
        ownship_position=np.zeros((n, 3)),
        ownship_velocity=own_v,
        goal=2.0 * g.t_cpa[:, None] * own_v,
        intruder_position=np.column_stack([g.intruder_position, z0]),
        intruder_velocity=int_v,
        hmd=g.hmd,
        t_cpa=g.t_cpa,
        ownship_speed=np.sqrt(g.ownship_speed**2 + vz**2),
        intruder_speed=np.sqrt(g.intruder_speed**2 + vzT**2),
        relative_heading=g.relative_heading,
        vmd=vmd,
        ownship_vertical_speed=vz,
        intruder_vertical_speed=vzT,
    )
