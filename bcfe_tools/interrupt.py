"""The process's Ctrl-C policy: the first press interrupts, every later one is swallowed,
and the process leaves with exit code 130 without going through the part of interpreter
shutdown that would make a press fatal.

    from bcfe_tools import interrupt
    interrupt.install()                       # once, at the start of a command
    try:
        work()                                # the first Ctrl-C raises KeyboardInterrupt here
    except KeyboardInterrupt:
        interrupt.leave("interrupted")        # prints, flushes, exits 130: never returns

Why a policy and not Python's default handler: Python raises KeyboardInterrupt for *every*
press, so a second press lands inside the first one's clean-up (``finally`` blocks that
stop workers or remove a temporary output folder) and cuts it short; and during
interpreter finalization Python puts back the default SIGINT action, so a press then kills
the process by signal (exit -2, no message, clean-up unfinished). Here the first press
raises KeyboardInterrupt and replaces the handler with a Python no-op, so later presses,
also those already pending, do nothing; :func:`leave` runs the ``atexit`` functions itself
and ends the process with ``os._exit``, so finalization, and its default SIGINT, never
comes. How fast the machine is, and when the presses land, no longer matters.

A SIGINT that was ignored when the process started (a background command of a shell without
job control) stays ignored, as Python itself does. Elsewhere than the main thread, where
handlers cannot be set, :func:`install` does nothing.
"""
from __future__ import annotations

import atexit
import os
import signal
import sys
import threading
from typing import NoReturn

#: The exit code of a process ended by Ctrl-C (128 + SIGINT), as shells report it.
EXIT_CODE = 130
#: The one line an interrupted bcfe command prints (on stderr): output folders are staged
#: and moved into place only when complete, so an interrupted command leaves none.
MESSAGE = "interrupted (Ctrl-C); no partial output was kept"

_received = False


def received() -> bool:
    """True once a Ctrl-C was taken by the handler :func:`install` set."""
    return _received


def _later_press(signum, frame) -> None:  # noqa: ARG001
    """Every press after the first: nothing (the clean-up of the first one goes on)."""


def _first_press(signum, frame) -> None:  # noqa: ARG001
    """The first press: from now on presses are swallowed; interrupt the work."""
    swallow_further()
    raise KeyboardInterrupt


def install():
    """Make the first Ctrl-C raise KeyboardInterrupt and every later one do nothing; return
    the handler that was there (for :func:`uninstall`), or None where nothing was set."""
    global _received
    if threading.current_thread() is not threading.main_thread():
        return None
    previous = signal.getsignal(signal.SIGINT)
    if previous is signal.SIG_IGN:
        return None
    _received = False
    signal.signal(signal.SIGINT, _first_press)
    return previous


def uninstall(previous) -> None:
    """Put back ``previous`` (what :func:`install` returned) after work that was not
    interrupted; after an interrupt, or with None, nothing."""
    if previous is not None and not _received and threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, previous)


def swallow_further() -> None:
    """Treat the process as interrupted: later presses do nothing (for a KeyboardInterrupt
    raised otherwise than by the first press, e.g. a deferred one)."""
    global _received
    _received = True
    if threading.current_thread() is threading.main_thread() \
            and signal.getsignal(signal.SIGINT) is not signal.SIG_IGN:
        signal.signal(signal.SIGINT, _later_press)


def leave(message: str | None = None, *, stream=None) -> NoReturn:
    """End the interrupted process: presses swallowed, ``message`` printed as one line on
    ``stream`` (stdout by default), the ``atexit`` functions run, both standard streams
    flushed, then ``os._exit(130)``. Call it once the outputs are consistent (every
    temporary folder removed or moved into place)."""
    swallow_further()
    out = sys.stdout if stream is None else stream
    try:
        if message:
            print(message, file=out, flush=True)
    except (OSError, ValueError):  # a closed or broken stream: nothing more to say
        pass
    try:
        atexit._run_exitfuncs()  # noqa: SLF001 - what finalization would have run
    finally:
        for s in (sys.stdout, sys.stderr):
            try:
                s.flush()
            except (OSError, ValueError, AttributeError):
                pass
        os._exit(EXIT_CODE)
