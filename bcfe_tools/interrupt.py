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
comes, however fast the machine is and whenever the presses land.

SIGTERM (``kill``, a service manager, a job scheduler) takes the same path: its handler
raises SIGINT in this process, so whatever handles Ctrl-C at that moment (the first-press
handler, or a parallel map's deferred flag checked at its safe point) stops the work, the
clean-up runs, the command prints ``terminated (SIGTERM); …`` and exits 143 (128 + SIGTERM).
Without it SIGTERM's default action ends the process mid-work, leaving the clean-up undone
and multiprocessing's semaphores to its resource tracker ("leaked semaphore objects").

A SIGINT or SIGTERM that was ignored when the process started (a background command of a
shell without job control, ``nohup``) stays ignored, as Python itself does: with SIGINT
ignored, presses still do nothing, but a SIGTERM takes the clean-up path all the same (its
press is the only one the SIGINT handler then takes). Elsewhere than the main thread, where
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
#: The exit code of a process ended by SIGTERM (128 + SIGTERM).
TERM_EXIT_CODE = 143
#: The one line an interrupted bcfe command prints (on stderr): output folders are staged
#: and moved into place only when complete, so an interrupted command leaves none.
MESSAGE = "interrupted (Ctrl-C); no partial output was kept"
#: The same line for a command ended by SIGTERM.
TERM_MESSAGE = "terminated (SIGTERM); no partial output was kept"

_received = False
_terminated = False
_previous_term = None


def message() -> str:
    """The line to print for the interruption received (:data:`MESSAGE` or :data:`TERM_MESSAGE`)."""
    return TERM_MESSAGE if _terminated else MESSAGE


def _sigterm(signum, frame) -> None:  # noqa: ARG001
    """SIGTERM: remembered (exit code 143), then handed on as a Ctrl-C to whatever handles
    SIGINT now, so it stops the work at the same places and through the same clean-up."""
    global _terminated
    _terminated = True
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:  # nothing would stop the work
        raise KeyboardInterrupt
    signal.raise_signal(signal.SIGINT)


def received() -> bool:
    """True once a Ctrl-C was taken by the handler :func:`install` set."""
    return _received


def _later_press(signum, frame) -> None:  # noqa: ARG001
    """Every press after the first: nothing (the clean-up of the first one goes on)."""


def _first_press(signum, frame) -> None:  # noqa: ARG001
    """The first press: from now on presses are swallowed; interrupt the work."""
    swallow_further()
    raise KeyboardInterrupt


def _terminate_only(signum, frame) -> None:  # noqa: ARG001
    """SIGINT of a process started with it ignored: a SIGTERM handed on as a press stops the
    work (as :func:`_first_press`); a real press stays ignored."""
    if _terminated:
        _first_press(signum, frame)


def install():
    """Make the first Ctrl-C raise KeyboardInterrupt and every later one do nothing; return
    the handler that was there (for :func:`uninstall`), or None where nothing was set."""
    global _received, _terminated, _previous_term
    if threading.current_thread() is not threading.main_thread():
        return None
    previous = signal.getsignal(signal.SIGINT)
    _received = _terminated = False
    signal.signal(signal.SIGINT, _terminate_only if previous is signal.SIG_IGN else _first_press)
    term = signal.getsignal(signal.SIGTERM)
    if term is not signal.SIG_IGN and term is not _sigterm:
        _previous_term = term
        signal.signal(signal.SIGTERM, _sigterm)
    return previous


def uninstall(previous) -> None:
    """Put back ``previous`` (what :func:`install` returned) after work that was not
    interrupted; after an interrupt, or with None, nothing."""
    global _previous_term
    if previous is not None and not _received and threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, previous)
        if _previous_term is not None:
            signal.signal(signal.SIGTERM, _previous_term)
            _previous_term = None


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
    flushed, then ``os._exit(130)`` (143 after a SIGTERM). Call it once the outputs are consistent (every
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
        os._exit(TERM_EXIT_CODE if _terminated else EXIT_CODE)
