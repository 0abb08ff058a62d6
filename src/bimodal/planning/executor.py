"""Run a plan in closed loop on the :class:`~bimodal.simulation.simulator.Simulator`, and the naive
policies it is compared with.

Closed loop: before each segment the remaining distance is measured on the simulated
robot (at rest) and the policy picks the next segment for it, so every segment's error
is corrected by the next. The run ends when the robot is within the tolerance, has
overshot, has tipped over, or after ``max_segments``.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from bimodal.planning.surrogate import planning_config, stop_time, tipped_over
from bimodal.simulation.simulator import MotorCommand, Simulator

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.figure import Figure

    from bimodal.model.params import Config
    from bimodal.planning.forecast import ArrivalForecast
    from bimodal.planning.planner import Action, Policy
    from bimodal.planning.surrogate import Surrogate
    from bimodal.simulation.result import SimulationResult


@dataclass(frozen=True)
class SegmentRecord:
    """One executed segment: the command, what the surrogate predicted, what happened."""

    index: int
    kind: str
    F_Md: float
    T_Md: float
    t_brake: float
    t_start: float
    duration: float
    predicted_m: float
    predicted_sd_m: float
    advanced_m: float
    remaining_m: float
    energy_J: float


@dataclass
class PlanResult:
    """A closed-loop run toward a target: segments, totals and the trajectory.

    ``status`` is ``reached`` (within the tolerance), ``short`` (stopped before it),
    ``overshot``, ``tipped`` (|theta| > TIP_ANGLE) or ``max-segments``.
    """

    policy: str
    minimize: str
    distance_m: float
    tolerance_m: float
    reached_m: float
    time_s: float
    energy_J: float
    status: str
    segments: list[SegmentRecord]
    result: SimulationResult = field(repr=False)
    surrogate_source: str = ""
    forecast: ArrivalForecast | None = None
    """The predicted arrival distribution of the plan the trip started with
    (planning/forecast.py); None for the naive policies."""
    stalls: list[dict[str, Any]] = field(default_factory=list, repr=False)
    """Each stall of the executed crawls (planning/stall.py): the segment that made it,
    where (x_m from the start, room_m to the target), the hops probed from the state
    reached, the one chosen (None: none qualified) and whether it was run (``taken``:
    not when the trip was out of segments)."""
    reprobes: list[dict[str, Any]] = field(default_factory=list, repr=False)
    """A course trip's obstacle hops probed again from the state reached
    (planning/course_hops.py): the segment before which, where (x_m, face_m from the
    start), the probes and the hop chosen (None: none cleared the face in a probe)."""

    @property
    def error_m(self) -> float:
        """reached - target (m)."""
        return self.reached_m - self.distance_m

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (no time series)."""
        return {"policy": self.policy, "minimize": self.minimize,
                "distance_m": self.distance_m, "tolerance_m": self.tolerance_m,
                "reached_m": self.reached_m, "error_m": self.error_m,
                "time_s": self.time_s, "energy_J": self.energy_J, "status": self.status,
                "n_segments": len(self.segments),
                "segments": [asdict(s) for s in self.segments],
                "surrogate": self.surrogate_source,
                "forecast": None if self.forecast is None else self.forecast.to_dict()}

    def to_pandas(self) -> pd.DataFrame:
        """The segments as a table, one row each."""
        import pandas as pd

        return pd.DataFrame([asdict(s) for s in self.segments])

    def plot(self) -> Figure:
        """Trajectory (distance, attitude), motor speed and the commands over time
        (:func:`bimodal.views.plotting_plan.plot_plan`)."""
        from bimodal.views.plotting_plan import plot_plan

        return plot_plan(self)


REST_SPEED = 2.0e-4
"""The robot is at rest below this CoM speed (m/s)."""
MAX_WAIT = 20.0
"""Longest extra wait for the robot to come to rest after a segment (s)."""


def _settle(sim: Simulator) -> None:
    # wait (in 0.5 s steps) until the body is at rest, as the map's cells start at rest
    waited = 0.0
    while waited < MAX_WAIT and math.hypot(*sim.state.velocity[:2]) > REST_SPEED:
        sim.step(0.5)
        waited += 0.5


def _segment(sim: Simulator, F: float, T: float, t_brake: float, settle: float) -> None:
    cfg = sim.config
    sim.step(t_brake, MotorCommand(F_Md=F, T_Md=T))
    sim.step(stop_time(cfg, F, T, t_brake) + settle, MotorCommand(brake=True, T_Md=T))
    _settle(sim)


def _energy(sim_result: SimulationResult) -> float:
    v = sim_result["energy_drawn"].values
    return float(v[-1] - v[0]) if len(v) else 0.0


def _finish(name: str, minimize: str, distance: float, tol: float, sim: Simulator,
            x0: float, segments: list[SegmentRecord], status: str, source: str
            ) -> PlanResult:
    res = sim.result()
    reached = float(sim.state.x - x0)
    if status == "":
        status = ("reached" if abs(reached - distance) <= tol else
                  "overshot" if reached > distance else "short")
    return PlanResult(name, minimize, distance, tol, reached, sim.t, _energy(res), status,
                      segments, res, source)


def run_closed_loop(policy: Policy, distance: float, *, seed: int | None = 0,
                    max_segments: int = 40, learn: bool = True,
                    with_forecast: bool = True, config: Config | None = None,
                    stall_hops: bool = True, hop_choice: str | None = None,
                    band: float | None = None) -> PlanResult:
    """Execute ``policy`` from rest toward ``distance`` m, re-planning after every segment.

    With ``learn`` the policy is solved again after each segment with the surrogate
    corrected by the segments run so far (:class:`~.planner.Policy` ``corrections``).
    With ``with_forecast`` the result carries the predicted arrival distribution of the
    plan it starts with (:func:`~.forecast.forecast`). ``config``: the robot and ground
    the trip runs on (default the surrogate's; a terrain class's map is built on other
    realizations of the ground than the trip's, surrogate.class_map_inputs).
    With ``stall_hops`` (the default; on 2 mm RMS rough ground the trip arrives within 5 %
    on 17 of 20 terrain seeds and 7 of 8 held out with the default choice, ``"band"``,
    11 and 4 with ``"two-sd"``, and without it on none of the 3 tried, its crawls stalled; on flat
    ground no stall fires and the trips are the same either way, docs/planning.md),
    when the executed crawls stall (:class:`~.stall.StallWatch`) the hops of
    :data:`~.stall.STALL_HOPS` are probed from the state reached and the best that fits is
    taken (:mod:`.stall`); then the crawl goes on, re-planned from where the
    hop left the robot. ``hop_choice`` (:data:`~.hop_choice.HOP_CHOICES`, None: the
    default :data:`~.hop_choice.DEFAULT_HOP_CHOICE`, ``"band"``) is how that hop is chosen, ``band``
    the trip's success band it is weighed against with ``"band"`` (m; None: 5 % of
    ``distance``, at least the tolerance, :func:`~.hop_choice.resolve_band`).
    """
    from bimodal.model.params import ConfigError
    from bimodal.planning.course import COURSE_KINDS
    from bimodal.planning.forecast import forecast
    from bimodal.planning.hop_choice import DEFAULT_HOP_CHOICE, check_hop_choice, resolve_band
    from bimodal.planning.planner import Policy
    from bimodal.planning.stall import StallHopper, forget_stalled

    choice = check_hop_choice(DEFAULT_HOP_CHOICE if hop_choice is None else hop_choice)
    band_m = resolve_band(band, distance, policy.tolerance)
    s = policy.surrogate
    ground = config if config is not None else s.config
    if ground.terrain.kind in COURSE_KINDS:
        raise ConfigError(f"terrain.kind = {ground.terrain.kind!r} is not planned here: the"
                          " closed loop does not look at the ground ahead, where a step or a"
                          " profile may block the way; use bimodal.planning.plan_course")
    fc = forecast(policy, distance, max_segments=max_segments) if with_forecast else None

    sim = Simulator(planning_config(ground))
    sim.reset(seed=seed)
    x0 = sim.state.x
    segs: list[SegmentRecord] = []
    ratios: dict[tuple[int, int], list[float]] = {}
    hopper = StallHopper(policy.minimize, choice=choice, band=band_m)
    status = ""
    e_prev = 0.0

    def solve(ratios: dict[tuple[int, int], list[float]], last: Action) -> Policy:
        corr = {}
        for key, v in ratios.items():
            m = float(np.mean(v))
            sd = float(np.std(v, ddof=1)) if len(v) > 1 else abs(m - 1.0)
            # the extra spread is the ratio's, at this family's typical displacement
            corr[key] = (m, sd * last.d_mean if key == last.key else
                         policy.corrections.get(key, (m, 0.0))[1])
        return Policy(s, policy.distance, policy.minimize, policy.tolerance, corr,
                      tail=policy.tail)

    while True:
        k = len(segs)
        if k >= max_segments:
            status = ("max-segments" if abs(distance - (sim.state.x - x0)) > policy.tolerance
                      else "")
            break
        r = distance - (sim.state.x - x0)
        a, _ = policy.best(r)
        if a is None:
            break
        pred, pred_sd = policy.predicted(a)
        t0 = sim.t
        x_before = sim.state.x
        _segment(sim, a.F_Md, a.T_Md, a.t_brake, s.grid.settle)
        e_now = _energy(sim.result())
        adv = sim.state.x - x_before
        segs.append(SegmentRecord(k, a.kind, a.F_Md, a.T_Md, a.t_brake, t0, sim.t - t0, pred,
                                  pred_sd, float(adv), float(distance - (sim.state.x - x0)),
                                  float(e_now - e_prev)))
        e_prev = e_now
        if tipped_over(sim.state.theta):
            status = "tipped"
            break
        if learn and a.d_mean > 1e-4:
            ratios.setdefault(a.key, []).append(adv / a.d_mean)
            policy = solve(ratios, a)
        # every segment of the map counts (on rough ground the mode classifier calls most
        # long drives hopping), against the map's own prediction (the corrections learn
        # the stall itself)
        if not (stall_hops and hopper.observe(a.d_mean, adv)):
            continue
        room = distance - (sim.state.x - x0)
        h = hopper.choose(sim, s.grid.settle, room, k, sim.state.x - x0)
        if h is None or len(segs) >= max_segments:
            continue
        t0, x_before = sim.t, sim.state.x
        hopper.hop(sim, h, s.grid.settle)
        e_now = _energy(sim.result())
        segs.append(SegmentRecord(len(segs), "hop", h.F_Md, h.T_Md, h.t_brake, t0, sim.t - t0,
                                  h.advance_m, h.advance_sd_m, float(sim.state.x - x_before),
                                  float(distance - (sim.state.x - x0)),
                                  float(e_now - e_prev)))
        e_prev = e_now
        if tipped_over(sim.state.theta):
            status = "tipped"
            break
        if learn:
            ratios = forget_stalled(ratios)
            policy = solve(ratios, a)
    res = _finish("planned", policy.minimize, distance, policy.tolerance, sim, x0, segs,
                  status, s.source)
    res.forecast = fc
    res.stalls = hopper.stalls
    return res


def _record(k: int, a: Action, t0: float, dur: float, adv: float, remaining: float,
            energy: float) -> SegmentRecord:
    return SegmentRecord(k, a.kind, a.F_Md, a.T_Md, a.t_brake, t0, dur, a.d_mean, a.d_sd,
                         float(adv), float(remaining), float(energy))


def naive_crawl(surrogate: Surrogate, distance: float, tolerance: float, *, seed: int | None = 0,
                torque: float | None = None, check: float = 0.1,
                max_time: float = 2000.0, config: Config | None = None) -> PlanResult:
    """Always crawl at the largest force of the map (ramp torque ``torque``, default the
    map's gentlest): drive until the target is reached, then brake and settle."""
    from bimodal.planning.planner import Action

    g = surrogate.grid
    F, T = g.forces[-1], (g.torques[0] if torque is None else float(torque))
    sim = Simulator(planning_config(config if config is not None else surrogate.config))
    sim.reset(seed=seed)
    x0 = sim.state.x
    sim.step(check, MotorCommand(F_Md=F, T_Md=T))
    while sim.state.x - x0 < distance and sim.t < max_time:
        if tipped_over(sim.state.theta):
            break
        sim.step(check)
    tb = sim.t
    sim.step(stop_time(sim.config, F, T, tb) + g.settle, MotorCommand(brake=True, T_Md=T))
    _settle(sim)
    a = Action(-1, (0, 0), 0, F, T, tb, sim.t, math.nan, math.nan, math.nan, 0.0, "crawl")
    seg = _record(0, a, 0.0, sim.t, sim.state.x - x0, distance - (sim.state.x - x0),
                  _energy(sim.result()))
    status = "tipped" if tipped_over(sim.state.theta) else ""
    return _finish("naive-crawl", "-", distance, tolerance, sim, x0, [seg], status,
                   surrogate.source)


def naive_hop(surrogate: Surrogate, distance: float, tolerance: float, *, seed: int | None = 0,
              max_segments: int = 40, config: Config | None = None) -> PlanResult:
    """Always hop at the largest torque of the map (at its largest force): full ramp,
    brake, settle, again, until the target is passed or the robot tips over."""
    from bimodal.planning.planner import Action

    g = surrogate.grid
    F, T = g.forces[-1], g.torques[-1]
    cfg = planning_config(config if config is not None else surrogate.config)
    tb = cfg.motor.J_M * math.sqrt(F / (cfg.motor.m_e * cfg.motor.r_e)) / T  # the full ramp
    sim = Simulator(cfg)
    sim.reset(seed=seed)
    x0 = sim.state.x
    segs = []
    status = ""
    e_prev = 0.0
    for k in range(max_segments):
        if sim.state.x - x0 >= distance - tolerance:
            break
        t0, xb = sim.t, sim.state.x
        _segment(sim, F, T, tb, g.settle)
        e_now = _energy(sim.result())
        jt = len(g.torques) - 1
        a = Action(-1, (jt, 0), jt, F, T, tb, sim.t - t0, math.nan, math.nan, math.nan,
                   math.nan, "hop")
        segs.append(_record(k, a, t0, sim.t - t0, sim.state.x - xb,
                            distance - (sim.state.x - x0), e_now - e_prev))
        e_prev = e_now
        if tipped_over(sim.state.theta):
            status = "tipped"
            break
    return _finish("naive-hop", "-", distance, tolerance, sim, x0, segs, status,
                   surrogate.source)


def summary_row(p: PlanResult) -> dict[str, Any]:
    """One line of the comparison table."""
    return {"policy": p.policy, "minimize": p.minimize, "reached_m": p.reached_m,
            "error_m": p.error_m, "time_s": p.time_s, "energy_J": p.energy_J,
            "segments": len(p.segments), "status": p.status,
            "hops": int(np.sum([s.kind == "hop" for s in p.segments]))}
