"""Hard multi-aircraft geometries, and generated encounters of one ownship with several intruders.

A :class:`Scene` is a set of aircraft that are each other's intruders: every one flies the method under
test (unless marked unequipped) against all the others, in one run of the closed loop
(:class:`~pncag.model.intruders.OtherAircraft`). The standard set (:func:`standard_geometries`):

* ``converging-3``, ``converging-4``, ``converging-8``: aircraft equally spaced on a circle, all heading
  for its centre and beyond it to the opposite point, arriving at the centre together (BlueSky's
  "super conflict" layout);
* ``circle-20``: 20 aircraft on a larger circle, each heading for the opposite side (the antipodal
  circle of the multi-agent literature), at speeds that differ by up to 10 %, so that they do not all
  meet at once;
* ``head-on-crossing``: two aircraft head-on and a third crossing their meeting point at right angles,
  all three due there at the same time.

:func:`combine` puts several scenes in one: the aircraft of one scene are not the intruders of another,
so the standard set runs as one batch. :func:`k_intruder_encounters` draws one ownship against ``K``
non-cooperative intruders at constant velocity, each aimed to pass within the protection circle at a
time of its own; every encounter has its stream ``default_rng([seed, index])``.

Everything is planar, in metres and m/s, x east and y north. The scale follows the paper's: aircraft at
100 m/s and a protection radius of 1,000 m; the circles are 20 and 30 km across.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.errors import InputError
from ..model.intruders import OtherAircraft
from ..model.validate import check_count, check_seed
from ..model.options import DEFAULT_SAFETY_RADIUS

__all__ = ["GEOMETRY_NAMES", "Scene", "circle", "combine", "converging", "geometry", "head_on_crossing",
           "k_intruder_encounters", "standard_geometries", "unique_pairs"]

GEOMETRY_NAMES = ("converging-3", "converging-4", "converging-8", "circle-20", "head-on-crossing")


@dataclass(frozen=True)
class Scene:
    """Aircraft that are each other's intruders.

    Attributes
    ----------
    name : str
    position, velocity, goal : ndarray, shape (N, 2)
        Initial states and goals [m, m/s].
    others : ndarray of int, shape (N, K)
        The intruders of each aircraft (:class:`~pncag.model.intruders.OtherAircraft`); -1 pads.
    group : ndarray of str, shape (N,)
        Which geometry each aircraft belongs to (one name, or several after :func:`combine`).
    equipped : ndarray of bool, shape (N,)
        The aircraft that fly the method; the others fly straight to their goals.
    """

    name: str
    position: np.ndarray
    velocity: np.ndarray
    goal: np.ndarray
    others: np.ndarray
    group: np.ndarray
    equipped: np.ndarray

    def __len__(self) -> int:
        return len(self.position)

    @property
    def intruders(self) -> OtherAircraft:
        return OtherAircraft(self.others, self.equipped)


def _scene(name: str, position, velocity, goal, equipped=None) -> Scene:
    position = np.asarray(position, dtype=float)
    N = len(position)
    others = OtherAircraft.all_pairs(N).others
    equipped = np.ones(N, dtype=bool) if equipped is None else np.asarray(equipped, dtype=bool)
    return Scene(name, position, np.asarray(velocity, dtype=float), np.asarray(goal, dtype=float), others,
                 np.full(N, name, dtype=object), equipped)


def converging(n: int, radius: float = 10000.0, speed: float = 100.0, name: str | None = None,
               speed_spread: float = 0.0) -> Scene:
    """``n`` aircraft on a circle of ``radius`` [m], the first due east, each flying at ``speed`` to the
    opposite point; ``speed_spread`` > 0 makes aircraft ``i``'s speed ``speed (1 + spread (i / (n-1) -
    1/2))``."""
    if n < 2:
        raise InputError(f"n: expected at least 2 aircraft, found {n}")
    angle = 2.0 * math.pi * np.arange(n) / n
    u = np.stack([np.cos(angle), np.sin(angle)], axis=1)
    s = speed * (1.0 + speed_spread * (np.arange(n) / max(n - 1, 1) - 0.5))
    return _scene(name or f"converging-{n}", radius * u, -u * s[:, None], -radius * u)


def circle(n: int = 20, radius: float = 15000.0, speed: float = 100.0) -> Scene:
    """``n`` aircraft on a circle of ``radius`` [m], each heading for the opposite side, with speeds spread
    over +-5 % (see the module docs)."""
    return converging(n, radius, speed, name=f"circle-{n}", speed_spread=0.1)


def head_on_crossing(distance: float = 10000.0, speed: float = 100.0) -> Scene:
    """Aircraft 0 from the south and 1 from the north head-on, and 2 from the east crossing, all ``distance``
    [m] from the meeting point at ``speed``, and each flying as far beyond it."""
    d = distance
    pos = [(0.0, -d), (0.0, d), (d, 0.0)]
    vel = [(0.0, speed), (0.0, -speed), (-speed, 0.0)]
    goal = [(0.0, d), (0.0, -d), (-d, 0.0)]
    return _scene("head-on-crossing", pos, vel, goal)


def geometry(name: str, scale: float = 1.0, speed: float = 100.0) -> Scene:
    """The standard geometry ``name`` (:data:`GEOMETRY_NAMES`) with its distances times ``scale`` and its
    aircraft at ``speed`` [m/s] (the circle's spread about it)."""
    if name not in GEOMETRY_NAMES:
        raise InputError(f"geometry: expected one of {', '.join(GEOMETRY_NAMES)}, found {name!r}")
    if name == "head-on-crossing":
        return head_on_crossing(10000.0 * scale, speed)
    if name == "circle-20":
        return circle(20, 15000.0 * scale, speed)
    return converging(int(name.split("-")[1]), 10000.0 * scale, speed)


def standard_geometries() -> list[Scene]:
    """The five geometries of :data:`GEOMETRY_NAMES`, in that order."""
    return [converging(3), converging(4), converging(8), circle(20), head_on_crossing()]


def combine(scenes: list[Scene], name: str = "geometries") -> Scene:
    """One scene of several, their aircraft kept apart: each one's intruders are those of its own scene, and
    the scenes are far enough apart in index only (positions are unchanged: they never see each other)."""
    if not scenes:
        raise InputError("scenes: expected at least one, found none")
    K = max(s.others.shape[1] for s in scenes)
    blocks, offset = [], 0
    for s in scenes:
        o = np.full((len(s), K), -1, dtype=np.int64)
        o[:, :s.others.shape[1]] = np.where(s.others >= 0, s.others + offset, -1)
        blocks.append(o)
        offset += len(s)
    cat = lambda attr: np.concatenate([getattr(s, attr) for s in scenes])  # noqa: E731
    return Scene(name, cat("position"), cat("velocity"), cat("goal"), np.concatenate(blocks), cat("group"),
                 cat("equipped"))


def unique_pairs(others: np.ndarray) -> np.ndarray:
    """The mask (N, K) of each pair's first appearance in ``others``: aircraft ``i`` against ``j > i`` (a pair
    of a scene appears twice, once from each side)."""
    return others > np.arange(len(others))[:, None]


def k_intruder_encounters(n: int, K: int, seed: int, safety_radius: float = DEFAULT_SAFETY_RADIUS, speed: float = 100.0,
                          course: float = 20000.0):
    """``n`` encounters of one ownship against ``K`` intruders (see the module docs).

    The ownship starts at the origin flying north at ``speed`` to ``(0, course)``. Intruder ``k`` meets it
    at a time ``t_k`` uniform in [40, 120] s (the ownship then at ``(0, speed t_k)``), from a direction
    uniform on the circle, at a speed uniform in [0.5, 1.5] ``speed``, and with a straight-line miss
    distance uniform in [0, ``safety_radius``): every intruder is a conflict of its own.

    Returns
    -------
    ownship_position, ownship_velocity, goal : ndarray, shape (n, 2)
    intruder_position, intruder_velocity : ndarray, shape (n, K, 2)
    """
    n = check_count("n", n)
    K = check_count("K", K)
    seed = check_seed("seed", seed)
    p = np.zeros((n, 2))
    v = np.tile([0.0, speed], (n, 1))
    goal = np.tile([0.0, course], (n, 1))
    pT = np.empty((n, K, 2))
    vT = np.empty((n, K, 2))
    for i in range(n):
        rng = np.random.default_rng([seed, i])
        t = rng.uniform(40.0, 120.0, K)
        heading = rng.uniform(0.0, 2.0 * math.pi, K)
        s = rng.uniform(0.5, 1.5, K) * speed
        miss = rng.uniform(0.0, safety_radius, K)
        u = np.stack([np.cos(heading), np.sin(heading)], axis=1)
        vel = u * s[:, None]
        meet = np.stack([np.zeros(K), speed * t], axis=1)
        w = v[i] - vel  # relative velocity; offset the meeting point normal to it by the miss distance
        normal = np.stack([-w[:, 1], w[:, 0]], axis=1) / np.linalg.norm(w, axis=1)[:, None]
        pT[i] = meet + miss[:, None] * normal - vel * t[:, None]
        vT[i] = vel
    return p, v, goal, pT, vT
