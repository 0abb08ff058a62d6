"""The predicted distribution of a course trip's arrival (issue 24), before the trip starts.

The plan of :func:`.terrain_plan.run_course` as it stands at the start, sampled: crawl
to each impassable obstacle's take-off point (its crawl MDP, the samples of
:func:`.forecast.sample_trips`), hop with the obstacle's probed hop (Gaussian with the
probes' mean advance and spread; a probe that did not end upright past the step is a
failed trip, ``p_tipped``, although the executor would try again after a hop that fell
back), and crawl the rest to the goal. What the plan does not know it cannot forecast:
the re-probed hops, the stall hops and the micro-hopping drives of a trip on textured
ground (they react to what the trip meets), the learnt corrections, the executor's wait
until rest in the time. The forecast's own crawl MDPs are solved apart from the trip's,
so computing it changes nothing the trip does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from bimodal.planning.forecast import SAMPLES, ArrivalForecast, sample_trips, summarize

if TYPE_CHECKING:
    from bimodal.planning.course import Course

ARRIVAL_BAND = 0.05
"""The band of the course benchmark's success (a fraction of the distance): the forecast's
``p_within_band`` is the chance of ending upright within it."""


@dataclass(frozen=True)
class CourseForecast(ArrivalForecast):
    """:class:`.forecast.ArrivalForecast` of a course, and the chance of ending upright
    within ``band_m`` of the goal (``p_within_band``) or stopped in front of an obstacle
    no probed hop clears (``p_blocked``, counted in ``p_short``)."""

    band_m: float = math.nan
    p_within_band: float = math.nan
    p_blocked: float = 0.0


def forecast_course(course: Course, minimize: str, x0: float, front: float,
                    tolerance: float, *, samples: int = SAMPLES, seed: int = 0,
                    max_segments: int = 60) -> CourseForecast:
    """The arrival distribution of the planned trip over ``course`` from ``x0`` (the CoM at
    rest, m; ``front``: the body's front face ahead of it), by ``samples`` Monte Carlo
    trips of the plan's segment models (see the module's docstring)."""
    from bimodal.planning.course_crawl import _Crawler, _forces_before
    from bimodal.planning.terrain_plan import TAKEOFF_TOL

    rng = np.random.default_rng(seed)
    crawler = _Crawler(course.surrogate, minimize, learn=False)
    goal = x0 + course.distance
    x = np.full(samples, float(x0))
    t = np.zeros(samples)
    e = np.zeros(samples)
    tipped = np.zeros(samples, bool)
    blocked = np.zeros(samples, bool)

    def crawl(forces: tuple[float, ...] | None, target: float, tol: float) -> None:
        need = ~tipped & ~blocked & (target - x > tol)
        if not need.any():
            return
        idx = np.where(need)[0]
        rem = target - x[idx]
        pol = crawler.policy(forces, True, float(rem.max()), tol)
        r, dt, de, tip = sample_trips(pol, rem, rng, max_segments)
        x[idx] = target - r
        t[idx] += dt
        e[idx] += de
        tipped[idx[tip]] = True

    obstacles = sorted(course.obstacles, key=lambda o: o.x)
    first = 0   # the first obstacle still ahead
    for i, block in enumerate(obstacles):
        if block.passable:
            continue
        h = block.hop
        if h is None or not h.p_success > 0:
            blocked[~tipped] = True   # the trip stops in front of it
            break
        crawl(_forces_before(obstacles[first:], block), block.x - front - h.gap,
              min(TAKEOFF_TOL, 0.5 * h.gap))
        idx = np.where(~tipped)[0]
        x[idx] += h.advance_m + h.advance_sd_m * rng.standard_normal(len(idx))
        t[idx] += h.duration_s
        e[idx] += h.energy_J
        tipped[idx[rng.random(len(idx)) >= h.p_success]] = True
        first = i + 1
    crawl(_forces_before(obstacles[first:], None), goal, tolerance)
    err = x - goal
    base = summarize(samples, err, t, e, tipped, tolerance)
    band = ARRIVAL_BAND * course.distance
    return CourseForecast(**base.__dict__, band_m=band,
                          p_within_band=float((~tipped & (np.abs(err) <= band)).mean()),
                          p_blocked=float(blocked.mean()))
