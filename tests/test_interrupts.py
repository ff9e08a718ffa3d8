"""Ctrl-C at many moments of a run, as a terminal sends it (SIGINT to the whole process group: the command and
the Dask workers it starts): exit code 2, one line of error, no traceback, and what was written stays whole.

Each moment is a delay after the interpreter has started and begun to load the libraries (before that, in
Python's own start of a few tens of milliseconds, a Ctrl-C is Python's to report); on a busy machine (these tests run beside the rest of the suite) the
same delay falls at another stage, so the delays span start-up (the libraries loading), the cluster
starting, flying and writing. A Ctrl-C that comes while the local workers start is not seen (they start
with SIGINT ignored, and so does the client meanwhile), so the test presses it again every 2 s, as a user
does.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pandas as pd
import pytest

from pncag.experiments.campaign.runner import MANIFEST

pytestmark = pytest.mark.engine


def _as_from_a_terminal() -> None:
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _wait_until_the_libraries_load(pid: int) -> None:
    """Until the interpreter maps a library of site-packages: it has started and runs ``pncag``'s entry.
    (Before that, in the interpreter's own start, a Ctrl-C is Python's to report.)"""
    deadline = time.time() + 60
    while time.time() < deadline:
        try:
            if "site-packages" in open(f"/proc/{pid}/maps").read():
                return
        except OSError:
            return
        time.sleep(0.01)


def _interrupt(cmd: list[str], delay: float, env: dict | None = None) -> tuple[int, str]:
    """Run ``python -m pncag CMD`` in a process group of its own; after ``delay`` s send SIGINT to the group,
    and again every 2 s until it exits. Its exit code and standard error."""
    proc = subprocess.Popen([sys.executable, "-m", "pncag", *cmd], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env={**os.environ, **(env or {})}, preexec_fn=_as_from_a_terminal,
                            start_new_session=True)
    _wait_until_the_libraries_load(proc.pid)
    time.sleep(delay)
    for _ in range(30):
        if proc.poll() is not None:
            break
        try:
            os.killpg(proc.pid, signal.SIGINT)
        except ProcessLookupError:
            break
        try:
            proc.wait(timeout=2)
        except subprocess.TimeoutExpired:
            continue
    _, err = proc.communicate(timeout=120)
    return proc.returncode, err


def _one_error_line(code: int, err: str) -> None:
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    errors = [line for line in err.splitlines() if line.startswith("pncag: error:")]
    if code == 2:
        assert len(errors) == 1 and "interrupted" in errors[0], err
    else:  # the run ended before the first Ctrl-C reached it
        assert code == 0 and not errors, err


@pytest.mark.parametrize("delay", [0.0, 0.5, 1.5, 3.0, 5.0, 8.0])
def test_ctrl_c_on_a_dask_campaign(tmp_path, delay):
    out = tmp_path / "c"
    code, err = _interrupt(["campaign", "--n", "1200", "--seed", "4", "--methods", "pncag", "--chunk", "200",
                            "--workers", "1", "--out", str(out)], delay, {"PNCAG_CHUNK_SLEEP": "1.0"})
    _one_error_line(code, err)
    if (out / MANIFEST).is_file():  # every chunk the manifest names is whole
        for c in json.loads((out / MANIFEST).read_text())["chunks"].values():
            assert len(pd.read_parquet(out / c["file"])) == c["rows"]
    else:
        assert "before anything was written" in err or code == 2, err


@pytest.mark.parametrize("delay", [0.0, 0.6, 2.0])
def test_ctrl_c_on_encounters_keeps_an_earlier_file(tmp_path, delay):
    target = tmp_path / "e.parquet"
    target.write_bytes(b"earlier output")
    code, err = _interrupt(["encounters", "--n", "200000", "--out", str(target), "--force"], delay)
    _one_error_line(code, err)
    if code == 2:
        assert target.read_bytes() == b"earlier output"


@pytest.mark.parametrize("delay", [0.0, 1.0, 2.5])
def test_ctrl_c_on_traffic(tmp_path, delay):
    code, err = _interrupt(["traffic", "--generate", "300", "--seed", "1", "--duration", "3000", "--out",
                            str(tmp_path / "t")], delay)
    _one_error_line(code, err)


_SWALLOWED = """
import sys, time, weakref
import pncag.cli

class Thing:
    pass

def cb(ref):  # where the import system's module locks are freed, Python prints and swallows an exception
    raise KeyboardInterrupt

def main(argv):
    thing = Thing()
    ref = weakref.ref(thing, cb)
    del thing
    time.sleep(10)
    return 0

pncag.cli.main = main
sys.argv = ["pncag"]
from pncag.__main__ import console
console()
"""


def test_a_ctrl_c_that_python_would_swallow_is_sent_again():
    """A KeyboardInterrupt raised in a weak reference's callback (as a Ctrl-C arriving while the import system
    frees a module lock) is not printed as ignored: the same interruption ends the run with one line."""
    proc = subprocess.run([sys.executable, "-c", _SWALLOWED], capture_output=True, text=True, timeout=60,
                          preexec_fn=_as_from_a_terminal)
    assert proc.returncode == 2, proc.stderr
    assert "Exception ignored" not in proc.stderr
    _one_error_line(proc.returncode, proc.stderr)
