"""The obstacle probes of the terrain planner (issue 24; :mod:`.terrain_plan`).

For every obstacle ahead (a step's face, or a step-like rise of a profile) the planner
measures by simulation, on the obstacle alone (a step of its rise rounded up to
:data:`PROBE_HEIGHT_STEP`, on flat ground), from :data:`PROBE_PHASES` initial eccentric
phases, whether crawling passes (:func:`probe_crawl`) and, where it does not, which hop
clears it (:func:`probe_hops`): :func:`analyse_obstacle`, cached beside the crawl map.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from bimodal.model.params import Config
from bimodal.planning.executor import _energy, _segment
from bimodal.planning.landing import LandingControl, controlled_hop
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
PROBE_HEIGHT_STEP = 1.0e-3
"""An obstacle's measured rise is probed as a step of that rise rounded away from zero to
a multiple of this (m): on a textured profile the rise (the medians either side) varies
with the texture (9.3-10.6 mm for a 10 mm step on 1 mm RMS ground), the higher step is the
conservative side for a hop's clearance, and one probe set serves the faces of a class."""
CLEAR_MARGIN = 5.0e-3
"""A rod tip this far past the face is on the other side (m)."""


def _front(config: Config) -> float:
    """x of the body's front face relative to the CoM at rest (m)."""
    return 0.5 * config.body.width - config.body.com_x


def _tips_x(sim: Simulator) -> np.ndarray:
    return np.asarray(sim.result(since=max(0.0, sim.t - 1.0)).data["tip_x"].values[-1], dtype=float)


def _cleared(sim: Simulator, face: float, width: float) -> bool:
    return bool(np.min(_tips_x(sim)) > face + 0.5 * width + CLEAR_MARGIN)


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

