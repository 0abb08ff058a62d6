"""The objectives and constraints of a design, from its two runs (docs/design.md).

- ``vibration_speed`` (m/s, maximised): the mean steady velocity along the ground of an
  ensemble of the vibration run over ``phases`` initial eccentric phases.
- ``hop_distance`` (m, maximised): progress along the ground from the hop run's lift-off to
  its landing (``Metrics.hop_distance``); the run ends 2 s after the landing.
- ``vibration_cot`` (J/m, minimised): the vibration ensemble's mean energy per metre.
- ``hop_cot`` (J/m, minimised): the energy the hop run draws (the whole run: ramp, strike,
  flight) over its hop distance; a hop that does not land has the worst value.
- ``controllability`` (m/s, maximised): the span (largest minus smallest) of the vibration
  ensemble's mean speed over the vibration command at :data:`CONTROL_LEVELS` of its
  centrifugal force (the motor speed times the square root of each), counting the levels
  whose members all vibrate; 0 when fewer than two do. How far the speed can be set by the
  command while the robot keeps vibrating.
- ``robustness`` (1, maximised): of the runs over the ``phases`` initial phases (times the
  ``[robustness]`` parameter draws, when ``perturb`` is given), the fraction of the
  vibration runs in a vibration mode and the fraction of the hop runs that hop and land,
  averaged (the two commands weigh alike whatever their run counts).

Constraints (optuna's convention: feasible when <= 0):

- ``unbalance``: m_e r_e at most that of a steel half disc filling the 65 mm x 23 mm
  envelope (:data:`~bimodal.design.space.MAX_UNBALANCE`), as a fraction above it;
- ``vibration_mode``: the fraction of vibration members *not* in a vibration mode
  (crawling, micro-hopping, wheelie);
- ``hop_mode``: 0 when the hop run is ``rotational-hopping`` and landed, else 1;
- ``mode_margin`` (with ``[constraints] margin = m`` > 0): both modes over a band of the
  (F_Md, T_Md) map around the commands, not only at them: the fraction of the four band
  edges that fail their mode, the vibration ensemble at the vibration command's F_Md times
  1 - m and 1 + m (every member vibrating, as ``vibration_mode``) and the hop run at the hop
  command's T_Md times 1 - m and 1 + m (hops and lands, as ``hop_mode``).

A design over the unbalance bound is not simulated; a run that diverges, or whose rods
find no static equilibrium, fails its mode constraint (mode ``failed``). Both get the
:data:`WORST` objective values, so every trial is complete.
"""

from __future__ import annotations

import contextlib
import math
import time
from dataclasses import dataclass, field
from typing import Any

from bimodal.model.vocabulary import VIBRATION_MODES

from .space import MAX_UNBALANCE, DesignSpec

CONSTRAINTS = ("unbalance", "vibration_mode", "hop_mode")

WORST = {"vibration_speed": 0.0, "hop_distance": 0.0, "vibration_cot": 1.0e6,
         "hop_cot": 1.0e6, "robustness": 0.0, "controllability": 0.0}

CONTROL_LEVELS = (0.25, 0.5, 1.0)
"""Fractions of the vibration command's F_Md (through omega_Md) that controllability runs."""
"""Objective values of a design that was not simulated or whose run diverged."""


@dataclass
class Evaluation:
    """The objective values, constraint values and what the runs showed, of one design."""

    values: dict[str, float]
    constraints: dict[str, float]
    details: dict[str, Any] = field(default_factory=dict)

    @property
    def feasible(self) -> bool:
        return all(c <= 0.0 for c in self.constraints.values())


def _finite(x: Any, default: float) -> float:
    try:
        x = float(x)
    except (TypeError, ValueError):
        return default
    return x if math.isfinite(x) else default


def evaluate(spec: DesignSpec, params: dict[str, float]) -> Evaluation:
    """Run the design ``params`` (variable name -> value) and score it."""
    from bimodal.errors import ConvergenceError, SimulationError
    from bimodal.simulation.engine import SimulationDiverged, simulate
    from bimodal.simulation.ensemble import simulate_ensemble

    # a run that diverges, or whose rods cannot carry the body (no static equilibrium)
    failed = (SimulationDiverged, ConvergenceError, SimulationError)

    t0 = time.perf_counter()
    cfgs = spec.apply(params)
    vib, hop = cfgs["vibration"], cfgs["hop"]
    unb = vib.motor.m_e * vib.motor.r_e
    details: dict[str, Any] = {"unbalance": unb, "F_Md_vibration": vib.F_Md,
                               "F_Md_hop": hop.F_Md}
    cons = {"unbalance": unb / MAX_UNBALANCE - 1.0, "vibration_mode": 1.0, "hop_mode": 1.0}
    if spec.margin > 0:   # every constraint of the search, also for a design not simulated
        cons["mode_margin"] = 1.0
    values = {k: WORST[k] for k in spec.objectives}
    if cons["unbalance"] > 0:
        details["note"] = "over the envelope's unbalance: not simulated"
        details["wall_time"] = time.perf_counter() - t0
        return Evaluation(values, cons, details)
    # both runs always: the mode constraint needs them whatever the objectives
    try:
        ens = simulate_ensemble(vib, phases=spec.phases)
    except failed as exc:
        details["vibration_mode"] = "failed"
        details["note"] = f"vibration: {exc}"[:200]
    else:
        fr = ens.mode_fraction()
        vibrating = sum(f for m, f in fr.items() if m in VIBRATION_MODES)
        cons["vibration_mode"] = 1.0 - vibrating
        s = ens.metric_stats()
        details["vibration_mode"] = ens.mode
        details["vibration_modes"] = ";".join(f"{m}:{f:g}" for m, f in fr.items())
        details["vibration_speed_sd"] = _finite(s["velocity_ground"]["sd"], math.nan)
        if "vibration_speed" in values:
            values["vibration_speed"] = _finite(s["velocity_ground"]["mean"], 0.0)
        if "vibration_cot" in values:
            cot = [m.cost_of_transport for m in ens.metrics]
            values["vibration_cot"] = _finite(sum(cot) / len(cot), WORST["vibration_cot"])
    try:
        m = simulate(hop).metrics()
    except failed as exc:
        details["hop_mode"] = "failed"
        details["note"] = f"hop: {exc}"[:200]
    else:
        landed = bool(m.hop) and m.hop.get("landing_time") is not None
        details["hop_mode"] = m.mode
        details["hop_landed"] = landed
        if m.hop:
            details["hop_velocity"] = _finite(m.hop.get("velocity"), math.nan)
            details["hop_angle_deg"] = _finite(m.hop.get("angle_deg"), math.nan)
            details["hop_landing_time"] = _finite(m.hop.get("landing_time"), math.nan)
        cons["hop_mode"] = 0.0 if (m.mode == "rotational-hopping" and landed) else 1.0
        if "hop_distance" in values:
            values["hop_distance"] = _finite(m.hop_distance, 0.0)
        if "hop_cot" in values and landed and _finite(m.hop_distance, 0.0) > 0:
            values["hop_cot"] = _finite(m.energy_J / m.hop_distance, WORST["hop_cot"])
    if "controllability" in values and details.get("vibration_mode") != "failed":
        # the full command's level is the ensemble above (None: not every member vibrated)
        speeds = {1.0: _finite(s["velocity_ground"]["mean"], math.nan)
                  if cons["vibration_mode"] <= 0 else None}
        values["controllability"], details["control_speeds"] = controllability(
            spec, vib, speeds, failed)
    if spec.margin > 0:
        cons["mode_margin"], details["margin_modes"] = mode_margin(spec, vib, hop, failed) \
            if cons["vibration_mode"] <= 0 and cons["hop_mode"] <= 0 else (1.0, "-")
    if "robustness" in values:
        # without draws the vibration members are the ensemble's: not run twice
        known = None if spec.perturb else 1.0 - cons["vibration_mode"]
        values["robustness"], details["robust_vibration"], details["robust_hop"] = \
            robustness(spec, vib, hop, failed, known)
    details["wall_time"] = time.perf_counter() - t0
    return Evaluation(values, cons, details)


def controllability(spec: DesignSpec, vib, known: dict[float, float | None],
                    failed: tuple[type[BaseException], ...]) -> tuple[float, str]:
    """(span of the vibrating levels' mean speeds, the speeds as text); ``known``: levels
    already run (None: it did not vibrate)."""
    from bimodal.simulation.ensemble import simulate_ensemble

    speeds = dict(known)
    for level in CONTROL_LEVELS:
        if level in speeds:
            continue
        cfg = vib.replace(**{"command.omega_Md": vib.command.omega_Md * math.sqrt(level)})
        try:
            ens = simulate_ensemble(cfg, phases=spec.phases)
        except failed:
            speeds[level] = None
            continue
        vibrating = all(m.mode in VIBRATION_MODES for m in ens.metrics)
        speeds[level] = (_finite(ens.metric_stats()["velocity_ground"]["mean"], math.nan)
                         if vibrating else None)
    good = [v for v in speeds.values() if v is not None and math.isfinite(v)]
    text = ";".join(f"{k:g}:{'-' if v is None else f'{v:.6g}'}" for k, v in sorted(speeds.items()))
    return (max(good) - min(good) if len(good) >= 2 else 0.0), text


def band_configs(spec: DesignSpec, vib, hop) -> list[tuple[str, Any]]:
    """The four edges of the both-modes band: (label, config), vibration then hop."""
    m = spec.margin
    out = []
    for f in (1.0 - m, 1.0 + m):   # F_Md = m_e r_e omega^2: through the motor speed
        out.append((f"vibration F x {f:g}",
                    vib.replace(**{"command.omega_Md": vib.command.omega_Md * math.sqrt(f)})))
    for f in (1.0 - m, 1.0 + m):
        out.append((f"hop T x {f:g}", hop.replace(**{"command.T_Md": hop.command.T_Md * f})))
    return out


def mode_margin(spec: DesignSpec, vib, hop,
                failed: tuple[type[BaseException], ...]) -> tuple[float, str]:
    """(fraction of the band's four edges that fail their mode, each edge's mode as text)."""
    from bimodal.errors import ConfigError
    from bimodal.simulation.engine import simulate
    from bimodal.simulation.ensemble import simulate_ensemble

    bad, text = 0, []
    for label, cfg in band_configs(spec, vib, hop):
        try:
            if label.startswith("vibration"):
                ens = simulate_ensemble(cfg, phases=spec.phases)
                ok = all(m.mode in VIBRATION_MODES for m in ens.metrics)
                mode = ens.mode
            else:
                m = simulate(cfg).metrics()
                ok, mode = _hopped(m), m.mode
        except (*failed, ConfigError):   # an edge outside the motor's range does not hold
            ok, mode = False, "failed"
        bad += not ok
        text.append(f"{label}:{mode}")
    return bad / 4.0, ";".join(text)


def _hopped(m) -> bool:
    return m.mode == "rotational-hopping" and bool(m.hop) and \
        m.hop.get("landing_time") is not None


def robustness(spec: DesignSpec, vib, hop, failed: tuple[type[BaseException], ...],
               vibration_fraction: float | None = None) -> tuple[float, float, float]:
    """(robustness, vibration fraction, hop fraction) over phases x draws; a run that fails
    counts as not giving its mode. ``vibration_fraction``: already known (no draws)."""
    from bimodal.simulation.engine import simulate
    from bimodal.simulation.ensemble import member_config, plan_members

    draws = {"perturb": spec.perturb or None, "members": spec.draws if spec.perturb else 1,
             "seed": spec.draw_seed if spec.perturb else None}
    fractions = []
    for cfg, intended in ((vib, lambda m: m.mode in VIBRATION_MODES), (hop, _hopped)):
        if cfg is vib and vibration_fraction is not None:
            fractions.append(vibration_fraction)
            continue
        plan = plan_members(cfg, spec.phases, **draws)
        ok = 0
        for member in plan:
            with contextlib.suppress(*failed):   # a failed run does not give its mode
                ok += bool(intended(simulate(member_config(cfg, member)).metrics()))
        fractions.append(ok / len(plan))
    return 0.5 * (fractions[0] + fractions[1]), fractions[0], fractions[1]
