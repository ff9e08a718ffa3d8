"""Where an episode's encounter comes from: the generator, the encounter model or recorded tracks.

:class:`EncounterSource` draws one encounter at a time from a ``numpy.random.Generator`` (the environment's
``np_random``), so that a seed gives the same episodes. Each draw is the same encounter that the
experiments fly from the same source:

* ``generated``: :func:`~pncag.scenarios.generator.generate_encounters` (2-D),
  :func:`~pncag.scenarios.generator.generate_encounters_3d` (3-D), or with several intruders
  :func:`~pncag.scenarios.geometries.k_intruder_encounters`, on a seed drawn from the generator;
* ``model``: :func:`~pncag.scenarios.model_encounters.build_encounters` of the encounter model (``cor_v1``
  by default), encounter ``index`` of a seed drawn from the generator; the intruder follows its sampled
  trajectory, the ownship starts on its own and flies to where that ends;
* ``tracks``: :func:`~pncag.scenarios.adsb.recorded_encounters` against one track, drawn uniformly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.errors import InputError
from ..model import ConstantVelocityIntruders, SampledTrajectories
from ..model.intruders import IntruderModel
from ..model.surveillance import track
from ..scenarios.adsb import bundled_tracks_path, read_tracks, recorded_encounters
from ..scenarios.encounter_model import bundled_model, read_model
from ..scenarios.generator import generate_encounters, generate_encounters_3d
from ..scenarios.geometries import k_intruder_encounters
from ..scenarios.model_encounters import build_encounters
from .config import EnvConfig

__all__ = ["Drawn", "EncounterSource", "encounter_from"]

_SEEDS = 2**31 - 1


@dataclass
class Drawn:
    """One encounter: the ownship's ``p``, ``v`` and ``goal`` (1, D), the true ``intruders`` and what the
    observation sees of them, ``perceived`` (None: perfect surveillance)."""

    p: np.ndarray
    v: np.ndarray
    goal: np.ndarray
    intruders: IntruderModel
    perceived: IntruderModel | None
    label: str


class EncounterSource:
    """Draws encounters of ``config.source`` (see the module docs)."""

    def __init__(self, config: EnvConfig) -> None:
        self.config = config
        if config.source == "model":
            self.model = read_model(config.model_file or bundled_model())
        elif config.source == "tracks":
            path = config.tracks_file or bundled_tracks_path()
            tracks = read_tracks(path)
            self.tracks = [tr for tr in tracks if tr.duration >= 120.0]
            if not self.tracks:
                raise InputError(f"tracks_file: expected a track of 120 s or more in {path}, found none")

    def draw(self, rng: np.random.Generator) -> Drawn:
        c = self.config
        seed = int(rng.integers(_SEEDS))
        if c.source == "generated" and c.intruders > 1:
            p, v, goal, pT, vT = k_intruder_encounters(1, c.intruders, seed, c.safety_radius)
            d = Drawn(p, v, goal, ConstantVelocityIntruders(pT, vT), None, f"k-intruders seed {seed}")
        elif c.source == "generated":
            g = (generate_encounters(1, np.random.default_rng(seed), c.encounter_set, c.safety_radius)
                 if c.dimensions == 2 else
                 generate_encounters_3d(1, np.random.default_rng(seed), c.encounter_set, c.safety_radius,
                                        c.half_height))
            d = Drawn(g.ownship_position, g.ownship_velocity, g.goal,
                      ConstantVelocityIntruders(g.intruder_position, g.intruder_velocity), None, f"generated seed {seed}")
        elif c.source == "model":
            e = build_encounters(self.model, 1, seed)
            d = Drawn(e.own_p[:, 0], e.own_v[:, 0], e.own_p[:, -1],
                      SampledTrajectories(e.intruder_p, e.intruder_v, step=float(e.t[1] - e.t[0])), None,
                      f"model seed {seed}")
        else:
            tr = self.tracks[int(rng.integers(len(self.tracks)))]
            r = recorded_encounters([tr], np.random.default_rng(seed), 1, safety_radius=c.safety_radius)
            d = Drawn(r.ownship_position, r.ownship_velocity, r.goal, r.intruders, None, f"track {tr.name}")
        if c.surveillance != "perfect":
            own = ConstantVelocityIntruders(d.p, d.v)
            d.perceived = track(d.intruders, c.surveillance_model, c.t_max + 1.0, seed, [0], ownship=own)
        return d


def encounter_from(options: dict, config: EnvConfig) -> Drawn:
    """An encounter given to ``reset(options={"encounter": ...})``: a table of ``ownship_position``,
    ``ownship_velocity``, ``goal``, ``intruder_position`` and ``intruder_velocity`` (D numbers each, or
    (K, D) intruders), flown at constant velocity with perfect surveillance, or ``intruders`` (and
    ``perceived``) as IntruderModels of one encounter."""
    names = ("ownship_position", "ownship_velocity", "goal")
    allowed = set(names) | {"intruder_position", "intruder_velocity", "intruders", "perceived", "label"}
    unknown = sorted(set(options) - allowed)
    if unknown:
        raise InputError(f"encounter: expected keys among {', '.join(sorted(allowed))}, found {', '.join(unknown)}")
    D = config.dimensions
    arrays = []
    for name in names:
        if name not in options:
            raise InputError(f"encounter.{name}: expected {D} numbers, found none")
        x = np.asarray(options[name], dtype=float).reshape(1, -1)
        if x.shape != (1, D) or not np.all(np.isfinite(x)):
            raise InputError(f"encounter.{name}: expected {D} finite numbers, found {np.asarray(options[name]).tolist()}")
        arrays.append(x)
    if "intruders" in options:
        model = options["intruders"]
        if not isinstance(model, IntruderModel) or len(model) != 1:
            raise InputError("encounter.intruders: expected an IntruderModel of one encounter, found "
                             f"{type(model).__name__}")
    else:
        pT = np.asarray(options.get("intruder_position"), dtype=float)
        vT = np.asarray(options.get("intruder_velocity"), dtype=float)
        if pT.shape[-1:] != (D,) or pT.shape != vT.shape or pT.ndim not in (1, 2):
            raise InputError(f"encounter.intruder_position, intruder_velocity: expected {D} numbers or (K, {D}) "
                             f"each, found shapes {pT.shape} and {vT.shape}")
        model = ConstantVelocityIntruders(pT[None], vT[None])  # (1, D): one intruder; (1, K, D): K
    if np.linalg.norm(arrays[1][0]) <= 0.0:
        raise InputError("encounter.ownship_velocity: expected a speed > 0, found 0")
    return Drawn(*arrays, model, options.get("perceived"), str(options.get("label", "given")))
