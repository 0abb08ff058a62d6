"""The compiled core in chunks of about 0.1 s, so that a signal stops an in-process run.

The core is one compiled loop that holds the interpreter lock: while it runs, Python runs
no signal handler, and a 2e8-step run would ignore Ctrl-C for minutes. :func:`run` has the
core's signature and result but calls it in chunks of steps (``P_CHUNK``: a chunk leaves
its last step to the next one; the global step count ``Q_STEP`` makes ``t = step * dt`` and
the recorded rows the same however the run is cut), so a run is the same bit for bit, and
between two chunks Python runs any pending signal handler: Ctrl-C raises
``KeyboardInterrupt`` within about a chunk's wall time wherever the core runs in-process
(sweep cells, ensemble members, identification runs, :class:`~.simulator.Simulator`).

The chunk length adapts to the measured speed (:data:`CHUNK_SECONDS` of wall time each);
a chunk costs one call (microseconds), so the run is not slower. Each call's steps and CPU
time are counted in :mod:`.kernel_work`.
"""

from __future__ import annotations

import time

import numpy as np

from bimodal.core import layout as L
from bimodal.core.integrator import run as core_run

from . import kernel_work

CHUNK_SECONDS = 0.1
"""Wall time of a chunk (s): the longest a signal waits for the core."""

FIRST_CHUNK = 2000
"""Steps of the first chunk (a few ms at most, before the speed is known)."""

MAX_CHUNK = 50_000_000
"""Most steps of a chunk."""


def run(p: np.ndarray, rp: np.ndarray, corners: np.ndarray, prof: np.ndarray, q: np.ndarray,
        rs: np.ndarray, cs: np.ndarray, n_steps: int, stride: int, out: np.ndarray,
        ) -> tuple[int, int, int]:
    """:func:`bimodal.core.integrator.run` (same arguments, result and arrays, bit for bit),
    with a point between chunks where Python handles signals."""
    n_steps = int(n_steps)
    last = p[L.P_CHUNK]   # the caller's: applies to the last chunk
    chunk = FIRST_CHUNK
    done = k = 0
    try:
        while n_steps - done > chunk:
            p[L.P_CHUNK] = 1.0
            t0 = time.perf_counter()
            c0 = time.thread_time()
            rows, status, step = core_run(p, rp, corners, prof, q, rs, cs, chunk, stride,
                                          out[k:])
            kernel_work.add(step, time.thread_time() - c0)
            k += int(rows)
            done += int(step)
            if status != L.ST_OK or step < chunk:  # diverged, or a hop's tail ended it
                return k, int(status), done
            wall = time.perf_counter() - t0
            # a pending signal's handler runs here (KeyboardInterrupt for Ctrl-C)
            grow = CHUNK_SECONDS / wall if wall > 0 else 8.0
            chunk = int(min(MAX_CHUNK, max(FIRST_CHUNK, chunk * min(8.0, grow))))
        p[L.P_CHUNK] = last
        c0 = time.thread_time()
        rows, status, step = core_run(p, rp, corners, prof, q, rs, cs, n_steps - done, stride,
                                      out[k:])
        kernel_work.add(step, time.thread_time() - c0)
        return k + int(rows), int(status), done + int(step)
    finally:
        p[L.P_CHUNK] = last
