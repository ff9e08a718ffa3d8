"""Run a BlueSky scenario headless with a chosen conflict-resolution method.

BlueSky 1.1.1 is initialised once per process with
``bs.init(mode='sim', detached=True, workdir=<temporary folder>)``, with
:mod:`pncag.integrations.bluesky_plugin` copied into that folder's
``plugins`` and enabled in a settings file there; it never touches
``~/bluesky``. Each run loads the scenario
with ``IC``, then sets ``CDMETHOD CSTATEBASED`` (see the plugin docs for
why), ``ASAS ON`` and ``RESO <method>``, and steps the simulation in
fast-forward until ``duration`` seconds of simulated time, or until a
``QUIT`` in the scenario ends the simulation.

In detached mode BlueSky's ``ECHO`` goes nowhere, and a scenario line that
is not a simulation command is silently forwarded to a GUI that is not
there; the runner captures both and raises :class:`BlueSkyCommandError`, so
errors in a scenario are never lost.
"""

from __future__ import annotations

import atexit
import contextlib
import math
import shutil
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
import pymap3d

from ..core.errors import InputError
from ..model.validate import check_count, check_memory_need
from ..policies.registry import REGISTRY

__all__ = ["BlueSkyCommandError", "MAX_BENCH_AIRCRAFT", "MAX_BENCH_MINUTES", "RunResult", "check_benchmark_sizes",
           "run_scenario", "resolve_benchmark", "check_resolution_lines", "METHODS"]

#: BlueSky's names of the methods it flies (the registry's ``bluesky`` attribute, :mod:`pncag.policies.registry`)
METHODS = tuple(m.bluesky for m in REGISTRY.values() if m.bluesky)
#: Largest traffic of :func:`resolve_benchmark`. BlueSky's conflict detection compares every pair of aircraft
#: at each step (about 20 n-by-n matrices of doubles): 10,000 aircraft hold 16 GB and take minutes per
#: simulated minute.
MAX_BENCH_AIRCRAFT = 10_000
#: Longest run of :func:`resolve_benchmark` [min]; the traffic scenario ends with a ``QUIT`` at mm:00.
MAX_BENCH_MINUTES = 59
#: BlueSky 1.1.1 GUI (display) commands; the sim forwards them to a GUI, and without one they do nothing.
DISPLAY_COMMANDS = frozenset({
    "PAN", "ZOOM", "SWRAD", "FILTERALT", "SHOWPZ", "SYMBOL", "LABEL", "COLOR", "COLOUR", "SCREENSHOT",
    "SHOWTRAIL", "TRAILS", "MCRE", "GUI", "SSD", "SHOWWIND", "SHOWROUTE", "ATCMODE", "CALC", "HELP", "DOC",
})
#: Up to this many aircraft the separation is tracked at every simulation step; above it, every ``asas_dt``.
_EVERY_STEP_UP_TO = 20
_state: dict = {}


class BlueSkyCommandError(InputError):
    """BlueSky rejected a command of the scenario (or of the runner)."""


@dataclass
class RunResult:
    """What :func:`run_scenario` measured.

    Attributes
    ----------
    reso : str
    conflicts, los : int
        Distinct aircraft pairs that were in conflict / lost separation.
    min_separation_m : float
        Smallest horizontal (great-circle) distance between any two aircraft:
        at every simulation step up to 20 aircraft, at every ``asas_dt``
        above that.
    min_separation_per_pair_m : dict
        ``"A-B"`` -> smallest horizontal distance of that pair [m].
    vertical_separation_at_min_m : float
        The pair's altitude difference when the smallest horizontal distance was taken [m].
    vertical_separation_per_pair_m : dict
        ``"A-B"`` -> that pair's altitude difference at its smallest horizontal distance [m].
    max_altitude_change_m : float
        Largest departure of any aircraft from its first altitude [m]: a vertical resolution's cost.
    path_stretch : float
        Mean over aircraft of flown distance / straight distance between
        its first and last positions (1 = straight).
    wall_s : float
    sim_s : float
        Simulated time covered.
    resolve_calls : int
    resolve_s : float
        Wall time spent in the resolution method's ``resolve``.
    resumenav_s : float
        Wall time spent in its ``resumenav`` (the decision to return to the route).
    """

    reso: str
    conflicts: int
    los: int
    min_separation_m: float
    min_separation_per_pair_m: dict = field(repr=False)
    path_stretch: float
    wall_s: float
    sim_s: float
    resolve_calls: int = 0
    resolve_s: float = 0.0
    resumenav_s: float = 0.0
    vertical_separation_at_min_m: float = math.nan
    max_altitude_change_m: float = 0.0
    vertical_separation_per_pair_m: dict = field(default_factory=dict, repr=False)

    def to_json(self) -> dict:
        return {
            "reso": self.reso,
            "conflicts": self.conflicts,
            "los": self.los,
            "min_separation_m": self.min_separation_m if math.isfinite(self.min_separation_m) else None,
            "vertical_separation_at_min_m": (self.vertical_separation_at_min_m
                                             if math.isfinite(self.vertical_separation_at_min_m) else None),
            "path_stretch": self.path_stretch,
            "max_altitude_change_m": self.max_altitude_change_m,
            "wall_s": self.wall_s,
        }


def _init_bluesky():
    if _state:
        return _state["bs"]
    import bluesky as bs

    workdir = Path(tempfile.mkdtemp(prefix="pncag-bluesky-"))
    # BlueSky keeps working in this folder for the life of the process (it is initialised once): remove it
    # when the process ends, so that no run leaves it behind
    atexit.register(shutil.rmtree, workdir, ignore_errors=True)
    (workdir / "plugins").mkdir()
    shutil.copyfile(Path(__file__).resolve().with_name("bluesky_plugin.py"), workdir / "plugins" / "pncag_reso.py")
    cfg = workdir / "settings.cfg"
    defaults = (Path(bs.__file__).resolve().parent / "resources" / "default.cfg").read_text()
    cfg.write_text(defaults + "\n# pncag\nenabled_plugins = ['datafeed', 'pncag']\n")
    bs.init(mode="sim", detached=True, workdir=str(workdir), configfile=str(cfg))
    messages: list = []
    real_send = bs.net.send

    def send(name, data=None, *args, **kwargs):
        if name in ("ECHO", b"ECHO") and isinstance(data, dict):
            messages.append((data.get("text", ""), data.get("flags", 0)))
        elif name in ("STACK", b"STACK"):
            # a line that is no simulation command is forwarded to a GUI, which detached runs lack;
            # display commands are harmless there, anything else is an unknown command
            for line in str(data).split(";"):
                word = line.strip().split(" ")[0].upper()
                if word and word not in DISPLAY_COMMANDS:
                    messages.append((f"Unknown command: {line.strip()}", bs.BS_CMDERR))
        return real_send(name, data, *args, **kwargs)

    bs.net.send = send
    _state.update(bs=bs, messages=messages, workdir=workdir)
    return bs


def _stack(bs, *commands: str) -> None:
    from bluesky import stack

    for cmd in commands:
        stack.stack(cmd)
    stack.process()
    _raise_errors(bs, "runner command")


def _raise_errors(bs, where: str) -> None:
    errors = [text for text, flags in _state["messages"] if flags in (bs.BS_ARGERR, bs.BS_FUNERR, bs.BS_CMDERR)]
    _state["messages"].clear()
    if errors:
        raise BlueSkyCommandError(f"{where}: BlueSky rejected a command: " + " | ".join(e.replace("\n", " ") for e in errors))


def _step_distance(lat0, lon0, lat1, lon1) -> np.ndarray:
    """Horizontal distances between matching points [m]: the second point in the local east-north frame of the
    first, WGS-84 (pymap3d), as the plugin measures its line of sight."""
    zero = np.zeros(np.broadcast(lat0, lon0, lat1, lon1).shape)
    east, north, _ = pymap3d.geodetic2enu(lat1, lon1, zero, lat0, lon0, zero)
    return np.hypot(east, north)


def _pair_distances(lat: np.ndarray, lon: np.ndarray) -> np.ndarray:
    """Matrix of great-circle distances between all aircraft [m]."""
    return _step_distance(lat[:, None], lon[:, None], lat[None, :], lon[None, :])


def _known_types() -> set[str]:
    """Aircraft types BlueSky 1.1.1's OpenAP performance model knows: its models, their synonyms, its rotorcraft."""
    import json

    import bluesky
    from openap import prop

    folder = Path(bluesky.__file__).resolve().parent / "resources" / "performance" / "OpenAP"
    known = {t.upper() for t in prop.available_aircraft(use_synonym=True)}
    for line in (folder / "synonym.dat").read_text(errors="replace").splitlines():
        key = line.split("#", 1)[0].split("=", 1)[0].strip()
        if key:
            known.add(key.upper())
    rotor = folder / "rotor" / "aircraft.json"
    if rotor.is_file():
        known.update(k.upper() for k in json.loads(rotor.read_text()))
    return known


def _scenario_commands(path: Path, text: str):
    """``(line number, command)`` of each timed line, read as BlueSky 1.1.1's ``readscn`` reads them, except
    that a line it would skip without a word (a bad time stamp; fewer than 10 characters) is an InputError."""
    pending, start = "", 0
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        line = pending + line
        start = start or number
        if line.endswith("\\"):  # continued on the next line
            pending = line[:-1].strip() + " "
            continue
        pending = ""
        body = line.split("#")[0].strip()
        stamp, sep, command = body.partition(">")
        parts = stamp.strip().split(":")
        try:
            if not sep or len(parts) < 3:
                raise ValueError
            int(parts[0]), int(parts[1]), float(parts[2])
        except ValueError:
            raise InputError(f"{path}: line {start}: expected a time stamp and a command, hh:mm:ss.ss>COMMAND, "
                             f"found {raw.strip()[:60]!r}, which BlueSky would skip") from None
        if len(line) < 10:
            raise InputError(f"{path}: line {start}: expected a line of at least 10 characters, found "
                             f"{raw.strip()!r}, which BlueSky would skip")
        yield start, command.strip()
        start = 0


def check_scenario_text(path: Path, warn: Callable[[str], None] | None = None) -> str:
    """The text of a scenario file, or an InputError that names the file, the line and the field.

    An aircraft type that BlueSky's performance model does not know is flown as BlueSky flies it, as its
    default type; ``warn`` is told of each such aircraft (BlueSky warns too, and some of its own example
    scenarios use such types).

    BlueSky drops an aircraft with a latitude of 95 without a word,
    prints its own traceback for a speed of ``abc``, and reports a scenario without two aircraft as a
    minimum separation of infinity, and skips a line with a bad time stamp (or of fewer than 10 characters)
    without a word. So before a run: the file must be UTF-8 text, each line a time stamp and a command
    (``hh:mm:ss.ss>COMMAND``, comments and blank lines aside), each ``CRE`` must have a latitude in [-90, 90], a longitude in [-180, 180] and numbers for heading and speed (the
    altitude may be a flight level), and at least two aircraft must be created.
    """
    data = path.read_bytes()
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InputError(f"{path}: expected a text scenario file (BlueSky .scn), found binary data at byte {exc.start}") from None
    if "\0" in text:
        raise InputError(f"{path}: expected a text scenario file (BlueSky .scn), found a NUL byte at {text.index(chr(0))}")
    known = None
    created = 0
    for number, command in _scenario_commands(path, text):
        if not command.upper().startswith("CRE ") and not command.upper().startswith("CRE,"):
            continue
        args = [a for a in command[3:].replace(",", " ").split() if a]
        where = f"{path}: line {number}: CRE"
        if len(args) < 7:
            raise InputError(f"{where}: expected acid, type, lat, lon, hdg, alt, spd, found {len(args)} arguments")
        acid, actype, lat, lon, hdg, alt, spd = args[:7]
        known = _known_types() if known is None else known
        if actype.upper() not in known and warn is not None:
            warn(f"{where} {acid}: the aircraft type {actype!r} is not in BlueSky's performance model; BlueSky flies "
                 f"it as its default type, and so does this run")
        for name, value, lo, hi in (("lat", lat, -90.0, 90.0), ("lon", lon, -180.0, 180.0),
                                    ("hdg", hdg, -360.0, 360.0), ("spd", spd, 0.0, 2000.0)):
            try:
                x = float(value)
            except ValueError:
                raise InputError(f"{where} {acid}: {name}: expected a number, found {value!r}") from None
            if not (math.isfinite(x) and lo <= x <= hi):
                raise InputError(f"{where} {acid}: {name}: expected a number in [{lo:g}, {hi:g}], found {value!r}")
        created += 1
    if created < 2:
        raise InputError(f"{path}: expected at least two aircraft (CRE commands) for a separation to measure, "
                         f"found {created}")
    return text


def check_resolution_lines(path: Path, text: str, reso: str) -> None:
    """Refuse a scenario whose own ``RESO`` (or ``ASAS OFF``) would override the method asked for.

    BlueSky runs the scenario's commands after the runner's, so a ``RESO PNCAG`` line in a scenario run with
    ``--reso MVP`` would fly PNCAG and report it as MVP. A ``RESO`` line naming the method asked for (or
    ``ASAS ON``) is accepted; any other is an InputError naming its line.
    """
    for number, command in _scenario_commands(path, text):
        words = command.replace(",", " ").split()
        if not words:
            continue
        head = words[0].upper()
        arg = words[1].upper() if len(words) > 1 else ""
        if head == "RESO" and arg and arg != reso:
            raise InputError(f"{path}: line {number}: RESO {words[1]}: the scenario sets its own resolution method, "
                             f"which would override --reso {reso} (expected RESO {reso} or no RESO line)")
        if head == "ASAS" and arg == "OFF" and reso != "OFF":
            raise InputError(f"{path}: line {number}: ASAS OFF: the scenario turns conflict detection off, which "
                             f"would override --reso {reso} (expected --reso OFF, or no ASAS OFF line)")


def run_scenario(path: str | Path, reso: str = "PNCAG", duration: float | None = None,
                 track_separation: bool = True) -> RunResult:
    """Run one scenario file headless (see the module docs).

    Raises
    ------
    FileNotFoundError
        If the scenario does not exist.
    ValueError
        For an unknown method or a non-positive duration.
    BlueSkyCommandError
        If BlueSky rejects a command of the scenario.
    """
    path = Path(path)
    reso = reso.upper()
    if reso not in METHODS:
        raise InputError(f"--reso: expected one of {', '.join(METHODS)}, found {reso!r}")
    if not path.is_file():
        raise FileNotFoundError(f"{path}: expected a BlueSky scenario file, found no such file")
    if duration is not None and not (math.isfinite(duration) and duration > 0):
        raise InputError(f"--duration: expected a time > 0 s, found {duration!r}")
    text = check_scenario_text(path, warn=lambda m: print(f"bluesky: {m}", file=sys.stderr, flush=True))
    check_resolution_lines(path, text, reso)
    if duration is None and "QUIT" not in text.upper():
        raise InputError(f"{path}: expected a QUIT in the scenario or a --duration, found neither")
    # BlueSky prints its progress to standard output; keep that free for the caller's results
    with contextlib.redirect_stdout(sys.stderr):
        return _run(path, reso, duration, track_separation)


def _load(path: Path, reso: str):
    """BlueSky with the scenario ``path`` loaded and its first step taken, CStateBased detection and
    ``RESO reso`` set before the scenario's own commands run (a new CDMETHOD resets the zone sizes)."""
    bs = _init_bluesky()
    from bluesky import stack

    _state["messages"].clear()
    stack.stack(f"IC {path.resolve()}")
    stack.process()
    _raise_errors(bs, str(path))
    _stack(bs, "CDMETHOD CSTATEBASED", "ASAS ON", f"RESO {reso}", "FF")
    bs.sim.step()
    _raise_errors(bs, str(path))
    return bs


def _run(path: Path, reso: str, duration: float | None, track_separation: bool) -> RunResult:
    bs = _load(path, reso)
    sim, traf = bs.sim, bs.traf

    cr = traf.cr
    calls = {"n": 0, "s": 0.0, "r": 0.0}
    real_resolve = cr.resolve

    def timed_resolve(conf, ownship, intruder):
        t0 = time.perf_counter()
        out = real_resolve(conf, ownship, intruder)
        calls["s"] += time.perf_counter() - t0
        calls["n"] += 1
        return out

    real_resume = cr.resumenav

    def timed_resume(conf, ownship, intruder):
        t0 = time.perf_counter()
        out = real_resume(conf, ownship, intruder)
        calls["r"] += time.perf_counter() - t0
        return out

    cr.resolve = timed_resolve
    cr.resumenav = timed_resume
    t_start = time.perf_counter()
    sim0 = sim.simt
    min_pair: dict = {}
    vertical_at: dict = {}
    alt_first: dict = {}
    alt_change = 0.0
    flown: dict = {}
    first: dict = {}
    track_ids: list = []
    flown_arr = np.zeros(0)
    prev_lat = prev_lon = np.zeros(0)
    last_sample = -math.inf
    try:
        while sim.state != bs.END:
            if duration is not None and sim.simt - sim0 >= duration:
                break
            sim.step()
            _raise_errors(bs, str(path))
            ids = list(traf.id)
            lat, lon, alt = np.array(traf.lat), np.array(traf.lon), np.array(traf.alt)
            for a, h in zip(ids, alt):
                alt_change = max(alt_change, abs(h - alt_first.setdefault(a, h)))
            if ids != track_ids:  # aircraft created or deleted: carry the tallies over by callsign
                for acid, d in zip(track_ids, flown_arr):
                    flown[acid] = d
                track_ids = ids
                flown_arr = np.array([flown.get(a, 0.0) for a in ids])
                for a, la, lo in zip(ids, lat, lon):
                    first.setdefault(a, (la, lo))
                prev_lat, prev_lon = lat, lon
            step_len = _step_distance(prev_lat, prev_lon, lat, lon)
            flown_arr = flown_arr + step_len
            prev_lat, prev_lon = lat, lon
            sample_now = len(ids) <= _EVERY_STEP_UP_TO or (sim.simt - last_sample) >= bs.settings.asas_dt - 1e-9
            if track_separation and len(ids) > 1 and sample_now:
                last_sample = sim.simt
                d = _pair_distances(lat, lon)
                iu, ju = np.triu_indices(len(ids), 1)
                dd = d[iu, ju]
                close = dd < 20_000.0  # pairs farther than 20 km cannot set a record worth keeping
                for a, b, v in zip(iu[close], ju[close], dd[close]):
                    key = "-".join(sorted((ids[a], ids[b])))
                    if v < min_pair.get(key, math.inf):
                        min_pair[key] = float(v)
                        vertical_at[key] = float(abs(alt[a] - alt[b]))
    finally:
        cr.resolve = real_resolve
        cr.resumenav = real_resume
    wall = time.perf_counter() - t_start
    for acid, d in zip(track_ids, flown_arr):
        flown[acid] = d
    last = {a: (la, lo) for a, la, lo in zip(list(traf.id), np.array(traf.lat), np.array(traf.lon))}
    stretches = []
    for acid, dist in flown.items():
        if acid not in last:
            continue
        straight = float(_step_distance(np.array([first[acid][0]]), np.array([first[acid][1]]),
                                        np.array([last[acid][0]]), np.array([last[acid][1]]))[0])
        if straight > 1.0:
            stretches.append(dist / straight)
    conf = traf.cd
    return RunResult(
        reso=reso,
        conflicts=len(conf.confpairs_all and {tuple(sorted(p)) for p in conf.confpairs_all}),
        los=len(conf.lospairs_all and {tuple(sorted(p)) for p in conf.lospairs_all}),
        min_separation_m=min(min_pair.values()) if min_pair else math.inf,
        min_separation_per_pair_m=min_pair,
        vertical_separation_at_min_m=vertical_at[min(min_pair, key=min_pair.get)] if min_pair else math.nan,
        vertical_separation_per_pair_m=vertical_at,
        max_altitude_change_m=float(alt_change),
        path_stretch=float(np.mean(stretches)) if stretches else 1.0,
        wall_s=wall,
        sim_s=float(sim.simt - sim0),
        resolve_calls=calls["n"],
        resolve_s=calls["s"],
        resumenav_s=calls["r"],
    )


def detection_step_time(text: str, reso: str = "MVP", steps: int = 3) -> tuple[float, float]:
    """BlueSky's cost of one detection-and-resolution step on the scenario ``text``: the mean wall time of
    ``traf.cd.update`` and ``traf.cr.update`` together (CStateBased detection, ``RESO reso``) over
    ``steps`` of them after the first (which carries the creation of the traffic), and the real-time factor
    of the simulation over those seconds (every step of BlueSky, detection or not)."""
    folder = Path(tempfile.mkdtemp(prefix="pncag-bluesky-step-"))
    try:
        path = folder / "traffic.scn"
        path.write_text(text)
        # BlueSky prints its progress to standard output; keep that free for the caller's results
        with contextlib.redirect_stdout(sys.stderr):
            bs = _load(path, reso.upper())
            from bluesky import stack

            sim, traf = bs.sim, bs.traf
            cd, cr = traf.cd, traf.cr
            real_cd, real_cr = cd.update, cr.update
            times: list[float] = []
            pending = {"t": 0.0}

            def timed_cd(*a, **k):
                t0 = time.perf_counter()
                out = real_cd(*a, **k)
                pending["t"] = time.perf_counter() - t0
                return out

            def timed_cr(*a, **k):
                t0 = time.perf_counter()
                out = real_cr(*a, **k)
                times.append(pending["t"] + time.perf_counter() - t0)
                return out

            # traf.cd and traf.cr are BlueSky proxies that hold copies of their objects' bound methods:
            # the traffic calls those copies, so they are what is replaced (and put back)
            cd.__dict__["update"], cr.__dict__["update"] = timed_cd, timed_cr
            try:
                while len(times) < 1:  # the first detection: not counted
                    sim.step()
                sim0, wall0 = sim.simt, time.perf_counter()
                while len(times) < steps + 1:
                    sim.step()
                    _raise_errors(bs, str(path))
                factor = (sim.simt - sim0) / max(time.perf_counter() - wall0, 1e-12)
            finally:
                cd.__dict__["update"], cr.__dict__["update"] = real_cd, real_cr
            stack.stack("RESET")
            stack.process()
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    return float(np.mean(times[1:])), float(factor)


def check_benchmark_sizes(sizes, minutes, names=("sizes", "minutes")) -> tuple[list[int], int]:
    """The aircraft counts and minutes of :func:`resolve_benchmark`, or an InputError naming the bad one
    (``names``: how the caller calls them)."""
    if len(sizes) == 0:
        raise InputError(f"{names[0]}: expected at least one aircraft count, found none")
    sizes = [check_count(names[0], n, minimum=2, what="aircraft", maximum=MAX_BENCH_AIRCRAFT,
                         why="BlueSky compares every pair of aircraft at each step") for n in sizes]
    minutes = check_count(names[1], minutes, minimum=1, what="minutes", maximum=MAX_BENCH_MINUTES,
                          why="the traffic scenario ends at mm:00 of the first hour")
    return sizes, minutes


def resolve_benchmark(sizes=(500, 2000), minutes: int = 2, methods=("PNCAG", "MVP"), progress=None) -> list[dict]:
    """Time ``resolve`` and ``resumenav`` per call for each method and traffic size, in one process.

    Each size flies :func:`pncag.integrations.bluesky_scenarios.traffic_scn`
    (seed = size, the density of ``traffic_200``) for ``minutes`` of
    simulated time; separation is not tracked, so the wall time is BlueSky's.
    """
    from .bluesky_scenarios import traffic_scn

    sizes, minutes = check_benchmark_sizes(sizes, minutes)
    for n in sizes:
        # BlueSky's conflict detection holds about twenty n-by-n matrices of doubles
        check_memory_need(f"bluesky-bench with {n} aircraft", int(n) ** 2 * 8 * 20, "use fewer aircraft")
    folder = Path(tempfile.mkdtemp(prefix="pncag-bluesky-bench-"))
    atexit.register(shutil.rmtree, folder, ignore_errors=True)
    rows = []
    for n in sizes:
        scn = folder / f"traffic_{n}.scn"
        scn.write_text(traffic_scn(int(n), seed=int(n), minutes=int(minutes)))
        for reso in methods:
            if progress:
                progress(f"{n} aircraft, RESO {reso} ...")
            r = run_scenario(scn, reso, track_separation=False)
            calls = max(r.resolve_calls, 1)
            rows.append({
                "aircraft": int(n), "reso": reso, "resolve_calls": r.resolve_calls,
                "resolve_ms_per_call": 1e3 * r.resolve_s / calls, "resumenav_ms_per_call": 1e3 * r.resumenav_s / calls,
                "conflicts": r.conflicts, "los": r.los, "wall_s": r.wall_s,
            })
    return rows
