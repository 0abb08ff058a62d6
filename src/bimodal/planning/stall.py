"""Hopping out of a stall on open ground (issue 24): the state reached, taken as an obstacle.

The crawl maps hold what a segment does from rest on ground of a class, not at the bump
the robot has actually run into. When the executed crawls **stall** (:class:`StallWatch`:
:data:`STALL_SEGMENTS` crawl segments in a row, each predicted to move at least
:data:`STALL_MIN_PRED`, that moved less than :data:`STALL_FRACTION` of their prediction),
the planner takes the robot's position on the known ground as an obstacle and probes the
hops of :data:`STALL_HOPS` from the **state actually reached** (the body, rods and
corners as they are, on the trip's own ground), from :data:`STALL_PHASES` rotor angles
(2 pi k / STALL_PHASES, as the obstacle probes of :mod:`.terrain_plan` vary the initial
eccentric phase; the executed hop starts from the rotor angle the robot has, which is in
general none of them). A probe succeeds when the robot ends upright with its CoM at least
:data:`STALL_MIN_ADVANCE` ahead. The hop taken (:func:`choose_stall_hop`) is, among those
whose mean advance plus two standard deviations stops short of the goal (the robot
cannot back up) and that succeed in at least :data:`STALL_MIN_SUCCESS` of the probes (the
spread and the success also pooled over the probes of the trip's earlier stalls), the
one of highest success, then the cheapest per metre advanced (duration or energy, the
plan's objective: on open ground a hop is part of the way, not a fixed obstacle). With
no such hop the robot crawls on and the rule waits for the next stall. That is the choice
``"two-sd"`` (the default until session 13); ``"band"`` (the default) weighs the pooled
probes against the trip's success band instead, ``"band-escape"`` that and a way out of a place
the crawls cannot leave (:mod:`.hop_choice`, docs/planning.md).

The rule of a trip (the watch, the probes of its stalls so far, each stall's record) is
:class:`StallHopper`, which both trips that hop out of stalls use: the 1-D closed loop
(:func:`.executor.run_closed_loop` ``stall_hops``) and the course
(:func:`.terrain_plan.run_course` ``stall_hops``).

Deterministic: the probes are simulations from a copied state, they change nothing of the
trip's run.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict
from typing import Any

import numpy as np

from bimodal.core import layout as L
from bimodal.model.params import Config
from bimodal.planning.hop_choice import (
    BAND_ARRIVAL,
    BAND_CHOICES,
    BAND_MAX_OVER,
    DEFAULT_HOP_CHOICE,
    ESCAPE_STALLS,
    check_hop_choice,
    escape_odds,
    landing_odds,
)
from bimodal.planning.landing import LandingControl
from bimodal.planning.probed_hop import ProbedHop
from bimodal.simulation.simulator import SimState, Simulator

STALL_FRACTION = 0.25
"""An executed crawl that moved less than this fraction of its predicted mean stalled."""
STALL_SEGMENTS = 2
"""Stalled crawl segments in a row that make the planner probe a hop."""
STALL_MIN_PRED = 0.01
"""Only crawls predicted to move at least this far (m) count: the planner's last pulses
before a target are a few mm, and their misses are no stall."""
STALL_PHASES = 4
"""Rotor angles each stall hop is probed from (2 pi k / STALL_PHASES)."""
STALL_MIN_ADVANCE = 0.03
"""A probed hop succeeds when it ends upright this far (m, CoM) ahead of the stall."""
STALL_MIN_SUCCESS = 0.5
"""A hop is taken only if it succeeded in at least this fraction of its probes: one that
tips the robot over more often than not is worse than crawling on."""
STALL_GROUND_T = 3.0e-3
"""The brake on the ground after a controlled stall hop (N m; the landing controller's
default is 1.5e-3): on 2 mm RMS rough ground it stops the rotor sooner (touch-down to
rotor stopped 12-29 s, mean per command, against 20-38 s) with the same upright count
(benchmarks/landing_brake.py)."""
STALL_HOPS = ((10.0, 0.132, True), (14.31, 0.132, True), (10.0, 0.08, True),
              (14.31, 0.08, True), (4.0, 0.132, True), (6.0, 0.132, True),
              (1.0, 0.132, True), (2.0, 0.132, True),
              (2.0, 0.132, False), (4.0, 0.132, False), (6.0, 0.132, False),
              (8.0, 0.132, False))
"""(F_Md N, T_Md N m, landing controller) of the hops probed at a stall: the obstacle
hops of :data:`.terrain_plan.HOP_COMMANDS` with the controller, four smaller controlled
hops (4 and 6 N: about 0.3 m on flat ground; 1 and 2 N: 0.07-0.16 +- 0.08 m on 2 mm RMS
rough ground, upright in 13-14 of 16, added after the trip on terrain seed 2 stalled 335 mm
short with no hop small enough, docs/planning.md) and four small uncontrolled ones at 132
mN m (ramp then brake; 4 and 6 N advance about 0.09 m and end upright in 8 of 8 phases on
flat ground, docs/planning.md "Landing upright"; the hop scan found 1-8 N hops upright,
3-15 cm), so that a stall near the goal has a hop that fits."""


class StallWatch:
    """Counts the executed crawl segments that stalled in a row (:data:`STALL_FRACTION`,
    :data:`STALL_MIN_PRED`); :meth:`observe` says when :data:`STALL_SEGMENTS` have."""

    def __init__(self) -> None:
        self.run = 0

    def observe(self, predicted: float, moved: float) -> bool:
        """Count one executed crawl; True when the last ``STALL_SEGMENTS`` all stalled (the
        count then starts again)."""
        if predicted >= STALL_MIN_PRED and moved < STALL_FRACTION * predicted:
            self.run += 1
        elif predicted >= STALL_MIN_PRED:
            self.run = 0
        if self.run >= STALL_SEGMENTS:
            self.run = 0
            return True
        return False


def _at_phase(state: SimState, phase: float) -> SimState:
    q = np.array(state.q)
    q[L.Q_THM] = phase
    return SimState(q, state.rods, state.corners, state.motor)


def full_ramp_time(config: Config, F: float, T: float) -> float:
    """t_brake of a full ramp to the speed of F at T (s)."""
    from bimodal.planning.surrogate import omega_of

    return config.motor.J_M * omega_of(config, F) / T


def stall_landing(config: Config) -> LandingControl:
    """The landing controller of a stall hop: upright on the ground's line over the body's
    width (:attr:`.LandingControl.ground_window`), braked at :data:`STALL_GROUND_T` once
    down (docs/planning.md, "The landing on rough ground")."""
    return LandingControl(ground_window=config.body.width, ground_T=STALL_GROUND_T)


def run_hop(sim: Simulator, F: float, T: float, landing: bool, settle: float) -> None:
    """One hop from rest: a full ramp, then the landing controller (``landing``,
    :func:`stall_landing`) or the brake."""
    from bimodal.planning.executor import _segment
    from bimodal.planning.landing import controlled_hop

    tb = full_ramp_time(sim.config, F, T)
    if landing:
        controlled_hop(sim, F, T, tb, settle, stall_landing(sim.config))
    else:
        _segment(sim, F, T, tb, settle)


def probe_stall_hops(sim: Simulator, settle: float, phases: int = STALL_PHASES,
                     hops: tuple[tuple[float, float, bool], ...] = STALL_HOPS
                     ) -> list[ProbedHop]:
    """Every hop of ``hops`` from ``sim``'s current state (its rotor set to each of
    ``phases`` angles), on ``sim``'s own ground. ``sim`` itself is not stepped."""
    from bimodal.planning.executor import _energy
    from bimodal.planning.surrogate import tipped_over

    state = sim.state
    out = []
    p = Simulator(sim.config)   # one for every probe: a reset keeps the packed ground
    for F, T, landing in hops:
        adv, en, du, ok = [], [], [], []
        for k in range(phases):
            p.reset(state=_at_phase(state, 2.0 * math.pi * k / phases))
            run_hop(p, F, T, landing, settle)
            a = p.state.x - state.x
            adv.append(a)
            en.append(_energy(p.result()))
            du.append(p.t - state.t)
            ok.append(bool((not tipped_over(p.state.theta)) and a >= STALL_MIN_ADVANCE))
        out.append(ProbedHop(F, T, full_ramp_time(sim.config, F, T), landing, sum(ok) / phases,
                             float(np.mean(adv)),
                             float(np.std(adv, ddof=1)) if phases > 1 else 0.0,
                             float(np.mean(en)), float(np.mean(du)),
                             tuple(float(a) for a in adv), tuple(ok)))
    return out


CLASS_GROUNDS = 2
"""Realizations of a textured crawl map's class (the first of its ``CLASS_SEEDS``) on which
:func:`class_hop_probes` probes the stall hops from rest."""


def class_hop_probes(surrogate: Any, settle: float, cache: bool = True,
                     hops: tuple[tuple[float, float, bool], ...] = STALL_HOPS,
                     phases: int = STALL_PHASES, grounds: int = CLASS_GROUNDS
                     ) -> list[ProbedHop]:
    """The hops of ``hops`` probed from rest (:func:`probe_stall_hops`) on the first
    ``grounds`` realizations of the crawl map's terrain class (``surrogate``'s config,
    ``terrain.seed`` = :data:`.surrogate.CLASS_SEEDS` k; grounds the trips never run on),
    one :class:`ProbedHop` per command and ground: a prior of the hop's spread on that class
    of ground for :func:`choose_stall_hop`'s pool (four rotor angles from one stall state
    undersample a landing that runs on: docs/planning.md). Cached beside the map."""
    import hashlib
    import json

    from bimodal import __version__
    from bimodal.planning.surrogate import CLASS_SEEDS, cache_dir, planning_config

    parts = [surrogate.key, [list(h) for h in hops], phases, grounds, settle, STALL_GROUND_T,
             STALL_MIN_ADVANCE, __version__, "class-hops-1"]
    key = hashlib.sha256(json.dumps(parts).encode()).hexdigest()[:16]
    path = cache_dir() / f"plan-class-hops-{key}.json"
    if cache and path.exists():
        try:
            raw = json.loads(path.read_text())
            return [ProbedHop(**{**h, "advances": tuple(h["advances"]),
                                 "successes": tuple(h["successes"])}) for h in raw]
        except (ValueError, RecursionError, TypeError, KeyError):
            pass
    out: list[ProbedHop] = []
    for k in range(grounds):
        cfg = planning_config(surrogate.config).replace(**{"terrain.seed": CLASS_SEEDS[k]})
        sim = Simulator(cfg)
        sim.reset(seed=0)
        out += probe_stall_hops(sim, settle, phases, hops)
    if cache:
        from bimodal.util.outputs import write_text

        path.parent.mkdir(parents=True, exist_ok=True)
        write_text(path, json.dumps([asdict(h) for h in out]))
    return out


def choose_stall_hop(hops: list[ProbedHop], room: float, minimize: str,
                     earlier: list[list[ProbedHop]] | tuple = (), choice: str = DEFAULT_HOP_CHOICE,
                     band: float = 0.0) -> ProbedHop | None:
    """The hop to take from a stall with ``room`` m left to the goal, or None.

    ``earlier``: the probes of the trip's earlier stalls (and the class prior's). Each
    command's probes at every stall so far are pooled: four rotor angles at one stall
    undersample a hop whose landing on rough ground can run on for a metre
    (docs/planning.md). A hop qualifies when its success here and pooled are both at least
    :data:`STALL_MIN_SUCCESS` and, with ``choice`` (:data:`.hop_choice.HOP_CHOICES`):

    - ``"two-sd"``: its mean advance here plus two standard deviations (the larger of here
      and pooled) stops short of ``room``; of those, the highest success here, then the
      cheapest per metre;
    - ``"band"`` (``band``: the trip's success band, m): none where the robot is already
      within the band (``room <= band``: any hop can only leave it); else its estimated
      chance of landing past ``room + band`` (:func:`.hop_choice.landing_odds`) is at most
      :data:`.hop_choice.BAND_MAX_OVER`; of those, the arrivals (pooled success x P(in the
      band) >= :data:`.hop_choice.BAND_ARRIVAL`), most likely first, then the cheapest
      per metre; with none, the order of ``"two-sd"``;
    - ``"band-escape"``: as ``"band"`` (its escape is :func:`choose_escape_hop`,
      which :class:`StallHopper` calls when the trip is stuck)."""
    check_hop_choice(choice)
    if choice in BAND_CHOICES and room <= band:
        return None
    ok, arrive = [], {}
    for h, a, p_pool in _likely_upright(hops, earlier):
        if choice == "two-sd":
            sd = max(h.advance_sd_m, float(np.std(a, ddof=1)) if len(a) > 1 else 0.0)
            if h.advance_m + 2.0 * sd <= room:
                ok.append(h)
            continue
        p_over, p_in = landing_odds(h.advances or (h.advance_m,), a, room, band,
                                     h.advance_sd_m)
        if p_over <= BAND_MAX_OVER:
            ok.append(h)
            arrive[id(h)] = min(h.p_success, p_pool) * p_in
    if not ok:
        return None
    arrivals = [h for h in ok if arrive.get(id(h), 0.0) >= BAND_ARRIVAL]
    if arrivals:
        return min(arrivals, key=lambda h: (-arrive[id(h)], h.cost_per_m(minimize)))
    return min(ok, key=lambda h: (-h.p_success, h.cost_per_m(minimize)))


def _likely_upright(hops: list[ProbedHop], earlier: list[list[ProbedHop]] | tuple
                    ) -> list[tuple[ProbedHop, list[float], float]]:
    """(hop, pooled advances, pooled success) of each of ``hops`` whose success here and
    pooled with ``earlier``'s probes of its command are both at least
    :data:`STALL_MIN_SUCCESS` (one that tips more often than not is worse than crawling on)."""
    pool: dict[tuple[float, float, bool], tuple[list[float], list[bool]]] = {}
    for probes in [*earlier, hops]:
        for h in probes:
            a, o = pool.setdefault(h.command, ([], []))
            a.extend(h.advances)
            o.extend(h.successes)
    out = []
    for h in hops:
        a, o = pool[h.command]
        p_pool = float(np.mean(o)) if o else h.p_success
        if h.p_success >= STALL_MIN_SUCCESS and p_pool >= STALL_MIN_SUCCESS:
            out.append((h, a, p_pool))
    return out


def choose_escape_hop(hops: list[ProbedHop], room: float, minimize: str,
                      earlier: list[list[ProbedHop]] | tuple = (), band: float = 0.0
                      ) -> ProbedHop | None:
    """``"band-escape"``'s hop out of a place the crawls cannot leave, ``room`` m short
    (outside the band ``band``): of the hops whose success here and pooled (with
    ``earlier``'s probes) are both at least :data:`STALL_MIN_SUCCESS`, the one of highest
    :func:`.hop_choice.escape_odds` (the smaller success x (1 - P(past room + band))), then
    the cheapest per metre, if that chance is at least :data:`.hop_choice.BAND_ARRIVAL`;
    else None (crawl on)."""
    odds = {}
    for h, a, p_pool in _likely_upright(hops, earlier):
        p_over, _ = landing_odds(h.advances or (h.advance_m,), a, room, band, h.advance_sd_m)
        if (chance := escape_odds(min(h.p_success, p_pool), p_over)) >= BAND_ARRIVAL:
            odds[id(h)] = chance
    fits = [h for h in hops if id(h) in odds]
    return min(fits, key=lambda h: (-odds[id(h)], h.cost_per_m(minimize)), default=None)


def forget_stalled(ratios: dict[tuple[int, int], list[float]]
                   ) -> dict[tuple[int, int], list[float]]:
    """The learned moved / predicted ratios of a trip without its stalled crawls' (below
    :data:`STALL_FRACTION`): after a stall hop what the crawls did against the bump left
    behind is not the ground ahead. Families left with no ratio are dropped."""
    return {key: kept for key, v in ratios.items()
            if (kept := [q for q in v if q >= STALL_FRACTION])}


class StallHopper:
    """The stall rule of one trip: :class:`StallWatch` on its executed crawls, the probes of
    its stalls so far (pooled by :func:`choose_stall_hop`) and a record of each stall
    (``stalls``: the segment that made it, where (``x_m`` from the start, ``room_m`` to
    the target), the probes, the hop chosen (None: none qualified) and whether it ran)."""

    def __init__(self, minimize: str,
                 prior: Callable[[], list[ProbedHop]] | None = None,
                 choice: str = DEFAULT_HOP_CHOICE, band: float = 0.0) -> None:
        self.minimize = minimize
        self.choice = check_hop_choice(choice)
        """How the hop is chosen (:data:`.hop_choice.HOP_CHOICES`)."""
        self.band = band
        """The trip's success band (m), for ``choice`` ``"band"``."""
        self.watch = StallWatch()
        self.earlier: list[list[ProbedHop]] = []
        self.stalls: list[dict[str, Any]] = []
        self._prior = prior
        """Called at the first stall or the first use of the pool (:meth:`load_prior`):
        probes pooled with every stall's (the course's textured grounds:
        :func:`class_hop_probes`); None: none."""

    def observe(self, predicted: float, moved: float) -> bool:
        """Count one executed crawl (:meth:`StallWatch.observe`): True at a stall."""
        return self.watch.observe(predicted, moved)

    def load_prior(self) -> None:
        """Put the prior's probes (once) first among the earlier stalls' (the pool)."""
        if self._prior is not None:
            self.earlier.insert(0, self._prior())
            self._prior = None

    def choose(self, sim: Simulator, settle: float, room: float, segment: int,
               x_m: float) -> ProbedHop | None:
        """Probe the hops from ``sim``'s state (:func:`probe_stall_hops`) and choose one
        with ``room`` m left (:func:`choose_stall_hop`); the stall is recorded."""
        self.load_prior()
        record = {"segment": segment, "x_m": float(x_m), "room_m": float(room), "probes": [],
                  "hop": None, "taken": False}
        if self.choice == "band-escape" and room <= self.band:
            self.stalls.append(record)   # inside the band: no hop is taken, none probed
            return None
        probes = probe_stall_hops(sim, settle)
        h = choose_stall_hop(probes, room, self.minimize, self.earlier, self.choice, self.band)
        escape = h is None and self.stuck(x_m, room)
        if escape:
            h = choose_escape_hop(probes, room, self.minimize, self.earlier, self.band)
        self.earlier.append(probes)
        self.stalls.append({**record, "probes": [asdict(p) for p in probes],
                            "hop": None if h is None else asdict(h),
                            **({"escape": True} if escape else {})})
        return h

    def stuck(self, x_m: float, room: float) -> bool:
        """``"band-escape"``: this stall (at ``x_m``, ``room`` m left) and the
        :data:`.hop_choice.ESCAPE_STALLS` - 1 before it all outside the band, within one
        band of each other, none of the earlier ones with a hop."""
        if self.choice != "band-escape" or room <= self.band:
            return False
        last = self.stalls[-(ESCAPE_STALLS - 1):]
        if len(last) < ESCAPE_STALLS - 1:
            return False
        xs = [x_m, *(st["x_m"] for st in last)]
        return (all(st["hop"] is None and st["room_m"] > self.band for st in last)
                and max(xs) - min(xs) <= self.band)

    def hop(self, sim: Simulator, h: ProbedHop, settle: float) -> None:
        """Run the hop chosen at the last stall (:func:`run_hop`)."""
        self.stalls[-1]["taken"] = True
        run_hop(sim, h.F_Md, h.T_Md, h.landing, settle)
