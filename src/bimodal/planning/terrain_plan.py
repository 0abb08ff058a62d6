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
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np

from bimodal.model.params import Config, ConfigError
from bimodal.planning.executor import (
    PlanResult,
    SegmentRecord,
    _energy,
    _finish,
    _segment,
)
from bimodal.planning.ground_ahead import (  # noqa: F401 (re-exported: the CLI, tests)
    MIN_RISE,
    ground_class,
    load_terrain,
    obstacles_ahead,
)
from bimodal.planning.landing import LandingControl, controlled_hop
from bimodal.planning.planner import Policy, check_inputs
from bimodal.planning.stall import StallHopper, stall_landing
from bimodal.planning.surrogate import (
    Surrogate,
    cache_dir,
    omega_of,
    planning_config,
    tipped_over,
)
from bimodal.simulation.simulator import MotorCommand, Simulator

PROBE_PHASES = 4
"""Initial eccentric phases of every probe."""
PROBE_GAP = 0.03
"""Front face to the step's face at the start of a crawl probe (m)."""
HOP_COMMANDS = ((10.0, 0.132), (14.31, 0.132), (10.0, 0.08), (14.31, 0.08))
"""(F_Md N, T_Md N m) of the hops tried at an impassable obstacle: a full ramp, then the
brake (14.31 N and 132 mN m is the hopping preset of Sec. 4.2.1). Chosen from a scan of
F_Md 1-14.31 N and T_Md 10-200 mN m against 10-30 mm steps (docs/planning.md): smaller
hops do not get the body over a 20-30 mm step, and every hop that does tips the robot
over in at least half of its phases."""
HOP_GAPS = (0.02, 0.05)
"""Take-off gaps tried: the front face's distance to the step's face (m)."""
TAKEOFF_TOL = 5.0e-3
"""How close to the take-off point the crawl stops (m)."""
PROBE_HEIGHT_STEP = 1.0e-3
"""An obstacle's measured rise is probed as a step of that rise rounded away from zero to
a multiple of this (m): on a textured profile the rise (the medians either side) varies
with the texture (9.3-10.6 mm for a 10 mm step on 1 mm RMS ground), the higher step is the
conservative side for a hop's clearance, and one probe set serves the faces of a class."""
CLEAR_MARGIN = 5.0e-3
"""A rod tip this far past the face is on the other side (m)."""
MODES = ("planned", "crawl-only", "hop-only", "scripted")
"""The policies :func:`run_course` runs: the planner and its three baselines."""
HOP_LANDINGS = ("auto", "tangent", "body-width")
"""Where the course's controlled hops (probes and executed) hold the body upright
(:func:`hop_landing_control`): ``tangent``, the ground's tangent under the CoM with the
controller's defaults (:class:`.landing.LandingControl`); ``body-width``, the ground's
least-squares line over the body's width, braked at 3 mN m once down (the stall hops'
landing, :func:`.stall.stall_landing`, docs/planning.md "The landing on rough ground");
``auto`` (default), body-width where the ground is rough (the course's terrain kind or its
crawl map's), the tangent elsewhere (a step on flat ground: as before)."""


def _front(config: Config) -> float:
    """x of the body's front face relative to the CoM at rest (m)."""
    return 0.5 * config.body.width - config.body.com_x


def _tips_x(sim: Simulator) -> np.ndarray:
    return np.asarray(sim.result(since=max(0.0, sim.t - 1.0)).data["tip_x"].values[-1], dtype=float)


def _cleared(sim: Simulator, face: float, width: float) -> bool:
    return bool(np.min(_tips_x(sim)) > face + 0.5 * width + CLEAR_MARGIN)


# --- probes ------------------------------------------------------------------------

@dataclass(frozen=True)
class HopChoice:
    """A hop command from a take-off gap and what the probe saw of it."""

    F_Md: float
    T_Md: float
    t_brake: float
    gap: float
    p_success: float
    advance_m: float
    advance_sd_m: float
    energy_J: float
    duration_s: float


@dataclass(frozen=True)
class Obstacle:
    """One obstacle ahead and the decision the probes gave."""

    x: float
    height: float
    crawl_forces: tuple[float, ...]   # forces that cleared it from every phase
    crawl_cleared: dict[str, float]   # per force, the fraction of phases that cleared
    hop: HopChoice | None             # the best hop (None: none probed, as where passable)
    hops_tried: tuple[HopChoice, ...] = ()
    rise: float = math.nan            # the rise measured on the ground (height: as probed)

    @property
    def passable(self) -> bool:
        """Crawling clears it (some force from every probed phase)."""
        return bool(self.crawl_forces)

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["passable"] = self.passable
        if math.isnan(self.rise):
            d["rise"] = None
        return d


def _probe_step(base: Config, height: float, face: float) -> Config:
    return planning_config(base).replace(**{"terrain.kind": "step", "terrain.step_height": height,
                                            "terrain.step_x": face, "terrain.step_width": 1e-3})


def probe_crawl(base: Config, height: float, F: float, T: float, phases: int = PROBE_PHASES,
                speed: float | None = None) -> float:
    """Fraction of ``phases`` drives at (F, T) that get both rod tips past a step of
    ``height`` from :data:`PROBE_GAP` in front of it, upright."""
    face = _front(base) + PROBE_GAP
    cfg = _probe_step(base, height, face)
    ramp = cfg.motor.J_M * omega_of(cfg, F) / T
    v = speed if speed and speed > 0 else 5e-3
    t_max = min(ramp + 2.0 * (PROBE_GAP + base.body.width + 0.05) / v, 240.0)
    ok = 0
    for k in range(phases):
        sim = Simulator(cfg.replace(**{"motor.theta_M0": 2.0 * math.pi * k / phases}))
        sim.reset()
        sim.step(0.5, MotorCommand(F_Md=F, T_Md=T))
        while sim.t < t_max and not tipped_over(sim.state.theta):
            sim.step(2.0)
            if _cleared(sim, face, cfg.terrain.step_width):
                break
        ok += (not tipped_over(sim.state.theta)) and _cleared(sim, face, cfg.terrain.step_width)
    return ok / phases


def full_ramp(config: Config, F: float, T: float) -> float:
    """t_brake of a full ramp to the speed of F at T (s)."""
    return config.motor.J_M * omega_of(config, F) / T


def hop_segment(sim: Simulator, F: float, T: float, t_brake: float, settle: float,
                landing: bool = True, ctl: LandingControl | None = None) -> None:
    """One hop segment from rest: with ``landing`` the controlled hop of
    :func:`.landing.controlled_hop` (controller ``ctl``, None: its defaults), else the ramp
    and the brake (:func:`.executor._segment`)."""
    if landing:
        controlled_hop(sim, F, T, t_brake, settle, ctl)
    else:
        _segment(sim, F, T, t_brake, settle)


def probe_hops(base: Config, height: float, settle: float, phases: int = PROBE_PHASES,
               commands: tuple[tuple[float, float], ...] = HOP_COMMANDS,
               gaps: tuple[float, ...] = HOP_GAPS, landing: bool = True,
               ctl: LandingControl | None = None) -> list[HopChoice]:
    """Every hop command from every take-off gap against a step of ``height`` (with the
    landing controller ``ctl`` (None: its defaults) unless ``landing`` is False)."""
    out = []
    for F, T in commands:
        tb = full_ramp(base, F, T)
        for gap in gaps:
            face = _front(base) + gap
            cfg = _probe_step(base, height, face)
            adv, en, du, good = [], [], [], 0
            for k in range(phases):
                sim = Simulator(cfg.replace(**{"motor.theta_M0": 2.0 * math.pi * k / phases}))
                sim.reset()
                x0 = sim.state.x
                hop_segment(sim, F, T, tb, settle, landing, ctl)
                adv.append(sim.state.x - x0)
                en.append(_energy(sim.result()))
                du.append(sim.t)
                good += (not tipped_over(sim.state.theta)) and _cleared(
                    sim, face, cfg.terrain.step_width)
            out.append(HopChoice(F, T, tb, gap, good / phases, float(np.mean(adv)),
                                 float(np.std(adv, ddof=1)), float(np.mean(en)),
                                 float(np.mean(du))))
    return out


def _best_hop(hops: list[HopChoice], minimize: str) -> HopChoice | None:
    if not hops:
        return None
    return min(hops, key=lambda h: (-h.p_success,
                                    h.duration_s if minimize == "time" else h.energy_J))


def probe_height(height: float) -> float:
    """The step height an obstacle of ``height`` is probed as (:data:`PROBE_HEIGHT_STEP`;
    a multiple of it is kept as it is)."""
    q = PROBE_HEIGHT_STEP
    up = math.copysign(math.ceil(abs(height) / q - 1e-6) * q, height)
    return height if abs(up - height) < 1e-9 else up


def analyse_obstacle(s: Surrogate, x: float, height: float, minimize: str,
                     cache: bool = True, landing: bool = True,
                     ctl: LandingControl | None = None) -> Obstacle:
    """Probe one obstacle (cached beside the crawl map, by its probe height
    (:func:`probe_height`), whether the hops are controlled and by which controller,
    ``ctl``, None: its defaults). The probes run on a step on flat ground (a textured
    class's texture is not in them)."""
    from bimodal import __version__

    rise, height = height, probe_height(height)
    parts: list[Any] = [s.key, round(height, 6), PROBE_PHASES, PROBE_GAP, HOP_COMMANDS,
                        HOP_GAPS, CLEAR_MARGIN, __version__, "probe-2"]
    if landing:
        parts.append(["landing-1", asdict(ctl or LandingControl())])
    key = hashlib.sha256(json.dumps(parts).encode()).hexdigest()[:16]
    path = cache_dir() / f"plan-probe-{key}.json"
    raw = None
    if cache and path.exists():
        try:
            raw = json.loads(path.read_text())
        except (ValueError, RecursionError):
            raw = None
    if raw is None:
        base = s.config
        cleared = {}
        T = s.grid.torques[0]
        for i, F in enumerate(s.grid.forces):
            sd = (s.steady or {}).get((i, 0))
            cleared[f"{F:g}"] = probe_crawl(base, height, F, T,
                                            speed=sd.v if sd is not None else None)
        # hops are probed only where crawling cannot pass (the plan crawls elsewhere)
        passable = any(c >= 1.0 for c in cleared.values())
        hops = [] if passable else probe_hops(base, height, s.grid.settle, landing=landing,
                                              ctl=ctl)
        raw = {"cleared": cleared, "hops": [asdict(h) for h in hops]}
        if cache:
            from bimodal.util.outputs import write_text

            path.parent.mkdir(parents=True, exist_ok=True)
            write_text(path, json.dumps(raw))
    hops = [HopChoice(**h) for h in raw["hops"]]
    forces = tuple(float(f) for f, c in raw["cleared"].items() if c >= 1.0)
    return Obstacle(x, height, forces, dict(raw["cleared"]), _best_hop(hops, minimize),
                    tuple(hops), rise)


# --- the course ---------------------------------------------------------------------

def _restrict(s: Surrogate, forces: tuple[float, ...] | None, crawl_only: bool) -> Surrogate:
    """``s`` with the cells of other forces (and, with ``crawl_only``, its hops) taken out."""
    d = s.d_mean.copy()
    for i, F in enumerate(s.grid.forces):
        for j in range(len(s.grid.torques)):
            if (forces is not None and not any(math.isclose(F, f) for f in forces)) or \
                    (crawl_only and s.kind(i, j) == "hop"):
                d[i, j, :] = np.nan
    return replace(s, d_mean=d)


@dataclass
class Course:
    """The ground ahead of a trip: its obstacles (world x), the goal and the crawl map."""

    config: Config
    distance: float
    x0: float
    surrogate: Surrogate
    obstacles: list[Obstacle]
    landing: bool = True   # the planner's hops are controlled (planning/landing.py)
    hop_landing: str = "tangent"   # their landing: "tangent" or "body-width" (HOP_LANDINGS)

    @property
    def landing_control(self) -> LandingControl | None:
        """The controller of the planner's hops (None: :class:`.landing.LandingControl`'s
        defaults, the tangent)."""
        return stall_landing(self.config) if self.hop_landing == "body-width" else None

    def to_dict(self) -> dict[str, Any]:
        return {"distance_m": self.distance, "x0_m": self.x0, "landing_control": self.landing,
                "hop_landing": self.hop_landing,
                "obstacles": [o.to_dict() for o in self.obstacles]}


def check_hop_landing(name: str) -> None:
    """One-line error for a landing name not in :data:`HOP_LANDINGS`."""
    if not isinstance(name, str) or name not in HOP_LANDINGS:
        raise ConfigError(f"hop_landing = {name!r} is not known: choose one of"
                          f" {', '.join(HOP_LANDINGS)}")


def resolve_hop_landing(config: Config, surrogate: Surrogate, name: str = "auto") -> str:
    """``name`` of :data:`HOP_LANDINGS` with ``auto`` resolved: ``body-width`` where the
    course's ground or its crawl map's is of the rough kind, else ``tangent``."""
    check_hop_landing(name)
    if name != "auto":
        return name
    rough = "rough" in (config.terrain.kind, surrogate.config.terrain.kind)
    return "body-width" if rough else "tangent"


def start_x(config: Config) -> float:
    """The CoM's x at the static start of ``config``'s ground (m)."""
    sim = Simulator(planning_config(config))
    return float(sim.reset(seed=0).x)


def analyse_course(config: Config, distance: float, surrogate: Surrogate,
                   minimize: str = "time", cache: bool = True, landing: bool = True,
                   hop_landing: str = "auto") -> Course:
    """The obstacles between the start and the goal, each probed (:func:`analyse_obstacle`;
    the hops with the landing controller unless ``landing`` is False, upright where
    ``hop_landing`` says, :data:`HOP_LANDINGS`)."""
    where = resolve_hop_landing(config, surrogate, hop_landing)
    x0 = start_x(config)
    course = Course(config, distance, x0, surrogate, [], landing, where)
    obs = [analyse_obstacle(surrogate, x, h, minimize, cache, landing, course.landing_control)
           for x, h in obstacles_ahead(config, x0, x0 + distance + 0.5 * config.body.width)]
    front = _front(planning_config(config))
    course.obstacles = [_short_of_goal(o, x0 + distance, front, minimize) for o in obs]
    return course


def _short_of_goal(o: Obstacle, goal: float, front: float, minimize: str) -> Obstacle:
    """``o`` with its best hop chosen among those that stop short of the goal: take-off
    point + advance + 2 sd <= goal (the robot cannot back up); all of them if none does."""
    fits = [h for h in o.hops_tried
            if o.x - front - h.gap + h.advance_m + 2.0 * h.advance_sd_m <= goal]
    if not fits or o.hop is None:
        return o
    return replace(o, hop=_best_hop(fits, minimize))


def check_course_inputs(distance: float, minimize: str, tolerance: float, mode: str) -> None:
    """One-line errors for a bad target, objective, tolerance or policy name."""
    check_inputs(distance, minimize, tolerance)
    if mode not in MODES:
        raise ConfigError(f"policy = {mode!r} is not known: choose one of {', '.join(MODES)}")


class _Crawler:
    """Crawl MDPs per stretch target, solved once per target and corrected after each
    executed crawl segment (the closed-loop learning of :func:`.executor.run_closed_loop`)."""

    def __init__(self, s: Surrogate, minimize: str, learn: bool = True):
        self.s, self.minimize, self.learn = s, minimize, learn
        self.ratios: dict[tuple[int, int], list[float]] = {}
        self.corr: dict[tuple[int, int], tuple[float, float]] = {}
        self.cache: dict[tuple, Policy] = {}
        self.stalls = 0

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


def run_course(course: Course, *, mode: str = "planned", minimize: str = "time",
               tolerance: float = 2e-3, seed: int | None = 0, max_segments: int = 60,
               learn: bool = True, stall_hops: bool = True) -> PlanResult:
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
      none: the crawl goes on), the crawl then re-planned from where the hop left it;
      each stall is in the result's ``stalls``);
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
    if not isinstance(stall_hops, bool):
        raise ConfigError(f"stall_hops = {stall_hops!r} is not allowed: expected True or False")
    cfg = planning_config(course.config)
    s = course.surrogate
    sim = Simulator(cfg)
    sim.reset(seed=seed)
    x0 = sim.state.x
    goal = x0 + course.distance
    width = cfg.terrain.step_width
    front = _front(cfg)
    crawler = _Crawler(s, minimize, learn)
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

    hopper = StallHopper(minimize) if stall_hops and mode == "planned" else None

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
        if h is None or len(segs) >= max_segments:
            return stuck
        t0, xb = sim.t, sim.state.x
        hopper.hop(sim, h, s.grid.settle)
        record("hop", h.F_Md, h.T_Md, h.t_brake, t0, xb, h.advance_m, h.advance_sd_m)
        crawler.stalls = 0
        crawler.forget_stalled()
        return False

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
                pol = crawler.policy(forces, True, target - x, tol)
                a, _ = pol.best(target - x)
                if a is not None:
                    if crawl(pol, a):
                        status = "stalled"
                        break
                    continue
            h = block.hop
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
        pol = crawler.policy(forces, True, r, tolerance)
        a, _ = pol.best(r)
        if a is None:
            break
        if crawl(pol, a):
            status = "stalled"
            break
    if status == "" and tipped_over(sim.state.theta):
        status = "tipped"
    res = _finish(mode, minimize, course.distance, tolerance, sim, x0, segs, status, s.source)
    if hopper is not None:
        res.stalls = hopper.stalls
    return res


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


def plan_course(config: Config, distance: float, *, minimize: str = "time",
                tolerance: float = 2e-3, seed: int | None = 0, mode: str = "planned",
                surrogate: Surrogate | None = None, max_workers: int | None = None,
                progress: bool = False, landing: bool = True, hop_landing: str = "auto",
                stall_hops: bool = True) -> tuple[Course, PlanResult]:
    """Analyse the ground ahead (:func:`analyse_course`) and drive over it (:func:`run_course`);
    ``landing`` False plans with uncontrolled hops (the ramp, then the brake);
    ``hop_landing`` (:data:`HOP_LANDINGS`) and ``stall_hops`` as there.

    The crawl map is the one of the ground class (:func:`ground_class`), loaded from the
    cache or built. Raises :class:`ConfigError` for bad input before any map is built.
    """
    from bimodal.planning.surrogate import load_or_build

    check_course_inputs(distance, minimize, tolerance, mode)
    check_hop_landing(hop_landing)
    if not isinstance(stall_hops, bool):
        raise ConfigError(f"stall_hops = {stall_hops!r} is not allowed: expected True or False")
    s = surrogate or load_or_build(ground_class(config), max_workers=max_workers,
                                   progress=progress)
    course = analyse_course(config, distance, s, minimize, landing=landing,
                            hop_landing=hop_landing)
    return course, run_course(course, mode=mode, minimize=minimize, tolerance=tolerance,
                              seed=seed, stall_hops=stall_hops)
