"""Compiled kernels of the traffic engine (:mod:`pncag.sim.traffic`): the spatial grid, the neighbour lists,
each aircraft's decision (PNCAG against several intruders, or MVP) and its acceleration. MVP's pair change
is :mod:`pncag.sim.kernels_baselines`'s, shared with the engine on sampled trajectories.

Every function mirrors a NumPy source, named in its docstring, and is tested against it unit by unit
(``tests/sim/test_traffic.py``); the planar and 3-D helpers of the other engines are reused
(:mod:`pncag.sim.kernels3d`). The per-aircraft loops run in parallel (``prange``), and each writes only
its own aircraft's entries, so the results do not depend on the number of threads.

The resolution is in the horizontal plane for PNCAG (the 3-D policy's ``plane="horizontal"``: a conflict
of the protection cylinder starts it, the planar law flies the horizontal components), and in 3-D for MVP
(:func:`pncag.policies.mvp.mvp_velocity_change_3d`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .kernels import TIE_TOLERANCE
from .kernels3d import (_norm, cylinder_conflict, cylinder_conflict_within, gate, navigation3, next_mode, pncag2,
                        released_side, segment_min)
from .kernels_baselines import clip_speed3, mvp_change

METHOD_OFF, METHOD_PNCAG, METHOD_MVP = 0, 1, 2
#: A method decided in Python at each detection (DAIDALUS), flown as a velocity command as MVP's is
METHOD_VELOCITY = 3
#: Neighbours kept per aircraft (the nearest, within the sensor range)
MAX_NEIGHBOURS = 32
#: Pairs an MVP aircraft remembers resolving
MAX_PARTNERS = 16


@njit(cache=True, inline="always")
def _cell_hash(ix, iy, mask):
    """A bucket of the hash table for the grid cell ``(ix, iy)``."""
    return ((ix * 73856093) ^ (iy * 19349663)) & mask


@njit(cache=True)
def build_grid(px, py, alive, cell, mask):
    """Bucket every live aircraft by its grid cell (a counting sort into a hash table of ``mask + 1``
    buckets): ``(start, order, cx, cy)``, the aircraft of bucket ``b`` being ``order[start[b]:start[b+1]]``."""
    N = len(px)
    n_buckets = mask + 1
    start = np.zeros(n_buckets + 1, dtype=np.int64)
    key = np.full(N, -1, dtype=np.int64)
    cx = np.zeros(N, dtype=np.int64)
    cy = np.zeros(N, dtype=np.int64)
    for i in range(N):
        if alive[i]:
            cx[i] = int(math.floor(px[i] / cell))
            cy[i] = int(math.floor(py[i] / cell))
            key[i] = _cell_hash(cx[i], cy[i], mask)
            start[key[i] + 1] += 1
    for b in range(n_buckets):
        start[b + 1] += start[b]
    fill = start[:n_buckets].copy()
    order = np.empty(start[n_buckets], dtype=np.int64)
    for i in range(N):
        if key[i] >= 0:
            order[fill[key[i]]] = i
            fill[key[i]] += 1
    return start, order, cx, cy


@njit(cache=True, inline="always")
def _insert(i, j, d, nb, nb_d, nb_n, kmax):
    """Keep ``j`` at horizontal distance ``d`` in aircraft ``i``'s list of the ``kmax`` nearest."""
    n = nb_n[i]
    if n < kmax:
        nb[i, n] = j
        nb_d[i, n] = d
        nb_n[i] = n + 1
        return
    far = 0
    for k in range(1, kmax):
        if nb_d[i, k] > nb_d[i, far] or (nb_d[i, k] == nb_d[i, far] and nb[i, k] > nb[i, far]):
            far = k
    if d < nb_d[i, far] or (d == nb_d[i, far] and j < nb[i, far]):
        nb[i, far] = j
        nb_d[i, far] = d


@njit(cache=True, inline="always")
def _sort_by_index(i, nb, nb_d, nb_n):
    """Aircraft ``i``'s neighbours in increasing index (the order of the closed loop's intruder slots)."""
    for a in range(1, nb_n[i]):
        j, d = nb[i, a], nb_d[i, a]
        b = a - 1
        while b >= 0 and nb[i, b] > j:
            nb[i, b + 1] = nb[i, b]
            nb_d[i, b + 1] = nb_d[i, b]
            b -= 1
        nb[i, b + 1] = j
        nb_d[i, b + 1] = d


@njit(cache=True, parallel=True)
def grid_neighbours(px, py, alive, start, order, cx, cy, mask, sensor_range, nb, nb_d, nb_n):
    """Each live aircraft's neighbours within ``sensor_range`` (horizontal), from the 3 x 3 cells around
    its own (the cell is the sensor range); at most ``nb.shape[1]``, the nearest, in index order."""
    N = len(px)
    kmax = nb.shape[1]
    for i in prange(N):
        nb_n[i] = 0
        if not alive[i]:
            continue
        for dx in range(-1, 2):
            for dy in range(-1, 2):
                qx, qy = cx[i] + dx, cy[i] + dy
                b = _cell_hash(qx, qy, mask)
                for a in range(start[b], start[b + 1]):
                    j = order[a]
                    if j == i or cx[j] != qx or cy[j] != qy:  # another cell hashed into the bucket
                        continue
                    ex, ey = px[j] - px[i], py[j] - py[i]
                    d = math.sqrt(ex * ex + ey * ey)
                    if d <= sensor_range:
                        _insert(i, j, d, nb, nb_d, nb_n, kmax)
        _sort_by_index(i, nb, nb_d, nb_n)


@njit(cache=True, parallel=True)
def all_pairs_neighbours(px, py, alive, sensor_range, nb, nb_d, nb_n):
    """:func:`grid_neighbours` by comparing every pair: the reference the grid is tested against."""
    N = len(px)
    kmax = nb.shape[1]
    for i in prange(N):
        nb_n[i] = 0
        if not alive[i]:
            continue
        for j in range(N):
            if j == i or not alive[j]:
                continue
            ex, ey = px[j] - px[i], py[j] - py[i]
            d = math.sqrt(ex * ex + ey * ey)
            if d <= sensor_range:
                _insert(i, j, d, nb, nb_d, nb_n, kmax)
        _sort_by_index(i, nb, nb_d, nb_n)


# --- the planar functions of pncag.core.multi and pncag.core.geometry ------------------------------------

@njit(cache=True, inline="always")
def penetration2(rx, ry, wx, wy, R):
    """:func:`pncag.core.multi.penetration` of one planar pair."""
    speed = math.sqrt(wx * wx + wy * wy)
    miss = abs(rx * wy - ry * wx) / (speed if speed > 0.0 else 1.0)
    if math.sqrt(rx * rx + ry * ry) < R:
        return R
    if rx * wx + ry * wy > 0.0 and speed > 0.0:
        return max(R - miss, 0.0)
    return 0.0


@njit(cache=True, inline="always")
def time_to_circle2(rx, ry, wx, wy, R):
    """:func:`pncag.core.multi.time_to_circle` of one planar pair."""
    a = wx * wx + wy * wy
    b = rx * wx + ry * wy
    c = rx * rx + ry * ry - R * R
    disc = b * b - a * c
    if c <= 0.0:
        return 0.0
    if a > 0.0 and b > 0.0 and disc >= 0.0:
        return max((b - math.sqrt(max(disc, 0.0))) / a, 0.0)
    return math.inf


@njit(cache=True, inline="always")
def side2(rx, ry, wx, wy):
    """:func:`pncag.core.geometry.avoidance_side`."""
    c = rx * wy - ry * wx
    tie = abs(c) <= TIE_TOLERANCE * math.sqrt(rx * rx + ry * ry) * math.sqrt(wx * wx + wy * wy)
    return -1.0 if (tie or c < 0.0) else 1.0


@njit(cache=True, inline="always")
def direction2(rx, ry, R, side):
    """:func:`pncag.core.geometry.avoidance_direction`."""
    R_T = math.sqrt(rx * rx + ry * ry)
    safe_R = R_T if R_T > 0.0 else 1.0
    cos_g = math.sqrt(max((R_T - R) * (R_T + R), 0.0)) / safe_R
    sin_g = R / safe_R if R_T > R else 1.0
    hx, hy = rx / safe_R, ry / safe_R
    s_sin = side * sin_g
    return cos_g * hx + s_sin * (hy * -1.0), cos_g * hy + s_sin * hx


@njit(cache=True)
def choose2(i, px, py, vx, vy, nb, nb_n, known, R, nearer_rule, graze, accel):
    """:func:`pncag.core.multi.choose_avoidance` for aircraft ``i`` against its neighbours ``known``:
    ``(slot, side, fallback)``, slot -1 where no known cone holds its relative velocity. ``graze`` is
    (R5)'s ``epsilon`` (0 for none), ``accel`` its reachable side's acceleration [m/s^2] (inf for every side
    reachable)."""
    # the most urgent among those penetrating by more than graze R (deep), where one does; else among all in
    # conflict: both in one pass
    best, deep = -1, -1
    best_t, best_r, deep_t, deep_r = math.inf, math.inf, math.inf, math.inf
    for k in range(nb_n[i]):
        if not known[k]:
            continue
        j = nb[i, k]
        rx, ry = px[j] - px[i], py[j] - py[i]
        wx, wy = vx[i] - vx[j], vy[i] - vy[j]
        pen = penetration2(rx, ry, wx, wy, R)
        if pen <= 0.0:
            continue
        t = time_to_circle2(rx, ry, wx, wy, R)
        rr = math.sqrt(rx * rx + ry * ry)
        if t < best_t or (t == best_t and rr < best_r):
            best, best_t, best_r = k, t, rr
        if pen > graze * R and (t < deep_t or (t == deep_t and rr < deep_r)):
            deep, deep_t, deep_r = k, t, rr
    if deep >= 0:
        best, best_t = deep, deep_t
    if best < 0:
        return -1, 1.0, False
    j = nb[i, best]
    rx, ry = px[j] - px[i], py[j] - py[i]
    wx, wy = vx[i] - vx[j], vy[i] - vy[j]
    nearer = side2(rx, ry, wx, wy)
    speed = math.sqrt(wx * wx + wy * wy)
    worst_near, worst_far = 0.0, 0.0
    for s in (1.0, -1.0):
        ux, uy = direction2(rx, ry, R, s)
        tx, ty = vx[j] + speed * ux, vy[j] + speed * uy
        worst = 0.0
        for k in range(nb_n[i]):
            if k == best or not known[k]:
                continue
            m = nb[i, k]
            worst = max(worst, penetration2(px[m] - px[i], py[m] - py[i], tx - vx[m], ty - vy[m], R))
        if s == nearer:
            worst_near = worst
        else:
            worst_far = worst
    near_clear = worst_near <= 0.0
    far_clear = worst_far <= 0.0 and not nearer_rule
    if accel < math.inf:  # (R5): the far side only where the turn onto it ends before the target's circle
        ux, uy = direction2(rx, ry, R, -nearer)
        turn_far = math.acos(min(max((wx * ux + wy * uy) / (speed if speed > 0.0 else 1.0), -1.0), 1.0))
        t_turn = turn_far * speed / accel if turn_far > 0.0 else 0.0
        if not t_turn <= best_t:  # best_t: the target's time to its circle
            far_clear = False
            worst_far = math.inf
    take_far = (not near_clear) and (far_clear or worst_far < worst_near) and not nearer_rule
    fallback = (not near_clear) and (not far_clear)
    return best, (-nearer if take_far else nearer), fallback


_SLACK = 1e-9  # pncag.policies.velocity_obstacle._SLACK


@njit(cache=True, inline="always")
def _inside_cone(rx, ry, wx, wy, R):
    """:func:`pncag.policies.velocity_obstacle.strictly_inside_cone`."""
    return (rx * wx + ry * wy > 0.0) and abs(rx * wy - ry * wx) < R * (1.0 - _SLACK) * math.sqrt(wx * wx + wy * wy)


@njit(cache=True, inline="always")
def _feasible(i, cx, cy, px, py, vx, vy, nb, K, known, R, v_min, v_max):
    """Whether the velocity ``(cx, cy)`` of aircraft ``i`` is a feasible candidate of
    :func:`union_velocity2`: finite, within ``[v_min, v_max]`` (with VO's slack) and strictly inside no cone
    of its ``known`` neighbours (the NumPy choice's ``feasible``)."""
    if not (math.isfinite(cx) and math.isfinite(cy)):
        return False
    speed = math.sqrt(cx * cx + cy * cy)
    if not (speed >= v_min * (1 - _SLACK) and speed <= v_max * (1 + _SLACK)):
        return False
    for k in range(K):
        if known[k]:
            m = nb[i, k]
            if _inside_cone(px[m] - px[i], py[m] - py[i], cx - vx[m], cy - vy[m], R):
                return False
    return True


@njit(cache=True)
def union_velocity2(i, px, py, vx, vy, nb, nb_n, known, R, v_min, v_max):
    """(R6): :func:`pncag.policies.velocity_obstacle.velocity_obstacle_choice_multi` in the plane for aircraft
    ``i`` against its ``known`` neighbours, ``v_pref`` its own velocity: the velocity nearest it outside the
    union of their cones and within ``[v_min, v_max]`` (among the same candidates: v_pref, each edge's, the
    band's and where two edges cross); where none is, the edge projection inside the fewest
    other cones, the nearest among those; inside a circle, the speed straight away from the nearest such
    neighbour. The candidates are tested in the NumPy order, so that ties go alike."""
    qx, qy = vx[i], vy[i]
    K = nb_n[i]
    best_x, best_y, best_d = 0.0, 0.0, math.inf
    for c in range(-1, 2 * K + 1):  # -1: v_pref; 0..2K-1: the edges of slot c // 2; 2K: the band's speeds
        if c == 2 * K:
            n_cand = 2
        elif c < 0:
            n_cand = 1
        else:
            if not known[c // 2]:
                continue
            n_cand = 6
        if 0 <= c < 2 * K:
            j = nb[i, c // 2]
            rx, ry = px[j] - px[i], py[j] - py[i]
            ux, uy = direction2(rx, ry, R, -1.0 if c % 2 == 0 else 1.0)
            b = vx[j] * ux + vy[j] * uy
            cc = vx[j] * vx[j] + vy[j] * vy[j]
        for e in range(n_cand):
            if c < 0:
                cx, cy = qx, qy
            elif c == 2 * K:
                sp = math.sqrt(qx * qx + qy * qy)
                spd = v_min if e == 0 else v_max
                den = sp if sp > 0.0 else 1.0
                cx, cy = qx / den * spd, qy / den * spd
            else:
                if e == 0:
                    sv = max((qx - vx[j]) * ux + (qy - vy[j]) * uy, 0.0)
                elif e == 1:
                    sv = 0.0
                else:
                    speed = v_min if e < 4 else v_max
                    disc = b * b - (cc - speed * speed)
                    root = math.sqrt(max(disc, 0.0))
                    sv = -b - root if e % 2 == 0 else -b + root
                    if not (disc >= 0.0 and sv >= 0.0):
                        continue
                cx, cy = vx[j] + sv * ux, vy[j] + sv * uy
            if not _feasible(i, cx, cy, px, py, vx, vy, nb, K, known, R, v_min, v_max):
                continue
            d = math.sqrt((cx - qx) * (cx - qx) + (cy - qy) * (cy - qy))
            if d < best_d:
                best_x, best_y, best_d = cx, cy, d
    for k in range(K):  # where two edges cross (pncag.policies.velocity_obstacle._edge_crossings)
        if not known[k]:
            continue
        j = nb[i, k]
        for m2 in range(k + 1, K):
            if not known[m2]:
                continue
            jm = nb[i, m2]
            dx, dy = vx[jm] - vx[j], vy[jm] - vy[j]
            for s1 in (-1.0, 1.0):
                u1x, u1y = direction2(px[j] - px[i], py[j] - py[i], R, s1)
                for s2 in (-1.0, 1.0):
                    u2x, u2y = direction2(px[jm] - px[i], py[jm] - py[i], R, s2)
                    det = u1x * u2y - u1y * u2x
                    if det == 0.0:
                        continue
                    sv = (dx * u2y - dy * u2x) / det
                    tv = (dx * u1y - dy * u1x) / det
                    if not (sv >= 0.0 and tv >= 0.0):
                        continue
                    cx, cy = vx[j] + sv * u1x, vy[j] + sv * u1y
                    if not _feasible(i, cx, cy, px, py, vx, vy, nb, K, known, R, v_min, v_max):
                        continue
                    d = math.sqrt((cx - qx) * (cx - qx) + (cy - qy) * (cy - qy))
                    if d < best_d:
                        best_x, best_y, best_d = cx, cy, d
    if not best_d < math.inf:  # the edge projection inside the fewest other cones, then the nearest
        best_s = math.inf
        for c in range(2 * K):
            k0 = c // 2
            if not known[k0]:
                continue
            j = nb[i, k0]
            rx, ry = px[j] - px[i], py[j] - py[i]
            ux, uy = direction2(rx, ry, R, -1.0 if c % 2 == 0 else 1.0)
            sv = max((qx - vx[j]) * ux + (qy - vy[j]) * uy, 0.0)
            cx, cy = vx[j] + sv * ux, vy[j] + sv * uy
            count = 0
            for k in range(K):
                if k != k0 and known[k]:
                    m = nb[i, k]
                    if _inside_cone(px[m] - px[i], py[m] - py[i], cx - vx[m], cy - vy[m], R):
                        count += 1
            score = count * 1e30 + math.sqrt((cx - qx) * (cx - qx) + (cy - qy) * (cy - qy))
            if score < best_s:
                best_x, best_y, best_s = cx, cy, score
    near, near_r = -1, math.inf  # inside a circle: straight away from the nearest such neighbour
    for k in range(K):
        if known[k]:
            m = nb[i, k]
            rx, ry = px[m] - px[i], py[m] - py[i]
            rr = math.sqrt(rx * rx + ry * ry)
            if rr <= R and rr < near_r:
                near, near_r = m, rr
    if near >= 0:
        rx, ry = px[near] - px[i], py[near] - py[i]
        size = near_r if near_r > 0.0 else 1.0
        sp = math.sqrt(qx * qx + qy * qy)
        best_x, best_y = -rx / size * sp, -ry / size * sp
    return best_x, best_y


@njit(cache=True)
def yielded_side2(wx, wy, ax, ay, side, rate):
    """(R7) for a far side: :func:`pncag.core.robust.yielded_side` of one episode whose side was chosen as the
    far one, the side after the yield (the other one where the target's acceleration ``(ax, ay)`` rotates
    ``(wx, wy)`` against ``side`` faster than ``rate``)."""
    w2 = wx * wx + wy * wy
    if w2 > 0.0 and side * (wx * (-ay) - wy * (-ax)) / w2 < -rate:
        return -side
    return side


@njit(cache=True)
def decide_pncag(i, px, py, pz, vx, vy, vz, alive, nb, nb_n, mode, target, side, chose_nearer, fallbacks, R, H,
                 detection_range, look_ahead, nearer_rule, release, graze, accel, union, union_on, prefx, prefy,
                 known, enter, last_vx, last_vy, interval, yield_rate):
    """One aircraft's decision: :meth:`pncag.policies.pncag_law.PNCAGPolicy.decide` with several intruders,
    ``plane="horizontal"`` (its ``_decide_multi``). Updates ``mode``, ``target``, ``side``, ``chose_nearer``
    (whether the side was the target's nearer one when chosen), ``fallbacks`` and ``union`` (whether it flies
    (R6)'s velocity outside the union of the cones: where ``union_on``, the choice was a fallback) of aircraft
    ``i``; ``(prefx, prefy)`` is its preferred velocity, and an episode of ``union`` ends only once it clears every
    known cone;
    ``release`` [m] is (R3)'s ``rho R`` (:func:`pncag.core.robust.released_side`, on the kept target, for a
    side chosen as the nearer; inf for the paper's law); ``graze`` and ``accel`` are (R5)'s (:func:`choose2`);
    ``known`` and ``enter`` are scratch space of the neighbour count; ``yield_rate`` [rad/s] is (R7)'s
    (:func:`pncag.core.robust.yielded_side`, on the kept target, for a far side; inf for the paper's law), with
    the target's acceleration from its velocity ``(last_vx, last_vy)`` one decision ``interval`` [s] before."""
    K = nb_n[i]
    any_enter = False
    for k in range(K):
        j = nb[i, k]
        rx, ry, rz = px[j] - px[i], py[j] - py[i], pz[j] - pz[i]
        wx, wy, wz = vx[i] - vx[j], vy[i] - vy[j], vz[i] - vz[j]
        g = gate(rx, ry, 0.0, wx, wy, 0.0, rx, ry, 0.0, detection_range, look_ahead, R)
        may = cylinder_conflict(rx, ry, rz, wx, wy, wz, R, H)
        known[k] = g and may
        enter[k] = next_mode(0, rx, ry, 0.0, wx, wy, 0.0, R, g and may) == 1
        any_enter = any_enter or enter[k]
    avoiding = mode[i] == 1
    resolved = False
    blocked = False
    t = target[i]
    if avoiding:
        if t < 0 or not alive[t]:
            resolved = True
        else:
            rx, ry = px[t] - px[i], py[t] - py[i]
            wx, wy = vx[i] - vx[t], vy[i] - vy[t]
            resolved = next_mode(1, rx, ry, 0.0, wx, wy, 0.0, R, True) == 0
            if look_ahead < math.inf:
                w2 = wx * wx + wy * wy
                if rx * wx + ry * wy > look_ahead * w2 and math.sqrt(rx * rx + ry * ry) >= R:
                    resolved = True
            # the running plan must clear every other cone in conflict
            ux, uy = direction2(rx, ry, R, side[i])
            speed = math.sqrt(wx * wx + wy * wy)
            qx, qy = vx[t] + speed * ux, vy[t] + speed * uy
            for k in range(K):
                m = nb[i, k]
                if m != t and enter[k] and penetration2(px[m] - px[i], py[m] - py[i], qx - vx[m], qy - vy[m], R) > 0.0:
                    blocked = True
    lost = avoiding and (resolved or blocked)
    leave = avoiding and resolved and not any_enter
    if leave and union[i]:  # (R6) ends only once the preferred velocity clears every known cone
        for k in range(K):
            m = nb[i, k]
            if known[k] and penetration2(px[m] - px[i], py[m] - py[i], prefx - vx[m], prefy - vy[m], R) > 0.0:
                leave = False
                break
    choose = any_enter and ((not avoiding) or (lost and not leave))
    if choose:
        slot, s, fb = choose2(i, px, py, vx, vy, nb, nb_n, known, R, nearer_rule, graze, accel)
        if slot < 0:
            for k in range(K):  # not reached: a cone in conflict is a known one
                if known[k]:
                    slot = k
                    break
        jj = nb[i, slot]
        if avoiding and (not resolved) and jj == t:
            choose = False  # the same target keeps its side
        else:
            target[i] = jj
            side[i] = s
            chose_nearer[i] = s == side2(px[jj] - px[i], py[jj] - py[i], vx[i] - vx[jj], vy[i] - vy[jj])
            if fb:
                fallbacks[i] += 1
            union[i] = fb and union_on
    keep = avoiding and (not leave) and (not choose)
    if keep and release < math.inf and chose_nearer[i]:  # (R3) on the kept target
        rx, ry = px[t] - px[i], py[t] - py[i]
        side[i] = released_side(rx, ry, vx[i] - vx[t], vy[i] - vy[t], side[i], release)
    if keep and yield_rate < math.inf and not chose_nearer[i]:  # (R7): a far side yields to the target's turn
        ax, ay = (vx[t] - last_vx[t]) / interval, (vy[t] - last_vy[t]) / interval
        s = yielded_side2(vx[i] - vx[t], vy[i] - vy[t], ax, ay, side[i], yield_rate)
        chose_nearer[i] = s != side[i]
        side[i] = s
    if choose or keep:
        mode[i] = 1
    else:
        mode[i] = 0
        target[i] = -1
        union[i] = False


# --- MVP: pncag.policies.mvp ------------------------------------------------------------------------------

@njit(cache=True)
def decide_mvp(i, px, py, pz, vx, vy, vz, alive, nb, nb_n, partners, vcmd, R, H, look_ahead, v_min, v_max):
    """One aircraft's decision: :meth:`pncag.policies.mvp.ModifiedVoltagePotential.decide` with several
    intruders (the sum of the pair changes; resolving until every resolved pair is past). Returns whether
    it is resolving; updates ``partners`` (ids, -1 empty) and ``vcmd`` of aircraft ``i``."""
    tx, ty, tz = 0.0, 0.0, 0.0
    any_conflict = False
    P = partners.shape[1]
    for k in range(nb_n[i]):
        j = nb[i, k]
        dx, dy, dz = px[j] - px[i], py[j] - py[i], pz[j] - pz[i]
        ux, uy, uz = vx[j] - vx[i], vy[j] - vy[i], vz[j] - vz[i]
        if cylinder_conflict_within(dx, dy, dz, -ux, -uy, -uz, R, H, look_ahead):
            any_conflict = True
            ax, ay, az = mvp_change(dx, dy, dz, ux, uy, uz, R, H, look_ahead)
            tx, ty, tz = tx + ax, ty + ay, tz + az
            known = False
            free = -1
            for a in range(P):
                if partners[i, a] == j:
                    known = True
                elif partners[i, a] < 0 and free < 0:
                    free = a
            if not known and free >= 0:
                partners[i, free] = j
    if any_conflict:
        cx, cy, cz = clip_speed3(vx[i] - tx, vy[i] - ty, vz[i] - tz, v_min, v_max, vx[i], vy[i], vz[i])
        vcmd[i, 0], vcmd[i, 1], vcmd[i, 2] = cx, cy, cz
    resolving = False
    for a in range(P):
        j = partners[i, a]
        if j < 0:
            continue
        if not alive[j]:
            partners[i, a] = -1
            continue
        dx, dy, dz = px[j] - px[i], py[j] - py[i], pz[j] - pz[i]
        ux, uy, uz = vx[j] - vx[i], vy[j] - vy[i], vz[j] - vz[i]
        outside = math.sqrt(dx * dx + dy * dy) >= R or abs(dz) >= H
        conflict_now = cylinder_conflict_within(dx, dy, dz, -ux, -uy, -uz, R, H, look_ahead)
        if (dx * ux + dy * uy + dz * uz > 0.0) and outside and not conflict_now:
            partners[i, a] = -1
        else:
            resolving = True
    return resolving


# --- one RK4 stage ----------------------------------------------------------------------------------------

@njit(cache=True, inline="always")
def stage_accel(px, py, pz, vx, vy, vz, gx, gy, gz, resolving, method, tpx, tpy, tvx, tvy, R, N, side, dt,
                cvx, cvy, cvz, tau, a_lim, envelope, v_min, v_max, nav_gain, omega, robust):
    """The acceleration flown at one RK4 stage: the loop's ``accel`` (:func:`pncag.sim.loop.simulate`) for
    PNCAG (the planar command against the target at this stage, :func:`~pncag.sim.kernels3d.pncag2`, with
    ``robust``, the robust PNCAG's ``(time_constant, one_sided)``: one argument, as a call of more than 30
    arguments is compiled by CPython to one that numba cannot inline) or MVP (the velocity command tracked with
    ``tau``), the navigation law to the waypoint elsewhere, the saturation and the speed envelope."""
    if resolving and method == METHOD_PNCAG:
        ax, ay, _ = pncag2(tpx - px, tpy - py, vx - tvx, vy - tvy, R, N, side, dt, a_lim, robust[0], robust[1])
        az = 0.0
    elif resolving and (method == METHOD_MVP or method == METHOD_VELOCITY):
        ax, ay, az = (cvx - vx) / tau, (cvy - vy) / tau, (cvz - vz) / tau
    else:
        ax, ay, az = navigation3(px, py, pz, vx, vy, vz, gx, gy, gz, False, nav_gain, omega, a_lim)
    n = _norm(ax, ay, az)
    if n > a_lim:
        c = a_lim / n
        ax, ay, az = ax * c, ay * c, az * c
    if envelope and resolving:
        speed = _norm(vx, vy, vz)
        sp = speed if speed > 0.0 else 1.0
        ux, uy, uz = vx / sp, vy / sp, vz / sp
        a_t = ax * ux + ay * uy + az * uz
        if (speed >= v_max and a_t > 0.0) or (speed <= v_min and a_t < 0.0):
            ax, ay, az = ax - a_t * ux, ay - a_t * uy, az - a_t * uz
    return ax, ay, az


@njit(cache=True, parallel=True)
def stage(S, base, k_prev, frac, h, out_p, out_v, out_a, alive, resolving, method, target, side, goal, R, N, dt,
          vcmd, tau, a_lim, envelope, v_min, v_max, nav_gain, omega, robust, union):
    """One RK4 stage for every live aircraft: the stage state ``base + frac h k_prev`` (``frac`` 0 for the
    first stage, which is the state itself) and the acceleration there. ``S`` is the state (N, 6); the
    stage state goes to ``out_p``, ``out_v`` and its acceleration to ``out_a``; the target's stage state is
    read from the same stage (every aircraft's is written first). A PNCAG aircraft of ``union`` ((R6)) tracks
    ``vcmd`` as MVP does."""
    Nn = S.shape[0]
    for i in prange(Nn):
        if not alive[i]:
            continue
        for c in range(3):
            out_p[i, c] = S[i, c] + frac * h * base[i, c]
            out_v[i, c] = S[i, 3 + c] + frac * h * k_prev[i, c]
    for i in prange(Nn):
        if not alive[i]:
            continue
        t = target[i]
        has_target = t >= 0 and alive[t]
        if has_target:
            tpx, tpy, tvx, tvy = out_p[t, 0], out_p[t, 1], out_v[t, 0], out_v[t, 1]
        else:
            tpx, tpy, tvx, tvy = 0.0, 0.0, 0.0, 0.0
        res = resolving[i]
        m = METHOD_VELOCITY if (method == METHOD_PNCAG and union[i]) else method
        ax, ay, az = stage_accel(out_p[i, 0], out_p[i, 1], out_p[i, 2], out_v[i, 0], out_v[i, 1], out_v[i, 2],
                                 goal[i, 0], goal[i, 1], goal[i, 2], res, m, tpx, tpy, tvx, tvy, R, N,
                                 side[i], dt, vcmd[i, 0], vcmd[i, 1], vcmd[i, 2], tau, a_lim, envelope, v_min[i],
                                 v_max[i], nav_gain, omega, robust)
        if res and m == METHOD_PNCAG and not has_target:  # the target left this step: no command
            ax, ay, az = 0.0, 0.0, 0.0
        out_a[i, 0], out_a[i, 1], out_a[i, 2] = ax, ay, az


@njit(cache=True, parallel=True)
def decide_all(method, px, py, pz, vx, vy, vz, alive, equipped, nb, nb_n, mode, target, side, chose_nearer,
               fallbacks, partners, vcmd, resolving, R, H, detection_range, look_ahead, nearer_rule, release, graze,
               accel, union, union_on, goal, speed0, v_min, v_max, last_vx, last_vy, interval, yield_rate):
    """Every live, equipped aircraft's decision (:func:`decide_pncag`, with (R3)'s ``release`` [m],
    (R5)'s ``graze`` and ``accel``, (R7)'s ``yield_rate`` on the velocities ``last_vx``, ``last_vy`` of the
    decision ``interval`` [s] before, and (R6)'s velocity :func:`union_velocity2` into ``vcmd`` where
    ``union``, or :func:`decide_mvp`)."""
    Nn = len(px)
    kmax = nb.shape[1]
    for i in prange(Nn):
        if not (alive[i] and equipped[i]):
            resolving[i] = False
            continue
        if method == METHOD_PNCAG:
            known = np.zeros(kmax, dtype=np.bool_)
            enter = np.zeros(kmax, dtype=np.bool_)
            # the preferred velocity: the nominal speed straight at the waypoint (PolicyContext.preferred_velocity)
            dx, dy, dz = goal[i, 0] - px[i], goal[i, 1] - py[i], goal[i, 2] - pz[i]
            dist = math.sqrt(dx * dx + dy * dy + dz * dz)
            f = speed0[i] / dist if dist > 0.0 else 0.0
            decide_pncag(np.int64(i), px, py, pz, vx, vy, vz, alive, nb, nb_n, mode, target, side, chose_nearer,
                         fallbacks, R, H, detection_range, look_ahead, nearer_rule, release, graze, accel, union,
                         union_on, dx * f, dy * f, known, enter, last_vx, last_vy, interval, yield_rate)
            resolving[i] = mode[i] == 1
            if union[i]:
                cx, cy = union_velocity2(np.int64(i), px, py, vx, vy, nb, nb_n, known, R, v_min[i], v_max[i])
                vcmd[i, 0], vcmd[i, 1], vcmd[i, 2] = cx, cy, vz[i]
        elif method == METHOD_MVP:
            resolving[i] = decide_mvp(np.int64(i), px, py, pz, vx, vy, vz, alive, nb, nb_n, partners, vcmd, R, H,
                                      look_ahead, v_min[i], v_max[i])
        else:
            resolving[i] = False


@njit(cache=True, parallel=True)
def pair_step(S0, S1, alive, nb, nb_n, h, R, H, nmac_r, nmac_h, slot_min, slot_los, slot_nmac):
    """The separations of one integration step for every neighbour pair: the least horizontal separation
    on the step's Hermite path (:func:`~pncag.sim.kernels3d.segment_min`) with the vertical separation
    then, and the step's end; the pair's least horizontal separation while within the cylinder's height
    goes to ``slot_min``, the protection cylinder (R, H) and the NMAC cylinder entered to ``slot_los`` and
    ``slot_nmac`` (:func:`pncag.metrics.cylinder_entered`, as the closed loop's 3-D bookkeeping)."""
    Nn = S0.shape[0]
    for i in prange(Nn):
        if not alive[i]:
            continue
        for k in range(nb_n[i]):
            j = nb[i, k]
            if not alive[j]:
                continue
            r0x, r0y, r0z = S0[j, 0] - S0[i, 0], S0[j, 1] - S0[i, 1], S0[j, 2] - S0[i, 2]
            u0x, u0y, u0z = S0[j, 3] - S0[i, 3], S0[j, 4] - S0[i, 4], S0[j, 5] - S0[i, 5]
            r1x, r1y, r1z = S1[j, 0] - S1[i, 0], S1[j, 1] - S1[i, 1], S1[j, 2] - S1[i, 2]
            u1x, u1y, u1z = S1[j, 3] - S1[i, 3], S1[j, 4] - S1[i, 4], S1[j, 5] - S1[i, 5]
            d_h, f = segment_min(r0x, r0y, 0.0, u0x, u0y, 0.0, r1x, r1y, 0.0, u1x, u1y, 0.0, h)
            m0, m1 = h * u0z, h * u1z
            c2 = 3.0 * (r1z - r0z) - 2.0 * m0 - m1
            c3 = 2.0 * (r0z - r1z) + m0 + m1
            dz = r0z + f * (m0 + f * (c2 + f * c3))
            d_end = math.sqrt(r1x * r1x + r1y * r1y)
            for hor, ver in ((d_h, dz), (d_end, r1z)):
                if abs(ver) < H and hor < slot_min[i, k]:
                    slot_min[i, k] = hor
                if hor < R * (1.0 - 1e-4) and abs(ver) < H * (1.0 - 1e-4):
                    slot_los[i, k] = True
                if hor < nmac_r * (1.0 - 1e-4) and abs(ver) < nmac_h * (1.0 - 1e-4):
                    slot_nmac[i, k] = True


@njit(cache=True, parallel=True)
def pair_conflicts(px, py, pz, vx, vy, vz, alive, nb, nb_n, R, H, look_ahead, slot_conflict):
    """Which neighbour pairs are in conflict now: the cylinder entered within the look-ahead on the
    straight paths (state-based detection, as BlueSky's), whatever the method."""
    Nn = len(px)
    for i in prange(Nn):
        if not alive[i]:
            continue
        for k in range(nb_n[i]):
            j = nb[i, k]
            slot_conflict[i, k] = cylinder_conflict_within(px[j] - px[i], py[j] - py[i], pz[j] - pz[i],
                                                           vx[i] - vx[j], vy[i] - vy[j], vz[i] - vz[j],
                                                           R, H, look_ahead)
