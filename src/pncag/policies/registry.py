"""The methods, as one table: every command that flies a method finds it here, and nowhere else.

A method is one :class:`MethodSpec`: its name, how its NumPy policy is built from the guidance options
(:class:`~pncag.model.options.GuidanceConfig`), which engines fly it, its dimensions, and whether it takes
several intruders. The engines:

===========  ==================================================================  ======================
engine       what it is                                                          commands
===========  ==================================================================  ======================
``loop``     the NumPy closed loop, :func:`pncag.sim.loop.simulate`              compare, campaign
``batch``    the compiled engine, :func:`pncag.sim.batch.simulate_batch`         batch
``sampled``  the compiled engine on sampled trajectories,                        campaign
             :func:`pncag.sim.sampled.simulate_sampled`
``traffic``  the compiled traffic engine, :func:`pncag.sim.traffic.simulate_traffic`  traffic
``bluesky``  BlueSky's resolution plugins (:mod:`pncag.integrations.bluesky_runner`)  bluesky
===========  ==================================================================  ======================

A command asks :func:`resolve` for a name and the engines it has (:data:`COMMAND_ENGINES`), and takes the
first of them that flies it; a name it cannot fly is refused with the engines that do fly it and the names
that the command can fly. The compiled engines fly an entry's :meth:`MethodSpec.options` (the entry's
variant of the guidance options: its gain, margin, plane); ``traffic`` and ``bluesky`` name the entry's
method in those engines.

Users' methods join the same table (:func:`user_method`, :func:`read_method_file`):

* ``module:Class``, a :class:`~pncag.policies.base.Policy` subclass, or a name registered by a package in
  the entry-point group ``pncag.policies``; flown on the loop;
* a TOML file (``--method-file FILE.toml`` of ``pncag compare`` and ``pncag campaign``), one table per
  method, which gives a user's class its parameters, or derives a variant of a built-in with other
  guidance options::

      [methods.cautious-vo]
      class = "my_package.avoid:CautiousVO"   # or an entry-point name
      summary = "VO with a longer horizon"
      params = { horizon = 180.0 }              # keyword arguments of its constructor

      [methods.pncag-n4]
      base = "pncag"                            # a built-in entry
      options = { nav_constant = 4.0 }          # nav_constant, weight, margin, detection_range,
                                                # look_ahead, avoidance_plane, time_constant,
                                                # one_sided, side_release,
                                                # resolution_margin, graze_tolerance,
                                                # reachable_side, union_fallback,
                                                # yield_rate, reachable_sense

  A class whose constructor takes a parameter ``options`` is given the command's
  :class:`~pncag.model.options.GuidanceConfig` there (the protection radius, the gain ...). A variant of a
  built-in keeps the base's engines that fly guidance options, so the compiled engines fly it too: the loop,
  the engine on sampled trajectories and, for the paper's law, the batch engine. ``traffic`` and
  ``bluesky`` fly the table's own methods by name, so they do not fly a variant.

* a callable on the learning environments' observations (:func:`observation_method`; a trained policy,
  :mod:`pncag.envs`), flown on the loop::

      [methods.learned]
      observation = "my_agent:load"            # module:callable
      params = { path = "ppo.zip" }            # with params: a factory, called once, returning the callable
      slots = 1                                # the observation it was trained on: intruder slots, their
      order = "identity"                       # order and its dimensions
      dimensions = 2
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import math
from dataclasses import dataclass, replace
from importlib.metadata import entry_points
from pathlib import Path
from typing import Callable

from ..core.errors import InputError
from ..core.gains import DirectOptimalGain, FixedGain, PaperOptimalGain
from ..core.robust import (DEFAULT_GRAZE_TOLERANCE, DEFAULT_LOOK_AHEAD, DEFAULT_RESOLUTION_MARGIN,
                           DEFAULT_SIDE_RELEASE, DEFAULT_TIME_CONSTANT, DEFAULT_YIELD_RATE)
from ..model.options import ROBUST_TERMS, GuidanceConfig
from .base import Policy
from .mvp import ModifiedVoltagePotential
from .nominal import NoAvoidance
from .observation import ObservationPolicy
from .daidalus import DaidalusPolicy
from .orca import ORCA
from .pncag_law import PNCAGPolicy
from .potential_field import PotentialField
from .velocity_obstacle import VelocityObstacle

__all__ = ["COMMAND_ENGINES", "DEFAULTS", "ENGINES", "ENTRY_POINT_GROUP", "MethodSpec", "REGISTRY", "default_methods",
           "flies_pncag", "from_bluesky", "method_table", "methods_for", "observation_method", "read_method_file",
           "forget_added", "resolve", "resolve_list", "user_method"]

ENGINES = ("loop", "batch", "sampled", "traffic", "bluesky")
#: the engines each command flies on, in the order it prefers them
COMMAND_ENGINES = {"compare": ("loop",), "campaign": ("sampled", "loop"), "batch": ("batch",),
                   "traffic": ("traffic",), "bluesky": ("bluesky",)}
ENTRY_POINT_GROUP = "pncag.policies"
#: the guidance options a variant of a built-in (``base = ...`` in a method file) may set
VARIANT_OPTIONS = ("nav_constant", "weight", "margin", "detection_range", "look_ahead", "avoidance_plane") + ROBUST_TERMS


def _same(options: GuidanceConfig) -> GuidanceConfig:
    return options


@dataclass(frozen=True)
class MethodSpec:
    """One method of the table (see the module docs).

    ``options(o)`` gives the guidance options this method flies, from the command's ``o``; ``make(o)``
    builds its NumPy policy from them. ``traffic`` and ``bluesky`` are its name in those engines.
    ``sampled`` is its method in the engine on sampled trajectories (:data:`pncag.sim.sampled.SAMPLED_METHODS`:
    ``"pncag"`` flies the entry's guidance options; ``"mvp"``, ``"vo"`` and ``"apf"`` the baselines).
    ``avoids`` is False for ``none`` (the compiled engines then fly without avoidance). ``robust``: it
    flies the robust margin of its surveillance (:func:`pncag.experiments.campaign.config.robust_margin`)
    where a command computes one. ``several_only``: flown only in the sets of several intruders.
    """

    name: str
    summary: str
    make: Callable[[GuidanceConfig], Policy]
    engines: frozenset[str]
    dimensions: tuple[int, ...] = (2, 3)
    multi: bool = True
    configure: Callable[[GuidanceConfig], GuidanceConfig] = _same
    avoids: bool = True
    robust: bool = False
    traffic: str | None = None
    bluesky: str | None = None
    sampled: str = "pncag"
    several_only: bool = False
    origin: str = "built-in"

    def __post_init__(self) -> None:
        unknown = set(self.engines) - set(ENGINES)
        if unknown:
            raise InputError(f"{self.name}: engines: expected names among {', '.join(ENGINES)}, found "
                             f"{sorted(unknown)}")

    def options(self, options: GuidanceConfig | None = None) -> GuidanceConfig:
        """The guidance options this method flies, from the command's."""
        return self.configure(options or GuidanceConfig())

    def policy(self, options: GuidanceConfig | None = None) -> Policy:
        """A fresh NumPy policy of this method, named after its entry."""
        policy = self.make(self.options(options))
        policy.name = self.name
        return policy

    def engine_for(self, command: str) -> str | None:
        """The engine ``command`` flies this method on, or None where it cannot."""
        return next((e for e in COMMAND_ENGINES[command] if e in self.engines), None)


def _pncag(side_rule: str = "clear"):
    def make(o: GuidanceConfig) -> Policy:
        return PNCAGPolicy(o.gain, detection_range=o.detection_range, look_ahead=o.look_ahead, margin=o.margin,
                           plane=o.avoidance_plane, side_rule=side_rule, **{t: getattr(o, t) for t in ROBUST_TERMS})
    return make


def _with(**changes):
    return lambda o: replace(o, **changes)


def _fixed(o: GuidanceConfig) -> GuidanceConfig:
    """The fixed-N PNCAG of ``o``: its gain where it is a FixedGain, else N = 3."""
    return o if isinstance(o.gain, FixedGain) else replace(o, gain=FixedGain())


def _robust(o: GuidanceConfig) -> GuidanceConfig:
    """The robust PNCAG of ``o`` (docs/theory-robust.md): fixed N, (R1) at ``o``'s time constant (default
    :data:`~pncag.core.robust.DEFAULT_TIME_CONSTANT`), (R2), (R3) at ``o``'s side release (default
    :data:`~pncag.core.robust.DEFAULT_SIDE_RELEASE`), (R4) at ``o``'s resolution margin (default, where
    ``o``'s is 1, :data:`~pncag.core.robust.DEFAULT_RESOLUTION_MARGIN`), (R5) against several intruders:
    the reachable side and ``o``'s graze tolerance (default, where ``o``'s is 0,
    :data:`~pncag.core.robust.DEFAULT_GRAZE_TOLERANCE`), (R6)'s velocity outside the union of the cones at a
    fallback, (R7) at ``o``'s yield rate (default :data:`~pncag.core.robust.DEFAULT_YIELD_RATE`), (R8)'s
    reachable vertical sense, and ``o``'s
    look-ahead (default :data:`~pncag.core.robust.DEFAULT_LOOK_AHEAD`). A variant's options apply after these, so ``inf``
    (a resolution margin of 1, a graze tolerance of 0, ``false``) there leaves a term out."""
    tau = o.time_constant if math.isfinite(o.time_constant) else DEFAULT_TIME_CONSTANT
    release = o.side_release if math.isfinite(o.side_release) else DEFAULT_SIDE_RELEASE
    look_ahead = o.look_ahead if math.isfinite(o.look_ahead) else DEFAULT_LOOK_AHEAD
    yield_rate = o.yield_rate if math.isfinite(o.yield_rate) else DEFAULT_YIELD_RATE
    factor = o.resolution_margin if o.resolution_margin != 1.0 else DEFAULT_RESOLUTION_MARGIN
    graze = o.graze_tolerance if o.graze_tolerance != 0.0 else DEFAULT_GRAZE_TOLERANCE
    return replace(_fixed(o), time_constant=tau, one_sided=True, side_release=release, look_ahead=look_ahead,
                   resolution_margin=factor, graze_tolerance=graze, reachable_side=True, union_fallback=True,
                   yield_rate=yield_rate, reachable_sense=True)


_COMPILED = frozenset({"loop", "batch", "sampled"})
_BUILT_IN = (
    MethodSpec("none", "no avoidance: the navigation law alone", lambda o: NoAvoidance(),
               frozenset(ENGINES), avoids=False, traffic="off", bluesky="OFF"),
    MethodSpec("pncag", "PNCAG at a fixed N (eq. (1); N from --N)", _pncag(), _COMPILED | {"traffic", "bluesky"},
               configure=_fixed, traffic="pncag", bluesky="PNCAG"),
    MethodSpec("pncag-optimal", "PNCAG, N from the paper's (33)-(34) at the weight K (--K)", _pncag(), _COMPILED,
               configure=lambda o: replace(o, gain=PaperOptimalGain(o.weight))),
    MethodSpec("pncag-direct", "PNCAG, N minimising the closed-loop cost (19) at K", _pncag(),
               frozenset({"loop"}), configure=lambda o: replace(o, gain=DirectOptimalGain(o.weight))),
    MethodSpec("pncag-margin", "PNCAG at a fixed N around the cylinder inflated by the robust margin of "
               "its surveillance", _pncag(), frozenset({"sampled"}), dimensions=(3,), configure=_fixed,
               robust=True),
    MethodSpec("pncag-robust", "PNCAG at a fixed N made for noisy states and well clear: a time constant of at "
               "most tau (R1), a one-sided command (R2), a side that follows the geometry (R3), the volume "
               "5 % larger (R4), a choice among several intruders that sees the graze and the turn (R5), the velocity outside the union of the cones where no side clears them (R6), a far side that yields to the target's own turn (R7), a vertical sense the aircraft can fly (R8), a look-ahead, and the robust margin of its surveillance (docs/theory-robust.md)", _pncag(),
               frozenset({"loop", "sampled", "traffic", "bluesky"}),
               configure=_robust, robust=True, traffic="pncag-robust", bluesky="PNCAGROBUST"),
    MethodSpec("pncag-horizontal", "PNCAG at a fixed N resolving in the horizontal plane only", _pncag(),
               _COMPILED, dimensions=(3,), configure=lambda o: replace(_fixed(o), avoidance_plane="horizontal")),
    MethodSpec("pncag-nearer", "PNCAG at a fixed N taking the nearer side against several intruders",
               _pncag("nearer"), frozenset({"loop"}), configure=_fixed,
               several_only=True),
    MethodSpec("pncag-3d", "PNCAG in 3-D against the most urgent intruder, in BlueSky (RESO PNCAG3D)", _pncag(),
               frozenset({"bluesky"}), dimensions=(3,), configure=_fixed, bluesky="PNCAG3D"),
    MethodSpec("vo", "Velocity Obstacle", lambda o: VelocityObstacle(), frozenset({"loop", "sampled"}), sampled="vo"),
    MethodSpec("orca", "ORCA, RVO2 library (the orca extra)", lambda o: ORCA(), frozenset({"loop"})),
    MethodSpec("mvp", "Modified Voltage Potential (BlueSky's MVP)", lambda o: ModifiedVoltagePotential(),
               frozenset({"loop", "sampled", "traffic", "bluesky"}), traffic="mvp", bluesky="MVP", sampled="mvp"),
    MethodSpec("apf", "artificial potential field", lambda o: PotentialField(), frozenset({"loop", "sampled"}),
               sampled="apf"),
    MethodSpec("daidalus", "NASA DAIDALUS's DO-365B guidance bands, flown at once (the daidalus extra)",
               lambda o: DaidalusPolicy(plane=o.avoidance_plane), frozenset({"loop", "traffic"}), traffic="daidalus"),
    MethodSpec("daidalus-pilot", "NASA DAIDALUS's DO-365B guidance, flown by DO-365's pilot model (5 s, then 3 s)",
               lambda o: DaidalusPolicy(plane=o.avoidance_plane, pilot="do365"), frozenset({"loop", "traffic"}),
               traffic="daidalus-pilot"),
    MethodSpec("daidalus-cylinder", "NASA DAIDALUS's DO-365B guidance around the command's protection cylinder "
               "(R_P by H_P, no modified tau) in place of DO-365 well clear",
               lambda o: DaidalusPolicy(plane=o.avoidance_plane,
                                        volume=(o.safety_radius, o.half_height or o.safety_radius)),
               frozenset({"loop", "traffic"}), traffic="daidalus-cylinder"),
)
#: What each command flies when it is given no names, in this order
DEFAULTS = {"compare": ("none", "pncag", "pncag-optimal", "pncag-direct", "vo", "orca", "mvp", "apf", "pncag-nearer"),
            "campaign": ("pncag", "pncag-optimal", "pncag-margin", "mvp", "vo"),
            "batch": ("pncag",), "traffic": ("pncag",), "bluesky": ("pncag",)}
#: The table: name -> entry. Users' methods are added by :func:`user_method` and :func:`read_method_file`.
REGISTRY: dict[str, MethodSpec] = {m.name: m for m in _BUILT_IN}


def _entry_points() -> dict:
    return {ep.name: ep for ep in entry_points(group=ENTRY_POINT_GROUP)}


def _load_class(name: str, where: str) -> type:
    registered = _entry_points()
    if name in registered:
        cls = registered[name].load()
    elif ":" in name:
        module, _, attr = name.partition(":")
        try:
            cls = getattr(importlib.import_module(module), attr)
        except (ImportError, AttributeError) as exc:
            raise InputError(f"{where}: cannot load {name!r} as module:Class ({exc})") from None
    else:
        known = ", ".join(list(REGISTRY) + sorted(registered))
        raise InputError(f"{where}: expected one of {known}, or module:Class, found {name!r}")
    if not (isinstance(cls, type) and issubclass(cls, Policy)):
        raise InputError(f"{where}: expected {name!r} to name a subclass of pncag.policies.Policy, found {cls!r}")
    return cls


def user_method(name: str, cls_name: str | None = None, params: dict | None = None, summary: str | None = None,
                where: str = "method") -> MethodSpec:
    """An entry for a user's Policy subclass (``module:Class`` or an entry point), flown on the loop; its
    constructor gets ``params`` (and ``options=`` the command's guidance options where it takes them).
    The class is loaded, and its constructor tried with ``params``, here: a wrong name or a wrong
    parameter is an :class:`InputError` before anything is flown."""
    cls = _load_class(cls_name or name, where)
    params = dict(params or {})
    try:
        takes_options = "options" in inspect.signature(cls).parameters
    except (TypeError, ValueError):
        takes_options = False

    def make(o: GuidanceConfig) -> Policy:
        try:
            return cls(**params, options=o) if takes_options else cls(**params)
        except TypeError as exc:
            raise InputError(f"{where}: {cls.__name__}({', '.join(f'{k}=' for k in params)}) fails: {exc}") from None

    spec = MethodSpec(name, summary or (cls.__doc__ or cls.__name__).strip().splitlines()[0], make,
                      frozenset({"loop"}), dimensions=tuple(getattr(cls, "dimensions", (2,))),
                      multi=bool(getattr(cls, "multi", False)), origin=cls_name or name)
    spec.policy()  # a wrong parameter fails now, with its name
    return spec


def _load_object(name: str, where: str):
    """The object ``module:attr`` names (or an entry point's), loaded."""
    registered = _entry_points()
    if name in registered:
        return registered[name].load()
    module, sep, attr = name.partition(":")
    if not sep or not module or not attr:
        raise InputError(f"{where}: expected module:callable, found {name!r}")
    try:
        obj = importlib.import_module(module)
        for part in attr.split("."):
            obj = getattr(obj, part)
    except (ImportError, AttributeError) as exc:
        raise InputError(f"{where}: cannot load {name!r} as module:callable ({exc})") from None
    return obj


def observation_method(name: str, act, slots: int = 1, order: str = "identity", params: dict | None = None,
                       summary: str | None = None, where: str = "method", dimensions: int = 2) -> MethodSpec:
    """An entry for a callable on the learning environments' observations (a trained policy), flown on the
    loop as :class:`~pncag.policies.observation.ObservationPolicy` flies it.

    ``act`` is the callable, or ``"module:callable"``; with ``params`` that callable is a factory, called
    once with them, that returns the one to fly (say, one that loads a saved model). ``slots``, ``order``
    and ``dimensions`` are the observation's the policy was trained on."""
    if isinstance(act, str):
        origin = act
        act = _load_object(act, where)
        if params:
            try:
                act = act(**params)
            except Exception as exc:  # a user's factory: its error, named
                raise InputError(f"{where}: {origin}({', '.join(f'{k}=' for k in params)}) fails: {exc}") from None
    else:
        origin = getattr(act, "__qualname__", type(act).__name__)
        if params:
            raise InputError(f"{where}: params: expected none with a callable given as an object, found {sorted(params)}")
    if not callable(act):
        raise InputError(f"{where}: expected a callable on observations, found {type(act).__name__}")

    def make(o: GuidanceConfig) -> Policy:
        try:
            return ObservationPolicy(act, slots=slots, name=name, order=order, dimensions=dimensions)
        except InputError as exc:
            raise InputError(f"{where}: {exc}") from None

    make(GuidanceConfig())  # a bad slots, order or dimensions fails now, with its name
    return MethodSpec(name, summary or f"a policy on observations ({origin})", make, frozenset({"loop"}),
                      dimensions=(dimensions,), multi=True, origin=origin)


def resolve(name: str, command: str | None = None) -> MethodSpec:
    """The entry called ``name``: a built-in, a method added by a method file, an entry point, or
    ``module:Class``. With ``command``, it must be one that command can fly (:data:`COMMAND_ENGINES`);
    otherwise the error names the engines that fly it and the methods the command can fly."""
    spec = REGISTRY.get(name)
    if spec is None:
        spec = user_method(name, where="method")
    if command is not None and spec.engine_for(command) is None:
        flown_by = sorted(c for c, engines in COMMAND_ENGINES.items() if set(engines) & spec.engines)
        raise InputError(f"method: pncag {command} cannot fly {name!r} (it flies on {', '.join(COMMAND_ENGINES[command])}; "
                         f"{name} flies on {', '.join(sorted(spec.engines))}, in pncag {', '.join(flown_by) or 'none'}); "
                         f"pncag {command} flies: {', '.join(methods_for(command))}")
    return spec


def resolve_list(text: str | None, command: str, option: str = "--methods") -> tuple[MethodSpec, ...]:
    """The entries of a comma-separated list (default: the command's default methods), each once."""
    if text is None:
        return tuple(REGISTRY[m] for m in default_methods(command))
    names = [m.strip() for m in text.split(",") if m.strip()]
    if not names:
        raise InputError(f"{option}: expected names among {', '.join(methods_for(command))} (or module:Class), "
                         f"found {text!r}")
    if len(set(names)) != len(names):
        raise InputError(f"{option}: expected each method once, found {names}")
    out = []
    for m in names:
        try:
            out.append(resolve(m, command))
        except InputError as exc:
            message = str(exc)
            raise InputError(f"{option}: {message.removeprefix('method: ')}") from None
    return tuple(out)


def from_bluesky(reso: str, command: str, where: str = "--reso") -> MethodSpec:
    """The entry whose BlueSky resolution is ``reso`` (``RESO PNCAG``, ``MVP``, ``OFF`` ...), checked for
    ``command``: the names of a BlueSky scenario, in the one table."""
    by_reso = {m.bluesky: m for m in REGISTRY.values() if m.bluesky}
    spec = by_reso.get(str(reso).upper())
    if spec is None or spec.engine_for(command) is None:
        known = [r for r, m in by_reso.items() if m.engine_for(command)]
        raise InputError(f"{where}: expected one of {', '.join(known)} (BlueSky's names of the methods "
                         f"{', '.join(by_reso[r].name for r in known)}), found {reso!r}")
    return spec


def methods_for(command: str) -> list[str]:
    """The names in the table that ``command`` can fly."""
    return [m.name for m in REGISTRY.values() if m.engine_for(command) is not None]


def flies_pncag(name: str) -> bool:
    """Whether ``name`` flies PNCAG: a built-in entry whose name starts with ``pncag``, or a method file's
    variant of one (whose base is a built-in). A report judges these against the other methods, not against
    each other."""
    spec = REGISTRY.get(name)
    if spec is not None and spec.origin.endswith(" variant"):
        return spec.origin[:-len(" variant")].startswith("pncag")
    return name.startswith("pncag")


def default_methods(command: str) -> tuple[str, ...]:
    """The names a command flies when it is given none."""
    return DEFAULTS[command]


def read_method_file(path) -> list[MethodSpec]:
    """Add the methods of a TOML method file (see the module docs) to the table; returns their entries.
    Every error names the file and the method's table."""
    import tomllib

    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError(f"{path}: expected a TOML method file, found no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: expected a readable UTF-8 TOML method file, found {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: expected TOML, found a syntax error: {exc}") from None
    unknown = set(data) - {"methods"}
    if unknown or not isinstance(data.get("methods"), dict) or not data["methods"]:
        raise InputError(f"{path}: expected tables [methods.NAME] and nothing else, found "
                         f"{sorted(unknown) or 'no [methods.NAME] table'}")
    added = []
    for name, entry in data["methods"].items():
        where = f"{path}: [methods.{name}]"
        if not isinstance(entry, dict):
            raise InputError(f"{where}: expected a table, found {entry!r}")
        if name in REGISTRY and REGISTRY[name].origin == "built-in":
            raise InputError(f"{where}: expected a new name, found the built-in method {name!r}")
        if not name or "," in name or any(c.isspace() for c in name):
            raise InputError(f"{where}: expected a name without commas or spaces, found {name!r}")
        keys = set(entry)
        kinds = sorted(keys & {"class", "base", "observation"})
        if len(kinds) != 1:
            raise InputError(f"{where}: expected exactly one of class = \"module:Class\", base = \"<built-in>\" or "
                             f"observation = \"module:callable\", found {kinds or 'none'}")
        allowed = {"class": {"class", "params", "summary"}, "base": {"base", "options", "summary"},
                   "observation": {"observation", "params", "slots", "order", "dimensions", "summary"}}[kinds[0]]
        if keys - allowed:
            raise InputError(f"{where}: expected keys among {', '.join(sorted(allowed))}, found {sorted(keys - allowed)}")
        summary = entry.get("summary")
        if summary is not None and not isinstance(summary, str):
            raise InputError(f"{where}: summary: expected a string, found {summary!r}")
        if "observation" in keys:
            params = entry.get("params", {})
            if not isinstance(entry["observation"], str) or not isinstance(params, dict):
                raise InputError(f"{where}: expected observation a string and params a table, found "
                                 f"{entry['observation']!r}, {params!r}")
            spec = observation_method(name, entry["observation"], entry.get("slots", 1), entry.get("order", "identity"),
                                      params, summary, where=where, dimensions=entry.get("dimensions", 2))
        elif "class" in keys:
            params = entry.get("params", {})
            if not isinstance(entry["class"], str) or not isinstance(params, dict):
                raise InputError(f"{where}: expected class a string and params a table, found {entry['class']!r}, "
                                 f"{params!r}")
            spec = user_method(name, entry["class"], params, summary, where=where)
        else:
            spec = _variant(name, entry, summary, where)
        REGISTRY[name] = spec
        added.append(spec)
    return added


def _variant(name: str, entry: dict, summary: str | None, where: str) -> MethodSpec:
    base = REGISTRY.get(entry["base"]) if isinstance(entry["base"], str) else None
    if base is None or base.origin != "built-in":
        raise InputError(f"{where}: base: expected a built-in method ({', '.join(m.name for m in _BUILT_IN)}), "
                         f"found {entry['base']!r}")
    opts = entry.get("options", {})
    if not isinstance(opts, dict) or set(opts) - set(VARIANT_OPTIONS):
        raise InputError(f"{where}: options: expected a table of {', '.join(VARIANT_OPTIONS)}, found "
                         f"{sorted(set(opts) - set(VARIANT_OPTIONS)) if isinstance(opts, dict) else opts!r}")
    for key, value in opts.items():
        if key == "avoidance_plane":
            ok, expected = isinstance(value, str), "a plane name"
        elif key in ("one_sided", "reachable_side", "union_fallback", "reachable_sense"):
            ok, expected = isinstance(value, bool), "true or false"
        else:
            ok = isinstance(value, (int, float)) and not isinstance(value, bool) and not math.isnan(value)
            expected = "a number"
        if not ok:
            raise InputError(f"{where}: options.{key}: expected {expected}, found {value!r}")

    def configure(o: GuidanceConfig) -> GuidanceConfig:
        o = base.configure(o)
        changes = {k: v for k, v in opts.items() if k != "nav_constant"}
        if "nav_constant" in opts:
            changes["gain"] = FixedGain(opts["nav_constant"])
        if "weight" in opts and isinstance(o.gain, (PaperOptimalGain, DirectOptimalGain)):
            changes["gain"] = type(o.gain)(opts["weight"])
        return replace(o, **changes)

    # traffic and bluesky fly the table's own methods by name, not its guidance options; the batch engine
    # flies the paper's law only (not the robust PNCAG's terms)
    robust_terms = set(ROBUST_TERMS) & set(opts) or base.name == "pncag-robust"
    engines = base.engines & ({"loop", "sampled"} if robust_terms else {"loop", "batch", "sampled"})
    spec = dataclasses.replace(base, name=name, summary=summary or f"{base.name} with {opts}", configure=configure,
                               origin=f"{base.name} variant", engines=frozenset(engines), traffic=None, bluesky=None)
    try:
        spec.policy()
    except (InputError, TypeError, ValueError) as exc:
        raise InputError(f"{where}: options: {exc}") from None
    return spec


def method_table(command: str | None = None) -> list[dict]:
    """The table as records (``pncag methods``), the entry points included; with ``command``, the methods
    it can fly."""
    rows = []
    for m in REGISTRY.values():
        if command is not None and m.engine_for(command) is None:
            continue
        rows.append({"name": m.name, "engines": [e for e in ENGINES if e in m.engines],
                     "dimensions": list(m.dimensions), "several_intruders": m.multi,
                     "commands": [c for c in COMMAND_ENGINES if m.engine_for(c)],
                     "default_in": [c for c, names in DEFAULTS.items() if m.name in names], "origin": m.origin, "summary": m.summary})
    if command in (None, "compare", "campaign"):
        for name, ep in sorted(_entry_points().items()):
            if name not in REGISTRY:
                rows.append({"name": name, "engines": ["loop"], "dimensions": None, "several_intruders": None,
                             "commands": ["compare", "campaign"], "default_in": [], "origin": f"entry point {ep.value}",
                             "summary": "(loaded when named)"})
    return rows


def forget_added() -> None:
    """Drop the methods that method files and users' names added: the table as it started (the command line
    does this after each run)."""
    for name in [n for n, m in REGISTRY.items() if m.origin != "built-in"]:
        del REGISTRY[name]

