"""Stop signals of the command line: Ctrl-C, SIGTERM and SIGHUP stop a command once.

:func:`install` (the CLI's ``main``) makes SIGINT, SIGTERM and SIGHUP raise
``KeyboardInterrupt`` the first time; a later one (a second Ctrl-C 50 ms after the first,
a SIGHUP as the terminal closes) only notes that it came, so that the command's own
handling of the first (saving the partial run, closing the checkpoint) is not interrupted
in turn. :func:`deferred` holds a stop signal during a short critical step (writing a
file) and raises it after. The compiled core returns to Python between chunks
(:mod:`bimodal.simulation.chunked`), where the handler runs.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator

SIGNALS = tuple(getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP")
                if hasattr(signal, name))
"""The signals that stop a command."""

_stopping = False
"""A stop signal has been raised as KeyboardInterrupt (or taken by a run that keeps its
part): the next ones are only noted."""

_held: list[int] = []
"""Stop signals that came inside :func:`deferred`."""

_deferring = 0


def stopping() -> bool:
    """True once a stop signal has arrived."""
    return _stopping


def note_stop() -> None:
    """Record that a stop signal was taken (by a handler of its own, :mod:`.interruptible`),
    so that the next ones do not interrupt the command's handling of it."""
    global _stopping
    _stopping = True


def reset() -> None:
    """Forget earlier stop signals (a new command in the same process: tests)."""
    global _stopping, _deferring
    _stopping = False
    _deferring = 0
    _held.clear()


def handler(signum: int, frame: object) -> None:
    """Raise ``KeyboardInterrupt`` for the first stop signal; note the later ones."""
    global _stopping
    if _deferring:
        _held.append(signum)
        return
    if _stopping:
        return
    _stopping = True
    raise KeyboardInterrupt


def install() -> None:
    """Make :data:`SIGNALS` stop the process through :func:`handler` (the main thread only;
    a signal the caller ignores, as under ``nohup``, stays ignored)."""
    if threading.current_thread() is not threading.main_thread():
        return
    for s in SIGNALS:
        with contextlib.suppress(OSError, ValueError):
            if signal.getsignal(s) is not signal.SIG_IGN:
                signal.signal(s, handler)


def quiet() -> None:
    """Ignore the stop signals from now on (the command is done and exiting: a late second
    Ctrl-C must not kill the interpreter's shutdown and change the exit status)."""
    if threading.current_thread() is not threading.main_thread():
        return
    for s in SIGNALS:
        with contextlib.suppress(OSError, ValueError):
            signal.signal(s, signal.SIG_IGN)


@contextlib.contextmanager
def holding() -> Iterator[list[int]]:
    """Hold stop signals while the block runs; the list it gives holds those that came
    (for the caller to act on once the block is done)."""
    global _deferring
    came: list[int] = []
    _deferring += 1
    try:
        yield came
    finally:
        _deferring -= 1
        came.extend(_held)
        if not _deferring:
            _held.clear()


@contextlib.contextmanager
def deferred() -> Iterator[None]:
    """Hold stop signals while the block runs (a file being written), then raise
    ``KeyboardInterrupt`` for one that came, if none was raised before."""
    global _stopping
    with holding() as came:
        yield
    if came and not _stopping:
        _stopping = True
        raise KeyboardInterrupt
