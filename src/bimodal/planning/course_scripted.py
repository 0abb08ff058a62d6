"""The scripted baseline of the course (:func:`.terrain_plan.run_course` ``mode="scripted"``):
a fixed rule without a model. Crawl at the map's largest force with its second ramp torque
and brake when the coast (half the steady speed times the stop time) would bring the front
face to 2 cm from an obstacle, hop with the hopping preset's hop, crawl again and brake the
same way before the goal."""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from typing import TYPE_CHECKING

from bimodal.planning.executor import _settle
from bimodal.planning.surrogate import stop_time, tipped_over
from bimodal.simulation.simulator import MotorCommand, Simulator

if TYPE_CHECKING:
    from bimodal.planning.terrain_plan import Course


def scripted(course: Course, sim: Simulator, goal: float, record: Callable[..., None],
             hop: Callable[..., None], tol: float) -> str:
    """Drive ``sim`` over ``course`` by the scripted rule of :func:`.terrain_plan.run_course`
    (``record`` and ``hop`` are its segment recorder and preset hop); the trip's status
    (``tipped`` or "")."""
    from bimodal.planning.terrain_plan import _front

    s = course.surrogate
    g = s.grid
    F, T = g.forces[-1], g.torques[min(1, len(g.torques) - 1)]
    i, j = len(g.forces) - 1, min(1, len(g.torques) - 1)
    sd = (s.steady or {}).get((i, j))
    front = _front(sim.config)
    check = 0.25
    t_stop = stop_time(sim.config, F, T, 1e3)   # braking from full speed

    def drive_until(stop_x: float) -> None:
        # brake when the coast (half the speed times the stop time) will about reach
        # stop_x; the speed is the map's steady speed, or where the map has none (a pair
        # the map calls hopping, as on rough ground) the speed measured over the last 2 s
        t0, xb = sim.t, sim.state.x
        sim.step(check, MotorCommand(F_Md=F, T_Md=T))
        past = deque([(sim.t, sim.state.x)])   # the samples of the last 2 s

        def coast() -> float:
            if sd is not None:
                return 0.5 * sd.v * t_stop
            while len(past) > 1 and past[0][0] < sim.t - 2.0 - 1e-9:
                past.popleft()
            tb, xb2 = past[0]
            return 0.5 * max(sim.state.x - xb2, 0.0) / max(sim.t - tb, check) * t_stop \
                if sim.t - t0 >= 2.0 else 0.0

        while (sim.state.x < stop_x - coast() and sim.t - t0 < 600
               and not tipped_over(sim.state.theta)):
            sim.step(check)
            past.append((sim.t, sim.state.x))
        tb = sim.t - t0
        sim.step(stop_time(sim.config, F, T, tb) + g.settle, MotorCommand(brake=True, T_Md=T))
        _settle(sim)
        record("crawl", F, T, tb, t0, xb, math.nan, math.nan)

    for o in course.obstacles:
        if sim.state.x + front < o.x - 0.02:
            drive_until(o.x - front - 0.02)
        if tipped_over(sim.state.theta):
            return "tipped"
        hop(14.31, 0.132)
        if tipped_over(sim.state.theta):
            return "tipped"
    if sim.state.x < goal - (0.5 * sd.v * t_stop if sd is not None else 0.0) - tol:
        drive_until(goal)
    return "tipped" if tipped_over(sim.state.theta) else ""
