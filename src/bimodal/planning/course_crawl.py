"""The crawl segments of a course trip (issue 24; :func:`.terrain_plan.run_course`): the
crawl MDPs per stretch target, corrected by what the executed crawls did, and the trip's
end rule for crawls that stall."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from bimodal.planning.executor import _segment
from bimodal.planning.obstacle_probe import Obstacle
from bimodal.planning.planner import Policy
from bimodal.planning.surrogate import Surrogate
from bimodal.simulation.simulator import Simulator


def _restrict(s: Surrogate, forces: tuple[float, ...] | None, crawl_only: bool) -> Surrogate:
    """``s`` with the cells of other forces (and, with ``crawl_only``, its hops) taken out."""
    d = s.d_mean.copy()
    for i, F in enumerate(s.grid.forces):
        for j in range(len(s.grid.torques)):
            if (forces is not None and not any(math.isclose(F, f) for f in forces)) or \
                    (crawl_only and s.kind(i, j) == "hop"):
                d[i, j, :] = np.nan
    return replace(s, d_mean=d)


class _Crawler:
    """Crawl MDPs per stretch target, solved once per target and corrected after each
    executed crawl segment (the closed-loop learning of :func:`.executor.run_closed_loop`)."""

    def __init__(self, s: Surrogate, minimize: str, learn: bool = True):
        self.s, self.minimize, self.learn = s, minimize, learn
        self.ratios: dict[tuple[int, int], list[float]] = {}
        self.corr: dict[tuple[int, int], tuple[float, float]] = {}
        self.cache: dict[tuple, Policy] = {}
        self.stalls = 0
        self.micro_hops = False
        """The map's micro-hopping drives are in the crawl MDPs (after a stall that no
        stall hop fits: :func:`.terrain_plan.run_course` ``micro_hops``)."""

    def policy(self, forces: tuple[float, ...] | None, crawl_only: bool, reach: float,
               tol: float) -> Policy:
        key = (forces, crawl_only, tol)
        pol = self.cache.get(key)
        if pol is None or pol.distance < reach:
            s = _restrict(self.s, forces, crawl_only)
            pol = Policy(s, max(reach, 2 * tol + 1e-3), self.minimize, tol, self.corr)
            self.cache[key] = pol
        return pol

    def observe(self, a, moved: float) -> None:
        if not self.learn or a.d_mean <= 1e-4:
            return
        self.ratios.setdefault(a.key, []).append(moved / a.d_mean)
        for key, v in self.ratios.items():
            m = float(np.mean(v))
            sd = float(np.std(v, ddof=1)) if len(v) > 1 else abs(m - 1.0)
            self.corr[key] = (m, sd * a.d_mean if key == a.key else
                              self.corr.get(key, (m, 0.0))[1])
        self.cache.clear()   # the corrections change every policy: solve again when asked

    def forget_stalled(self) -> None:
        """After a stall hop: the ratios of the stalled crawls dropped
        (:func:`.stall.forget_stalled`), the corrections made again from those left."""
        if not self.learn:
            return
        from bimodal.planning.stall import forget_stalled

        self.ratios = forget_stalled(self.ratios)
        corr = {}
        for key, v in self.ratios.items():
            m = float(np.mean(v))
            corr[key] = (m, self.corr.get(key, (m, 0.0))[1])
        self.corr = corr
        self.cache.clear()


def _forces_before(ahead: list[Obstacle], block: Obstacle | None) -> tuple[float, ...] | None:
    """The crawl forces that clear every passable obstacle before ``block`` (None: any)."""
    forces: set[float] | None = None
    for o in ahead:
        if o is block:
            break
        forces = set(o.crawl_forces) if forces is None else forces & set(o.crawl_forces)
    return None if forces is None else tuple(sorted(forces))


STALL_SEGMENTS = 3
"""Crawl segments in a row that moved less than :data:`STALL_FRACTION` of their prediction
(the corrected one) end a trip as ``stalled``; with :func:`run_course`'s ``stall_hops``
only where the stall hops probed then (:class:`.stall.StallHopper`) have none that
qualifies (its own count, two stalls in a row of the map's prediction, usually comes
first; a stall hop starts this count again)."""
STALL_FRACTION = 0.1


def _crawl(sim: Simulator, pol: Policy, a, record, crawler: _Crawler, s: Surrogate) -> bool:
    """Run one crawl segment; True when the last few crawls all stalled."""
    pred, sd = pol.predicted(a)
    t0, xb = sim.t, sim.state.x
    _segment(sim, a.F_Md, a.T_Md, a.t_brake, s.grid.settle)
    record(a.kind, a.F_Md, a.T_Md, a.t_brake, t0, xb, pred, sd)
    moved = sim.state.x - xb
    crawler.observe(a, moved)
    crawler.stalls = crawler.stalls + 1 if moved < STALL_FRACTION * max(pred, 1e-4) else 0
    return crawler.stalls >= STALL_SEGMENTS
