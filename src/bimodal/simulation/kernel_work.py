"""How much the compiled core has integrated in this process: steps and CPU seconds.

Every in-process call of the core goes through :func:`bimodal.simulation.chunked.run`
(``simulate``, the steady-stop runs, the shared ramps, the stepping API), which adds the
steps the core took and the CPU time of the calling thread inside it here. Sweep workers
count in their own process; the executors that start them (:mod:`bimodal.sweep.executors`)
send each task's count back with its records and add it here, so :func:`totals` in the
process that ran a sweep counts the whole process tree. The speed benchmark
(``benchmarks/bench_speed.py``) reads it: kernel steps and the kernel's own CPU time beside
the wall and CPU time of a command (issue 21). Nothing here changes a result.

The ``simulate`` command's interruptible run (a forked child, :mod:`.interruptible`) is
not counted.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class KernelWork:
    """Steps the core integrated and the CPU seconds it took (a difference of two is the
    work in between)."""

    steps: int = 0
    seconds: float = 0.0

    def __add__(self, other: KernelWork) -> KernelWork:
        return KernelWork(self.steps + other.steps, self.seconds + other.seconds)

    def __sub__(self, other: KernelWork) -> KernelWork:
        return KernelWork(self.steps - other.steps, self.seconds - other.seconds)

    @property
    def rate(self) -> float:
        """Steps per CPU second (NaN without any time)."""
        return self.steps / self.seconds if self.seconds > 0 else float("nan")


_total = [0, 0.0]


def add(steps: int, seconds: float) -> None:
    """Count ``steps`` integrated in ``seconds`` of CPU time (here or in a worker)."""
    _total[0] += int(steps)
    _total[1] += float(seconds)


def credit(work: KernelWork) -> None:
    """Count a worker's work in this process."""
    add(work.steps, work.seconds)


def totals() -> KernelWork:
    """The work counted in this process so far (its own runs and its workers')."""
    return KernelWork(_total[0], _total[1])
