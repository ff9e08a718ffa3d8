"""Scenario files: TOML, read with :mod:`tomllib` and validated in full.

The format (every length in metres, speed in m/s, time in s; angles in
radians counter-clockwise from the x (east) axis, or in degrees under the
same key with a ``_deg`` suffix, converted once here)::

    name = "crossing"                 # optional; default: the file's stem

    [ownship]
    position = [0.0, 0.0]             # required; [x, y, z] (z up) in 3-D: every vector then has 3
    goal = [0.0, 20000.0]             # required
    velocity = [0.0, 100.0]           # either velocity ...
    # speed = 100.0                   # ... or (horizontal) speed and heading / heading_deg,
    # heading_deg = 90.0
    # vertical_speed = 0.0            #     and in 3-D a vertical speed (default 0)

    [[obstacles]]                     # a list: several tables are several obstacles, avoided at once
    position = [-10000.0, 10000.0]    # required
    speed = 100.0                     # velocity, or speed and heading
    heading_deg = 0.0

    [guidance]                        # optional table
    safety_radius = 1000.0            # R_P, default 1000
    nav_constant = 3.0                # N > 1 (default 3) ...
    # weight_K = 0.75                 # ... or K in [0, 1): N from (33)-(34)
    # accel_limit = 30.0              # |a| limit [m/s^2], default none
    # vertical_half_height = 137.16   # 3-D: H_P [m] of the protection cylinder; default a sphere of R_P
    # detection_range = 20000.0       # start avoidance only within this range [m]; default any
    # look_ahead = 60.0               # ... and for a conflict at most this far ahead [s]; default any
    # avoidance_plane = "any"         # 3-D: or "horizontal", or "vertical"

    [navigation]                      # optional table
    law = "pursuit"                   # or "pn"
    # gain = 0.2                      # 1/s for pursuit, N_g for pn
    # max_turn_rate_deg = 3.0
    # goal_tolerance = 50.0

    [simulation]                      # optional table
    dt = 0.1
    t_max = 600.0

Validation collects every problem before it reports, each with its field
path (``obstacles[0].speed``), what was expected and what was found, and
raises :class:`ScenarioError`.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any, NamedTuple

from ..core.errors import InputError
from ..core.guidance3d import AVOIDANCE_PLANES
from ..core.navigation import NavigationLaw
from ..model import (
    geometry_problems,
    DEFAULT_NAV_CONSTANT,
    DEFAULT_SAFETY_RADIUS,
    Encounter,
    FixedGain,
    GuidanceConfig,
    NavigationConfig,
    PaperOptimalGain,
    SimulationConfig,
)
from .model import Scenario, name_problem

__all__ = ["Problem", "ScenarioError", "load_scenario", "parse_scenario"]

_TOP_KEYS = ("name", "description", "ownship", "obstacles", "guidance", "navigation", "simulation")
_OWNSHIP_KEYS = ("position", "goal", "velocity", "speed", "heading", "heading_deg", "vertical_speed")
_OBSTACLE_KEYS = ("position", "velocity", "speed", "heading", "heading_deg", "vertical_speed")
#: Encounter fields -> where they stand in a scenario file
_FILE_FIELDS = {"ownship_position": "ownship.position", "ownship_velocity": "ownship.speed", "goal": "ownship.goal",
                "obstacle_position": "obstacles[0].position", "obstacle_velocity": "obstacles[0].speed"}
_GUIDANCE_KEYS = ("safety_radius", "nav_constant", "weight_K", "accel_limit", "vertical_half_height",
                  "detection_range", "look_ahead", "avoidance_plane")
_NAVIGATION_KEYS = ("law", "gain", "max_turn_rate", "max_turn_rate_deg", "goal_tolerance")
_SIMULATION_KEYS = ("dt", "t_max")


class Problem(NamedTuple):
    """One validation problem: the field's path and what is wrong with it."""

    field: str
    message: str

    def __str__(self) -> str:
        # a problem of the whole file ("<file>") is said after the file's name alone
        return self.message if self.field == "<file>" else f"{self.field}: {self.message}"


class ScenarioError(InputError):
    """A scenario file that cannot be used; lists every problem found.

    Attributes
    ----------
    source : str
        The file (or ``"<string>"``).
    problems : list of Problem
    """

    def __init__(self, source: str, problems: list[Problem]):
        self.source = source
        self.problems = list(problems)
        lines = [f"{source}: {p}" for p in self.problems]
        head = f"{source}: {len(self.problems)} problem{'s' if len(self.problems) != 1 else ''} in the scenario"
        super().__init__("\n".join([head, *lines]) if len(lines) > 1 else lines[0])


def _found(value: Any) -> str:
    if isinstance(value, bool):
        return f"boolean {str(value).lower()}"
    if isinstance(value, (int, float)):
        return f"{value!r}"
    if isinstance(value, str):
        return f"string {value!r}"
    if isinstance(value, list):
        return f"a list of {len(value)} item{'s' if len(value) != 1 else ''}"
    if isinstance(value, dict):
        return "a table"
    return type(value).__name__


class _Reader:
    """Collects problems while reading a parsed TOML document."""

    def __init__(self) -> None:
        self.problems: list[Problem] = []
        self.dimensions: int | None = None  # of the first vector read; every other one must match it
        self.first_vector = ""

    def add(self, field: str, message: str) -> None:
        self.problems.append(Problem(field, message))

    def expect(self, field: str, expected: str, found: str) -> None:
        self.add(field, f"expected {expected}, found {found}")

    def table(self, doc: dict, key: str, path: str, allowed: tuple[str, ...], required: bool) -> dict | None:
        if key not in doc:
            if required:
                self.add(path, "missing (a required table)")
            return None if required else {}
        value = doc[key]
        if not isinstance(value, dict):
            self.expect(path, "a table", _found(value))
            return None
        self.unknown(value, path, allowed)
        return value

    def unknown(self, table: dict, path: str, allowed: tuple[str, ...]) -> None:
        for key in table:
            if key not in allowed:
                self.add(f"{path}.{key}" if path else key, f"unknown key (expected one of: {', '.join(allowed)})")

    def lookup(self, table: dict, key: str, path: str, required: bool, expected: str):
        """``(field path, value)``; value is None (and a problem noted if required) when absent."""
        field = f"{path}.{key}"
        if key not in table and required:
            self.add(field, f"missing (expected {expected})")
        return field, table.get(key)

    def number(self, table: dict, key: str, path: str, required: bool = False) -> float | None:
        field, value = self.lookup(table, key, path, required, "a number")
        if value is None:
            return None
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.expect(field, "a number", _found(value))
            return None
        if not math.isfinite(value):
            self.expect(field, "a finite number", _found(value))
            return None
        return float(value)

    def checked(self, table: dict, key: str, path: str, ok, expected: str) -> float | None:
        """A number that must satisfy ``ok``; otherwise a problem ``expected ...`` and None."""
        value = self.number(table, key, path)
        if value is not None and not ok(value):
            self.expect(f"{path}.{key}", expected, _found(value))
            return None
        return value

    def vector(self, table: dict, key: str, path: str, required: bool = False) -> tuple[float, ...] | None:
        """A list of 2 numbers (x, y) or 3 (x, y, z); every vector of a file must have as many."""
        field, value = self.lookup(table, key, path, required, "a list of 2 or 3 numbers")
        if value is None:
            return None
        if not isinstance(value, list) or len(value) not in (2, 3):
            self.expect(field, "a list of 2 numbers [x, y] or 3 [x, y, z]", _found(value))
            return None
        if self.dimensions is None:
            self.dimensions, self.first_vector = len(value), field
        elif len(value) != self.dimensions:
            self.expect(field, f"a list of {self.dimensions} numbers, as {self.first_vector} has", _found(value))
            return None
        out = []
        for i, item in enumerate(value):
            if isinstance(item, bool) or not isinstance(item, (int, float)):
                self.expect(f"{field}[{i}]", "a number", _found(item))
                return None
            if not math.isfinite(item):
                self.expect(f"{field}[{i}]", "a finite number", _found(item))
                return None
            out.append(float(item))
        return tuple(out)

    def angle(self, table: dict, key: str, path: str) -> float | None:
        """An angle in radians from ``key`` or ``key_deg`` (not both)."""
        if key in table and f"{key}_deg" in table:
            self.add(f"{path}.{key}", f"expected one of {key} (rad) or {key}_deg, found both")
            return None
        # beyond one turn an angle is a typing error (and cos/sin of 1e30 are rounding noise)
        if f"{key}_deg" in table:
            value = self.checked(table, f"{key}_deg", path, lambda x: abs(x) <= 360.0, "an angle in [-360, 360] deg")
            return None if value is None else math.radians(value)
        return self.checked(table, key, path, lambda x: abs(x) <= 2.0 * math.pi, "an angle in [-2 pi, 2 pi] rad")

    def velocity(self, table: dict, path: str) -> tuple[float, float] | None:
        """``velocity``, or ``speed`` with ``heading``/``heading_deg``."""
        has_polar = any(k in table for k in ("speed", "heading", "heading_deg"))
        if "velocity" in table and "vertical_speed" in table:
            self.add(f"{path}.vertical_speed", "expected it with speed and heading, not with velocity (give v_z there)")
            return None
        if "velocity" in table and has_polar:
            self.add(f"{path}.velocity", "expected either velocity or speed and heading, found both")
            return None
        if "velocity" in table:
            return self.vector(table, "velocity", path)
        if not has_polar:
            self.add(f"{path}.velocity", "missing (expected velocity = [vx, vy], or speed and heading)")
            return None
        speed = self.number(table, "speed", path, required=True)
        if "heading" not in table and "heading_deg" not in table:
            self.add(f"{path}.heading", "missing (expected heading [rad] or heading_deg, with speed)")
            return None
        heading = self.angle(table, "heading", path)
        if speed is None or heading is None:
            return None
        if speed < 0.0:
            self.expect(f"{path}.speed", "a speed >= 0", _found(speed))
            return None
        horizontal = (speed * math.cos(heading), speed * math.sin(heading))
        vertical = self.number(table, "vertical_speed", path)
        if self.dimensions == 3:
            return horizontal + (0.0 if vertical is None else vertical,)
        if vertical is not None:
            self.add(f"{path}.vertical_speed", "expected none in a 2-D scenario (positions of 2 numbers), found one")
        return horizontal


def parse_scenario(text: str, source: str = "<string>", default_name: str = "scenario") -> Scenario:
    """Parse and validate the TOML text of a scenario.

    Raises
    ------
    ScenarioError
        With every problem found (invalid TOML is one problem).
    """
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(source, [Problem("<file>", f"expected valid TOML, found a syntax error: {exc}")]) from None
    rd = _Reader()
    rd.unknown(doc, "", _TOP_KEYS)

    name = doc.get("name", default_name)
    problem = name_problem(name)
    if problem is not None:
        rd.expect("name", problem, _found(name))
        name = default_name
    if "description" in doc and not isinstance(doc["description"], str):
        rd.expect("description", "a string", _found(doc["description"]))

    own = rd.table(doc, "ownship", "ownship", _OWNSHIP_KEYS, required=True)
    own_pos = own_vel = goal = None
    if own is not None:
        own_pos = rd.vector(own, "position", "ownship", required=True)
        goal = rd.vector(own, "goal", "ownship", required=True)
        own_vel = rd.velocity(own, "ownship")
        if own_vel is not None and math.hypot(*own_vel) == 0.0:  # hypot of 2 or 3 components
            rd.expect("ownship.speed" if "speed" in own else "ownship.velocity", "a non-zero ownship speed", "0")
            own_vel = None

    obstacles = []
    raw_obs = doc.get("obstacles")
    if raw_obs is None:
        rd.add("obstacles", "missing (expected a list of obstacle tables, [[obstacles]])")
    elif not isinstance(raw_obs, list) or not all(isinstance(o, dict) for o in raw_obs):
        rd.expect("obstacles", "a list of tables ([[obstacles]])", _found(raw_obs))
    elif len(raw_obs) == 0:
        rd.expect("obstacles", "at least 1 obstacle", "none")
    else:
        for i, ob in enumerate(raw_obs):
            path = f"obstacles[{i}]"
            rd.unknown(ob, path, _OBSTACLE_KEYS)
            obstacles.append((rd.vector(ob, "position", path, required=True), rd.velocity(ob, path)))

    guid = rd.table(doc, "guidance", "guidance", _GUIDANCE_KEYS, required=False)
    R_P, gain, accel_limit = DEFAULT_SAFETY_RADIUS, FixedGain(DEFAULT_NAV_CONSTANT), None
    extra: dict[str, Any] = {}
    if guid is not None:
        value = rd.checked(guid, "safety_radius", "guidance", lambda x: x > 0.0, "a safety radius R_P > 0 m")
        R_P = R_P if value is None else value
        if "nav_constant" in guid and "weight_K" in guid:
            rd.add("guidance.nav_constant", "expected one of nav_constant (N) or weight_K (K), found both")
        else:
            N = rd.checked(guid, "nav_constant", "guidance", lambda x: x > 1.0, "N > 1 (convergence condition, eq. (10))")
            K = rd.checked(guid, "weight_K", "guidance", lambda x: 0.0 <= x < 1.0,
                           "a cost weight K in [0, 1) (eqs. (19), (33))")
            gain = FixedGain(N) if N is not None else PaperOptimalGain(K) if K is not None else gain
        accel_limit = rd.checked(guid, "accel_limit", "guidance", lambda x: x > 0.0,
                                 "an acceleration limit > 0 m/s^2 (omit it for none)")
        half_height = rd.checked(guid, "vertical_half_height", "guidance", lambda x: x > 0.0,
                                 "a half-height H_P > 0 m (omit it for a sphere of safety_radius)")
        if half_height is not None and rd.dimensions == 2:
            rd.add("guidance.vertical_half_height", "expected none in a 2-D scenario (a cylinder is 3-D: give "
                   "positions and velocities as [x, y, z]), found one")
            half_height = None
        extra["half_height"] = half_height
        for key, expected in (("detection_range", "a range > 0 m (omit it for any)"),
                              ("look_ahead", "a time > 0 s (omit it for any)")):
            value = rd.checked(guid, key, "guidance", lambda x: x > 0.0, expected)
            if value is not None:
                extra[key] = value
        if "avoidance_plane" in guid:
            plane = guid["avoidance_plane"]
            if not isinstance(plane, str) or plane not in AVOIDANCE_PLANES:
                rd.expect("guidance.avoidance_plane", f"one of {', '.join(repr(v) for v in AVOIDANCE_PLANES)}",
                          _found(plane))
            elif rd.dimensions == 2:
                rd.add("guidance.avoidance_plane", "expected none in a 2-D scenario (the plane of the avoidance is a "
                       "3-D choice: give positions and velocities as [x, y, z]), found one")
            elif plane == "vertical" and isinstance(gain, PaperOptimalGain):
                rd.add("guidance.weight_K", "expected none with avoidance_plane = 'vertical' (eqs. (33)-(34) are the "
                       "planar law's: give nav_constant), found one")
            else:
                extra["avoidance_plane"] = plane

    nav = rd.table(doc, "navigation", "navigation", _NAVIGATION_KEYS, required=False)
    nav_kwargs: dict[str, Any] = {}
    if nav is not None:
        if "law" in nav:
            law = nav["law"]
            valid = [m.value for m in NavigationLaw]
            if not isinstance(law, str) or law not in valid:
                rd.expect("navigation.law", f"one of {', '.join(repr(v) for v in valid)}", _found(law))
            else:
                nav_kwargs["law"] = NavigationLaw(law)
        for key in ("gain", "goal_tolerance"):
            value = rd.checked(nav, key, "navigation", lambda x: x > 0.0, "a number > 0")
            if value is not None:
                nav_kwargs[key] = value
        value = rd.angle(nav, "max_turn_rate", "navigation")
        if value is not None and value <= 0.0:
            key = "max_turn_rate_deg" if "max_turn_rate_deg" in nav else "max_turn_rate"
            rd.expect(f"navigation.{key}", "a turn rate > 0", _found(nav[key]))
        elif value is not None:
            nav_kwargs["max_turn_rate"] = value

    simt = rd.table(doc, "simulation", "simulation", _SIMULATION_KEYS, required=False)
    dt, t_max = SimulationConfig.dt, SimulationConfig.t_max
    if simt is not None:
        value = rd.checked(simt, "dt", "simulation", lambda x: x > 0.0, "a time > 0 s")
        dt = dt if value is None else value
        value = rd.checked(simt, "t_max", "simulation", lambda x: x > 0.0, "a time > 0 s")
        t_max = t_max if value is None else value
    simulation = None
    if dt > 0 and t_max > 0:  # (else already reported)
        try:
            simulation = SimulationConfig(dt=dt, t_max=t_max)
        except InputError as exc:  # the rules of the model: dt < t_max, dt <= MAX_DT, at most MAX_STEPS steps
            field_, _, message = str(exc).partition(": ")
            rd.add("simulation." + field_, message)

    if not rd.problems:
        tolerance = nav_kwargs.get("goal_tolerance", NavigationConfig.goal_tolerance)
        for k, (ob_pos, ob_vel) in enumerate(obstacles):
            try:  # the model's own bounds: speeds, coordinates
                enc = Encounter(own_pos, own_vel, goal, ob_pos, ob_vel)
            except InputError as exc:
                field_, _, message = str(exc).partition(": ")
                rd.add(_FILE_FIELDS.get(field_, field_).replace("obstacles[0]", f"obstacles[{k}]"), message)
                continue
            if k == 0:
                encounter = enc
            for field_, expected, found in geometry_problems(enc, R_P, tolerance, extra.get("half_height")):
                if k > 0 and field_ == "ownship.goal":
                    continue  # said once, for the first obstacle
                rd.expect(field_ if k == 0 else f"obstacles[{k}].position", expected, found)

    if rd.problems:
        raise ScenarioError(source, rd.problems)
    return Scenario(
        name=name,
        encounter=encounter,
        others=tuple(obstacles[1:]),
        guidance=GuidanceConfig(safety_radius=R_P, gain=gain, accel_limit=accel_limit, **extra),
        navigation=NavigationConfig(**nav_kwargs),
        simulation=simulation,
    )


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file (see the module docs for the format).

    Raises
    ------
    ScenarioError
        If the file cannot be read, is not valid TOML or UTF-8, or fails
        validation; the message names the file and every field at fault.
    """
    path = Path(path)
    source = str(path)
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise ScenarioError(source, [Problem("<file>", "expected a readable scenario file, found no such file")]) from None
    except IsADirectoryError:
        raise ScenarioError(source, [Problem("<file>", "expected a readable scenario file, found a directory")]) from None
    except OSError as exc:
        raise ScenarioError(source, [Problem("<file>", f"expected a readable scenario file, found: {exc.strerror}")]) from None
    try:
        text = data.decode("utf-8-sig")  # a byte-order mark, as some editors write, is not part of the TOML
    except UnicodeDecodeError as exc:
        raise ScenarioError(source, [Problem("<file>", f"expected UTF-8 text, found an invalid byte at offset {exc.start}")]) from None
    return parse_scenario(text, source=source, default_name=path.stem)
