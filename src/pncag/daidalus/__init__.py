"""NASA DAIDALUS through JPype: a configuration, an ownship and its traffic in the package's frame, and
DAIDALUS's alert levels, times to violation and guidance bands, in SI units.

DAIDALUS 2.0 (Java, NASA Open Source Agreement 1.3) is not shipped with pncag: :mod:`.build` finds or
builds its jar, and :func:`start_jvm` loads it (``pip install 'pncag[daidalus]'`` for JPype; a Java runtime).

**Frames and units.** pncag's local frame is east-north-up in metres and metres per second. DAIDALUS's
Euclidean states (``Position.makeXYZ``, ``Velocity.makeVxyz``) are the same axes, so a state passes
unchanged, in "m" and "m/s". DAIDALUS's directions are tracks, clockwise from north: a band of directions
``[a, b]`` holds the velocities ``(sin psi, cos psi)`` for ``psi`` in it, in radians here (DAIDALUS's
internal unit). Speeds are in m/s, vertical speeds in m/s (up positive), altitudes in m.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.errors import InputError
from .build import DaidalusMissing, daidalus_jar

__all__ = ["Band", "Bands", "Daidalus", "DaidalusMissing", "Recovery", "REGIONS", "start_jvm"]

#: DAIDALUS's band regions, in its order (``BandsRegion``): NONE is conflict-free, FAR, MID and NEAR are the
#: preventive, corrective and warning levels, RECOVERY the bands to regain well clear
REGIONS = ("NONE", "FAR", "MID", "NEAR", "RECOVERY", "UNKNOWN")

_JAVA = {}


def start_jvm(jar: str | Path | None = None):
    """Start the Java virtual machine with DAIDALUS on its class path (once per process) and return the
    ``gov.nasa.larcfm`` package. ``jar`` defaults to :func:`~.build.daidalus_jar`. Raises
    :class:`~.build.DaidalusMissing` naming what is missing: JPype, a Java runtime, or the jar."""
    if "pkg" in _JAVA:
        return _JAVA["pkg"]
    try:
        import jpype
        import jpype.imports  # noqa: F401  (the import hook for Java packages)
    except ImportError:
        raise DaidalusMissing("DAIDALUS: expected JPype to load the Java library, found none; install the "
                              "daidalus extra: pip install 'pncag[daidalus]'") from None
    path = Path(jar) if jar is not None else daidalus_jar()
    if not jpype.isJVMStarted():
        try:
            jvm = jpype.getDefaultJVMPath()
        except jpype.JVMNotFoundException:
            raise DaidalusMissing("DAIDALUS: expected a Java runtime (11 or later), found none; install one, or "
                                  "set JAVA_HOME to it") from None
        jpype.startJVM(jvm, classpath=[str(path)], convertStrings=True)
    else:
        jpype.addClassPath(str(path))
    try:
        pkg = jpype.JPackage("gov").nasa.larcfm
        pkg.ACCoRD.Daidalus  # noqa: B018  (fails here if the class path lacks it)
    except (AttributeError, TypeError, ImportError):
        raise DaidalusMissing(f"{path}: expected a DAIDALUS jar (gov.nasa.larcfm.ACCoRD.Daidalus), found no such "
                              f"class in it") from None
    _JAVA["pkg"] = pkg
    return pkg


@dataclass(frozen=True)
class Band:
    """One interval of a band: ``[low, high]`` in SI units (rad clockwise from north for directions) and
    its region (:data:`REGIONS`)."""

    low: float
    high: float
    region: str


@dataclass(frozen=True)
class Recovery:
    """DAIDALUS's recovery information of one dimension of the bands (``RecoveryInformation``)."""

    computed: bool
    saturated: bool
    time_to_recovery: float
    horizontal_distance: float
    vertical_distance: float
    n_factor: int


@dataclass(frozen=True)
class Bands:
    """The guidance bands of the current states, per dimension, each with its recovery information."""

    direction: tuple[Band, ...]
    horizontal_speed: tuple[Band, ...]
    vertical_speed: tuple[Band, ...]
    altitude: tuple[Band, ...]
    recovery: dict


_DIMENSIONS = {"direction": "horizontalDirection", "horizontal_speed": "horizontalSpeed",
               "vertical_speed": "verticalSpeed", "altitude": "altitude"}


def _vector(name: str, value, size: int = 3) -> np.ndarray:
    x = np.asarray(value, dtype=float)
    if x.shape != (size,) or not np.all(np.isfinite(x)):
        raise InputError(f"{name}: expected {size} finite numbers (east, north, up) in SI units, found {value!r}")
    return x


class Daidalus:
    """One DAIDALUS object: its configuration, the ownship and the traffic, in the package's frame.

    Parameters
    ----------
    configuration : str or Path, optional
        A DAIDALUS ``.conf`` file; default DO-365B without sensor uncertainty mitigation, as DAIDALUS's
        ``set_DO_365B(true, false)`` sets it (the same as its ``Configurations/DO_365B_no_SUM.conf``).
    """

    def __init__(self, configuration: str | Path | None = None) -> None:
        self._pkg = start_jvm()
        self._daa = self._pkg.ACCoRD.Daidalus()
        if configuration is None:
            self._daa.set_DO_365B(True, False)
        else:
            path = Path(configuration)
            if not path.is_file():
                raise InputError(f"configuration: expected a DAIDALUS configuration file, found no such file {path}")
            if not self._daa.loadFromFile(str(path)):
                raise InputError(f"{path}: expected a DAIDALUS configuration (key = value lines), found one "
                                 f"DAIDALUS could not read")
        self._traffic = 0

    def set_volume(self, radius: float, half_height: float) -> None:
        """Protect a cylinder of ``radius`` by ``half_height`` [m] in place of the configuration's well clear:
        every well-clear detector of every alerter (DO-365's are ``WCV_TAUMOD``) takes DTHR = ``radius``, ZTHR =
        ``half_height`` and TTHR = TCOA = 0 (no modified tau: the cylinder itself), and the recovery bands aim at the same
        distances (``min_horizontal_recovery``, ``min_vertical_recovery``). The alerting times and every
        other parameter stay the configuration's. This is how ``pncag compare`` gives DAIDALUS the volume
        every other method protects there (the ``daidalus-cylinder`` method)."""
        for name, x in (("radius", radius), ("half_height", half_height)):
            if not (isinstance(x, (int, float)) and np.isfinite(x) and x > 0):
                raise InputError(f"{name}: expected a distance > 0 m, found {x!r}")
        pd = self._daa.getParameterData()
        keys = [str(k) for k in pd.getKeyList()]
        if not any(k.endswith("_WCV_DTHR") for k in keys):
            raise InputError("volume: expected a configuration whose detectors are DAIDALUS's well-clear (WCV_*) "
                             "ones, found none")
        values = {"_WCV_DTHR": (radius, "m"), "_WCV_ZTHR": (half_height, "m"), "_WCV_TTHR": (0.0, "s"),
                  "_WCV_TCOA": (0.0, "s")}
        for key in keys:
            for suffix, (value, unit) in values.items():
                if key.endswith(suffix):
                    pd.set(key, float(value), unit)
        pd.set("min_horizontal_recovery", float(radius), "m")
        pd.set("min_vertical_recovery", float(half_height), "m")
        self._daa.setParameterData(pd)

    @property
    def java(self):
        """The ``gov.nasa.larcfm.ACCoRD.Daidalus`` object itself."""
        return self._daa

    def set_ownship(self, position, velocity, time: float = 0.0, name: str = "ownship") -> None:
        """The ownship's state (east, north, up [m], [m/s]) at ``time`` [s]; the traffic is cleared."""
        Util = self._pkg.Util
        p, v = _vector("position", position), _vector("velocity", velocity)
        self._daa.setOwnshipState(name, Util.Position.makeXYZ(p[0], "m", p[1], "m", p[2], "m"),
                                  Util.Velocity.makeVxyz(v[0], v[1], "m/s", v[2], "m/s"), float(time))
        self._traffic = 0

    def add_traffic(self, position, velocity, time: float | None = None, name: str | None = None) -> int:
        """An intruder's state in the same frame; returns its index (1, 2, ...) for :meth:`alert_level`."""
        Util = self._pkg.Util
        p, v = _vector("position", position), _vector("velocity", velocity)
        self._traffic += 1
        pos = Util.Position.makeXYZ(p[0], "m", p[1], "m", p[2], "m")
        vel = Util.Velocity.makeVxyz(v[0], v[1], "m/s", v[2], "m/s")
        name = name or f"intruder{self._traffic}"
        if time is None:
            return int(self._daa.addTrafficState(name, pos, vel))
        return int(self._daa.addTrafficState(name, pos, vel, float(time)))

    def alert_level(self, index: int) -> int:
        """DAIDALUS's alert level of intruder ``index`` (0 none; in DO-365, 1 preventive, 2 corrective,
        3 warning)."""
        return int(self._daa.alertLevel(int(index)))

    def time_to_violation(self, index: int) -> float:
        """Seconds to the violation of the corrective volume (0 in violation, inf for none within the
        look-ahead)."""
        return float(self._daa.timeToCorrectiveVolume(int(index)))

    def corrective_level(self) -> int:
        """The alert level of the corrective region (2 in DO-365)."""
        return int(self._daa.correctiveAlertLevel(1))

    def bands(self) -> Bands:
        """The four kinds of bands of the current states, in SI units, with their recovery information."""
        daa = self._daa
        out = {}
        recovery = {}
        for key, stem in _DIMENSIONS.items():
            n = int(getattr(daa, f"{stem}BandsLength")())
            interval, region = getattr(daa, f"{stem}IntervalAt"), getattr(daa, f"{stem}RegionAt")
            bands = []
            for i in range(n):
                iv = interval(i)
                bands.append(Band(float(iv.low), float(iv.up), str(region(i).toString())))
            out[key] = tuple(bands)
            info = getattr(daa, f"{stem}RecoveryInformation")()
            recovery[key] = Recovery(bool(info.recoveryBandsComputed()), bool(info.recoveryBandsSaturated()),
                                     float(info.timeToRecovery()), float(info.recoveryHorizontalDistance()),
                                     float(info.recoveryVerticalDistance()), int(info.nFactor()))
        return Bands(recovery=recovery, **out)

