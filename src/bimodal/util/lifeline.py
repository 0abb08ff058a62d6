"""Child processes that end when the process they work for dies.

A SIGKILL (or the OOM killer) gives the parent no chance to stop its workers, so
each worker watches for itself: on Linux the kernel sends it SIGKILL when its
parent dies (``prctl(PR_SET_PDEATHSIG)``), and a daemon thread also watches the
process that started the work (a worker's parent may be a fork server, not the
sweep itself) and ends the worker within :data:`POLL` seconds of its death.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import select
import signal
import sys
import threading

PR_SET_PDEATHSIG = 1
POLL = 0.5
"""Seconds between checks of the watched process (where no pidfd is available)."""


def die_with_parent(sig: int = signal.SIGKILL) -> bool:
    """Ask the kernel to send ``sig`` to this process when its parent exits (Linux only).

    Returns True if that was arranged. Note the parent *thread* counts: call it in
    processes started from the main thread.
    """
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        if libc.prctl(PR_SET_PDEATHSIG, int(sig), 0, 0, 0) != 0:
            return False
    except (OSError, AttributeError):
        return False
    return True


def watch_process(pid: int) -> threading.Thread | None:
    """End this process (``os._exit``) as soon as process ``pid`` has died.

    Uses a pidfd where the kernel has one (woken at once, immune to pid reuse),
    else polls every :data:`POLL` seconds. Returns the daemon thread, or None when
    ``pid`` is this process or already gone.
    """
    if pid == os.getpid() or pid <= 1:
        return None
    fd = None
    with contextlib.suppress(AttributeError, OSError):
        fd = os.pidfd_open(pid)
    if fd is None and not _alive(pid):
        os._exit(1)

    def wait() -> None:
        if fd is not None:
            poller = select.poll()
            poller.register(fd, select.POLLIN)
            while not poller.poll(int(POLL * 1000) * 20):
                pass
        else:
            while _alive(pid) and os.getppid() != 1:
                threading.Event().wait(POLL)
        os._exit(1)

    t = threading.Thread(target=wait, name=f"bimodal-lifeline-{pid}", daemon=True)
    t.start()
    return t


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def in_forkserver() -> bool:
    """True when running inside multiprocessing's fork server (while it imports its
    preload modules)."""
    f = sys._getframe()
    while f is not None:
        if f.f_code.co_name == "main" and f.f_code.co_filename.endswith(
                os.path.join("multiprocessing", "forkserver.py")):
            return True
        f = f.f_back
    return False
