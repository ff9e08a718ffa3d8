"""Encounters built from an encounter model's samples: both aircraft's 3-D trajectories, in SI units.

:func:`build_encounters` samples a model (:mod:`pncag.scenarios.encounter_model`), initial network and
dynamic network, and flies each sample's two aircraft second by second from its sampled states. It then
places them so that at the time of closest approach ``t_ca`` their horizontal and vertical miss distances
are the sampled ``hmd`` and ``vmd``, with the sampled approach angle. Aircraft 1 is the ownship, aircraft
2 the intruder.

The construction, and what it assumes about each variable (the files give names and bins, not meanings;
the meanings are those of the Lincoln Laboratory report that defines the correlated model, ATC-344):

* ``v_i`` [kt]: the true airspeed along the flight path, no wind. The horizontal speed is
  ``sqrt(v^2 - hdot^2)``.
* ``\\dot v_i`` [kt/s]: held for the whole encounter (its resample rate is 0). The speed stays within the
  airspeed variable's outermost bin edges (50-600 kt in ``cor_v1``): the acceleration stops at an edge.
* ``\\dot h_i`` [ft/min], ``\\dot \\psi_i`` [deg/s]: at 1 s steps from the dynamic network
  (:func:`~pncag.scenarios.encounter_model.sample_dynamic`, values by
  :func:`~pncag.scenarios.encounter_model.dynamic_values` at the file's resample rates). A positive turn
  rate turns right (clockwise seen from above); the heading is measured clockwise from north.
* The initial network's speeds, accelerations and rates hold at ``t = 0``, the start of the dynamic
  network. ``\\beta`` [deg], ``hmd`` [NM] and ``vmd`` [ft] hold at ``t_ca``.
* ``\\beta`` is the approach angle: the intruder's heading minus the ownship's at ``t_ca``.
* The files do not say on which side the intruder passes, or which aircraft is above: ``hmd`` and ``vmd``
  are non-negative. Each is drawn with probability 1/2. The model supports this: its table of ``\\chi``
  given ``\\beta`` is the same at ``\\beta`` and ``360 - \\beta`` (mirror-symmetric). One exception: if
  the chosen side makes ``t_ca`` a maximum of the horizontal range (a slow closure and a manoeuvre), the
  other side is taken, and :attr:`ModelEncounters.side_flipped` counts these.
* ``\\chi``, ``C_1``, ``C_2`` and ``A`` are kept with the encounter but do not enter the construction.
* ``L`` (altitude layer, 5 layers) sets the ownship's altitude at ``t_ca``, uniform in the layer
  (1,000-3,000, 3,000-10,000, 10,000-18,000, 18,000-29,000 and 29,000-45,000 ft; the last layer's upper
  end is this package's choice). The altitude enters no dynamics (no terrain, no atmosphere).

Each aircraft's trajectory is given at whole seconds by its position and velocity. The velocity at
second ``k`` comes from the speed, heading and vertical rate then; the position advances by the mean of the
velocities at both ends (``p[k+1] = p[k] + (v[k] + v[k+1]) / 2``). Between the seconds the trajectory is
the cubic Hermite interpolant of those positions and velocities
(:class:`~pncag.model.intruders.SampledTrajectories`), which the simulators fly.

At ``t_ca`` the horizontal relative position is ``side * hmd`` along the normal of the horizontal relative
velocity, so the horizontal range there is ``hmd`` and its rate zero. With manoeuvres, the aircraft may
come closer at another time; :attr:`ModelEncounters.tca_is_global` says where they do not.

Every encounter has its own random stream, derived from the seed and its index alone
(:class:`EncounterStreams`), so that an encounter is the same in any batch or chunk.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..core.constants import FOOT, KNOT, NAUTICAL_MILE, NMAC_DISTANCE, NMAC_HEIGHT
from ..core.errors import InputError
from ..model.intruders import SampledTrajectories
from .encounter_model import (
    EncounterModel,
    dediscretize,
    dynamic_values,
    sample_dynamic,
    sample_initial,
)

__all__ = ["ALTITUDE_LAYERS_FT", "FOOT", "KNOT", "NAUTICAL_MILE", "TRAJECTORY_COLUMNS", "EncounterStreams",
           "ModelEncounters", "build_encounters", "encounters_table", "horizontal_range", "min_horizontal_range",
           "read_encounters", "write_encounters"]

#: The altitude layers of ``L`` [ft] (see the module docs).
ALTITUDE_LAYERS_FT = ((1000.0, 3000.0), (3000.0, 10000.0), (10000.0, 18000.0), (18000.0, 29000.0),
                      (29000.0, 45000.0))
_NEEDED = ("v_1", "v_2", r"\dot v_1", r"\dot v_2", r"\dot h_1", r"\dot h_2", r"\dot \psi_1", r"\dot \psi_2",
           r"\beta", "hmd", "vmd")
_BLOCK = 64


class EncounterStreams:
    """One random stream per encounter, from ``numpy.random.default_rng([seed, index])``.

    It offers the two calls the samplers make, ``random(n)`` and ``integers(low, high, n)``, each taking
    the next number of every encounter's stream; so encounter ``index`` draws the same numbers whichever
    other encounters are sampled with it.
    """

    def __init__(self, seed: int, indices) -> None:
        self.indices = np.asarray(indices, dtype=np.int64)
        self._gens = [np.random.default_rng([int(seed), int(i)]) for i in self.indices]
        self._buf = np.empty((len(self.indices), 0))
        self._at = 0

    def __len__(self) -> int:
        return len(self.indices)

    def random(self, n: int | None = None) -> np.ndarray:
        if n is not None and n != len(self.indices):
            raise ValueError(f"expected draws for the {len(self.indices)} encounters, asked for {n}")
        if self._at == self._buf.shape[1]:
            self._buf = np.stack([g.random(_BLOCK) for g in self._gens])
            self._at = 0
        u = self._buf[:, self._at]
        self._at += 1
        return u

    def integers(self, low: int, high: int, n: int | None = None) -> np.ndarray:
        return low + np.minimum(np.floor(self.random(n) * (high - low)).astype(np.int64), high - low - 1)


@dataclass(frozen=True)
class ModelEncounters:
    """Encounters from a model (see the module docs). Arrays are SI: m, m/s, s, rad.

    Attributes
    ----------
    index : (n,) the encounters' indices (their streams').
    t : (T + 1,) whole seconds 0 .. T.
    own_p, own_v, intruder_p, intruder_v : (n, T + 1, 3) positions (east, north, up) and velocities.
    t_ca : the time of closest approach [s].
    variables : the sampled initial variables by label, each (n,): categories as numbers (1-based), the
        rest in SI (``hmd`` and ``vmd`` in m, ``\\beta`` in rad, speeds m/s, rates m/s and rad/s, ``\\dot v``
        m/s^2).
    side : (n,) +1 or -1, the side the intruder passes on; ``above`` (n,) +1 if it is above at ``t_ca``.
    side_flipped : (n,) where the side was flipped so that ``t_ca`` is a minimum of the horizontal range.
    tca_is_global : (n,) where no other time of the encounter (on its Hermite path, 0.1 s grid) has a
        horizontal range smaller than ``hmd`` by more than 1 m.
    model_path : the model file.
    """

    index: np.ndarray
    t: np.ndarray
    own_p: np.ndarray
    own_v: np.ndarray
    intruder_p: np.ndarray
    intruder_v: np.ndarray
    t_ca: float
    variables: dict = field(repr=False)
    side: np.ndarray = field(repr=False)
    above: np.ndarray = field(repr=False)
    side_flipped: np.ndarray = field(repr=False)
    tca_is_global: np.ndarray = field(repr=False)
    model_path: str = ""

    def __len__(self) -> int:
        return len(self.index)

    @property
    def hmd(self) -> np.ndarray:
        return self.variables["hmd"]

    @property
    def vmd(self) -> np.ndarray:
        return self.variables["vmd"]

    def subset(self, rows) -> "ModelEncounters":
        rows = np.asarray(rows)
        return ModelEncounters(
            index=self.index[rows], t=self.t, own_p=self.own_p[rows], own_v=self.own_v[rows],
            intruder_p=self.intruder_p[rows], intruder_v=self.intruder_v[rows], t_ca=self.t_ca,
            variables={k: v[rows] for k, v in self.variables.items()}, side=self.side[rows],
            above=self.above[rows], side_flipped=self.side_flipped[rows], tca_is_global=self.tca_is_global[rows],
            model_path=self.model_path)


def _si(label: str, values: np.ndarray) -> np.ndarray:
    """A variable of the file's units in SI (see the module docs)."""
    factor = {"v_1": KNOT, "v_2": KNOT, r"\dot v_1": KNOT, r"\dot v_2": KNOT, r"\dot h_1": FOOT / 60.0,
              r"\dot h_2": FOOT / 60.0, r"\dot \psi_1": math.pi / 180.0, r"\dot \psi_2": math.pi / 180.0,
              r"\beta": math.pi / 180.0, "hmd": NAUTICAL_MILE, "vmd": FOOT}.get(label)
    return values if factor is None else values * factor


def horizontal_range(own_p, own_v, intruder_p, intruder_v, t, fine: int = 10):
    """The horizontal range on the Hermite paths at ``fine`` points per second: (times, ranges (n, K))."""
    h = np.diff(t)[0]
    s = np.arange(fine) / fine
    rel = SampledTrajectories((intruder_p - own_p)[..., :2], (intruder_v - own_v)[..., :2], step=float(h))
    r0, m0, c2, c3 = rel.pieces()
    sv = s[None, None, :, None]
    pts = r0[:, :, None] + sv * (m0[:, :, None] + sv * (c2[:, :, None] + sv * c3[:, :, None]))
    d = np.hypot(pts[..., 0], pts[..., 1]).reshape(len(own_p), -1)
    times = (t[:-1, None] + h * s[None, :]).ravel()
    last = np.hypot(*(intruder_p[:, -1, :2] - own_p[:, -1, :2]).T)
    return np.append(times, t[-1]), np.concatenate([d, last[:, None]], axis=1)


def min_horizontal_range(own_p, own_v, intruder_p, intruder_v, t, fine: int = 10) -> np.ndarray:
    """The least of :func:`horizontal_range`'s ranges of each encounter (n,), the same numbers taken one
    fraction of a second at a time, without the (n, K, fine) array."""
    h = np.diff(t)[0]
    rel = SampledTrajectories((intruder_p - own_p)[..., :2], (intruder_v - own_v)[..., :2], step=float(h))
    r0, m0, c2, c3 = rel.pieces()
    least = np.hypot(*(intruder_p[:, -1, :2] - own_p[:, -1, :2]).T)
    for s in np.arange(fine) / fine:
        pts = r0 + s * (m0 + s * (c2 + s * c3))
        least = np.minimum(least, np.hypot(pts[..., 0], pts[..., 1]).min(axis=1))
    return least


def _fly(speed0, accel, heading0, hdot, psidot, v_lo, v_hi):
    """Velocities (n, T + 1, 3) and positions from 0: speed, heading and vertical rate second by second."""
    n, T1 = hdot.shape
    v = np.empty((n, T1, 3))
    s = speed0.copy()
    psi = heading0.copy()
    for k in range(T1):
        g = np.sqrt(np.maximum(s * s - hdot[:, k] ** 2, 0.0))
        v[:, k, 0], v[:, k, 1], v[:, k, 2] = g * np.sin(psi), g * np.cos(psi), hdot[:, k]
        s = np.clip(s + accel, v_lo, v_hi)
        psi = psi + psidot[:, k]
    p = np.zeros((n, T1, 3))
    p[:, 1:] = np.cumsum(0.5 * (v[:, :-1] + v[:, 1:]), axis=1)
    return p, v


def build_encounters(model: EncounterModel, n: int, seed: int, *, first_index: int = 0, duration: float = 90.0,
                     t_ca: float = 60.0, prior: str = "zero", empty: str = "first-bin",
                     zero_bins: str = "zero") -> ModelEncounters:
    """``n`` encounters of ``model``, indices ``first_index .. first_index + n - 1`` (see the module docs).

    Parameters
    ----------
    duration : float
        Seconds of flight, a whole number >= 2; the trajectories are given at 0, 1, ..., ``duration``.
    t_ca : float
        The time of closest approach, a whole number of seconds in [1, duration - 1].
    prior : str
        The Dirichlet prior of the sampling (:data:`~pncag.scenarios.encounter_model.PRIORS`).
    empty : str
        What an empty parent configuration gives (:data:`~pncag.scenarios.encounter_model.EMPTY_RULES`):
        the first bin, as the reference, or a uniform bin.
    zero_bins : str
        What a value in a zero bin is (:data:`~pncag.scenarios.encounter_model.ZERO_BIN_RULES`): exactly 0,
        as the reference, or uniform within the bin.
    """
    if isinstance(n, bool) or int(n) != n or n < 1:
        raise InputError(f"n: expected a whole number of encounters >= 1, found {n!r}")
    if isinstance(seed, bool) or int(seed) != seed or seed < 0:
        raise InputError(f"seed: expected a whole number >= 0, found {seed!r}")
    if not (math.isfinite(duration) and duration == int(duration) and 2 <= duration <= 3600):
        raise InputError(f"duration: expected a whole number of seconds in [2, 3600], found {duration!r}")
    if not (math.isfinite(t_ca) and t_ca == int(t_ca) and 1 <= t_ca <= duration - 1):
        raise InputError(f"t_ca: expected a whole number of seconds in [1, duration - 1 = {duration - 1:g}], "
                         f"found {t_ca!r}")
    labels = model.initial.labels
    missing = [x for x in _NEEDED if x not in labels]
    if missing:
        raise InputError(f"{model.path}: section labels_initial: expected the variables {', '.join(_NEEDED)} to "
                         f"build two aircraft's trajectories, found none named {', '.join(missing)}")
    T = int(duration)
    k_ca = int(t_ca)
    rng = EncounterStreams(seed, np.arange(first_index, first_index + int(n)))
    initial = sample_initial(model, int(n), rng, prior, empty)
    values = dediscretize(initial.bins, model, rng, zero_bins)
    dyn = sample_dynamic(model, initial, T, rng, prior, empty)
    dvals = dynamic_values(model, values, dyn, rng, zero_bins)
    col = {labels[i]: j for j, i in enumerate(dyn.variables)}
    idx = {x: labels.index(x) for x in labels}

    def initial_si(label):
        return _si(label, values[:, idx[label]])

    def series(label):  # SI, (n, T + 1); a variable with no dynamics is held
        if label in col:
            return _si(label, dvals[:, :, col[label]])
        return np.repeat(initial_si(label)[:, None], T + 1, axis=1)

    variables = {x: (values[:, idx[x]] if model.boundaries[idx[x]] is None else initial_si(x)) for x in labels}
    heading1 = 2.0 * math.pi * rng.random(int(n))
    side = np.where(rng.random(int(n)) < 0.5, 1.0, -1.0)
    above = np.where(rng.random(int(n)) < 0.5, 1.0, -1.0)
    u_alt = rng.random(int(n))
    edges = {j: model.boundaries[idx[f"v_{j}"]] for j in (1, 2)}
    psidot = {j: series(rf"\dot \psi_{j}") for j in (1, 2)}
    # the intruder's heading at t_ca is the ownship's plus beta
    heading2 = heading1 + psidot[1][:, :k_ca].sum(axis=1) + variables[r"\beta"] - psidot[2][:, :k_ca].sum(axis=1)
    flown = {}
    for j, h0 in ((1, heading1), (2, heading2)):
        lo, hi = (edges[j][0] * KNOT, edges[j][-1] * KNOT) if edges[j] is not None else (0.0, np.inf)
        flown[j] = _fly(initial_si(f"v_{j}"), initial_si(rf"\dot v_{j}"), h0, series(rf"\dot h_{j}"), psidot[j],
                        lo, hi)
    (p1, v1), (p2, v2) = flown[1], flown[2]
    # place the intruder: at t_ca, side * hmd along the normal of the horizontal relative velocity
    w = v2[:, k_ca, :2] - v1[:, k_ca, :2]
    wn = np.hypot(w[:, 0], w[:, 1])
    ref = np.where(wn[:, None] > 1e-9, w, v1[:, k_ca, :2])
    refn = np.hypot(ref[:, 0], ref[:, 1])
    refn = np.where(refn > 0.0, refn, 1.0)
    normal = np.stack([-ref[:, 1], ref[:, 0]], axis=1) / refn[:, None]
    a_rel = 0.5 * ((v2[:, k_ca + 1, :2] - v1[:, k_ca + 1, :2]) - (v2[:, k_ca - 1, :2] - v1[:, k_ca - 1, :2]))
    hmd, vmd = variables["hmd"], variables["vmd"]
    curvature = wn ** 2 + side * hmd * np.sum(normal * a_rel, axis=1)
    flipped = curvature < 0.0
    side = np.where(flipped, -side, side)
    d_h = side[:, None] * hmd[:, None] * normal
    if "L" in idx and model.boundaries[idx["L"]] is None and int(model.initial.r[idx["L"]]) == 5:
        layer = variables["L"].astype(int) - 1
        lo_ft = np.array([a for a, _ in ALTITUDE_LAYERS_FT])[layer]
        hi_ft = np.array([b for _, b in ALTITUDE_LAYERS_FT])[layer]
        alt1 = (lo_ft + (hi_ft - lo_ft) * u_alt) * FOOT
    else:
        alt1 = np.zeros(int(n))
    p1 = p1 + np.stack([np.zeros(int(n)), np.zeros(int(n)), alt1 - p1[:, k_ca, 2]], axis=1)[:, None, :]
    target = np.concatenate([p1[:, k_ca, :2] + d_h, (p1[:, k_ca, 2] + above * vmd)[:, None]], axis=1)
    p2 = p2 + (target - p2[:, k_ca])[:, None, :]
    t = np.arange(T + 1, dtype=float)
    closer = min_horizontal_range(p1, v1, p2, v2, t) < hmd - 1.0
    tca_is_global = ~closer
    return ModelEncounters(index=rng.indices.copy(), t=t, own_p=p1, own_v=v1, intruder_p=p2, intruder_v=v2,
                           t_ca=float(k_ca), variables=variables, side=side, above=above, side_flipped=flipped,
                           tca_is_global=tca_is_global, model_path=str(model.path))


#: the trajectory columns of :func:`encounters_table`, each a list of the T + 1 samples
TRAJECTORY_COLUMNS = tuple(f"{who}_{q}" for who in ("own", "intruder") for q in ("x", "y", "z", "vx", "vy", "vz"))


def _variable_column(label: str) -> str:
    """A model label as a column name: ``\\dot \\psi_1`` -> ``dot_psi_1``; SI units in the suffix."""
    name = label.replace("\\", "").replace(" ", "_").replace("(", "").replace(")", "")
    unit = {"v_1": "mps", "v_2": "mps", "dot_v_1": "mps2", "dot_v_2": "mps2", "dot_h_1": "mps", "dot_h_2": "mps",
            "dot_psi_1": "radps", "dot_psi_2": "radps", "beta": "rad", "hmd": "m", "vmd": "m"}.get(name)
    return f"{name}_{unit}" if unit else name


def encounters_table(enc: ModelEncounters):
    """One row per encounter: its index, the sampled variables (SI), ``t_ca_s``, the side and sense, whether
    ``t_ca`` is the closest approach, and both trajectories (list columns :data:`TRAJECTORY_COLUMNS`, at
    ``t = 0, 1, ..., T`` s; east, north, up [m] and their rates [m/s])."""
    import pyarrow as pa

    cols = {"encounter": pa.array(enc.index)}
    for label, values in enc.variables.items():
        cols[_variable_column(label)] = pa.array(np.asarray(values, dtype=float))
    cols["t_ca_s"] = pa.array(np.full(len(enc), enc.t_ca))
    cols["side"] = pa.array(enc.side)
    cols["above"] = pa.array(enc.above)
    cols["side_flipped"] = pa.array(enc.side_flipped)
    cols["tca_is_global"] = pa.array(enc.tca_is_global)
    T1 = len(enc.t)
    for who, P, V in (("own", enc.own_p, enc.own_v), ("intruder", enc.intruder_p, enc.intruder_v)):
        for k, q in enumerate("xyz"):
            for name, X in ((q, P), (f"v{q}", V)):
                flat = pa.array(np.ascontiguousarray(X[:, :, k]).ravel())
                cols[f"{who}_{name}"] = pa.FixedSizeListArray.from_arrays(flat, T1)
    return pa.table(cols)


def write_encounters(model: EncounterModel, n: int, seed: int, path, *, chunk: int = 10_000, progress=None,
                     **build) -> dict:
    """Sample ``n`` encounters (:func:`build_encounters`, ``build`` its options) in chunks and write them
    to the Parquet file ``path`` atomically (:func:`pncag.output.write_atomic`). Returns a summary."""
    import pyarrow.parquet as pq

    from ..output import write_atomic

    summary = {"encounters": 0, "nmac_at_tca": 0, "tca_is_global": 0, "side_flipped": 0}

    def write(tmp):
        writer = None
        try:
            for start in range(0, n, chunk):
                enc = build_encounters(model, min(chunk, n - start), seed, first_index=start, **build)
                table = encounters_table(enc)
                if writer is None:
                    writer = pq.ParquetWriter(tmp, table.schema)
                    summary.update(duration_s=float(enc.t[-1]), t_ca_s=enc.t_ca, columns=table.column_names)
                writer.write_table(table)
                summary["encounters"] += len(enc)
                summary["nmac_at_tca"] += int(np.sum((enc.hmd < NMAC_DISTANCE) & (enc.vmd < NMAC_HEIGHT)))
                summary["tca_is_global"] += int(enc.tca_is_global.sum())
                summary["side_flipped"] += int(enc.side_flipped.sum())
                if progress is not None:
                    progress(summary["encounters"], n)
        finally:
            if writer is not None:
                writer.close()

    write_atomic(path, write)
    return summary


def read_encounters(path) -> ModelEncounters:
    """Encounters written by :func:`write_encounters` (the model's variables under their column names)."""
    import pyarrow.parquet as pq

    try:
        table = pq.read_table(path)
    except (OSError, ValueError) as exc:
        raise InputError(f"{path}: expected a Parquet file of encounters (pncag encounters), found {exc}") from None
    missing = [c for c in ("encounter", "t_ca_s", "hmd_m", "vmd_m", *TRAJECTORY_COLUMNS) if c not in table.column_names]
    if missing:
        raise InputError(f"{path}: expected the columns of pncag encounters, found none named {', '.join(missing)}")

    def traj(prefix):
        p = np.stack([np.stack(table[f"{prefix}_{q}"].to_numpy(zero_copy_only=False)) for q in "xyz"], axis=-1)
        v = np.stack([np.stack(table[f"{prefix}_v{q}"].to_numpy(zero_copy_only=False)) for q in "xyz"], axis=-1)
        return p, v

    own_p, own_v = traj("own")
    int_p, int_v = traj("intruder")
    skip = {"encounter", "t_ca_s", "side", "above", "side_flipped", "tca_is_global", *TRAJECTORY_COLUMNS}
    variables = {c: table[c].to_numpy() for c in table.column_names if c not in skip}
    variables["hmd"], variables["vmd"] = variables["hmd_m"], variables["vmd_m"]
    return ModelEncounters(index=table["encounter"].to_numpy(), t=np.arange(own_p.shape[1], dtype=float),
                           own_p=own_p, own_v=own_v, intruder_p=int_p, intruder_v=int_v,
                           t_ca=float(table["t_ca_s"].to_numpy()[0]), variables=variables,
                           side=table["side"].to_numpy(), above=table["above"].to_numpy(),
                           side_flipped=table["side_flipped"].to_numpy(),
                           tca_is_global=table["tca_is_global"].to_numpy(), model_path=str(path))
