"""Ensembles: the same command from several initial eccentric phases and parameter draws.

The model is multistable and phase-sensitive (docs/model.md, "Convergence"), so a result is
a distribution: run N initial eccentric phases evenly spaced over a turn (``theta_M0 =
2 pi k / N``), optionally times M Monte Carlo draws of parameter tolerances (each ``key`` drawn
from a normal distribution around the configured value with standard deviation ``sd``, from a
seeded generator), and report the mean, standard deviation, minimum and maximum of every
metric, the fraction of members in each mode, and hop statistics over the members that hopped.

>>> import bimodal
>>> ens = bimodal.simulate_ensemble(bimodal.hopping_preset(0.132), phases=8)  # doctest: +SKIP
>>> ens.summary()["ensemble"]["hop"]["angle_deg"]                            # doctest: +SKIP

The same arguments give bit-identical results: members run in a fixed order, each member's
configuration depends only on its index, and draws come from ``numpy.random.default_rng(seed)``.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from collections import Counter
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from bimodal.analysis.metrics import Metrics
from bimodal.model.params import Config, ConfigError, require_config

if TYPE_CHECKING:
    from matplotlib.figure import Figure


SCALAR_METRICS = ("velocity_x", "max_tip_height", "velocity_ground")
"""Metrics with one value per run."""
ROD_METRICS = ("contact_fraction", "stick_slip_hz", "stick_rate_hz")
"""Metrics with one value per rod (their statistics are lists, one entry per rod)."""
HOP_METRICS = ("contact_time", "time", "velocity", "vx", "vy", "angle_deg", "contact_angle_deg",
               "apex_height")
"""Hop metrics summarised over the members that hopped."""


@dataclass(frozen=True)
class Member:
    """One member of an ensemble: its initial phase and the parameter values drawn for it."""

    index: int
    phase: float
    """Initial eccentric phase theta_M0 (rad)."""
    draws: dict[str, float]
    """Perturbed parameters, dotted key -> value (empty without ``perturb``)."""


def phases_over_a_turn(n: int) -> list[float]:
    """``n`` initial phases evenly spaced over a turn, from 0 (rad)."""
    return [2.0 * math.pi * k / n for k in range(n)]


def _float_field(config: Config, key: str) -> float:
    section, _, name = key.partition(".")
    sub = getattr(config, section, None)
    if sub is None or not dataclasses.is_dataclass(sub) or not name:
        raise ConfigError(f"--perturb {key!r}: unknown key (expected section.key, e.g."
                          " body.com_x)")
    fields = {f.name: f for f in dataclasses.fields(sub)}
    if name not in fields:
        raise ConfigError(f"--perturb {key!r}: unknown key; {section} has"
                          f" {', '.join(sorted(fields))}")
    if fields[name].metadata.get("kind") != "float":
        raise ConfigError(f"--perturb {key!r}: only numeric parameters can be perturbed")
    if key == "motor.theta_M0":
        raise ConfigError("--perturb 'motor.theta_M0': the initial phase is set by --phases")
    return float(getattr(sub, name))


def plan_members(config: Config, phases: int = 8, perturb: Mapping[str, float] | None = None,
                 members: int = 1, seed: int | None = None) -> list[Member]:
    """The members of an ensemble, in their fixed order (draw-major, then phase).

    Raises :class:`~bimodal.model.params.ConfigError` naming the argument for bad input, before
    anything runs; every drawn configuration is validated here too.
    """
    if isinstance(phases, bool) or not isinstance(phases, int) or not 1 <= phases <= 4096:
        raise ConfigError(f"phases = {phases!r} is out of range: must be an integer from 1 to"
                          " 4096")
    perturb = dict(perturb or {})
    if isinstance(members, bool) or not isinstance(members, int) or not 1 <= members <= 100000:
        raise ConfigError(f"members = {members!r} is out of range: must be an integer from 1 to"
                          " 100000")
    from .resources import check_grid_memory

    # 4096 phases x 100000 draws is 409.6 M members: refused before the plan is built
    check_grid_memory(phases * members, what="ensemble", unit="members (phases x members)",
                      fix="fewer --phases or --members")
    if members > 1 and not perturb:
        raise ConfigError(f"members = {members} needs at least one --perturb KEY=SD to draw"
                          " from")
    if perturb and seed is None:
        raise ConfigError("--perturb needs an explicit --seed (randomness takes a seed)")
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int) or seed < 0):
        raise ConfigError(f"seed = {seed!r} is out of range: must be an integer >= 0")
    base = {k: _float_field(config, k) for k in perturb}
    for key, sd in perturb.items():
        if isinstance(sd, bool) or not isinstance(sd, numbers.Real) or not math.isfinite(sd) \
                or sd < 0:
            raise ConfigError(f"--perturb {key}={sd!r}: the standard deviation must be a finite"
                              " number >= 0")
    rng = np.random.default_rng(seed) if perturb else None
    plan = []
    angles = phases_over_a_turn(phases)
    for _draw in range(members):
        values: dict[str, float] = {}
        if rng is not None:
            for key in sorted(perturb):
                values[key] = float(base[key] + perturb[key] * rng.standard_normal())
        for phase in angles:
            plan.append(Member(len(plan), phase, dict(values)))
    for m in plan[::phases]:
        member_config(config, m)      # validate every draw before any run
    return plan


def member_config(config: Config, member: Member) -> Config:
    """The configuration of one member."""
    return config.replace(**{"motor.theta_M0": member.phase, **member.draws})


def _stats(values: list[float]) -> dict[str, float]:
    a = np.asarray(values, dtype=float)
    a = a[np.isfinite(a)]
    if a.size == 0:
        return {"mean": math.nan, "sd": math.nan, "min": math.nan, "max": math.nan, "n": 0}
    return {"mean": float(a.mean()), "sd": float(a.std(ddof=1)) if a.size > 1 else 0.0,
            "min": float(a.min()), "max": float(a.max()), "n": int(a.size)}


def _rod_stats(rows: list[list[float]]) -> dict[str, list[float]]:
    n_rods = max((len(r) for r in rows), default=0)
    per = [_stats([r[i] for r in rows if len(r) > i]) for i in range(n_rods)]
    return {k: [p[k] for p in per] for k in ("mean", "sd", "min", "max")}


@dataclass(frozen=True)
class EnsembleResult:
    """The members of an ensemble and their metrics (:class:`~bimodal.analysis.metrics.Metrics`)."""

    config: Config
    members: tuple[Member, ...]
    metrics: tuple[Metrics, ...]
    seed: int | None = None
    perturb: dict[str, float] = dataclasses.field(default_factory=dict)

    @property
    def n(self) -> int:
        return len(self.members)

    @property
    def metric_names(self) -> tuple[str, ...]:
        """The metrics of each member, by name: the run's, then its hop's as ``hop.KEY``."""
        return SCALAR_METRICS + ROD_METRICS + tuple(f"hop.{k}" for k in HOP_METRICS)

    def plot(self, *args: Any, **kwargs: Any) -> Figure:
        """Each metric against the members' initial phase, mean +- sd
        (:func:`bimodal.views.plotting_ensemble.plot_ensemble`; lazy matplotlib)."""
        from bimodal.views.plotting_ensemble import plot_ensemble

        return plot_ensemble(self, *args, **kwargs)

    def mode_fraction(self) -> dict[str, float]:
        """Fraction of members in each mode, most frequent first (ties by name)."""
        counts = Counter(m.mode for m in self.metrics)
        order = sorted(counts, key=lambda k: (-counts[k], k))
        return {k: counts[k] / self.n for k in order}

    @property
    def mode(self) -> str:
        """The most frequent mode (ties broken by name, so the choice is deterministic)."""
        return next(iter(self.mode_fraction()))

    def metric_stats(self) -> dict[str, dict[str, Any]]:
        """mean, sd (sample, ddof 1), min, max of each metric over the members."""
        out: dict[str, dict[str, Any]] = {}
        for name in SCALAR_METRICS:
            out[name] = _stats([getattr(m, name) for m in self.metrics])
        for name in ROD_METRICS:
            out[name] = _rod_stats([list(getattr(m, name)) for m in self.metrics])
        return out

    def hop_stats(self) -> dict[str, Any] | None:
        """Statistics of the hop metrics over the members that hopped (None if none did)."""
        hops = [m.hop for m in self.metrics if m.hop]
        if not hops:
            return None
        out: dict[str, Any] = {"n_hopped": len(hops)}
        for name in HOP_METRICS:
            out[name] = _stats([h[name] for h in hops if h.get(name) is not None])
        return out

    def summary(self) -> dict[str, Any]:
        """The ``simulate --phases N --json`` object: ensemble means under today's keys (``mode``
        the most frequent) and an ``ensemble`` object with the distributions."""
        ms = self.metric_stats()
        hs = self.hop_stats()
        first = self.metrics[0]
        hop_mean = None if hs is None else {k: hs[k]["mean"] for k in HOP_METRICS}
        return {
            "mode": self.mode,
            "velocity_x": ms["velocity_x"]["mean"],
            "velocity_ground": ms["velocity_ground"]["mean"],
            "max_tip_height": ms["max_tip_height"]["mean"],
            "contact_fraction": ms["contact_fraction"]["mean"],
            "stick_slip_hz": ms["stick_slip_hz"]["mean"],
            "stick_rate_hz": ms["stick_rate_hz"]["mean"],
            "hop": hop_mean,
            "window": [first.window.start, first.window.end],
            "ensemble": {
                "n": self.n,
                "phases": [m.phase for m in self.members],
                "draws": [m.draws for m in self.members] if self.perturb else [],
                "perturb": dict(self.perturb),
                "seed": self.seed,
                "mode_fraction": self.mode_fraction(),
                "metrics": ms,
                "hop": hs,
            },
        }

    def to_pandas(self):
        """One row per member: phase, draws and the scalar metrics (hop metrics prefixed)."""
        import pandas as pd

        rows = []
        for mem, m in zip(self.members, self.metrics, strict=True):
            row: dict[str, Any] = {"member": mem.index, "phase": mem.phase, **mem.draws,
                                   "mode": m.mode}
            for name in SCALAR_METRICS:
                row[name] = getattr(m, name)
            for name in ROD_METRICS:
                for i, v in enumerate(getattr(m, name)):
                    row[f"{name}_{i}"] = v
            for name in HOP_METRICS:
                row[f"hop_{name}"] = m.hop.get(name) if m.hop else math.nan
            rows.append(row)
        return pd.DataFrame(rows).set_index("member")


def simulate_ensemble(config: Config, phases: int = 8, perturb: Mapping[str, float] | None = None,
                      members: int = 1, seed: int | None = None) -> EnsembleResult:
    """Run ``phases`` initial phases (times ``members`` parameter draws) of ``config``.

    Parameters
    ----------
    config : Config
        The run; its ``motor.theta_M0`` is replaced by each member's phase.
    phases : int
        Initial eccentric phases, evenly spaced over a turn from 0.
    perturb : mapping of str to float, optional
        Standard deviation (in the key's unit) of each perturbed parameter, e.g.
        ``{"body.com_x": 1e-3}``.
    members : int
        Number of parameter draws (each run at every phase); needs ``perturb``.
    seed : int, optional
        Seed of the draws; required with ``perturb``.

    Returns
    -------
    EnsembleResult

    Raises
    ------
    SimulationDiverged
        If a member diverges; the message names the member (phase and draws).
    """
    require_config(config, "simulate_ensemble")
    from .engine import SimulationDiverged, simulate

    plan = plan_members(config, phases, perturb, members, seed)
    metrics = []
    for member in plan:
        try:
            result = simulate(member_config(config, member))
        except SimulationDiverged as exc:
            where = f"ensemble member {member.index} (theta_M0 = {member.phase:.6g} rad" + (
                "".join(f", {k} = {v:.6g}" for k, v in member.draws.items())) + ")"
            raise SimulationDiverged(f"{where}: {exc}", exc.result, exc.time) from None
        metrics.append(result.metrics())
    return EnsembleResult(config, tuple(plan), tuple(metrics), seed, dict(perturb or {}))
