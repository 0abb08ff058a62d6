"""Planning over terrain (issue 24): crawl where crawling passes, hop where it stalls.

The ground ahead is cut into **stretches** at its **obstacles** (a rise of more than
:data:`MIN_RISE` over a body width: a step's face, or a step-like rise of a profile).
For every obstacle the planner measures, on the obstacle alone (a step of its height,
rounded up to :data:`PROBE_HEIGHT_STEP`, on flat ground: a textured class's texture is not
in the probes), two things by simulation, from :data:`PROBE_PHASES` initial eccentric
phases:

- **does crawling pass?** For each force of the crawl map, a drive at the map's gentlest
  ramp torque from rest, :data:`PROBE_GAP` in front of the face, until both rod tips are
  past the face (cleared) or the robot tips over or stalls. The obstacle is passable by
  crawling when some force clears it from every phase; the stretch across it is then
  crawled with the forces that did (the others are taken out of its crawl map).
- **which hop clears it?** (only where crawling cannot pass) Each hop command of
  :data:`HOP_COMMANDS` (a full ramp at F_Md, T_Md; with ``landing`` (default) the speed
  held to lift-off and the landing controller of :mod:`.landing` in flight, else braking
  from the ramp's end) from each take-off gap of :data:`HOP_GAPS` (front face to the
  step's face): the fraction of phases that end with both rod tips past the face and
  upright (success), and the advance, energy and duration. The best is the highest
  success, then the cheapest (time or energy, the plan's objective).

The plan is then, per stretch: crawl (the MDP of :mod:`.planner` on the crawl map of the
stretch's ground class) to the take-off point of the next impassable obstacle, hop over
it, and crawl on; the last stretch ends at the goal. After **every** executed segment the
robot's position is measured and the plan re-made from there: the stretch it is in, the
distance left to the take-off point or the goal, a hop again if a hop fell short of
clearing, and the crawl maps corrected by what the executed crawl segments did (as in
:func:`.executor.run_closed_loop`).

The crawl map is built on the ground with its obstacles removed (for ``step``: flat; a
``profile`` too, so its texture is not in the map, unless the caller gives the map, as
``benchmarks/plan_course.py --rough-rms`` gives a rough step course its rough class map;
flat, slope and rough ground are their own class), cached like every planning map. The
probes are cached beside it.

The parts live in their own modules (re-exported here): the obstacle probes in
:mod:`.obstacle_probe`, the course (its obstacles, goal, map and hop landing) in
:mod:`.course`, the crawl MDPs of a trip and its end rule in :mod:`.course_crawl`, the
obstacle's hop probed again from the state reached in :mod:`.course_hops`, the
scripted baseline in :mod:`.course_scripted`, the stall rule in :mod:`.stall`; this module
drives a trip (:func:`run_course`, :func:`plan_course`).
"""

from __future__ import annotations

import math
from dataclasses import asdict
from typing import Any

import numpy as np

from bimodal.model.params import Config, ConfigError
from bimodal.planning.course import (  # noqa: F401 (re-exported: the CLI, tests)
    HOP_LANDINGS,
    Course,
    _short_of_goal,
    analyse_course,
    check_hop_landing,
    resolve_hop_landing,
    start_x,
)
from bimodal.planning.course_crawl import (  # noqa: F401 (re-exported)
    STALL_FRACTION,
    STALL_SEGMENTS,
    _crawl,
    _Crawler,
    _forces_before,
    _restrict,
)
from bimodal.planning.course_hops import choose_obstacle_hop, probe_hops_here
from bimodal.planning.executor import PlanResult, SegmentRecord, _energy, _finish
from bimodal.planning.ground_ahead import (  # noqa: F401 (re-exported: the CLI, tests)
    MIN_RISE,
    ground_class,
    load_terrain,
    obstacles_ahead,
)
from bimodal.planning.hop_choice import DEFAULT_HOP_CHOICE, check_hop_choice, resolve_band
from bimodal.planning.obstacle_probe import (  # noqa: F401 (re-exported: the CLI, tests)
    CLEAR_MARGIN,
    HOP_COMMANDS,
    HOP_GAPS,
    PROBE_GAP,
    PROBE_HEIGHT_STEP,
    PROBE_PHASES,
    HopChoice,
    Obstacle,
    _best_hop,
    _cleared,
    _front,
    _probe_step,
    _tips_x,
    analyse_obstacle,
    full_ramp,
    hop_segment,
    probe_crawl,
    probe_height,
    probe_hops,
)
from bimodal.planning.planner import Policy, check_inputs
from bimodal.planning.probed_hop import ProbedHop
from bimodal.planning.stall import StallHopper, class_hop_probes
from bimodal.planning.surrogate import Surrogate, planning_config, tipped_over
from bimodal.simulation.simulator import Simulator

TAKEOFF_TOL = 5.0e-3
"""How close to the take-off point the crawl stops (m)."""
MODES = ("planned", "crawl-only", "hop-only", "scripted")
"""The policies :func:`run_course` runs: the planner and its three baselines."""


def check_course_inputs(distance: float, minimize: str, tolerance: float, mode: str) -> None:
    """One-line errors for a bad target, objective, tolerance or policy name."""
    check_inputs(distance, minimize, tolerance)
    if mode not in MODES:
        raise ConfigError(f"policy = {mode!r} is not known: choose one of {', '.join(MODES)}")


def run_course(course: Course, *, mode: str = "planned", minimize: str = "time",
               tolerance: float = 2e-3, seed: int | None = 0, max_segments: int = 60,
               learn: bool = True, stall_hops: bool = True, reprobe: bool = True,
               micro_hops: bool = True, class_prior: bool = True,
               with_forecast: bool = True, hop_choice: str | None = None,
               band: float | None = None) -> PlanResult:
    """Drive the robot over ``course`` to its goal with one of :data:`MODES`.

    - ``planned``: crawl where crawling passes, hop over each impassable obstacle with
      its best probed hop from its take-off gap (with the landing controller when
      ``course.landing``, as probed), re-planning after every segment from
      the measured position (a hop that fell short is tried again from where it left the
      robot; a crawl is re-solved for the distance left to the take-off point or goal;
      with ``stall_hops`` (default) the planner's crawls hop out of a stall
      (:class:`.stall.StallHopper`, the rule of the 1-D closed loop's ``stall_hops``: the
      hops of :data:`.stall.STALL_HOPS` probed from the state reached on the course's own
      ground, step included, the best whose mean advance + 2 sd stops short of the goal;
      none: the crawl goes on, and with ``micro_hops`` (default) the map's micro-hopping
      drives (its cells of kind ``hop``, with their tip risk) join the crawl MDPs for the
      rest of the trip), the crawl then re-planned from where the hop left it;
      each stall is in the result's ``stalls``); with ``reprobe`` (default) the
      obstacle's hop is probed again from the state reached where that is past the
      take-off point or the ground is textured (:mod:`.course_hops`: the hop commands on
      the trip's own ground, one chosen by ``hop_choice``, below), each in the result's
      ``reprobes``; with
      ``class_prior`` (default) on textured ground the stall hops' spread is pooled with
      their probes from rest on the map's class grounds (:func:`.stall.class_hop_probes`);
      ``hop_choice`` (:data:`.hop_choice.HOP_CHOICES`, None: the default
      :data:`.hop_choice.DEFAULT_HOP_CHOICE`, ``"band"``) is how the stall
      hops and the re-probed obstacle hop are chosen, ``band`` the trip's success band
      they are weighed against with ``"band"`` (m; None: 5 % of the distance, at least
      ``tolerance``);
      with ``with_forecast`` (default) the result carries the predicted arrival of the
      plan it starts with (:func:`.course_forecast.forecast_course`: the crawls, the
      obstacles' probed hops; not the stall hops or re-probes a trip may make);
    - ``crawl-only``: the crawl MDP (no hop segments) straight to the goal, obstacles or
      not;
    - ``hop-only``: the hopping preset's hop (14.31 N, 132 mN m, full ramp) again and
      again until the goal is within the tolerance or passed;
    - ``scripted``: a fixed rule without a model: crawl at the map's largest force with
      its second ramp torque and brake when the coast (half the measured steady speed
      times the stop time) would bring the front face to 2 cm from an obstacle, hop with
      the hopping preset's hop, crawl again and brake the same way before the goal.
    """
    check_course_inputs(course.distance, minimize, tolerance, mode)
    for name, v in (("stall_hops", stall_hops), ("reprobe", reprobe),
                    ("micro_hops", micro_hops), ("class_prior", class_prior),
                    ("with_forecast", with_forecast)):
        if not isinstance(v, bool):
            raise ConfigError(f"{name} = {v!r} is not allowed: expected True or False")
    choice = check_hop_choice(DEFAULT_HOP_CHOICE if hop_choice is None else hop_choice)
    band_m = resolve_band(band, course.distance, tolerance)
    cfg = planning_config(course.config)
    s = course.surrogate
    sim = Simulator(cfg)
    sim.reset(seed=seed)
    x0 = sim.state.x
    goal = x0 + course.distance
    width = cfg.terrain.step_width
    front = _front(cfg)
    crawler = _Crawler(s, minimize, learn)
    fc = None
    if with_forecast and mode == "planned":
        from bimodal.planning.course_forecast import forecast_course

        fc = forecast_course(course, minimize, x0, front, tolerance, max_segments=max_segments)
    segs: list[SegmentRecord] = []
    status = ""
    e_prev = 0.0

    def record(kind: str, F: float, T: float, tb: float, t0: float, xb: float,
               pred: float, pred_sd: float) -> None:
        nonlocal e_prev
        e_now = _energy(sim.result())
        segs.append(SegmentRecord(len(segs), kind, F, T, tb, t0, sim.t - t0, pred, pred_sd,
                                  float(sim.state.x - xb), float(goal - sim.state.x),
                                  float(e_now - e_prev)))
        e_prev = e_now

    def hop(F: float, T: float, pred: float = math.nan, sd: float = math.nan,
            landing: bool = False) -> None:
        t0, xb = sim.t, sim.state.x
        tb = full_ramp(cfg, F, T)
        hop_segment(sim, F, T, tb, s.grid.settle, landing,
                    course.landing_control if landing else None)
        record("hop", F, T, tb, t0, xb, pred, sd)

    if mode == "scripted":
        from bimodal.planning.course_scripted import scripted

        status = scripted(course, sim, goal, record, hop, tolerance)
        return _finish(mode, minimize, course.distance, tolerance, sim, x0, segs, status,
                       s.source)

    prior = None
    if course.textured and class_prior:
        def prior() -> list:
            return class_hop_probes(s, s.grid.settle)
    hopper = (StallHopper(minimize, prior, choice, band_m) if stall_hops and mode == "planned"
              else None)

    def crawl(pol: Policy, a) -> bool:
        """One crawl segment, and a stall hop after it if it made a stall (the stall rule's,
        or the trip's end rule of :func:`_crawl`: a trip ends stalled only where no stall
        hop qualifies); True when the trip ends stalled."""
        stuck = _crawl(sim, pol, a, record, crawler, s)
        if hopper is None:
            return stuck
        if not (hopper.observe(a.d_mean, segs[-1].advanced_m) or stuck):
            return False
        h = hopper.choose(sim, s.grid.settle, goal - sim.state.x, len(segs) - 1,
                          sim.state.x - x0)
        if h is None and micro_hops and not crawler.micro_hops:
            # no stall hop fits: the map's micro-hopping drives join the crawl MDPs,
            # the end rule's count starts again
            crawler.micro_hops = True
            crawler.stalls = 0
            return False
        if h is None or len(segs) >= max_segments:
            return stuck
        t0, xb = sim.t, sim.state.x
        hopper.hop(sim, h, s.grid.settle)
        record("hop", h.F_Md, h.T_Md, h.t_brake, t0, xb, h.advance_m, h.advance_sd_m)
        crawler.stalls = 0
        crawler.forget_stalled()
        return False

    reprobes: list[dict[str, Any]] = []

    def probe_again(block: Obstacle) -> ProbedHop | None:
        """The obstacle's hops probed again from the state reached (:mod:`.course_hops`),
        the choice among them pooled with the trip's earlier probes; recorded."""
        probes = probe_hops_here(sim, block.x, width, s.grid.settle, True,
                                 course.landing_control)
        earlier = [((p.F_Md, p.T_Md), p.advances) for r in reprobes for p in r["probes"]]
        if hopper is not None and course.hop_landing == "body-width":
            hopper.load_prior()
            earlier += [((p.F_Md, p.T_Md), p.advances) for ps in hopper.earlier for p in ps
                        if p.landing]
        h = choose_obstacle_hop(probes, goal - sim.state.x, minimize, earlier, choice, band_m)
        reprobes.append({"segment": len(segs), "x_m": float(sim.state.x - x0),
                         "face_m": float(block.x - x0), "probes": probes, "hop": h})
        return h

    while True:
        if len(segs) >= max_segments:
            status = "max-segments"
            break
        x = sim.state.x
        if tipped_over(sim.state.theta):
            status = "tipped"
            break
        if mode == "hop-only":
            if x >= goal - tolerance:
                break
            hop(14.31, 0.132)
            continue
        ahead = [o for o in course.obstacles if np.min(_tips_x(sim)) <= o.x + 0.5 * width
                 + CLEAR_MARGIN]
        block = next((o for o in ahead if not o.passable), None) if mode == "planned" else None
        if block is not None and block.hop is not None and block.hop.p_success > 0:
            target = block.x - front - block.hop.gap
            tol = min(TAKEOFF_TOL, 0.5 * block.hop.gap)
            if x < target - tol:
                forces = _forces_before(ahead, block)
                pol = crawler.policy(forces, not crawler.micro_hops, target - x, tol)
                a, _ = pol.best(target - x)
                if a is not None:
                    if crawl(pol, a):
                        status = "stalled"
                        break
                    continue
            h = block.hop
            if reprobe and course.landing and (x > target + tol or course.textured):
                h = probe_again(block) or h
            hop(h.F_Md, h.T_Md, h.advance_m, h.advance_sd_m, course.landing)
            continue
        if block is not None:
            status = "blocked"   # no probed hop clears it: stop in front of it
            break
        forces = (None if mode == "crawl-only" else
                  _forces_before(ahead, None))
        r = goal - x
        if r <= tolerance:
            break
        pol = crawler.policy(forces, mode == "crawl-only" or not crawler.micro_hops, r,
                              tolerance)
        a, _ = pol.best(r)
        if a is None:
            break
        if crawl(pol, a):
            status = "stalled"
            break
    if status == "" and tipped_over(sim.state.theta):
        status = "tipped"
    res = _finish(mode, minimize, course.distance, tolerance, sim, x0, segs, status, s.source)
    res.forecast = fc
    if hopper is not None:
        res.stalls = hopper.stalls
    res.reprobes = [{**r, "probes": [asdict(p) for p in r["probes"]],
                     "hop": None if r["hop"] is None else asdict(r["hop"])} for r in reprobes]
    return res


def plan_course(config: Config, distance: float, *, minimize: str = "time",
                tolerance: float = 2e-3, seed: int | None = 0, mode: str = "planned",
                surrogate: Surrogate | None = None, max_workers: int | None = None,
                progress: bool = False, landing: bool = True, hop_landing: str = "auto",
                stall_hops: bool = True, hop_choice: str | None = None
                ) -> tuple[Course, PlanResult]:
    """Analyse the ground ahead (:func:`analyse_course`) and drive over it (:func:`run_course`);
    ``landing`` False plans with uncontrolled hops (the ramp, then the brake);
    ``hop_landing`` (:data:`HOP_LANDINGS`), ``stall_hops`` and ``hop_choice`` as there.

    The crawl map is the one of the ground class (:func:`ground_class`), loaded from the
    cache or built. Raises :class:`ConfigError` for bad input before any map is built.
    """
    from bimodal.planning.surrogate import load_or_build

    check_course_inputs(distance, minimize, tolerance, mode)
    check_hop_landing(hop_landing)
    if not isinstance(stall_hops, bool):
        raise ConfigError(f"stall_hops = {stall_hops!r} is not allowed: expected True or False")
    if hop_choice is not None:
        check_hop_choice(hop_choice)
    s = surrogate or load_or_build(ground_class(config), max_workers=max_workers,
                                   progress=progress)
    course = analyse_course(config, distance, s, minimize, landing=landing,
                            hop_landing=hop_landing)
    return course, run_course(course, mode=mode, minimize=minimize, tolerance=tolerance,
                              seed=seed, stall_hops=stall_hops, hop_choice=hop_choice)
