"""Run the compiled core so that Ctrl-C stops it and keeps what was computed.

The core is one compiled loop that holds the interpreter lock, so a signal handler
cannot run until it returns: a 1e9-step run would ignore Ctrl-C for hours. Cutting
it into chunks would change the floating-point time sums (``t0 + n dt``) and hence
the results. Instead :func:`run_core` runs the unchanged single call in a forked
child that writes the output straight into shared memory; the parent watches,
reports progress, and on SIGINT/SIGTERM kills the child and keeps the rows written
so far. Same call, same arrays: bit-identical to the direct run.

Used where a person waits (the ``simulate`` command); elsewhere (sweep cells, the
API by default) the core runs directly in the calling process.
"""

from __future__ import annotations

import contextlib
import mmap
import os
import signal
import threading
import time
from collections.abc import Callable

import numpy as np

from bimodal.core import layout as L
from bimodal.errors import SimulationError

POLL = 0.05
"""Seconds between the parent's checks of the child (signal latency and progress rate)."""


class CoreProcessDied(SimulationError):
    """The child running the core died without a result (e.g. killed by the OOM killer)."""


def can_interrupt() -> bool:
    """True where :func:`run_core` can run the core interruptibly (fork, main thread)."""
    return hasattr(os, "fork") and threading.current_thread() is threading.main_thread()


def _rows_written(out: np.ndarray) -> int:
    """Rows whose time stamp is written (time is 0 at row 0, then increases)."""
    lo, hi = 1, out.shape[0]  # invariant: rows < lo written, rows >= hi not
    while lo < hi:
        mid = (lo + hi) // 2
        if out[mid, L.O_T] > 0.0:
            lo = mid + 1
        else:
            hi = mid
    return lo


def run_core(run: Callable, args: tuple, n_rows: int, ncol: int, *,
             progress: Callable[[float], None] | None = None
             ) -> tuple[np.ndarray, int, int, int, int | None]:
    """Call ``run(*args, n_steps, stride, out)`` (the core) on a fresh ``out`` array.

    ``args`` are the core's arguments up to ``out``. Returns ``(out, rows, status,
    step, signal)`` where ``signal`` is None for a finished run, or the signal
    (SIGINT/SIGTERM) that stopped it; then ``rows`` counts only complete rows and
    ``step`` is the last recorded step.
    """
    nbytes = n_rows * ncol * 8
    head = 64  # rows, status, step, finished flag
    buf = mmap.mmap(-1, head + max(nbytes, 8))  # anonymous and shared with the child
    info = np.ndarray((4,), dtype=np.int64, buffer=buf)
    out = np.ndarray((n_rows, ncol), dtype=np.float64, buffer=buf, offset=head)
    caught: list[int] = []

    from bimodal.util import stopping

    def handler(signum, frame):
        caught.append(signum)
        stopping.note_stop()  # a second signal must not interrupt the saving of this part

    # a signal the caller ignores (nohup, a background job) stays ignored
    old = {s: signal.signal(s, handler) for s in stopping.SIGNALS
           if signal.getsignal(s) is not signal.SIG_IGN}
    pid = -1
    try:
        pid = os.fork()
        if pid == 0:  # the child: run, publish, leave without any cleanup of the parent's
            code = 1
            try:
                signal.signal(signal.SIGINT, signal.SIG_IGN)
                signal.signal(signal.SIGTERM, signal.SIG_DFL)
                if hasattr(signal, "SIGHUP"):
                    signal.signal(signal.SIGHUP, signal.SIG_IGN)
                from bimodal.util.lifeline import die_with_parent

                die_with_parent()
                rows, status, step = run(*args, out)
                info[0], info[1], info[2] = rows, status, step
                info[3] = 1
                code = 0
            finally:
                os._exit(code)
        child_status = None
        nap = 0.001  # short runs end fast; long ones are checked every POLL
        while child_status is None:
            if caught:
                os.kill(pid, signal.SIGKILL)
                os.waitpid(pid, 0)
                pid = -1
                break
            done, child_status = os.waitpid(pid, os.WNOHANG)
            if done:
                pid = -1
                break
            child_status = None
            if progress is not None:
                k = _rows_written(out)
                progress(float(out[k - 1, L.O_T]) if k > 1 else 0.0)
            time.sleep(nap)
            nap = min(POLL, nap * 2)
    finally:
        if pid > 0:  # the parent itself failed: do not leave the child running
            with contextlib.suppress(OSError):
                os.kill(pid, signal.SIGKILL)
                os.waitpid(pid, 0)
        for s, h in old.items():
            signal.signal(s, h)
    if info[3] == 1:
        rows, status, step = int(info[0]), int(info[1]), int(info[2])
        return _detach(out, rows), rows, status, step, None
    if caught:
        # the row being written when the child was killed may be torn: drop it
        rows = max(0, _rows_written(out) - 1)
        step = int(round(out[rows - 1, L.O_T] / args[0][L.P_DT])) if rows else 0
        return _detach(out, rows), rows, L.ST_OK, step, caught[0]
    raise CoreProcessDied("the process running the simulation died without a result"
                          " (killed, or out of memory)")


def _detach(out: np.ndarray, rows: int) -> np.ndarray:
    # a private copy of the rows kept, so the shared mapping can go
    return np.array(out[:rows])
