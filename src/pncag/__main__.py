"""``python -m pncag`` and the ``pncag`` console script: the command-line interface.

This module imports nothing of the package until it runs, so that a Ctrl-C while the libraries load
(the first seconds of a run) ends as any other interruption does: one line and exit code 2.
"""

import os
import signal
import sys

_INTERRUPTED = "pncag: error: interrupted while starting, before anything was written\n"
_SEEN = []


def _on_sigint(signum, frame):
    _SEEN.append(signum)
    if _in_a_c_callback(frame):
        # a KeyboardInterrupt raised in a ctypes callback (llvmlite's object cache, while numba compiles or
        # loads its cache) or a finaliser would be printed and swallowed there: the same Ctrl-C is sent again
        # a moment later
        _send_again()
        return
    raise KeyboardInterrupt


def _send_again() -> None:
    import threading

    threading.Timer(0.1, os.kill, (os.getpid(), signal.SIGINT)).start()


def _on_unraisable(unraisable) -> None:
    """``sys.unraisablehook``: a KeyboardInterrupt that Python could not raise where it came (a weak
    reference's callback, such as the import system's module locks; a finaliser; a ctypes callback that
    ``_in_a_c_callback`` does not know) is not printed but sent again a moment later; anything else is
    reported as Python reports it."""
    if isinstance(unraisable.exc_value, KeyboardInterrupt):
        _send_again()
        return
    sys.__unraisablehook__(unraisable)


def _in_a_c_callback(frame) -> bool:
    """Whether ``frame`` runs where Python would print and swallow an exception: a ctypes callback of
    llvmlite, or a finaliser (``__del__``)."""
    while frame is not None:
        if "llvmlite" in frame.f_code.co_filename or frame.f_code.co_name == "__del__":
            return True
        frame = frame.f_back
    return False


def _exit_now(code: int) -> None:
    """Exit with ``code`` at once. After a Ctrl-C the interpreter may still remember it (a KeyboardInterrupt
    that crossed a C extension's ``PyRun_String`` while a library loaded) and would end the process by
    SIGINT instead of the code; everything the command writes is closed by then."""
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


def console() -> None:
    """Run ``pncag`` with the process's arguments and exit with its code."""
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:  # not where SIGINT is ignored
        signal.signal(signal.SIGINT, _on_sigint)
        sys.unraisablehook = _on_unraisable
    try:
        from .cli import main

        code = main(sys.argv[1:])
    except BaseException:
        # a Ctrl-C while a library loads: the KeyboardInterrupt itself, or what an extension module's
        # initialisation made of it (an ImportError "initialization failed")
        if not _SEEN or isinstance(sys.exc_info()[1], SystemExit):
            raise
        sys.stderr.write(_INTERRUPTED)
        _exit_now(2)
    if _SEEN:
        _exit_now(code)
    sys.exit(code)


if __name__ == "__main__":
    console()
