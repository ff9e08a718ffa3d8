"""Navigation constant: convergence bound and optimal value (secs. 3-4 of [1]_).

With a constant navigation constant ``N``, (15) gives
``psi_rel - N theta = const`` (30); the heading error ``xi = theta - psi_rel``
falls from ``xi_0`` to 0 while theta travels ``xi_0 / (N - 1)``, so the
cost (19) is

.. math::

    J(N) = |\\xi_0| \\frac{K + (1-K) N^2}{N - 1}

whose minimum over ``N > 1`` is :func:`closed_form_optimum`,
``N* = 1 + 1/sqrt(1 - K)``, whatever the obstacle's velocity
(docs/paper-notes.md, note 9). The paper's necessary conditions (33)-(34) give the same
value only when ``mu = 0``; :func:`paper_optimal_nav_constant` solves them as
printed. The difference comes from the costates: the velocity components
``v_r``, ``v_theta`` enter neither the cost (19) nor the terminal condition
``psi_rel(theta_f) = theta_f`` and are free at ``theta_f``, so their costates
vanish (``A = 0`` in (27)); and ``lambda_psi(theta_f)`` is the multiplier of
that terminal condition, not 0 as (25) prints. With those two corrections
the transversality condition ``H(theta_f) = lambda_psi`` gives ``N*``.

References
----------
.. [1] S.-C. Han and H. Bang, "Proportional navigation-based optimal collision
   avoidance for UAVs", 2004.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple, Union

import numpy as np
from scipy.optimize import brentq

from .errors import InputError
from .geometry import wrap_angle

__all__ = [
    "DEFAULT_NAV_CONSTANT",
    "DirectOptimalGain",
    "FixedGain",
    "Gain",
    "PaperOptimalGain",
    "ConvergenceError",
    "NoOptimalGainError",
    "PaperOptimum",
    "check_nav_constant",
    "check_weight",
    "closed_form_optimum",
    "constant_gain_cost",
    "paper_optimal_nav_constant",
    "paper_residual",
    "root_grid",
    "ROOT_GRID_POINTS",
]


class ConvergenceError(InputError):
    """A navigation constant that violates the convergence condition (10)."""


class NoOptimalGainError(InputError):
    """Eqs. (33)-(34) have no root with N > 1 for the given geometry."""


def check_nav_constant(N: float, name: str = "nav_constant") -> float:
    """Return ``N`` as float, or raise :class:`ConvergenceError` unless ``N > 1``.

    By (9), ``xi_dot = (1 - N) theta_dot``; the heading error converges only
    for ``N > 1`` (10).
    """
    value = float(N)
    if not math.isfinite(value) or value <= 1.0:
        raise ConvergenceError(
            f"{name}: expected a navigation constant N > 1 (convergence condition, eq. (10)), found {N!r}"
        )
    return value


def check_weight(K: float, name: str = "weight_K") -> float:
    """Return ``K`` as float, or raise ``ValueError`` unless ``0 <= K < 1``.

    ``K = 1`` removes the control effort from (19) and makes (33) singular.
    """
    value = float(K)
    if not math.isfinite(value) or not 0.0 <= value < 1.0:
        raise InputError(f"{name}: expected a cost weight K in [0, 1) (eqs. (19), (33)), found {K!r}")
    return value


#: N used when no other is given: the classic PN value. It satisfies (10), is the optimum of (19) for
#: K = 0.75, and being above 2 it lets the command fall to zero as the relative path grazes the circle.
DEFAULT_NAV_CONSTANT = 3.0


@dataclass(frozen=True)
class FixedGain:
    """A constant navigation constant ``N > 1`` (10), the same in every avoidance episode."""

    nav_constant: float = DEFAULT_NAV_CONSTANT

    def __post_init__(self) -> None:
        object.__setattr__(self, "nav_constant", check_nav_constant(self.nav_constant))


@dataclass(frozen=True)
class PaperOptimalGain:
    """N from the paper's optimality conditions (33)-(34) for the cost weight ``K``.

    It is solved afresh at the start of each avoidance episode from the geometry at that moment, as
    sec. 4 of the paper intends (:func:`paper_optimal_nav_constant`). Where (33)-(34) have no root with
    ``N > 1``, the episode flies the direct optimum ``1 + 1/sqrt(1 - K)`` instead, and the episode is
    counted as a fallback; every simulator does the same (see :mod:`pncag.core.supervisor`).
    """

    weight: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "weight", check_weight(self.weight))


@dataclass(frozen=True)
class DirectOptimalGain:
    """The minimiser of the constant-N cost (19), ``N* = 1 + 1/sqrt(1 - K)`` (:func:`closed_form_optimum`)."""

    weight: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "weight", check_weight(self.weight))

    @property
    def nav_constant(self) -> float:
        return closed_form_optimum(self.weight)


#: The choice of navigation constant, one type across the library, the CLI and the scenario files.
Gain = Union[FixedGain, PaperOptimalGain, DirectOptimalGain]


def closed_form_optimum(K: float) -> float:
    """Minimiser of :func:`constant_gain_cost` over ``N > 1``: ``1 + 1/sqrt(1-K)``."""
    K = check_weight(K)
    return 1.0 + 1.0 / math.sqrt(1.0 - K)


def constant_gain_cost(K: float, N: float, xi_0: float) -> float:
    """Cost (19) for a constant N: ``|xi_0| (K + (1-K) N^2) / (N - 1)``."""
    return abs(xi_0) * (K + (1.0 - K) * N * N) / (N - 1.0)


class PaperOptimum(NamedTuple):
    """Root of eqs. (33)-(34).

    Attributes
    ----------
    N : float
        Navigation constant.
    theta_f : float
        Final direction of the avoidance vector (34) [rad].
    mu : float
        ``v_T cos(theta_f - psi_T) / v_rel`` at that root.
    residual : float
        ``|N - rhs(33)|`` at the returned N.
    roots : tuple of float
        Every root found with ``1 < N``; ``N`` is the one of least cost (19).
    """

    N: float
    theta_f: float
    mu: float
    residual: float
    roots: tuple[float, ...]


#: Points of the logarithmic grid of ``N - 1`` on which roots of (33)-(34) are bracketed.
ROOT_GRID_POINTS = 4000


def root_grid(n_hi: float) -> np.ndarray:
    """``N`` values ``1 + exp(linspace(log 1e-4, log(n_hi - 1)))`` used to bracket roots."""
    return 1.0 + np.exp(np.linspace(math.log(1e-4), math.log(n_hi - 1.0), ROOT_GRID_POINTS))


def _theta_f(N: float, theta_0: float, xi_0: float) -> float:
    # (34) theta_f = (N theta_0 - psi_rel_0) / (N - 1) = theta_0 + xi_0 / (N - 1)
    return theta_0 + xi_0 / (N - 1.0)


def _rhs33(N, K, theta_0, xi_0, rel_speed, obstacle_speed, obstacle_heading):
    theta_f = _theta_f(N, theta_0, xi_0)
    mu = obstacle_speed * math.cos(theta_f - obstacle_heading) / rel_speed
    # (33) N = 1 - mu + sqrt(K / (1 - K) + (1 - mu)^2)   (the + root; the - root is <= 0)
    return 1.0 - mu + math.sqrt(K / (1.0 - K) + (1.0 - mu) ** 2), theta_f, mu


def paper_residual(
    N: float, K: float, theta_0: float, psi_rel_0: float, rel_speed: float, obstacle_speed: float, obstacle_heading: float
) -> float:
    """``N - rhs(33)`` with theta_f from (34); zero at a root."""
    xi_0 = float(wrap_angle(theta_0 - psi_rel_0))
    rhs, _, _ = _rhs33(N, K, theta_0, xi_0, rel_speed, obstacle_speed, obstacle_heading)
    return N - rhs


def paper_optimal_nav_constant(
    K: float,
    theta_0: float,
    psi_rel_0: float,
    rel_speed: float,
    obstacle_speed: float,
    obstacle_heading: float,
) -> PaperOptimum:
    """Solve (33) and (34) jointly for ``N > 1``.

    Parameters
    ----------
    K : float
        Cost weight in [0, 1).
    theta_0 : float
        Direction of the avoidance vector at the start of avoidance [rad].
    psi_rel_0 : float
        Direction of ``v_rel`` then [rad].
    rel_speed : float
        ``|v_rel|`` [m/s] (constant under the law).
    obstacle_speed, obstacle_heading : float
        ``v_T`` [m/s] and ``psi_T`` [rad].

    Notes
    -----
    Angles enter only through ``xi_0 = wrap(theta_0 - psi_rel_0)`` and
    ``theta_f - psi_T``, so a rotated scene gives the same N
    (docs/paper-notes.md, note 8). As ``N -> 1`` theta_f runs off to infinity and ``mu``
    oscillates, so there can be several roots; they are bracketed on a
    logarithmic grid of ``N - 1`` from 1e-4 to beyond the largest possible
    right-hand side, refined with Brent's method, and the one of least cost
    (19) is returned. Raises :class:`NoOptimalGainError` if there is none.
    """
    K = check_weight(K)
    if not rel_speed > 0.0:
        raise NoOptimalGainError(f"rel_speed: expected |v_rel| > 0 for (33), found {rel_speed!r}")
    xi_0 = float(wrap_angle(theta_0 - psi_rel_0))
    args = (K, theta_0, xi_0, rel_speed, obstacle_speed, obstacle_heading)
    mu_max = abs(obstacle_speed) / rel_speed
    n_hi = 2.0 + 2.0 * (1.0 + mu_max) + math.sqrt(K / (1.0 - K))

    def f(N: float) -> float:
        return N - _rhs33(N, *args)[0]

    grid = root_grid(n_hi)
    values = np.array([f(float(n)) for n in grid])
    roots = []
    for i in np.flatnonzero(np.sign(values[:-1]) * np.sign(values[1:]) <= 0):
        a, b = float(grid[i]), float(grid[i + 1])
        if values[i] == 0.0:
            roots.append(a)
            continue
        if values[i + 1] == 0.0:
            continue  # picked up as the left end of the next interval
        roots.append(brentq(f, a, b, xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=200))
    if not roots:
        raise NoOptimalGainError(
            "eqs. (33)-(34) have no root with N > 1 (eq. (10)) for this geometry "
            f"(K = {K}, xi_0 = {xi_0:.6g} rad, v_T/v_rel = {mu_max:.6g}); "
            "give nav_constant instead or a larger K"
        )
    costs = [constant_gain_cost(K, n, xi_0) for n in roots]
    N = float(roots[int(np.argmin(costs))])
    rhs, theta_f, mu = _rhs33(N, *args)
    return PaperOptimum(N=N, theta_f=float(wrap_angle(theta_f)), mu=mu, residual=abs(N - rhs), roots=tuple(roots))
