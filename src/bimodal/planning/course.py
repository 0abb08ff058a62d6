"""The ground ahead of a course trip (issue 24; :mod:`.terrain_plan`): its obstacles, each
probed (:mod:`.obstacle_probe`), the goal, the crawl map and where the hops land
(:data:`HOP_LANDINGS`)."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

from bimodal.model.params import Config, ConfigError
from bimodal.planning.ground_ahead import obstacles_ahead
from bimodal.planning.landing import LandingControl
from bimodal.planning.obstacle_probe import Obstacle, _best_hop, _front, analyse_obstacle
from bimodal.planning.stall import stall_landing
from bimodal.planning.surrogate import Surrogate, planning_config
from bimodal.simulation.simulator import Simulator

COURSE_KINDS = ("step", "profile")
"""Terrain kinds whose ground ahead may block the way: planned as a course (obstacles found
and probed, :func:`.terrain_plan.plan_course`); :func:`bimodal.planning.plan` (the 1-D
planner, blind to them) refuses them and ``bimodal plan`` takes them to the course."""

HOP_LANDINGS = ("auto", "tangent", "body-width")
"""Where the course's controlled hops (probes and executed) hold the body upright
(:func:`hop_landing_control`): ``tangent``, the ground's tangent under the CoM with the
controller's defaults (:class:`.landing.LandingControl`); ``body-width``, the ground's
least-squares line over the body's width, braked at 3 mN m once down (the stall hops'
landing, :func:`.stall.stall_landing`, docs/planning.md "The landing on rough ground");
``auto`` (default), body-width where the ground is rough (the course's terrain kind or its
crawl map's), the tangent elsewhere (a step on flat ground: as before)."""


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
    def textured(self) -> bool:
        """The course's ground or its crawl map's is of the rough kind."""
        return textured(self.config, self.surrogate)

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
    return "body-width" if textured(config, surrogate) else "tangent"


def textured(config: Config, surrogate: Surrogate) -> bool:
    """``config``'s ground or the crawl map's is of the rough kind."""
    return "rough" in (config.terrain.kind, surrogate.config.terrain.kind)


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
