"""Batched, compiled encounter engine.

Simulates ``M`` independent encounters (ownship, goal, one constant-velocity
intruder) with the same dynamics, guidance, mode logic, limits and RK4
integrator as the reference :func:`pncag.sim.encounter.simulate_encounters`,
compiled with numba (:mod:`pncag.sim.kernels`). Metrics are accumulated as
the batch runs, so memory is O(M); trajectories are kept only for the
encounters listed in ``record``.

The encounters are split into tiles of ``tile_size`` (1024), each run from
start to end on one thread with its arrays in the core's cache; inside a
tile the time loop is outside and the loop over its encounters is
vectorised. Tiles go to the compiled kernel in groups, so that long runs can
report progress and be interrupted between groups. No result depends on the
tile size or on the order in which the threads take the tiles.
The compiled kernels are cached on disk (numba ``cache=True``): only the
first run on a machine pays the compile time (:func:`compile_engine`
measures it).
"""

from __future__ import annotations

import math
import time
from typing import Callable

import numba
import numpy as np

from ..core.errors import InputError
from ..core.gains import PaperOptimalGain
from ..metrics import loss_of_separation
from ..core.navigation import NavigationLaw
from . import kernels as K_
from .engine_checks import check_compiled_simulation, check_gate, check_law, check_volume_3d, engine_arguments
from .result import SimulationResult, Trajectories
from ..model import (
    GuidanceConfig,
    NavigationConfig,
    SimulationConfig,
    MemoryEstimateError,
    check_memory_need,
    check_vectors,
)

__all__ = ["ENGINE_PARTS", "MemoryEstimateError", "simulate_batch", "memory_estimate", "check_memory",
           "compile_engine"]

#: encounters per tile: a tile's working set (about 400 bytes per encounter) stays in a core's L2 cache
DEFAULT_TILE_SIZE = 1024
#: tiles per compiled call; progress is reported and an interrupt taken between calls
TILES_PER_CALL = 64
#: encounters per tile of the 3-D engine (a row of state is 37 numbers)
DEFAULT_TILE_SIZE_3D = 1024


def memory_estimate(n_encounters: int, n_steps: int, n_recorded: int = 0) -> int:
    """Bytes the engine allocates for a batch (inputs, working state and its reordered copy, results, trajectories)."""
    per_encounter = 8 * (10 + 3 * (K_.F_COLUMNS + K_.I_COLUMNS) + 16)
    per_sample = 8 * 8 + 8 + 8
    return n_encounters * per_encounter + n_recorded * (n_steps + 1) * per_sample


def check_memory(n_encounters: int, n_steps: int, n_recorded: int = 0, extra_bytes: int = 0) -> int:
    """Raise :class:`MemoryEstimateError` unless the batch fits in 80 % of the available memory.

    Returns the estimate in bytes. Called before anything is allocated.
    """
    return check_memory_need(
        f"batch of {n_encounters} encounters ({n_recorded} recorded, {n_steps} steps)",
        memory_estimate(n_encounters, n_steps, n_recorded) + int(extra_bytes),
        "use fewer encounters, or record fewer trajectories",
    )


def _sample_times(n: int, dt: float, t_max: float) -> np.ndarray:
    """The times of the first ``n`` samples, accumulated as the time loop does."""
    times = np.empty(n)
    t = 0.0
    for j in range(n):
        times[j] = t
        t = t + min(dt, t_max - t)
    return times


def _trajectories(rec, steps, rec_Y, rec_mode, rec_a, n_steps, dt, t_max) -> Trajectories | None:
    """The recorded encounters' time series (None for none), NaN after each one's last sample: an
    encounter has one more sample than its ``steps``."""
    if not rec.size:
        return None
    samples = steps + 1
    for row, n in enumerate(samples):
        rec_Y[row, n:] = np.nan
        rec_a[row, n:] = np.nan
    return Trajectories(index=rec.copy(), t=_sample_times(n_steps + 1, dt, t_max), state=rec_Y, mode=rec_mode,
                        accel=rec_a, samples=samples)


def simulate_batch(
    ownship_position,
    ownship_velocity,
    goal,
    intruder_position,
    intruder_velocity,
    guidance: GuidanceConfig | None = None,
    *,
    per_encounter=None,
    navigation: NavigationConfig | None = None,
    simulation: SimulationConfig | None = None,
    avoidance: bool = True,
    record=None,
    progress: Callable[[int, int], None] | None = None,
    tile_size: int = DEFAULT_TILE_SIZE,
) -> SimulationResult:
    """Simulate ``M`` encounters at once with the compiled engine, in 2-D or 3-D.

    Parameters
    ----------
    ownship_position, ownship_velocity, goal, intruder_position, intruder_velocity : array_like, shape (M, 2) or (M, 3)
        Initial states [m, m/s] and goals [m]; in 3-D z is up, and the engine is the 3-D closed loop
        (:mod:`pncag.sim.kernels3d`): :func:`pncag.sim.loop.simulate` with
        :class:`~pncag.policies.pncag_law.PNCAGPolicy`.
    guidance : GuidanceConfig, optional
        The guidance options (:class:`~pncag.model.options.GuidanceConfig`; default the paper's): the
        protection volume (``safety_radius``; in 3-D ``half_height`` of a cylinder, default the sphere, and
        the ``margin`` k of the ellipsoid the law steers around, default ``sqrt(2)`` around a cylinder), the
        gain (a :class:`~pncag.core.gains.FixedGain`, or a :class:`~pncag.core.gains.PaperOptimalGain`:
        N from (33)-(34) at the start of each avoidance episode, the direct optimum where they have no
        root, as in :mod:`pncag.core.supervisor`), the gate (``detection_range``, ``look_ahead``), the
        plane (3-D: ``"horizontal"`` or ``"vertical"`` confine the resolution, on the engine's exact path)
        and the limits (``accel_limit``; in 3-D ``vertical_speed_limit``, ``vertical_accel_limit``).
    per_encounter : mapping, optional
        (M,) arrays of ``safety_radius``, ``half_height``, ``nav_constant`` (fixed gains), ``weight``
        ((33)-(34)) or ``accel_limit`` (inf for none), one value per encounter, in place of those of
        ``guidance`` (:data:`pncag.sim.engine_checks.PER_ENCOUNTER`).
    navigation, simulation : optional
        Shared options, as for the NumPy loop (:mod:`pncag.model.options`).
    avoidance : bool
        False flies every encounter unmitigated (navigation only).
    record : sequence of int, optional
        Encounters whose trajectories are kept. They take the exact path
        (the reference's arithmetic) at every step, so their metrics can
        differ from an unrecorded run's by rounding (up to about 1e-10
        relative in ``accel_integral``).
    progress : callable(encounters_done, encounters_total), optional
        Called after each compiled call (a group of tiles run to the end).
    tile_size : int
        Encounters per tile: a tile runs from start to end on one thread,
        its arrays in the core's cache. The results do not depend on it.

    Returns
    -------
    SimulationResult
        The one result type (:mod:`pncag.sim.result`): ``result.min_separation[i]`` equals the NumPy closed
        loop's value for encounter ``i`` to rounding.

    Raises
    ------
    InputError
        For arrays of the wrong shape, non-finite values or values out of
        range, each naming the argument and the first bad row.
    MemoryEstimateError
        If the estimated memory exceeds the memory available, before
        anything is allocated.
    """
    return _run_batch(ownship_position, ownship_velocity, goal, intruder_position, intruder_velocity,
                      navigation=navigation, simulation=simulation, avoidance=avoidance, record=record,
                      progress=progress, tile_size=tile_size, **engine_arguments(guidance, per_encounter))


def _run_batch(
    ownship_position,
    ownship_velocity,
    goal,
    intruder_position,
    intruder_velocity,
    *,
    safety_radius,
    nav_constant,
    weight,
    accel_limit,
    navigation,
    simulation,
    avoidance,
    record,
    progress,
    tile_size,
    detection_range,
    look_ahead,
    half_height,
    margin,
    avoidance_plane,
    vertical_speed_limit,
    vertical_accel_limit,
    time_constant=math.inf,
    one_sided=False,
    side_release=math.inf,
    resolution_margin=1.0,
    reachable_sense=False,
) -> SimulationResult:
    """:func:`simulate_batch` with the guidance options unpacked (:func:`~pncag.sim.engine_checks.engine_arguments`)."""
    if math.isfinite(time_constant) or one_sided or math.isfinite(side_release) or resolution_margin != 1.0 \
            or reachable_sense:
        raise InputError(f"guidance: expected the paper's law on the batch engine (time_constant inf, one_sided False, "
                         f"side_release inf, resolution_margin 1, reachable_sense False), found time_constant "
                         f"{time_constant:g}, one_sided {one_sided}, side_release {side_release:g}, resolution_margin "
                         f"{resolution_margin:g}, reachable_sense {reachable_sense} (the "
                         f"robust PNCAG flies on "
                         f"the NumPy loop, the engine on sampled trajectories and the traffic engine)")
    navigation = navigation or NavigationConfig()
    simulation = check_compiled_simulation(simulation or SimulationConfig())
    pos = check_vectors("ownship_position", ownship_position, None, dims=(2, 3))
    M, D = pos.shape
    if M == 0:
        raise InputError("ownship_position: expected at least one encounter, found 0 rows")
    vel = check_vectors("ownship_velocity", ownship_velocity, M, dims=(D,))
    gl = check_vectors("goal", goal, M, dims=(D,))
    ipos = check_vectors("intruder_position", intruder_position, M, dims=(D,))
    ivel = check_vectors("intruder_velocity", intruder_velocity, M, dims=(D,))
    gate = check_gate(detection_range, look_ahead)
    if D == 2:
        for name, value, default in (("half_height", half_height, None), ("margin", margin, None),
                                     ("avoidance_plane", avoidance_plane, "any"),
                                     ("vertical_speed_limit", vertical_speed_limit, math.inf),
                                     ("vertical_accel_limit", vertical_accel_limit, math.inf)):
            if value != default:
                raise InputError(f"{name}: expected it only in a 3-D batch (shape (M, 3)), found {value!r} with "
                                 "planar encounters")
    speed = np.sqrt(np.sum(vel * vel, axis=1))
    if (speed == 0).any():
        raise InputError(f"ownship_velocity: expected a non-zero ownship speed, found 0 at row {int(np.argmin(speed))}")
    R_P, N, Kw, a_lim = check_law(M, safety_radius, nav_constant, weight, accel_limit)
    rec = np.arange(M) if record is True else np.unique(np.asarray([] if record is None else record, dtype=np.int64))
    if rec.size and (rec.min() < 0 or rec.max() >= M):
        raise InputError(f"record: expected encounter indices in [0, {M}), found {rec.min()}..{rec.max()}")
    if int(tile_size) < 1:
        raise InputError(f"tile_size: expected an integer >= 1, found {tile_size!r}")

    dt, t_max = simulation.dt, simulation.t_max
    n_steps = int(math.ceil(t_max / dt - 1e-9))
    check_memory(M, n_steps, rec.size)
    if D == 3:
        return _simulate_3d(pos, vel, gl, ipos, ivel, R_P, N, Kw, a_lim, rec, navigation, simulation, avoidance,
                            gate, half_height, margin, avoidance_plane, vertical_speed_limit, vertical_accel_limit,
                            progress)

    F = np.zeros((K_.F_COLUMNS, M))
    F[K_.F_PX : K_.F_PY + 1] = pos.T
    F[K_.F_VX : K_.F_VY + 1] = vel.T
    F[K_.F_TX : K_.F_TY + 1] = ipos.T
    F[K_.F_TVX : K_.F_TVY + 1] = ivel.T
    F[K_.F_SIDE] = -1.0
    F[K_.F_N] = np.nan
    F[K_.F_FIRST_N] = np.nan
    F[K_.F_XI0] = np.nan
    # the engine keeps the minimum separation squared; the samples at t = 0 count (as in the reference)
    F[K_.F_MIN_SEP] = np.sum((ipos - pos) ** 2, axis=1)
    F[K_.F_ARRIVAL] = np.nan
    F[K_.F_RP] = R_P
    F[K_.F_N_FIXED] = N
    F[K_.F_K] = Kw
    F[K_.F_ALIM] = a_lim
    F[K_.F_GX : K_.F_GY + 1] = gl.T
    F[K_.F_SX : K_.F_SY + 1] = pos.T
    clen = np.hypot(gl[:, 0] - pos[:, 0], gl[:, 1] - pos[:, 1])
    F[K_.F_INV_CLEN] = np.divide(1.0, clen, out=np.zeros(M), where=clen > 0)  # 0: the exact path handles it
    I = np.zeros((K_.I_COLUMNS, M), dtype=np.int64)
    I[K_.I_ACTIVE] = 1
    I[K_.I_REC] = -1
    I[K_.I_REC, rec] = np.arange(rec.size)
    rec_Y = np.zeros((rec.size, n_steps + 1, 8))
    rec_mode = np.zeros((rec.size, n_steps + 1), dtype=np.int8)
    rec_a = np.zeros((rec.size, n_steps + 1))

    I[K_.I_ORIG] = np.arange(M)
    law_pn = navigation.law is NavigationLaw.PN
    tile = int(tile_size)
    starts = np.arange(0, M, tile, dtype=np.int64)
    ends = np.minimum(starts + tile, M)
    # tiles go to the compiled kernel in calls of TILES_PER_CALL (a few seconds), so that long runs
    # report progress and can be interrupted between calls; a call runs its tiles to the end of the run
    for c in range(0, starts.size, TILES_PER_CALL):
        lo, hi = starts[c : c + TILES_PER_CALL], ends[c : c + TILES_PER_CALL]
        # rows of F and I never overlap, so they are passed as separate (non-aliased) arrays; tiles are
        # handed to the threads one at a time (dynamic scheduling), so a thread slowed by the machine
        # does not hold the other back
        chunk = numba.set_parallel_chunksize(1)
        try:
            K_.run_tiles(lo, hi, *F, *I, n_steps, dt, t_max, law_pn, float(navigation.gain),
                         float(navigation.max_turn_rate), float(navigation.goal_tolerance), bool(avoidance),
                         gate[0] * gate[0], gate[1], rec_Y, rec_mode, rec_a)
        finally:
            numba.set_parallel_chunksize(chunk)
        if progress is not None:
            progress(int(hi[-1]), M)
    # the tiles moved finished encounters behind active ones: put every encounter back in its place
    order = np.empty(M, dtype=np.int64)
    order[I[K_.I_ORIG]] = np.arange(M)
    F = F[:, order]
    I = I[:, order]

    trajectories = _trajectories(rec, I[K_.I_STEPS, rec], rec_Y, rec_mode, rec_a, n_steps, dt, t_max)
    return SimulationResult(
        policy="pncag" if avoidance else "none",
        safety_radius=F[K_.F_RP].copy(),
        min_separation=np.sqrt(F[K_.F_MIN_SEP]),
        t_min_separation=F[K_.F_T_MIN].copy(),
        avoidance_time=F[K_.F_AVOID_T].copy(),
        avoidance_entries=I[K_.I_ENTRIES].copy(),
        avoidance_exits=I[K_.I_EXITS].copy(),
        accel_integral=F[K_.F_A_INT].copy(),
        max_accel=F[K_.F_MAX_A].copy(),
        max_avoidance_accel=F[K_.F_MAX_A_AVOID].copy(),
        max_cross_track=F[K_.F_MAX_XT].copy(),
        arrival_time=F[K_.F_ARRIVAL].copy(),
        final_speed=np.sqrt(F[K_.F_VX] * F[K_.F_VX] + F[K_.F_VY] * F[K_.F_VY]),
        nav_constant=F[K_.F_FIRST_N].copy(),
        xi_0=F[K_.F_XI0].copy(),
        theta_travel=F[K_.F_THETA_TRAVEL].copy(),
        gain_fallbacks=I[K_.I_FALLBACKS].copy(),
        well_clear_violation=I[K_.I_HWC].astype(bool),
        steps=I[K_.I_STEPS].copy(),
        end_time=_sample_times(n_steps + 1, dt, t_max)[I[K_.I_STEPS]],
        decisions=int(I[K_.I_STEPS].sum()),
        trajectories=trajectories,
    )


def _simulate_3d(pos, vel, gl, ipos, ivel, R_P, N, Kw, a_lim, rec, navigation, simulation, avoidance, gate,
                 half_height, margin, plane, vz_limit, az_limit, progress, exact_only=False) -> SimulationResult:
    """The 3-D engine (:mod:`pncag.sim.kernels3d`) on checked inputs; see :func:`simulate_batch`."""
    from . import kernels3d as K3
    from ..core.guidance3d import AVOIDANCE_PLANES

    M = pos.shape[0]
    cylinder, H, k, vz_lim, az_lim = check_volume_3d(M, R_P, half_height, margin, plane, Kw, vz_limit, az_limit)
    inp = np.empty((M, K3.IN_COLUMNS))
    inp[:, K3.IN_PX : K3.IN_PZ + 1] = pos
    inp[:, K3.IN_VX : K3.IN_VZ + 1] = vel
    inp[:, K3.IN_GX : K3.IN_GZ + 1] = gl
    inp[:, K3.IN_TX : K3.IN_TZ + 1] = ipos
    inp[:, K3.IN_TVX : K3.IN_TVZ + 1] = ivel
    inp[:, K3.IN_RP] = R_P
    inp[:, K3.IN_HP] = H
    inp[:, K3.IN_MARGIN] = k
    inp[:, K3.IN_N] = N
    inp[:, K3.IN_K] = Kw
    inp[:, K3.IN_ALIM] = a_lim
    # tiles of encounters of similar length (the straight-line time to the goal), so that a tile's
    # encounters end at about the same time; every result is put back in its place below
    course = np.sqrt(np.sum((gl - pos) ** 2, axis=1))
    order = np.argsort(course / np.sqrt(np.sum(vel * vel, axis=1)), kind="stable")
    inp = np.ascontiguousarray(inp[order])
    S = np.zeros((M, K3.S_COLUMNS))
    S[:, K3.S_PX : K3.S_PZ + 1] = inp[:, K3.IN_PX : K3.IN_PZ + 1]
    S[:, K3.S_VX : K3.S_VZ + 1] = inp[:, K3.IN_VX : K3.IN_VZ + 1]
    S[:, K3.S_TX : K3.S_TZ + 1] = inp[:, K3.IN_TX : K3.IN_TZ + 1]
    S[:, K3.S_SIDE] = -1.0
    S[:, K3.S_LZ] = -1.0
    S[:, K3.S_N] = np.nan
    S[:, K3.S_FIRST_N] = np.nan
    S[:, K3.S_XI0] = np.nan
    S[:, K3.S_MIN_SEP2] = np.inf
    S[:, K3.S_MIN_H2] = np.inf
    S[:, K3.S_ARRIVAL] = np.nan
    Si = np.zeros((M, K3.SI_COLUMNS), dtype=np.int64)
    Si[:, K3.SI_ACTIVE] = 1
    # the same state as a structure of arrays for the vectorised passes (rows of F and I), and the
    # inputs they read (rows of G)
    F = np.ascontiguousarray(S.T)
    I = np.ascontiguousarray(Si.T)
    R_o, H_o = inp[:, K3.IN_RP], inp[:, K3.IN_HP]
    course_o = course[order]
    G = np.stack([inp[:, K3.IN_GX], inp[:, K3.IN_GY], inp[:, K3.IN_GZ], inp[:, K3.IN_TVX], inp[:, K3.IN_TVY],
                  inp[:, K3.IN_TVZ], R_o, H_o, inp[:, K3.IN_MARGIN] * R_o, R_o / H_o, H_o / R_o, inp[:, K3.IN_ALIM],
                  np.divide(1.0, course_o, out=np.zeros(M), where=course_o > 0), inp[:, K3.IN_PX],
                  inp[:, K3.IN_PY], inp[:, K3.IN_PZ]])
    dt, t_max = simulation.dt, simulation.t_max
    n_steps = int(math.ceil(t_max / dt - 1e-9))
    rec_row = np.full(M, -1, dtype=np.int64)
    rec_row[rec] = np.arange(rec.size)
    rec_row = rec_row[order]
    X = np.zeros((3, M), dtype=np.int64)  # scratch (the flag for pass C), the recorded row, the lane's origin
    X[1] = rec_row
    X[2] = np.arange(M)
    rec_Y = np.zeros((rec.size, n_steps + 1, 12))
    rec_mode = np.zeros((rec.size, n_steps + 1), dtype=np.int8)
    rec_a = np.zeros((rec.size, n_steps + 1))
    law_pn = navigation.law is NavigationLaw.PN
    plane_code = AVOIDANCE_PLANES.index(plane)  # kernels3d.PLANE_ANY, PLANE_HORIZONTAL, PLANE_VERTICAL
    tile = DEFAULT_TILE_SIZE_3D
    starts = np.arange(0, M, tile, dtype=np.int64)
    ends = np.minimum(starts + tile, M)
    for c in range(0, starts.size, TILES_PER_CALL):
        lo, hi = starts[c : c + TILES_PER_CALL], ends[c : c + TILES_PER_CALL]
        chunk = numba.set_parallel_chunksize(1)
        try:
            K3.run_3d(lo, hi, np.zeros(lo.size, dtype=np.int64), inp, S, Si, *F, *I, *G, *X, t_max,
                      bool(exact_only or plane_code != K3.PLANE_ANY),
                      gate[0] * gate[0], n_steps, dt, law_pn, float(navigation.gain),
                      float(navigation.max_turn_rate), float(navigation.goal_tolerance), bool(avoidance), gate[0],
                      gate[1], plane_code, cylinder, vz_lim, az_lim, rec_Y, rec_mode, rec_a)
        finally:
            numba.set_parallel_chunksize(chunk)
        if progress is not None:
            progress(int(hi[-1]), M)
    # the tiles sorted their lanes (X[2]: where each lane came from), and the encounters were sorted
    # (order): put every one back in its place
    S = np.empty((M, K3.S_COLUMNS))
    Si = np.empty((M, K3.SI_COLUMNS), dtype=np.int64)
    S[order[X[2]]] = F.T
    Si[order[X[2]]] = I.T
    steps = Si[:, K3.SI_STEPS].copy()
    trajectories = _trajectories(rec, steps[rec], rec_Y, rec_mode, rec_a, n_steps, dt, t_max)
    min_sep = np.sqrt(S[:, K3.S_MIN_SEP2])
    los = Si[:, K3.SI_CYL_LOS].astype(bool) if cylinder else loss_of_separation(min_sep, R_P)
    vx, vy, vz = S[:, K3.S_VX], S[:, K3.S_VY], S[:, K3.S_VZ]
    return SimulationResult(
        policy="pncag" if avoidance else "none",
        safety_radius=R_P.copy(),
        min_separation=min_sep,
        t_min_separation=S[:, K3.S_T_MIN].copy(),
        avoidance_time=S[:, K3.S_AVOID_T].copy(),
        avoidance_entries=Si[:, K3.SI_ENTRIES].copy(),
        avoidance_exits=Si[:, K3.SI_EXITS].copy(),
        accel_integral=S[:, K3.S_A_INT].copy(),
        max_accel=S[:, K3.S_MAX_A].copy(),
        max_avoidance_accel=S[:, K3.S_MAX_A_AVOID].copy(),
        max_cross_track=S[:, K3.S_MAX_XT].copy(),
        arrival_time=S[:, K3.S_ARRIVAL].copy(),
        final_speed=np.sqrt(vx * vx + vy * vy + vz * vz),
        nav_constant=S[:, K3.S_FIRST_N].copy(),
        xi_0=S[:, K3.S_XI0].copy(),
        theta_travel=S[:, K3.S_TRAVEL].copy(),
        gain_fallbacks=Si[:, K3.SI_FALLBACKS].copy(),
        well_clear_violation=Si[:, K3.SI_HWC].astype(bool),
        steps=steps,
        end_time=S[:, K3.S_END_T].copy(),
        decisions=int(steps.sum()),
        trajectories=trajectories,
        half_height=H.copy(),
        min_horizontal_separation=np.sqrt(S[:, K3.S_MIN_H2]),
        vertical_separation_at_min=S[:, K3.S_Z_AT_MIN].copy(),
        cylinder_los=los,
        cylinder_nmac=Si[:, K3.SI_CYL_NMAC].astype(bool),
    )


#: The engines :func:`compile_engine` can compile: the planar batch engine, the 3-D one, the sampled-trajectory one
ENGINE_PARTS = ("planar", "3d", "sampled")


def compile_engine(parts=ENGINE_PARTS) -> float:
    """Run the engines named in ``parts`` (:data:`ENGINE_PARTS`, default all) once on a tiny batch; returns
    the seconds it took.

    On a machine without numba's on-disk cache for this version this is the
    compile time; afterwards it is the time to load the cache.
    """
    unknown = sorted(set(parts) - set(ENGINE_PARTS))
    if unknown:
        raise InputError(f"parts: expected some of {', '.join(ENGINE_PARTS)}, found {unknown}")
    t0 = time.perf_counter()
    if "planar" in parts:
        simulate_batch([[0.0, 0.0]], [[0.0, 100.0]], [[0.0, 5000.0]], [[-2000.0, 2500.0]], [[100.0, 0.0]],
                       simulation=SimulationConfig(dt=0.5, t_max=5.0))
        simulate_batch([[0.0, 0.0]], [[0.0, 100.0]], [[0.0, 5000.0]], [[-2000.0, 2500.0]], [[100.0, 0.0]],
                       GuidanceConfig(gain=PaperOptimalGain(0.5)), simulation=SimulationConfig(dt=0.5, t_max=5.0))
    if "3d" in parts:
        simulate_batch([[0.0, 0.0, 0.0]], [[0.0, 100.0, 0.0]], [[0.0, 5000.0, 0.0]], [[-2000.0, 2500.0, 50.0]],
                       [[100.0, 0.0, -1.0]], GuidanceConfig(half_height=100.0),
                       simulation=SimulationConfig(dt=0.5, t_max=5.0))
    if "sampled" not in parts:
        return time.perf_counter() - t0
    from ..model.intruders import SampledTrajectories
    from .sampled import simulate_sampled

    t = np.arange(6.0)[None, :, None]
    own = SampledTrajectories(np.array([0.0, 100.0, 0.0]) * t, np.tile([0.0, 100.0, 0.0], (1, 6, 1)))
    intr = SampledTrajectories(np.array([-2000.0, 2500.0, 50.0]) + np.array([100.0, 0.0, -1.0]) * t,
                               np.tile([100.0, 0.0, -1.0], (1, 6, 1)))
    simulate_sampled(own, intr, guidance=GuidanceConfig(half_height=100.0), simulation=SimulationConfig(dt=0.5, t_max=5.0))
    return time.perf_counter() - t0
