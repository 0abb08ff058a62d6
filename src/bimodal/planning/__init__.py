"""Mission planning: which motor commands take the robot a given distance, fastest or cheapest.

>>> res = bimodal.plan(hopping_preset(), distance=1.0, minimize="energy")
>>> res.reached_m, res.time_s, res.energy_J
>>> res.to_pandas(); res.plot()

Three parts (docs/planning.md): :mod:`.surrogate` (a cached ensemble sweep map of
segments), :mod:`.planner` (dynamic programming over the remaining distance, with the
spread of each segment's outcome) and :mod:`.executor` (closed loop on the simulator,
re-planning after each segment; the naive policies for comparison).
"""

from __future__ import annotations

from bimodal.model.params import Config, ConfigError
from bimodal.planning.executor import (
    PlanResult,
    SegmentRecord,
    naive_crawl,
    naive_hop,
    run_closed_loop,
)
from bimodal.planning.planner import Policy, check_inputs
from bimodal.planning.surrogate import Surrogate, SurrogateGrid, load_or_build

__all__ = ["PlanResult", "Policy", "SegmentRecord", "Surrogate", "SurrogateGrid",
           "load_or_build", "naive_crawl", "naive_hop", "plan", "run_closed_loop"]


def plan(config: Config, distance: float, *, minimize: str = "time", tolerance: float = 2e-3,
         seed: int | None = 0, grid: SurrogateGrid | None = None,
         surrogate: Surrogate | None = None, max_segments: int = 40,
         executor: str = "process", max_workers: int | None = None,
         progress: bool = False, stall_hops: bool = True,
         hop_choice: str | None = None) -> PlanResult:
    """Plan and execute a trip of ``distance`` m along +X on ``config``'s robot and ground.

    Parameters
    ----------
    config : Config
        Robot, gravity and ground (any config; ``command.*`` is replaced by the plan).
    distance : float
        Target distance (m).
    minimize : {"time", "energy"}
        The objective: total time (s) or energy drawn (J, docs/energy.md).
    tolerance : float
        Arrived when |reached - distance| <= tolerance (m).
    seed : int or None
        Initial eccentric phase of the executed run (:meth:`Simulator.reset`).
    grid, surrogate
        The planning map's axes, or a ready surrogate (else loaded from the cache or
        built: about 2 min on 2 cores for the default grid; on rough ground the map of
        its terrain class, built on other realizations, surrogate.class_map_inputs).
    max_segments : int
        Stop after this many segments.
    executor, max_workers, progress
        How the map is built, if it has to be (:func:`bimodal.sweep.sweep`).
    stall_hops : bool
        Hop out of a stall of the executed crawls (:mod:`bimodal.planning.stall`; on by
        default: within 5 % of 1 m on 2 mm RMS rough ground on 17 of 20 terrain seeds
        and 7 of 8 held out with ``"band"``, 11 and 4 with ``"two-sd"``, none of 3
        without; the same trips on flat ground, where no stall fires; docs/planning.md).
    hop_choice : {"band", "band-escape", "two-sd"} or None
        How the stall hop is chosen (:mod:`bimodal.planning.hop_choice`; None: its
        ``DEFAULT_HOP_CHOICE``, ``"band"``): weighed against the 5 % band (with
        ``"band-escape"`` also a hop out of a place stalled three times), or mean + 2 sd
        short of the target.

    Returns
    -------
    PlanResult
        Segments, totals (``reached_m``, ``time_s``, ``energy_J``), ``status`` and the
        executed run (``.result``); ``.to_pandas()``, ``.plot()``, ``.to_dict()``.

    Raises
    ------
    bimodal.params.ConfigError
        For a bad distance, objective or tolerance, or a ground of
        :data:`.course.COURSE_KINDS` (plan it with :func:`plan_course`), before any map
        is built.
    """
    from bimodal.planning.course import COURSE_KINDS
    from bimodal.planning.hop_choice import check_hop_choice
    from bimodal.planning.surrogate import class_map_inputs

    check_inputs(distance, minimize, tolerance)  # before the map is built
    if config.terrain.kind in COURSE_KINDS:
        raise ConfigError(f"terrain.kind = {config.terrain.kind!r} is not planned here: the 1-D"
                          " planner does not look at the ground ahead, where a step or a"
                          " profile may block the way; use bimodal.planning.plan_course"
                          " (bimodal plan takes such a ground there)")
    if hop_choice is not None:
        check_hop_choice(hop_choice)
    if surrogate is None:
        mcfg, mgrid = class_map_inputs(config, grid)
        surrogate = load_or_build(mcfg, mgrid, executor=executor, max_workers=max_workers,
                                  progress=progress)
    policy = Policy(surrogate, distance, minimize, tolerance)
    return run_closed_loop(policy, distance, seed=seed, max_segments=max_segments,
                           config=config, stall_hops=stall_hops, hop_choice=hop_choice)
