"""What a campaign flies: its configuration, validated once, the robust margin of pncag-margin, and the
room it takes on the disk and in memory."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import pandas as pd

from ...core.constants import DMOD, G0, ZTHR
from ...core.errors import InputError
from ...core.gains import FixedGain
from ...core.guidance3d import inflated_margin
from ...model.options import DEFAULT_NAV_CONSTANT, DEFAULT_WEIGHT, GuidanceConfig
from ...model.surveillance import SURVEILLANCE, Surveillance, track_uncertainty
from ...policies.registry import default_methods, read_method_file, resolve
from ...scenarios.encounter_model import EMPTY_RULES, PRIORS, ZERO_BIN_RULES

#: the methods a campaign flies when it is given none (:data:`pncag.policies.registry.DEFAULTS`)
DEFAULT_METHODS = default_methods("campaign")
#: intruder accelerations the robust margin covers [m/s^2]: 0.25 g horizontally, 0.1 g vertically
MANOEUVRE_H, MANOEUVRE_V = 0.25 * G0, 0.1 * G0
#: the ownship's response time the robust margin covers [s]
RESPONSE_TIME = 2.0
#: the standard deviations of the tracker's error the robust margin covers
K_SIGMA = 3.0


def robust_margin(surveillance: Surveillance, radius: float, half_height: float) -> tuple[float, float, float]:
    """The margin of ``pncag-margin``: ``(k, delta_h, delta_v)``.

    The cylinder is inflated by what the law cannot know:

    ``delta = K_SIGMA sigma + a_max (lag + RESPONSE_TIME^2 / 2)`` on each axis,

    ``sigma`` the tracker's position error and ``lag`` its error per unit of intruder acceleration, both
    at the oldest an estimate gets (:func:`~pncag.model.surveillance.track_uncertainty`), and ``a_max``
    the intruder's acceleration (:data:`MANOEUVRE_H`, :data:`MANOEUVRE_V`): how far it can move off its
    predicted path before the tracker shows it and the ownship has responded. ``k`` is the margin of the
    law's ellipsoid around the inflated cylinder (:func:`~pncag.core.guidance3d.inflated_margin`).
    """
    u = track_uncertainty(surveillance)
    d_h = K_SIGMA * u["sigma_h"] + MANOEUVRE_H * (u["lag_h"] + 0.5 * RESPONSE_TIME ** 2)
    d_v = K_SIGMA * u["sigma_v"] + MANOEUVRE_V * (u["lag_v"] + 0.5 * RESPONSE_TIME ** 2)
    return inflated_margin(radius, half_height, d_h, d_v), d_h, d_v


@dataclass(frozen=True)
class CampaignConfig:
    """What a campaign flies (see the module docs). SI units."""

    model: str
    n: int
    seed: int
    methods: tuple[str, ...] = DEFAULT_METHODS
    surveillance: tuple[str, ...] = ("perfect",)
    chunk: int = 5000
    duration: float = 90.0
    t_ca: float = 60.0
    dt: float = 0.1
    safety_radius: float = DMOD
    half_height: float = ZTHR
    accel_limit: float = 0.25 * G0
    nav_constant: float = DEFAULT_NAV_CONSTANT
    weight: float = DEFAULT_WEIGHT
    prior: str = "zero"
    empty: str = "first-bin"
    zero_bins: str = "zero"
    #: TOML method files (:func:`pncag.policies.registry.read_method_file`) whose methods it flies; read
    #: again wherever a chunk is flown (a Dask worker has its own table)
    method_files: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "method_files", tuple(self.method_files))
        self.load_methods()
        if isinstance(self.n, bool) or int(self.n) != self.n or not 1 <= self.n <= 100_000_000:
            raise InputError(f"n: expected a whole number of encounters in [1, 1e8], found {self.n!r}")
        if isinstance(self.seed, bool) or int(self.seed) != self.seed or self.seed < 0:
            raise InputError(f"seed: expected a whole number >= 0, found {self.seed!r}")
        if isinstance(self.surveillance, str):
            object.__setattr__(self, "surveillance", (self.surveillance,))
        object.__setattr__(self, "methods", tuple(self.methods))
        object.__setattr__(self, "surveillance", tuple(self.surveillance))
        if not self.surveillance or len(set(self.surveillance)) != len(self.surveillance):
            raise InputError(f"surveillance: expected each of {', '.join(SURVEILLANCE)} at most once, found "
                             f"{list(self.surveillance)}")
        for kind in self.surveillance:
            if kind not in SURVEILLANCE:
                raise InputError(f"surveillance: expected one of {', '.join(SURVEILLANCE)}, found {kind!r}")
        if not self.methods:
            raise InputError("methods: expected at least one method, found none")
        if len(set(self.methods)) != len(self.methods):
            raise InputError(f"methods: expected each method once, found {list(self.methods)}")
        for m in self.methods:
            try:
                spec = resolve(m, "campaign")
            except InputError as exc:
                raise InputError(f"methods: {str(exc).removeprefix('method: ')}") from None
            if 3 not in spec.dimensions:
                raise InputError(f"methods: expected methods with a 3-D form (the encounter model is 3-D), found {m!r}, "
                                 f"which flies in {', '.join(f'{d}-D' for d in spec.dimensions)} only")
        if isinstance(self.chunk, bool) or int(self.chunk) != self.chunk or not 1 <= self.chunk <= 100_000:
            raise InputError(f"chunk: expected a whole number of encounters in [1, 100000], found {self.chunk!r}")
        if not (math.isfinite(self.duration) and self.duration == int(self.duration) and 2 <= self.duration <= 3600):
            raise InputError(f"duration: expected a whole number of seconds in [2, 3600], found {self.duration!r}")
        if not (math.isfinite(self.t_ca) and self.t_ca == int(self.t_ca) and 1 <= self.t_ca <= self.duration - 1):
            raise InputError(f"t_ca: expected a whole number of seconds in [1, duration - 1 = {self.duration - 1:g}], "
                             f"found {self.t_ca!r}")
        for name, rules in (("prior", PRIORS), ("empty", EMPTY_RULES), ("zero_bins", ZERO_BIN_RULES)):
            if getattr(self, name) not in rules:
                raise InputError(f"{name}: expected one of {', '.join(rules)}, found {getattr(self, name)!r}")
        if not (0 < self.dt <= 1.0 and abs(round(1.0 / self.dt) * self.dt - 1.0) < 1e-12):
            raise InputError(f"dt: expected a step in (0, 1] s that divides 1 s, found {self.dt!r}")
        for name in ("safety_radius", "half_height", "accel_limit"):
            x = getattr(self, name)
            if not (math.isfinite(x) and x > 0):
                raise InputError(f"{name}: expected a number > 0, found {x!r}")
        if not self.nav_constant > 1:
            raise InputError(f"nav_constant: expected N > 1 (eq. (10)), found {self.nav_constant!r}")
        if not 0 <= self.weight < 1:
            raise InputError(f"weight: expected K in [0, 1), found {self.weight!r}")
        self.guidance()  # the guidance options, checked where they are defined

    def load_methods(self) -> None:
        """Add the methods of :attr:`method_files` to this process's table."""
        for path in self.method_files:
            read_method_file(path)

    def guidance(self) -> GuidanceConfig:
        """The guidance options every method of the campaign takes its own from (the registry's
        :meth:`~pncag.policies.registry.MethodSpec.options`): the cylinder, N and K."""
        return GuidanceConfig(safety_radius=self.safety_radius, half_height=self.half_height,
                              gain=FixedGain(self.nav_constant), weight=self.weight)


@dataclass
class Campaign:
    """A campaign's per-encounter table (one row per encounter and method), its configuration and its
    timings (``throughput``: seconds and encounters per second, per stage and method)."""

    config: CampaignConfig
    table: pd.DataFrame
    throughput: dict = field(default_factory=dict)
    margins: dict = field(default_factory=dict)
    elapsed_s: float = 0.0


def disk_estimate(cfg: CampaignConfig) -> int:
    """Bytes a campaign's folder takes: its per-encounter table as Parquet (about 120 bytes a row, one row per
    encounter, method and surveillance; 10^6 encounters of two methods took 126 MB) and its figures."""
    return int(cfg.n * len(cfg.methods) * len(cfg.surveillance) * 120 + 5e6)


def memory_estimate(cfg: CampaignConfig) -> int:
    """Bytes a campaign holds at its peak: a chunk's trajectories, tracks and random streams (about 24
    arrays of ``duration + 1`` samples of 3 doubles per encounter, 64 doubles of stream, and each method's
    state where it first acts: :data:`pncag.sim.kernels_sampled.S_COLUMNS`, 42 doubles), and the
    per-encounter table (about 200 bytes a row)."""
    per_encounter = 24 * (int(cfg.duration) + 1) * 3 * 8 + 64 * 8 + len(cfg.methods) * 42 * 8
    rows = cfg.n * len(cfg.methods) * len(cfg.surveillance)
    return int(min(cfg.chunk, cfg.n) * per_encounter + rows * 200)


def campaign_margins(cfg: CampaignConfig) -> dict:
    """The robust margin of ``pncag-margin`` for each surveillance kind of ``cfg`` (:func:`robust_margin`)."""
    return {kind: robust_margin(Surveillance.named(kind), cfg.safety_radius, cfg.half_height)
            for kind in cfg.surveillance}
