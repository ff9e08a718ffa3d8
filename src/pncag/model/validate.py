"""Validation rules of the model, stated once.

Every public constructor (the option dataclasses, :class:`~pncag.model.encounter.Encounter`, the
batch engine, the policy simulator, the scenario files and the CLI options) checks its numbers through
these functions, so that one rule gives one message: the name of the field or option, what was
expected and what was found.
"""

from __future__ import annotations

import math

import numpy as np
from ..core.errors import InputError

__all__ = ["MemoryEstimateError", "check_at_least_zero", "check_graze_tolerance", "check_resolution_margin", "available_memory", "check_memory_need", "check_count", "check_seed", "check_per_encounter", "check_positive", "check_vector", "check_vectors"]


class MemoryEstimateError(InputError):
    """A run whose memory estimate exceeds what the machine has available."""


def available_memory() -> int:
    """Bytes of memory available to a new allocation without swapping (psutil, on every platform)."""
    import psutil

    return int(psutil.virtual_memory().available)


def check_memory_need(what: str, need_bytes: int, advice: str) -> int:
    """Raise :class:`MemoryEstimateError` unless ``need_bytes`` fit in 80 % of the available memory.

    Called before anything large is allocated, so that a run that cannot fit fails at once with a message
    (``what``: the run; ``advice``: what to change) instead of numpy's allocation error or the swap.
    """
    have = available_memory()
    if need_bytes > 0.8 * have:
        raise MemoryEstimateError(
            f"{what}: expected a memory estimate within 80 % of the {have / 2**20:.0f} MiB available, "
            f"found {need_bytes / 2**20:.0f} MiB; {advice}"
        )
    return int(need_bytes)


def check_positive(name: str, value: float, expected: str = "a finite number > 0") -> float:
    """``value`` as a float, or an InputError naming ``name`` (and saying ``expected``) unless it is finite and > 0."""
    value = float(value)
    if not math.isfinite(value) or value <= 0.0:
        raise InputError(f"{name}: expected {expected}, found {value:g}")
    return value


def check_at_least_zero(name: str, value, expected: str) -> float:
    """``value`` as a float, or an InputError naming ``name`` unless it is >= 0 (``inf`` included)."""
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name}: expected {expected}, found {value!r}") from None
    if math.isnan(value) or value < 0.0:
        raise InputError(f"{name}: expected {expected}, found {value:g}")
    return value


def _check_between(name: str, value, low: float, high: float, expected: str) -> float:
    """``value`` as a float in [``low``, ``high``]; the error names ``name`` and what was ``expected``."""
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name}: expected {expected}, found {value!r}") from None
    if not low <= value <= high:
        raise InputError(f"{name}: expected {expected}, found {value:g}")
    return value


def check_resolution_margin(value) -> float:
    """A resolution margin, the factor on the volume a method resolves against: a number in [1, 2]."""
    return _check_between("resolution_margin", value, 1.0, 2.0, "a factor in [1, 2]")


def check_graze_tolerance(value) -> float:
    """(R5)'s graze tolerance, a fraction of the law's radius: a number in [0, 0.5]."""
    return _check_between("graze_tolerance", value, 0.0, 0.5, "a fraction in [0, 0.5] of the law's radius")


#: The largest protection radius or half-height the package takes [m]: 1,000 km
MAX_LENGTH = 1e6


def check_length(name: str, value: float, expected: str) -> float:
    """A length of the protection volume: finite, > 0 and at most :data:`MAX_LENGTH`."""
    value = check_positive(name, value, expected)
    if value > MAX_LENGTH:
        raise InputError(f"{name}: expected {expected} of at most {MAX_LENGTH:g} m, found {value:g}")
    return value


def check_count(name: str, value, minimum: int = 1, what: str = "encounters", maximum: int | None = None,
                why: str = "") -> int:
    """``value`` as an int, or an InputError naming ``name`` unless it is a whole number >= ``minimum`` (and
    <= ``maximum``, if given; ``why`` gives the reason of that limit in the message)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise InputError(f"{name}: expected a whole number of {what} >= {minimum}, found {value!r}")
    if maximum is not None and value > maximum:
        reason = f" ({why})" if why else ""
        raise InputError(f"{name}: expected at most {maximum} {what}{reason}, found {value!r}")
    return int(value)


def check_seed(name: str, value) -> int:
    """``value`` as an int, or an InputError naming ``name`` unless it is a whole number >= 0 (a seed of
    :func:`numpy.random.default_rng`)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
        raise InputError(f"{name}: expected a seed, a whole number >= 0, found {value!r}")
    return int(value)


def check_per_encounter(name: str, value, M: int, check, expected: str) -> np.ndarray:
    """``value`` (a number, or one per encounter) as a float array of shape (M,), or an InputError naming
    ``name``, the shape, or the first element for which ``check(array)`` is False and what was ``expected``."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(M, float(arr))
    if arr.shape != (M,):
        raise InputError(f"{name}: expected a number or an array of shape ({M},), found shape {arr.shape}")
    bad = ~check(arr)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise InputError(f"{name}: expected {expected}, found {float(arr[i])!r} at index {i}")
    return arr


def check_vectors(name: str, value, M: int | None = None, dims: tuple[int, ...] = (2,)) -> np.ndarray:
    """``value`` as a contiguous float array of shape (M, D), D in ``dims`` (any M if None), or a ValueError
    naming ``name``, the shape expected and found, or the first row that is not finite."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim != 2 or arr.shape[1] not in dims or (M is not None and arr.shape[0] != M):
        rows = M if M is not None else "M"
        want = " or ".join(f"({rows}, {d})" for d in dims)
        raise InputError(f"{name}: expected an array of shape {want}, found shape {arr.shape}")
    bad = ~np.isfinite(arr).all(axis=1)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise InputError(f"{name}: expected finite numbers, found {arr[i].tolist()} at row {i} ({int(bad.sum())} rows)")
    return np.ascontiguousarray(arr)


def check_vector(name: str, value, dims: tuple[int, ...] = (2,)) -> tuple[float, ...]:
    """``value`` as a tuple of floats, or a ValueError naming ``name`` unless it is D finite numbers, D in
    ``dims``."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim != 1 or arr.shape[0] not in dims:
        want = " or ".join(str(d) for d in dims)
        raise InputError(f"{name}: expected a vector of {want} numbers, found shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name}: expected finite numbers, found {arr.tolist()}")
    return tuple(float(x) for x in arr)
