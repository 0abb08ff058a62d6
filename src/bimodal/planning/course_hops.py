"""The obstacle's hop probed again from where the robot is (issue 24, the course trip of
:func:`.terrain_plan.run_course`).

The obstacle probes of :mod:`.obstacle_probe` run on a step on flat ground from the
take-off gaps of :data:`.obstacle_probe.HOP_GAPS`. Two things of a trip are not what they
measured:

- **the robot is not at a probed take-off gap**: a stall hop, or a hop that fell short,
  left it closer to the face than either gap or across it (the front face over the step);
  the flat probes say nothing of a hop from there (issue 24's session 8: seed 14 tipped
  over on the obstacle's hop taken with the front face already over the step);
- **the ground is textured** (the course's or its crawl map's terrain kind is rough): a hop
  lands on the texture, and the rotor, which lands spinning, shakes the robot on until the
  brake has stopped it, so that the hops ran 779-902 mm where the flat probes measured
  392-407 mm (the trips past the goal of session 8).

In both cases the planner probes the hops of :data:`.obstacle_probe.HOP_COMMANDS` again
from the **state reached** (body, rods, corners, as they are) on the trip's own ground
(step and texture included), from :data:`REPROBE_PHASES` rotor angles, with the landing
controller of the course (:func:`probe_hops_here`), and takes (:func:`choose_obstacle_hop`),
with the choice ``"two-sd"``, the most successful (both rod tips past the face and upright)
whose mean advance plus two standard deviations (the larger of here and pooled over the
trip's earlier probes of the same command and controller, the stall probes included) stops
short of the goal; where
none fits, the most successful with the shortest such upper tail (the robot must get over
the obstacle; a hop short of the goal can be crawled on from, one past it cannot be undone).
With the choice ``"band"`` (:mod:`.hop_choice`, the default since session 13) the pooled
probes are weighed against the trip's success band instead (:func:`choose_obstacle_hop`).

Deterministic: the probes are simulations from a copied state, they change nothing of the
trip's run.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

from bimodal.planning.executor import _energy
from bimodal.planning.hop_choice import (
    BAND_ARRIVAL,
    BAND_MAX_OVER,
    DEFAULT_HOP_CHOICE,
    check_hop_choice,
    landing_odds,
)
from bimodal.planning.landing import LandingControl
from bimodal.planning.obstacle_probe import HOP_COMMANDS, _cleared, full_ramp, hop_segment
from bimodal.planning.probed_hop import ProbedHop
from bimodal.planning.stall import _at_phase
from bimodal.planning.surrogate import tipped_over
from bimodal.simulation.simulator import Simulator

REPROBE_PHASES = 4
"""Rotor angles each hop is probed from again (2 pi k / REPROBE_PHASES)."""


def probe_hops_here(sim: Simulator, face: float, width: float, settle: float,
                    landing: bool = True, ctl: LandingControl | None = None,
                    commands: tuple[tuple[float, float], ...] = HOP_COMMANDS,
                    phases: int = REPROBE_PHASES) -> list[ProbedHop]:
    """Every hop of ``commands`` (a full ramp; with ``landing`` the controller ``ctl``)
    from ``sim``'s current state (its rotor set to each of ``phases`` angles) on ``sim``'s
    own ground; success: upright with both rod tips past the face at ``face`` (step width
    ``width``). ``sim`` itself is not stepped."""
    state = sim.state
    p = Simulator(sim.config)   # one for every probe: a reset keeps the packed ground
    out = []
    for F, T in commands:
        tb = full_ramp(sim.config, F, T)
        adv, en, du, ok = [], [], [], []
        for k in range(phases):
            p.reset(state=_at_phase(state, 2.0 * math.pi * k / phases))
            hop_segment(p, F, T, tb, settle, landing, ctl)
            adv.append(float(p.state.x - state.x))
            en.append(_energy(p.result()))
            du.append(float(p.t - state.t))
            ok.append(bool((not tipped_over(p.state.theta)) and _cleared(p, face, width)))
        out.append(ProbedHop(F, T, tb, landing, sum(ok) / phases, float(np.mean(adv)),
                             float(np.std(adv, ddof=1)) if phases > 1 else 0.0,
                             float(np.mean(en)), float(np.mean(du)), tuple(adv), tuple(ok)))
    return out


def pooled_sd(command: tuple[float, float], here: float,
              earlier: Iterable[tuple[tuple[float, float], tuple[float, ...]]]) -> float:
    """The larger of ``here`` and the spread of every earlier probe's advance of
    ``command`` ((F_Md, T_Md), the same controller) in the trip, together (m)."""
    a = [x for c, advances in earlier if c == command for x in advances]
    return max(here, float(np.std(a, ddof=1)) if len(a) > 1 else 0.0)


def choose_obstacle_hop(hops: list[ProbedHop], room: float, minimize: str,
                        earlier: Iterable[tuple[tuple[float, float], tuple[float, ...]]] = (),
                        choice: str = DEFAULT_HOP_CHOICE, band: float = 0.0
                        ) -> ProbedHop | None:
    """The hop to take over the obstacle with ``room`` m left to the goal (None: none of
    ``hops`` cleared it in any probe).

    Of the most successful hops (``p_success``), with ``choice``
    (:data:`.hop_choice.HOP_CHOICES`):

    - ``"two-sd"``: those whose mean advance + 2 sd (:func:`pooled_sd` over ``earlier``:
      (command, advances) of the trip's earlier probes) stops short of ``room``, the
      cheapest (duration or energy, ``minimize``); where none does, the one of shortest
      upper tail;
    - ``"band"`` (``band``: the trip's success band, m): those whose chance of landing
      past ``room + band`` (:func:`.hop_choice.landing_odds`, the probes here pooled with
      ``earlier``'s of the command) is at most :data:`.hop_choice.BAND_MAX_OVER`: the
      arrivals (success x P(in the band) >= :data:`.hop_choice.BAND_ARRIVAL`) most likely
      first, else the cheapest; where none fits, the one least likely past the band (the
      robot must get over the obstacle)."""
    check_hop_choice(choice)
    best = max((h.p_success for h in hops), default=0.0)
    if best <= 0.0:
        return None
    earlier = list(earlier)
    top = [h for h in hops if h.p_success == best]

    def cost(h: ProbedHop) -> float:
        return h.duration_s if minimize == "time" else h.energy_J

    if choice == "two-sd":
        tails = {id(h): h.upper(pooled_sd((h.F_Md, h.T_Md), h.advance_sd_m, earlier))
                 for h in top}
        fits = [h for h in top if tails[id(h)] <= room]
        if fits:
            return min(fits, key=cost)
        return min(top, key=lambda h: tails[id(h)])
    odds = {}
    for h in top:
        pool = [x for c, adv in earlier if c == (h.F_Md, h.T_Md) for x in adv]
        here = h.advances or (h.advance_m,)
        odds[id(h)] = landing_odds(here, [*pool, *here], room, band, h.advance_sd_m)
    fits = [h for h in top if odds[id(h)][0] <= BAND_MAX_OVER]
    if not fits:
        return min(top, key=lambda h: (odds[id(h)][0], cost(h)))
    arrivals = [h for h in fits if h.p_success * odds[id(h)][1] >= BAND_ARRIVAL]
    if arrivals:
        return min(arrivals, key=lambda h: (-h.p_success * odds[id(h)][1], cost(h)))
    return min(fits, key=cost)
