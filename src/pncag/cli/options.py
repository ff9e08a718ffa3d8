"""The options several commands share, each declared here once.

A command adds the ones it takes (:func:`add_guidance`, :func:`add_methods`) and builds the guidance options
from them with :func:`guidance_from`: one :class:`~pncag.model.options.GuidanceConfig`, whose constructor
checks every value. No option has a default of its own here: an option not given keeps the value of the
command's base options (the paper's :data:`~pncag.model.options.PAPER`, or DO-365's
:data:`~pncag.model.options.WELL_CLEAR`), so each default is written once, in :mod:`pncag.model.options`.
The help text shows the command's default.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

from ..core.errors import InputError
from ..core.gains import FixedGain, PaperOptimalGain
from ..model.options import PAPER, GuidanceConfig
from .common import CliError, finite, finite_or_inf

__all__ = ["GUIDANCE_OPTIONS", "GuidanceOption", "add_guidance", "check_guidance_options", "add_method_file", "add_methods", "guidance_from", "methods_from"]


@dataclass(frozen=True)
class GuidanceOption:
    """One command-line option of the guidance options: its flags, the field it sets, how it reads."""

    flags: tuple[str, ...]
    field: str
    metavar: str
    help: str
    kind: object = finite

    @property
    def flag(self) -> str:
        return self.flags[0]


#: Every guidance option of the command line, by the name a command asks for
GUIDANCE_OPTIONS = {
    "safety_radius": GuidanceOption(("--safety-radius",), "safety_radius", "M", "R_P, the protection radius [m]"),
    "half_height": GuidanceOption(("--half-height", "--vertical-half-height"), "half_height", "M",
                                  "H_P, the half-height of the protection cylinder in 3-D [m]"),
    "margin": GuidanceOption(("--margin",), "margin", "K", "3-D: k of the ellipsoid the law steers around"),
    "nav_constant": GuidanceOption(("--N",), "nav_constant", "N", "navigation constant N > 1 of PNCAG (eq. (10))"),
    "weight": GuidanceOption(("--K",), "weight", "K",
                             "cost weight K in [0, 1) of pncag-optimal and pncag-direct (eqs. (19), (33)-(34))"),
    "accel_limit": GuidanceOption(("--accel-limit",), "accel_limit", "MPS2", "|a| limit [m/s^2]"),
    "detection_range": GuidanceOption(("--detection-range",), "detection_range", "M",
                                      "start avoidance only within this range [m]", finite_or_inf),
    "look_ahead": GuidanceOption(("--look-ahead",), "look_ahead", "S",
                                 "start avoidance only for a conflict at most this far ahead [s]", finite_or_inf),
}


def _default_text(base: GuidanceConfig, name: str) -> str:
    value = getattr(base, name)  # nav_constant is GuidanceConfig's property: N of a fixed gain
    if value is None:
        return {"half_height": "none: the sphere of R_P", "margin": "the law's own",
                "accel_limit": "none"}.get(name, "none")
    if isinstance(value, float) and math.isinf(value):
        return "inf: any"
    return f"{value:g}"


def add_guidance(p, names, base: GuidanceConfig = PAPER, group: str | None = None, defaults: dict | None = None,
                 helps: dict | None = None) -> None:
    """Add the guidance options ``names`` (keys of :data:`GUIDANCE_OPTIONS`) to the parser ``p``, each
    defaulting to None (the value of ``base``, said in the help; ``defaults`` gives the text instead where
    a command's default depends on more, and ``helps`` a command's own words for an option)."""
    target = p.add_argument_group(group) if group else p
    for name in names:
        opt = GUIDANCE_OPTIONS[name]
        default = (defaults or {}).get(name, _default_text(base, name))
        text = (helps or {}).get(name, opt.help)
        target.add_argument(*opt.flags, dest=opt.field, type=opt.kind, default=None, metavar=opt.metavar,
                            help=f"{text} (default {default})")


def guidance_from(args, base: GuidanceConfig = PAPER, names=None, weight_sets_gain: bool = False) -> GuidanceConfig:
    """The guidance options of ``args``: ``base`` with each option given in its place, checked once by
    :class:`~pncag.model.options.GuidanceConfig`; an error names the option, not the field.
    ``weight_sets_gain``: for a command that flies one PNCAG, ``--K`` (without ``--N``) makes its gain the
    paper's (33)-(34) at that K."""
    names = names or [n for n in GUIDANCE_OPTIONS if hasattr(args, GUIDANCE_OPTIONS[n].field)]
    changes = {}
    for name in names:
        value = getattr(args, GUIDANCE_OPTIONS[name].field, None)
        if value is None:
            continue
        if name == "nav_constant":
            changes["gain"] = value
        else:
            changes[name] = value
    try:
        if "gain" in changes:
            changes["gain"] = FixedGain(changes["gain"])
        if weight_sets_gain and "weight" in changes and "gain" not in changes:
            changes["gain"] = PaperOptimalGain(changes["weight"])
        return replace(base, **changes)
    except InputError as exc:
        field, _, message = str(exc).partition(": ")
        field = field.split(" ")[0]
        flag = next((o.flag for o in GUIDANCE_OPTIONS.values() if o.field == field), None)
        if flag is None and field in ("nav_constant", "gain"):
            flag = "--N"
        raise CliError(f"{flag or field}: {message}") from None


def check_guidance_options(args) -> None:
    """Each guidance option given on the command line, checked by :class:`~pncag.model.options.GuidanceConfig`
    on its own (before a command reads a file or compiles anything); the error names the option."""
    for name, opt in GUIDANCE_OPTIONS.items():
        if getattr(args, opt.field, None) is not None:
            guidance_from(args, names=(name,))


def add_methods(p, command: str, single: bool = False, help_extra: str = "") -> None:
    """``--methods`` (or, ``single``, ``--method``) and ``--method-file`` for a command of the method
    registry (:mod:`pncag.policies.registry`)."""
    from ..policies.registry import default_methods

    defaults = ",".join(default_methods(command))
    if single:
        p.add_argument("--method", default=None, metavar="NAME",
                       help=f"the method (default {defaults}; `pncag methods --command {command}` lists those this "
                            f"command flies){help_extra}")
    else:
        p.add_argument("--methods", default=None, metavar="A,B,...",
                       help=f"comma-separated methods (default {defaults}; `pncag methods --command {command}` lists "
                            f"those this command flies: a user's too, as module:Class or an entry point of "
                            f"pncag.policies){help_extra}")
    add_method_file(p)


def add_method_file(p) -> None:
    """``--method-file``: TOML files whose methods join the registry's table."""
    p.add_argument("--method-file", type=Path, metavar="FILE.toml", action="append",
                   help="a TOML file of methods to add to the table: users' classes with their parameters, or "
                        "variants of a built-in with other options (docs/methods.md); may be repeated")


def methods_from(args, command: str):
    """The registry's entries that ``args`` names (after reading its method files), for ``command``."""
    from ..policies.registry import read_method_file, resolve_list

    for path in getattr(args, "method_file", None) or ():
        read_method_file(path)
    text = getattr(args, "methods", None) if hasattr(args, "methods") else getattr(args, "method", None)
    option = "--methods" if hasattr(args, "methods") else "--method"
    try:
        return resolve_list(text, command, option)
    except InputError as exc:
        raise CliError(str(exc)) from None
