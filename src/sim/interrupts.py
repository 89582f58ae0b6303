"""Ctrl-C and SIGTERM during a run: they stop the simulation loop, never the writing of its outputs.

The command line calls :func:`install` once. From then on SIGINT and SIGTERM only raise
inside an :func:`interruptible` block (the simulation loops), where they end the run as
``interrupted`` or ``terminated``; anywhere else (loading the scenario, writing the summary,
the NPZ and the recording) the signal is remembered (:func:`pending`) and the command
reports it once its outputs are in place. Without :func:`install` (the library, the
benchmarks) nothing changes: Ctrl-C raises ``KeyboardInterrupt`` wherever it lands.
"""

import os
import signal
import sys
from contextlib import contextmanager

from sim.errors import Terminated

__all__ = [
    "Terminated",
    "end_of",
    "exit_now",
    "install",
    "interruptible",
    "pending",
    "uninstall",
]


#: How a run stopped by each exception ends (``RunResult.end``).
INTERRUPTED_END = "interrupted"
TERMINATED_END = "terminated"

_installed = False
_armed = False
_pending: type[KeyboardInterrupt] | None = None


def _on_signal(signum, frame) -> None:  # noqa: ARG001 - the signal module's signature
    global _pending
    error = Terminated if signum == signal.SIGTERM else KeyboardInterrupt
    if _armed:
        raise error()
    if _pending is None or error is Terminated:
        _pending = error


def install() -> None:
    """Route SIGINT and SIGTERM through this module (call once, from the main thread)."""
    global _installed
    signal.signal(signal.SIGINT, _on_signal)
    signal.signal(signal.SIGTERM, _on_signal)
    _installed = True


def uninstall() -> None:
    """Restore the default handlers and forget any pending signal (tests, embedding)."""
    global _installed, _pending, _armed
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    _installed, _pending, _armed = False, None, False


@contextmanager
def interruptible():
    """The block a signal may stop: it raises there (a signal that came before, on entry).

    Raises:
        KeyboardInterrupt: Ctrl-C, or :class:`Terminated` for SIGTERM, once installed.
    """
    global _armed, _pending
    if not _installed:
        yield
        return
    if _pending is not None:
        error, _pending = _pending, None
        raise error()
    _armed = True
    try:
        yield
    finally:
        _armed = False


def pending() -> type[KeyboardInterrupt] | None:
    """The signal that arrived outside an :func:`interruptible` block, if any."""
    return _pending


def end_of(error: KeyboardInterrupt) -> str:
    """``terminated`` for SIGTERM, ``interrupted`` for Ctrl-C: a stopped run's ``end``."""
    return TERMINATED_END if isinstance(error, Terminated) else INTERRUPTED_END


def exit_now(code: int) -> None:
    """End the process with ``code`` once a command's outputs are written, skipping teardown.

    The interpreter's own teardown after a run (rerun's and the other extensions' exit
    handlers, the modules' finalisation) takes about half a second, and in its last part
    Python has put SIGTERM back to its default action: a SIGTERM then would kill the process
    with status 143 although every output is complete. Every output of ``run`` and ``teleop``
    is written and closed before the command returns (the recording is disconnected
    explicitly), so nothing is left for that teardown to do. A signal that came after the
    command checked :func:`pending` still turns a 0 into 1.
    """
    if code == 0 and _pending is not None:
        print(f"{end_of(_pending())} (after the outputs were written)", file=sys.stderr)
        code = 1
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)
