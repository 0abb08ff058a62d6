"""When a run is steady: the start of the analysis window, found from the run itself.

The paper shows its time histories "from the start of the steady state" (Sec. 3). A fixed
settling time after the motor ramp is not that: at 7.5e-4 G every initial phase's highest
micro-hop comes 3.7-4.9 s into a run, just after a 2 s settle has opened the window, and later
blocks reach a fifth of it. So the window opens where the run's own block statistics stop
drifting, by a stated rule (docs/model.md, "Steady-state window"):

1. **Blocks.** From the end of the motor ramp (``command.t_start + ramp_time``) the run is cut
   into consecutive blocks of whole motor periods, each at least :data:`BLOCK_MIN` long
   (at 2 Hz: 2 periods, 1 s; at 25 Hz: 25 periods); a motor that does not turn gives 1 s
   blocks.
2. **Block statistics.** Per block: the mean CoM velocity along X, the contact fraction of
   every rod tip and the highest rod tip -- the quantities the claims are made of.
3. **Truncation (MSER, White 1997).** For each series X_1 ... X_n the truncation d* is the
   d in 0 ... floor(n / 2) that minimises the squared standard error of the mean of what is
   left, ``sum_{i > d} (X_i - mean_{>d})^2 / (n - d)^2``: it cuts the start-up transient
   exactly while cutting costs less in variance than the transient costs in bias, and
   never more than half the run. Scores within a resolution (:data:`RESOLUTION` of the
   series' magnitude) of the least are ties, broken by the earliest cut, so that a run
   converging to four digits is not cut for the fifth. A series that is constant to
   round-off has d* = 0.
4. **Window.** The run is steady from the latest truncation over all series; the window
   opens there, but never before ``sim.settle_time`` after the ramp (the least settling
   time, kept as the floor), and spans whole motor periods to the end of the run.

A run a sweep stopped early once it converged (:mod:`bimodal.simulation.steady`) keeps the
window it converged over.
"""

from __future__ import annotations

import itertools
import math
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from bimodal.simulation.result import SimulationResult

BLOCK_MIN = 1.0
"""Shortest block (s); blocks are whole motor periods."""

MIN_BLOCKS = 4
"""With fewer blocks than this after the ramp no truncation is attempted."""

RESOLUTION = 1e-3
"""Relative resolution of a block statistic (of its largest magnitude): means that differ by
less are the same steady state (the claims' tolerances are percent-level)."""


def mser_truncation(x: np.ndarray) -> int:
    """The MSER truncation of a series of block statistics: the number of leading blocks
    to drop (0 ... len(x) // 2).

    The score of a cut d is the squared standard error of the mean of what is left,
    ``sum_{i > d} (X_i - mean_{>d})^2 / (n - d)^2``. Of the cuts whose score is within
    ``(RESOLUTION * max|X|)^2 / n`` of the least (the squared standard error of n blocks
    that scatter by the resolution) the earliest is taken: a run that converges
    exponentially keeps improving its score by ever smaller amounts, and plain MSER would
    then cut half the run for digits no claim is stated to.

    >>> mser_truncation(np.array([9.0, 5.0, 1.0, 1.1, 0.9, 1.0, 1.05, 0.95]))
    2
    >>> mser_truncation(np.ones(8))
    0
    >>> mser_truncation(np.array([2.8, 3.6, 3.76, 3.699, 3.6995] + [3.7] * 10))
    3
    """
    x = np.asarray(x, float)
    n = x.size
    if n < MIN_BLOCKS or not np.all(np.isfinite(x)):
        return 0
    scale = float(np.abs(x).max())
    if float(x.max() - x.min()) <= 1e-9 * scale:
        return 0   # constant to round-off: nothing to cut
    scores = np.array([float(((x[d:] - x[d:].mean()) ** 2).sum()) / (n - d) ** 2
                       for d in range(n // 2 + 1)])
    tie = (RESOLUTION * scale) ** 2 / n
    return int(np.flatnonzero(scores <= scores.min() + tie)[0])


def block_edges(start: float, end: float, period: float) -> np.ndarray:
    """Edges of consecutive blocks of whole motor periods, each >= :data:`BLOCK_MIN`, from
    ``start`` to no later than ``end`` (s)."""
    if math.isfinite(period) and period > 0:
        length = math.ceil(BLOCK_MIN / period - 1e-9) * period
    else:
        length = BLOCK_MIN
    if not length > 0:   # a period beyond 1e9 blocks (a motor at 1e-160 rad/s): no periods
        length = BLOCK_MIN
    n = math.floor((end - start) / length + 1e-9)
    return start + length * np.arange(max(n, 0) + 1)


def block_statistics(result: SimulationResult, edges: np.ndarray) -> dict[str, np.ndarray]:
    """Per block between ``edges``: mean velocity (m/s), highest tip (m), and each rod's
    contact fraction (-), as series named ``velocity``, ``max_tip_height``, ``contact_<i>``."""
    from .metrics import series, tip_heights

    t = result.time
    x = np.interp(edges, t, series(result, "x"))
    lengths = np.diff(edges)
    out = {"velocity": np.diff(x) / lengths}
    air = series(result, "air_time")
    for i in range(air.shape[1]):
        a = np.interp(edges, t, air[:, i])
        out[f"contact_{i}"] = np.clip(1.0 - np.diff(a) / lengths, 0.0, 1.0)
    heights = tip_heights(result)
    seen = np.isfinite(heights).all(axis=0)   # a measurement's unobserved rods are NaN
    h = heights[:, seen].max(axis=1) if seen.any() else np.full(t.size, np.nan)
    idx = np.searchsorted(t, edges)
    out["max_tip_height"] = np.array([h[a:b].max() if b > a else np.nan
                                      for a, b in itertools.pairwise(idx)])
    return out


def steady_start(result: SimulationResult, least_settle: float | None = None
                 ) -> tuple[float, dict[str, int]]:
    """The time the run is steady from (s) and each series' MSER truncation (blocks).

    ``least_settle`` (s after the ramp; default ``sim.settle_time``) is the floor.
    """
    cfg = result.config
    t = result.time
    ramp_end = cfg.command.t_start + cfg.ramp_time
    settle = cfg.sim.settle_time if least_settle is None else least_settle
    floor = ramp_end + settle
    edges = block_edges(max(ramp_end, float(t[0])), float(t[-1]), cfg.motor_period)
    if edges.size - 1 < MIN_BLOCKS:
        return floor, {}
    cuts = {k: mser_truncation(v) for k, v in block_statistics(result, edges).items()}
    d = max(cuts.values(), default=0)
    return max(floor, float(edges[d])), cuts
