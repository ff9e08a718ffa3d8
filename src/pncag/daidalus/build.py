"""Finding, or building, NASA DAIDALUS's jar.

DAIDALUS is Java (NASA Open Source Agreement 1.3); pncag does not ship it. :func:`daidalus_jar` returns
the jar to load, the first of:

1. ``PNCAG_DAIDALUS_JAR``: a jar the user already has;
2. ``PNCAG_DAIDALUS``: a DAIDALUS checkout (its top folder, which holds ``Java/src``, or ``Java/`` itself),
   built into the cache;
3. the copy beside this repository, ``../shared/vendor/daidalus``, where it exists, built into the cache.

The jar is built with ``javac`` (a JDK 11 or later) from the checkout's ``Java/src/gov`` tree into
``<cache>/daidalus/DAIDALUS-<version>-<digest>.jar``, ``<digest>`` a hash of the sources, so a changed
checkout builds anew and an unchanged one is built once. Nothing is written into the checkout (the
upstream ``make lib`` writes its classes beside the sources). The cache is ``PNCAG_CACHE_DIR`` if set,
else ``$XDG_CACHE_HOME/pncag`` (``~/.cache/pncag``); ``make test`` sets it to ``.cache/`` in the
repository.
"""

from __future__ import annotations

import hashlib
import os
import re
import shutil
import subprocess
import tempfile
import zipfile
from pathlib import Path

from ..core.errors import InputError

__all__ = ["DaidalusMissing", "cache_dir", "build_jar", "daidalus_jar", "find_source"]

_HERE = Path(__file__).resolve()
#: ``../shared/vendor/daidalus`` from the repository root, for a checkout of this repository
VENDORED = _HERE.parents[3] / ".." / "shared" / "vendor" / "daidalus"
HOW = ("set PNCAG_DAIDALUS_JAR to a DAIDALUS jar, or PNCAG_DAIDALUS to a checkout of "
       "https://github.com/nasa/daidalus (the folder that holds Java/src) and have a JDK's javac on PATH")


class DaidalusMissing(InputError):
    """DAIDALUS cannot be loaded: the message says what is missing (the jar, a JDK, a JVM, JPype) and how to
    provide it."""


def cache_dir() -> Path:
    """Where built jars are kept: ``PNCAG_CACHE_DIR``, else ``$XDG_CACHE_HOME/pncag`` (``~/.cache/pncag``)."""
    if os.environ.get("PNCAG_CACHE_DIR"):
        return Path(os.environ["PNCAG_CACHE_DIR"]).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or (Path.home() / ".cache")
    return Path(base).expanduser() / "pncag"


def find_source() -> Path | None:
    """The ``Java`` folder of the DAIDALUS checkout to build (``PNCAG_DAIDALUS``, else the vendored copy), or
    None where there is neither. A ``PNCAG_DAIDALUS`` that is not a checkout is an error that names it."""
    given = os.environ.get("PNCAG_DAIDALUS")
    if given:
        root = Path(given).expanduser()
        for java in (root / "Java", root):
            if (java / "src" / "gov" / "nasa" / "larcfm" / "ACCoRD").is_dir():
                return java
        raise DaidalusMissing(f"PNCAG_DAIDALUS: expected a DAIDALUS checkout (a folder holding "
                              f"Java/src/gov/nasa/larcfm/ACCoRD), found {root}")
    java = VENDORED.resolve() / "Java"
    return java if (java / "src" / "gov").is_dir() else None


def _version(java: Path) -> str:
    notes = java / "RELEASE-NOTES.txt"
    if notes.is_file():
        m = re.search(r"Release:\s+v?(\d+\.\d+(?:\.\d+)?)", notes.read_text(errors="replace"))
        if m:
            return m.group(1)
    return "unknown"


def _sources(java: Path) -> list[Path]:
    return sorted((java / "src" / "gov").rglob("*.java"))


def build_jar(java: Path, cache: Path | None = None) -> Path:
    """The jar of the checkout's ``Java`` folder, built into the cache unless it is there already.

    Raises :class:`DaidalusMissing` without a ``javac``, and with javac's own message if it fails."""
    sources = _sources(java)
    if not sources:
        raise DaidalusMissing(f"{java}: expected the DAIDALUS Java sources under src/gov, found none")
    digest = hashlib.sha256()
    for path in sources:
        digest.update(path.relative_to(java).as_posix().encode())
        digest.update(path.read_bytes())
    out_dir = (cache or cache_dir()) / "daidalus"
    jar = out_dir / f"DAIDALUS-{_version(java)}-{digest.hexdigest()[:12]}.jar"
    if jar.is_file():
        return jar
    javac = shutil.which("javac")
    if javac is None:
        raise DaidalusMissing(f"DAIDALUS: expected a Java compiler (javac, JDK 11 or later) on PATH to build the "
                              f"jar from {java}, found none; install a JDK, or {HOW}")
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=out_dir, prefix=".build-") as tmp:
        classes = Path(tmp) / "classes"
        listing = Path(tmp) / "sources.txt"
        listing.write_text("\n".join(f'"{p.as_posix()}"' for p in sources) + "\n")
        done = subprocess.run([javac, "-nowarn", "-encoding", "UTF-8", "-d", str(classes), f"@{listing}"],
                              capture_output=True, text=True)
        if done.returncode != 0:
            raise DaidalusMissing(f"{java}: javac could not build DAIDALUS (exit {done.returncode}):\n"
                                  f"{done.stderr.strip()[-2000:]}")
        part = Path(tmp) / jar.name
        with zipfile.ZipFile(part, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr("META-INF/MANIFEST.MF", "Manifest-Version: 1.0\nCreated-By: pncag\n")
            for path in sorted(classes.rglob("*.class")):
                z.write(path, path.relative_to(classes).as_posix())
        os.replace(part, jar)  # whole or absent: a run killed mid-build leaves no half jar
    return jar


def daidalus_jar() -> Path:
    """The jar to load (see the module docs), built if it must be; :class:`DaidalusMissing` says what to do
    where there is none."""
    given = os.environ.get("PNCAG_DAIDALUS_JAR")
    if given:
        jar = Path(given).expanduser()
        if not jar.is_file():
            raise DaidalusMissing(f"PNCAG_DAIDALUS_JAR: expected a DAIDALUS jar, found no such file {jar}")
        return jar
    java = find_source()
    if java is None:
        raise DaidalusMissing(f"DAIDALUS: expected a DAIDALUS jar or checkout, found neither; {HOW}")
    return build_jar(java)


def main() -> int:
    """Find or build the jar and print its path (``make daidalus``); exit 2 with the reason where there is
    none."""
    import sys

    try:
        print(daidalus_jar())
    except DaidalusMissing as exc:
        print(f"pncag: error: {exc}", file=sys.stderr)
        return 2
    return 0

