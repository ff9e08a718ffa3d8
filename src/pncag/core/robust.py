"""The terms of the robust PNCAG (``pncag-robust``, docs/theory-robust.md), pure and batched like the law's.

Three terms change the paper's command (1) or its side, and each vanishes where the paper's assumptions hold;
a fourth moves the volume the law steers around:

* **(R1) A bounded time constant.** Under (1) the heading error ``xi = theta - psi_rel`` obeys
  ``xi_dot = (1 - N) |v_rel| sin(xi) / L`` (:func:`pncag.core.guidance.xi_dot`), ``L`` the tangent length:
  its time constant ``L / ((N - 1) |v_rel|)`` is the time to the tangent point over ``N - 1``, 30 s for
  N = 3 at a minute to go. The relative velocity then reaches the tangent only as the path grazes the
  volume, and DO-365's modified tau (35 s) counts the whole approach as a loss of well clear. (R1) flies

  .. math:: N_e = \\max\\left(N,\\; 1 + \\frac{L}{|v_{rel}|\\,\\tau}\\right) \\qquad (R1)

  so the time constant is ``min(L / ((N - 1) |v_rel|), tau)``. ``N_e >= N > 1`` keeps (10), so ``xi``
  still decays without changing sign and the tangent-length floor ``N_e |v_rel| dt`` still stops one step
  short of the tangent: the guarantee (the volume never entered) is kept. ``tau = inf`` is the paper's law.
* **(R2) A one-sided command.** (1) steers ``v_rel`` onto the tangent from either side: an estimate that
  shows ``v_rel`` just outside the cone turns it back toward the intruder. (R2) commands only while
  ``v_rel`` is inside the cone of the volume (:func:`pncag.core.geometry.in_obstacle_cone`). With exact
  states and an intruder at constant velocity, (1) never takes ``v_rel`` out of the cone (the floor again),
  so (R2) never acts and the law is the paper's; with a tracker's estimates it halves the effort that
  answers noise.

* **(R3) A side that follows the geometry.** The paper latches the side (in 3-D, the avoidance plane's
  normal) when an episode opens. Where the estimate that opened it was wrong (a track's first seconds),
  the latched tangent is the far one, and the law turns ``v_rel`` across the whole cone, through the
  intruder's altitude or heading, to reach it. (R3) releases the side once ``v_rel`` lies on the other
  side of the line of sight with a straight-line miss there of at least ``rho R`` (``R`` the law's
  radius): the nearer tangent is then the other one, and the episode takes it
  (:func:`released_side`, :func:`released_normal`). With exact states and an intruder at constant
  velocity, ``xi`` keeps its sign under (1) ((10)), so ``v_rel`` never reaches the other side and (R3)
  never acts: the law is the paper's. ``rho = inf`` is the paper's law at any state. Against several
  intruders the policy releases only a side that was its target's nearer one when chosen; a far side that
  the side rule took to clear the other cones is kept.

* **(R4) A margin against the graze.** The law's guarantee is a graze: with exact states the miss
  converges on the volume's surface, and any error of the state or any intruder that does not fly the
  predicted line takes the pass inside. (R4) flies the law around the volume scaled by a factor ``f``
  (``R_P`` and ``H_P`` times ``f``; the metrics judge the volume itself), BlueSky's resolution margin
  ``resofach``: the guarantee then holds on the larger volume, ``(f - 1) R_P`` outside the one judged.
  ``f = 1`` is the paper's law. The traffic engine and BlueSky already resolve every method at their
  own factor; there the larger of theirs and ``f`` is flown.

* **(R7) A far side that yields.** Against several intruders, the side rule takes the target's far tangent
  where another cone blocks the nearer one. Where the target avoids too, its own choice can rotate the
  relative velocity the other way, and the two commands cancel: the pair turns together and the relative
  velocity stays on the line of sight. (R7) gives up a far side once the target's own acceleration ``a_T``
  rotates ``v_rel`` against it faster than ``omega_y``: ``side * (v_rel x (-a_T)) / |v_rel|^2 < -omega_y``
  (:func:`yielded_side`). The nearer side it then takes is the one the target's rotation already turns
  ``v_rel`` toward. With one intruder no far side is taken, and against intruders at constant velocity
  ``a_T = 0``: in both cases (R7) never acts and the run is the paper's (or the other terms'). ``omega_y =
  inf`` is the paper's law.

* **(R8) A vertical sense the aircraft can fly.** In the vertical plane the sense is latched when an episode
  opens: the one that needs the smaller change of vertical speed (:func:`pncag.core.guidance3d.vertical_sense`).
  That change can take the ownship past its vertical-speed limit, where the limit removes the command and
  the climb or descent it needs never comes. PN on the zero-effort miss removes a deficit ``Delta`` (the
  change of vertical speed still needed, :func:`pncag.core.guidance3d.vertical_deficit`) as
  ``Delta ~ t_go^(N-1)`` with ``a_z = N Delta / t_go``; its whole change of vertical speed is then

  .. math:: \\int a_z\\,dt = \\frac{N}{N - 1}\\,\\Delta_0 \\qquad (R8)

  so a sense ``s`` ends at ``u_s = v_z + N Delta_s / (N - 1)``. (R8) takes the sense whose ``u_s`` exceeds the
  limit ``v_max`` by less, ``max(|u_s| - v_max, 0)``, and where both are within it (or both exceed it by as
  much) the smaller change, the sense as it is without (R8) (:func:`reachable_sense`). With no vertical
  limit both are within it and the sense is the one without (R8): the run is unchanged.

The method's margin on the encounter model is the protection volume inflated by what the law cannot know
(:func:`pncag.experiments.campaign.config.robust_margin`, the margin of ``pncag-margin``), on which (R4)
acts as on the volume.
"""

from __future__ import annotations

import math

import numpy as np

from .geometry import cross2, in_obstacle_cone, norm, tangent_length
from .guidance import PNCommand, pncag_command
from .guidance3d import PNCommand3D, cross3, dot3, in_obstacle_cone3, norm3, pncag_command3, vertical_deficit

__all__ = ["DEFAULT_GRAZE_TOLERANCE", "DEFAULT_LOOK_AHEAD", "DEFAULT_RESOLUTION_MARGIN", "DEFAULT_SIDE_RELEASE",
           "DEFAULT_TIME_CONSTANT", "DEFAULT_YIELD_RATE", "effective_nav_constant", "reachable_sense",
           "released_normal", "released_side", "robust_command", "robust_command3", "yielded_side"]

#: the look-ahead [s] of ``pncag-robust``: an episode opens only for a closest approach at most this far
#: ahead, and closes once it is further (docs/theory-robust.md, "The look-ahead")
DEFAULT_LOOK_AHEAD = 120.0
#: tau of (R1) [s] flown by ``pncag-robust``: chosen on cor_v1 encounters of seeds below 1000
#: (docs/theory-robust.md, "Choosing tau")
DEFAULT_TIME_CONSTANT = 3.0
#: rho of (R3) flown by ``pncag-robust``: chosen on cor_v1 encounters of seed 5 (docs/theory-robust.md,
#: "(R3) A side that follows the geometry")
DEFAULT_SIDE_RELEASE = 0.1
#: f of (R4) flown by ``pncag-robust``: BlueSky's resolution margin, chosen on cor_v1 encounters of seed 5 and
#: the three-intruder sets of seeds 3 and 4 (docs/theory-robust.md, "(R4) A margin against the graze")
DEFAULT_RESOLUTION_MARGIN = 1.05
#: epsilon of (R5)'s graze flown by ``pncag-robust``: chosen on the three-intruder sets of seeds 3 to 6
#: (docs/theory-robust.md, "(R5) A choice that sees the graze and the turn")
DEFAULT_GRAZE_TOLERANCE = 0.01
#: omega_y of (R7) [rad/s] flown by ``pncag-robust``: chosen on the standard geometries
#: (docs/theory-robust.md, "(R7) A far side that yields")
DEFAULT_YIELD_RATE = 0.003


def effective_nav_constant(N, tangent_length, speed, time_constant) -> np.ndarray:
    """(R1): ``max(N, 1 + L / (|v_rel| tau))``, the navigation constant whose heading-error time constant
    is at most ``tau`` [s]. ``tau = inf`` (or ``|v_rel| = 0``) gives ``N``."""
    N = np.asarray(N, dtype=float)
    L = np.asarray(tangent_length, dtype=float)
    w = np.asarray(speed, dtype=float)
    tau = np.asarray(time_constant, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):  # w = 0 or tau = inf: N
        bound = 1.0 + L / (w * tau)
    return np.where(np.isfinite(bound), np.maximum(N, bound), N)


def _robust_gain(N, r, v_rel, radius, time_constant):
    """N of (1), or (R1)'s ``N_e`` for a finite ``time_constant``, from the range and speed of ``r``, ``v_rel``
    (2-D, or 3-D in the sphere's frame) around the circle or sphere of ``radius``."""
    if not math.isfinite(time_constant):
        return N
    return effective_nav_constant(N, tangent_length(norm(r), radius), norm(v_rel), time_constant)


def _zero_outside(cmd, inside, fields):
    """(R2): ``cmd`` with its ``fields`` set to 0 where ``v_rel`` is outside the cone (``~inside``)."""
    return cmd._replace(**{f: np.where(inside.reshape(inside.shape + (1,) * (np.ndim(getattr(cmd, f)) - inside.ndim)),
                                       getattr(cmd, f), 0.0) for f in fields})


def robust_command(r, v_rel, R_P, N, side, dt: float = 0.0, accel_limit=None, time_constant: float = math.inf,
                   one_sided: bool = False) -> PNCommand:
    """The planar command (1) (:func:`pncag.core.guidance.pncag_command`, same arguments) with (R1) at
    ``time_constant`` [s] and, with ``one_sided``, (R2). ``inf`` and False give :func:`pncag_command` itself."""
    r = np.asarray(r, dtype=float)
    v_rel = np.asarray(v_rel, dtype=float)
    cmd = pncag_command(r, v_rel, R_P, _robust_gain(N, r, v_rel, R_P, time_constant), side, dt, accel_limit)
    if not one_sided:
        return cmd
    return _zero_outside(cmd, in_obstacle_cone(r, v_rel, R_P), ("accel", "accel_vec", "theta_dot"))


def robust_command3(r, v_rel, radius, N, normal=None, dt: float = 0.0, accel_limit=None,
                    time_constant: float = math.inf, one_sided: bool = False) -> PNCommand3D:
    """The 3-D command (:func:`pncag.core.guidance3d.pncag_command3`, same arguments, in the sphere's frame)
    with (R1) and (R2) as for :func:`robust_command`."""
    r = np.asarray(r, dtype=float)
    v_rel = np.asarray(v_rel, dtype=float)
    cmd = pncag_command3(r, v_rel, radius, _robust_gain(N, r, v_rel, radius, time_constant), normal, dt, accel_limit)
    if not one_sided:
        return cmd
    return _zero_outside(cmd, in_obstacle_cone3(r, v_rel, radius), ("accel_vec", "theta_dot", "omega"))


def released_side(r, v_rel, side, release) -> np.ndarray:
    """(R3) in the plane: the episode's ``side`` (+1 or -1, of :func:`pncag.core.guidance.pncag_command`),
    or the other one where ``v_rel`` lies on the other side of the line of sight ``r`` (``side *
    cross2(r, v_rel) < 0``) with a straight-line miss ``|cross2(r, v_rel)| / |v_rel|`` above ``release``
    [m] (``rho R``; ``inf`` never releases)."""
    r = np.asarray(r, dtype=float)
    v_rel = np.asarray(v_rel, dtype=float)
    side = np.asarray(side, dtype=float)
    c = cross2(r, v_rel)
    other = (side * c < 0.0) & (np.abs(c) > np.asarray(release, dtype=float) * norm(v_rel))
    return np.where(other, -side, side)


def released_normal(r, v_rel, normal, release) -> np.ndarray:
    """(R3) in 3-D, in the sphere's frame: the episode's plane normal ``normal`` (shape (..., 3)), or the
    unit ``r x v_rel`` where that lies on the other side (``(r x v_rel) . normal < 0``) with a straight-line
    miss ``|r x v_rel| / |v_rel|`` above ``release`` [m]. :func:`pncag.core.guidance3d.avoidance_normal`
    then keeps the plane on the returned normal's side."""
    r = np.asarray(r, dtype=float)
    v_rel = np.asarray(v_rel, dtype=float)
    normal = np.asarray(normal, dtype=float)
    c = cross3(r, v_rel)
    size = norm3(c)
    other = (dot3(c, normal) < 0.0) & (size > np.asarray(release, dtype=float) * norm3(v_rel))
    return np.where(other[..., None], c / np.where(size > 0.0, size, 1.0)[..., None], normal)


def yielded_side(v_rel, target_accel, side, chose_nearer, rate):
    """(R7) in the plane: ``(side, chose_nearer)`` after the yield. Where the episode flies its target's far
    side (``~chose_nearer``) and the target's acceleration ``target_accel`` rotates ``v_rel`` against ``side``
    faster than ``rate`` [rad/s] (``side * cross2(v_rel, -a_T) / |v_rel|^2 < -rate``), the other side, now
    counted as the nearer; elsewhere unchanged. ``rate = inf`` never yields; a NaN acceleration (no previous
    velocity) does not either."""
    v_rel = np.asarray(v_rel, dtype=float)
    a_T = np.asarray(target_accel, dtype=float)
    side = np.asarray(side, dtype=float)
    chose_nearer = np.asarray(chose_nearer, dtype=bool)
    w2 = np.sum(v_rel * v_rel, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        turn = np.where(w2 > 0.0, cross2(v_rel, -a_T) / np.where(w2 > 0.0, w2, 1.0), 0.0)
        yields = ~chose_nearer & (side * turn < -np.asarray(rate, dtype=float))
    return np.where(yields, -side, side), chose_nearer | yields


def reachable_sense(r, v_rel, radius, half_height, v_z, v_z_limit, N, t_floor=0.0) -> np.ndarray:
    """(R8): the sense of a vertical resolution (+1 above the intruder, -1 below) that the ownship's
    vertical-speed limit lets it fly. Each sense ``s`` needs the change ``Delta_s`` of vertical speed
    (:func:`~pncag.core.guidance3d.vertical_deficit`), which PN at ``N > 1`` makes as ``N / (N - 1)`` times
    ``Delta_s`` in all (module docs), ending at ``u_s = v_z + N Delta_s / (N - 1)``. The sense whose excess
    ``max(|u_s| - v_z_limit, 0)`` is the smaller; where the two excesses are equal (both 0: both within the
    limit), the one that needs the smaller change, a tie to the climb, as
    :func:`~pncag.core.guidance3d.vertical_sense` chooses. ``v_z_limit = inf`` is that function's choice.
    ``N <= 1`` takes the factor 1 (the change itself)."""
    v_z = np.asarray(v_z, dtype=float)
    limit = np.asarray(v_z_limit, dtype=float)
    N = np.asarray(N, dtype=float)
    factor = np.where(N > 1.0, N / np.where(N > 1.0, N - 1.0, 1.0), 1.0)
    up, _ = vertical_deficit(r, v_rel, radius, half_height, 1.0, t_floor)
    down, _ = vertical_deficit(r, v_rel, radius, half_height, -1.0, t_floor)
    with np.errstate(invalid="ignore"):
        over_up = np.maximum(np.abs(v_z + factor * up) - limit, 0.0)
        over_down = np.maximum(np.abs(v_z + factor * down) - limit, 0.0)
    smaller = np.where(np.abs(down) < np.abs(up), -1.0, 1.0)
    return np.where(over_down < over_up, -1.0, np.where(over_up < over_down, 1.0, smaller))
