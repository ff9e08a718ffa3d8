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
from ..core.navigation import NavigationLaw
from . import kernels as K_
from .result import SimulationResult, Trajectories
from ..model import (
    DEFAULT_NAV_CONSTANT,
    DEFAULT_SAFETY_RADIUS,
    NavigationConfig,
    SimulationConfig,
    MemoryEstimateError,
    check_memory_need,
    check_per_encounter,
    check_vectors,
)

__all__ = ["MemoryEstimateError", "simulate_batch", "memory_estimate", "check_memory", "compile_engine"]

#: encounters per tile: a tile's working set (about 400 bytes per encounter) stays in a core's L2 cache
DEFAULT_TILE_SIZE = 1024
#: tiles per compiled call; progress is reported and an interrupt taken between calls
TILES_PER_CALL = 64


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


def simulate_batch(
    ownship_position,
    ownship_velocity,
    goal,
    intruder_position,
    intruder_velocity,
    *,
    safety_radius=DEFAULT_SAFETY_RADIUS,
    nav_constant=None,
    weight=None,
    accel_limit=None,
    navigation: NavigationConfig | None = None,
    simulation: SimulationConfig | None = None,
    avoidance: bool = True,
    record=None,
    progress: Callable[[int, int], None] | None = None,
    tile_size: int = DEFAULT_TILE_SIZE,
) -> SimulationResult:
    """Simulate ``M`` encounters at once with the compiled engine.

    Parameters
    ----------
    ownship_position, ownship_velocity, goal, intruder_position, intruder_velocity : array_like, shape (M, 2)
        Initial states [m, m/s] and goals [m].
    safety_radius : float or array_like, shape (M,)
        ``R_P`` [m].
    nav_constant : float or array_like, shape (M,), optional
        N > 1 (10); default 3.
    weight : float or array_like, shape (M,), optional
        K in [0, 1): N from (33)-(34) at the start of each avoidance
        episode (the direct optimum where they have no root, as in
        :mod:`pncag.core.supervisor`). Excludes ``nav_constant``.
    accel_limit : float or array_like, shape (M,), optional
        ``|a|`` limit [m/s^2]; None or inf for none.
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
    ValueError
        For arrays of the wrong shape, non-finite values or values out of
        range, each naming the argument and the first bad row.
    MemoryEstimateError
        If the estimated memory exceeds the memory available, before
        anything is allocated.
    """
    navigation = navigation or NavigationConfig()
    simulation = simulation or SimulationConfig()
    if np.ndim(ownship_position) == 2 and np.shape(ownship_position)[1] == 3:
        raise InputError("ownship_position: expected planar encounters, shape (M, 2): the compiled engine flies "
                         "2-D encounters; fly 3-D ones with pncag.sim.loop.simulate")
    pos = check_vectors("ownship_position", ownship_position, None)
    M = pos.shape[0]
    if M == 0:
        raise InputError("ownship_position: expected at least one encounter, found 0 rows")
    vel = check_vectors("ownship_velocity", ownship_velocity, M)
    gl = check_vectors("goal", goal, M)
    ipos = check_vectors("intruder_position", intruder_position, M)
    ivel = check_vectors("intruder_velocity", intruder_velocity, M)
    speed = np.hypot(vel[:, 0], vel[:, 1])
    if (speed == 0).any():
        raise InputError(f"ownship_velocity: expected a non-zero ownship speed, found 0 at row {int(np.argmin(speed))}")
    R_P = check_per_encounter("safety_radius", safety_radius, M, lambda a: np.isfinite(a) & (a > 0), "a safety radius > 0 m")
    if nav_constant is not None and weight is not None:
        raise InputError("nav_constant, weight: expected at most one of them, found both")
    N = check_per_encounter(
        "nav_constant", DEFAULT_NAV_CONSTANT if nav_constant is None else nav_constant, M,
        lambda a: np.isfinite(a) & (a > 1), "N > 1 (convergence condition, eq. (10))",
    )
    Kw = np.full(M, np.nan)
    if weight is not None:
        Kw = check_per_encounter("weight", weight, M, lambda a: np.isfinite(a) & (a >= 0) & (a < 1), "K in [0, 1)")
    a_lim = check_per_encounter(
        "accel_limit", np.inf if accel_limit is None else accel_limit, M,
        lambda a: ~np.isnan(a) & (a > 0), "an acceleration limit > 0 m/s^2 (None for none)",
    )
    rec = np.arange(M) if record is True else np.unique(np.asarray([] if record is None else record, dtype=np.int64))
    if rec.size and (rec.min() < 0 or rec.max() >= M):
        raise InputError(f"record: expected encounter indices in [0, {M}), found {rec.min()}..{rec.max()}")
    if int(tile_size) < 1:
        raise InputError(f"tile_size: expected an integer >= 1, found {tile_size!r}")

    dt, t_max = simulation.dt, simulation.t_max
    n_steps = int(math.ceil(t_max / dt - 1e-9))
    check_memory(M, n_steps, rec.size)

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
                         rec_Y, rec_mode, rec_a)
        finally:
            numba.set_parallel_chunksize(chunk)
        if progress is not None:
            progress(int(hi[-1]), M)
    # the tiles moved finished encounters behind active ones: put every encounter back in its place
    order = np.empty(M, dtype=np.int64)
    order[I[K_.I_ORIG]] = np.arange(M)
    F = F[:, order]
    I = I[:, order]

    samples = I[K_.I_STEPS, rec] + 1  # the samples of an encounter: one more than its steps
    for row, n in enumerate(samples):
        rec_Y[row, n:] = np.nan
        rec_a[row, n:] = np.nan
    trajectories = None
    if rec.size:
        trajectories = Trajectories(index=rec.copy(), t=_sample_times(n_steps + 1, dt, t_max), state=rec_Y,
                                    mode=rec_mode, accel=rec_a, samples=samples)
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


def compile_engine() -> float:
    """Run the engine once on a tiny batch; returns the seconds it took.

    On a machine without numba's on-disk cache for this version this is the
    compile time; afterwards it is the time to load the cache.
    """
    t0 = time.perf_counter()
    simulate_batch([[0.0, 0.0]], [[0.0, 100.0]], [[0.0, 5000.0]], [[-2000.0, 2500.0]], [[100.0, 0.0]],
                   simulation=SimulationConfig(dt=0.5, t_max=5.0))
    simulate_batch([[0.0, 0.0]], [[0.0, 100.0]], [[0.0, 5000.0]], [[-2000.0, 2500.0]], [[100.0, 0.0]],
                   weight=0.5, simulation=SimulationConfig(dt=0.5, t_max=5.0))
    return time.perf_counter() - t0
