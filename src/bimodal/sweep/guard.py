"""Sweep workers end when the sweep process dies, even by SIGKILL (no orphans).

Imported by the process pool's fork server (as a preload module: it then arranges
its own death with its parent), called by each pool worker's initializer, and
loaded by Dask workers as a preload module (``dask_setup``). The sweep's process id
travels in the environment variable :data:`ENV`, which every child inherits.
"""

from __future__ import annotations

import contextlib
import os

from bimodal.util.lifeline import die_with_parent, in_forkserver, watch_process

ENV = "BIMODAL_SWEEP_PID"


def mark_sweep_process() -> None:
    """Record this process as the one the workers serve (call before starting them)."""
    os.environ[ENV] = str(os.getpid())


def protect_worker() -> None:
    """In a worker: die with the parent, and with the sweep process named by :data:`ENV`."""
    die_with_parent()
    try:
        pid = int(os.environ.get(ENV, "0"))
    except ValueError:
        pid = 0
    if pid > 1:
        watch_process(pid)


def dask_setup(service=None) -> None:
    """Dask preload hook: the sweep handles Ctrl-C (a worker would print a traceback)
    and a killed sweep takes its workers with it."""
    import signal

    with contextlib.suppress(ValueError):  # only possible in the main thread
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    protect_worker()


if in_forkserver():
    # the fork server outlives a killed sweep otherwise, and keeps its workers' pipes open
    die_with_parent()
    _pid = os.environ.get(ENV, "")
    if _pid.isdigit() and int(_pid) > 1:
        watch_process(int(_pid))
