"""``bimodal identify geometry``: the robot's unpublished geometry, identified reproducibly.

The paper does not give where the rods are attached, where the CoM sits in the square or
where the motor axis is. This module searches those five numbers, and nothing the paper
states, against the paper's claims (:data:`~.paper.CLAIMS`) computed on ensemble means
over initial eccentric phases (:func:`bimodal.simulation.ensemble.simulate_ensemble`).

Search space (one vector ``x``, :data:`NAMES`):

- ``root_x``: the two rods sit on the bottom face at ``(+root_x, -height/2)`` and
  ``(-root_x, -height/2)`` (a pair symmetric about the square's centre; the CoM offset
  breaks the symmetry about the CoM);
- ``com_x``, ``com_y``: the CoM from the square's centre;
- ``axis_x``, ``axis_y``: the motor axis from the square's centre, inside the box that keeps
  the 65 mm eccentric weight (Sec. 2.2.2) 2 mm from every wall.

The optimiser is scipy's :func:`~scipy.optimize.differential_evolution` (bounded continuous
box, no derivatives, deterministic under a seed, and its ``workers=`` takes a map callable,
so each generation runs on the sweep executors). The scalar it minimises is
:func:`objective`: the number of failed claims plus the mean squashed distance outside the
bands (below 1, so one more failed claim always costs more than any distance). Every
evaluated candidate is written to a JSON-lines checkpoint; with the same seed DE proposes
the same candidates again, so a resumed run reads their scores back and ends bit-identically
where an uninterrupted one does. See docs/identification.md.
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import itertools
import json
import math
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from bimodal.errors import CheckpointError
from bimodal.model.params import Config, ConfigError

NAMES = ("root_x", "com_x", "com_y", "axis_x", "axis_y")
"""The searched numbers, in the order of the vector ``x`` (m)."""

KEYS = {"root_x": "elastic.roots", "com_x": "body.com_x", "com_y": "body.com_y",
        "axis_x": "motor.axis_x", "axis_y": "motor.axis_y"}
"""The config key each searched number sets."""

WEIGHT_DIAMETER = 0.065
"""Diameter of the eccentric weight (m), Sec. 2.2.2."""
WALL = 0.002
"""Least wall between the eccentric weight and the body's outer surface (m)."""

ROOT_X_MIN = 0.02
"""Smallest root distance from the centre searched (m): the two rods stay 40 mm apart."""
COM_BOX = 0.03
"""The CoM is searched within +-30 mm of the square's centre (a prior, not a constraint)."""

SCORED = ("velocity_positive", "decreasing_in_g_0.092", "decreasing_in_g_0.164",
          "decreasing_in_g_0.219", "linear_in_g", "increasing_in_force", "crawling_contact",
          "stick_slip_hz", "micro_hopping", "micro_hop_height", "hop_velocity_linear",
          "hop_angle", "contact_angle", "contact_time", "map_vibration_below_5mNm")
"""Claims the objective scores (keys of :data:`bimodal.analysis.paper.CLAIMS`)."""

NOT_SCORED = {
    "damping_eq25": "does not depend on the geometry (Eq. 25 from R_ey, M and k_y)",
    "map_velocity_proportional": "needs the full Fig. 17 map per candidate (441 cells x"
                                 " phases); run bimodal reproduce on the result",
    "map_hop_velocity_flat": "needs the full Fig. 17 map per candidate; run bimodal"
                             " reproduce on the result",
    **{k: "the map's regions (issue 26): need the full Fig. 17 map per candidate, and no"
          " proxy has been validated for them yet; run bimodal reproduce on the result"
       for k in ("map_regions_connected", "map_interior_agreement",
                 "map_hopping_above_vibration")},
    **{k: "the experiment's 25 conditions (issue 26): no proxy validated yet; run bimodal"
          " reproduce on the result"
       for k in ("exp_crawling_not_rising", "exp_crawling_at_0.37N",
                 "exp_micro_hopping_at_5.86_9.16N")},
}
"""Claims of the table left out of the objective, and why."""


# --- constraints --------------------------------------------------------------------------

def axis_limit(side: float) -> float:
    """Largest |motor axis| from the centre along a side of length ``side`` (m): the 65 mm
    eccentric weight keeps :data:`WALL` to the outer surface."""
    return 0.5 * side - 0.5 * WEIGHT_DIAMETER - WALL


def _on_surface(x: float, y: float, hw: float, hh: float, tol: float = 1e-9) -> bool:
    on_bottom_or_top = abs(abs(y) - hh) <= tol and abs(x) <= hw + tol
    on_side = abs(abs(x) - hw) <= tol and abs(y) <= hh + tol
    return on_bottom_or_top or on_side


def check_geometry(config: Config) -> None:
    """Raise :class:`~bimodal.model.params.ConfigError` unless the geometry is physically possible.

    The eccentric weight (65 mm diameter, Sec. 2.2.2) fits inside the square with at least
    2 mm of wall; every rod root lies on the square's surface; the CoM lies strictly inside.
    The message names the field, its value and the allowed range.
    """
    b, m = config.body, config.motor
    hw, hh = 0.5 * b.width, 0.5 * b.height
    for name, value, side in (("motor.axis_x", m.axis_x, b.width),
                              ("motor.axis_y", m.axis_y, b.height)):
        lim = axis_limit(side)
        if lim < 0:
            raise ConfigError(f"body side {side!r} m is too small for the {WEIGHT_DIAMETER} m"
                              f" eccentric weight with {WALL} m of wall")
        if abs(value) > lim + 1e-12:
            raise ConfigError(f"{name} = {value!r} puts the {WEIGHT_DIAMETER * 1e3:g} mm"
                              f" eccentric weight outside the body: must be between {-lim:.6g}"
                              f" and {lim:.6g} (m; half side - 32.5 mm - {WALL * 1e3:g} mm wall)")
    for name, value, half in (("body.com_x", b.com_x, hw), ("body.com_y", b.com_y, hh)):
        if not abs(value) < half:
            raise ConfigError(f"{name} = {value!r} puts the CoM outside the square: must be"
                              f" between {-half:.6g} and {half:.6g}, exclusive (m)")
    for i, (x, y) in enumerate(config.elastic.roots):
        if not _on_surface(x, y, hw, hh):
            raise ConfigError(f"elastic.roots[{i}] = [{x!r}, {y!r}] is off the body's surface:"
                              f" a root needs |y| = {hh:.6g} with |x| <= {hw:.6g}, or |x| ="
                              f" {hw:.6g} with |y| <= {hh:.6g} (m)")


def bounds(config: Config) -> list[tuple[float, float]]:
    """The search box for :data:`NAMES` (m), from the body's size."""
    hw = 0.5 * config.body.width
    ax, ay = axis_limit(config.body.width), axis_limit(config.body.height)
    return [(ROOT_X_MIN, hw), (-COM_BOX, COM_BOX), (-COM_BOX, COM_BOX), (-ax, ax), (-ay, ay)]


def apply_geometry(config: Config, x: Sequence[float]) -> Config:
    """``config`` with the geometry ``x`` (:data:`NAMES`), checked by :func:`check_geometry`."""
    root_x, com_x, com_y, axis_x, axis_y = (float(v) for v in x)
    y = -0.5 * config.body.height
    cfg = config.replace(**{"elastic.roots": ((root_x, y), (-root_x, y)), "body.com_x": com_x,
                            "body.com_y": com_y, "motor.axis_x": axis_x,
                            "motor.axis_y": axis_y})
    check_geometry(cfg)
    return cfg


def geometry_of(config: Config) -> tuple[float, ...]:
    """The vector ``x`` of a config whose roots are a symmetric pair on the bottom face.

    Raises :class:`ConfigError` when the roots are not of that form (the search cannot
    represent them) or the geometry is impossible.
    """
    check_geometry(config)
    roots = config.elastic.roots
    y = -0.5 * config.body.height
    ok = (len(roots) == 2 and all(abs(r[1] - y) <= 1e-12 for r in roots)
          and abs(roots[0][0] + roots[1][0]) <= 1e-12 and roots[0][0] > 0)
    if not ok:
        raise ConfigError(f"elastic.roots = {[list(r) for r in roots]!r}: identify geometry"
                          f" searches a symmetric pair on the bottom face, [[x, {y:g}],"
                          f" [-x, {y:g}]] with x > 0")
    b, m = config.body, config.motor
    return (float(roots[0][0]), b.com_x, b.com_y, m.axis_x, m.axis_y)


def check_in_bounds(x: Sequence[float], box: Sequence[tuple[float, float]]) -> None:
    """Raise :class:`ConfigError` if a starting geometry lies outside the search box."""
    for name, v, (lo, hi) in zip(NAMES, x, box, strict=True):
        if not lo <= v <= hi:
            raise ConfigError(f"{KEYS[name]} ({name}) = {v!r} is outside the search box: must"
                              f" be between {lo:.6g} and {hi:.6g} (m)")


# --- what a candidate runs ----------------------------------------------------------------

@dataclass(frozen=True)
class Settings:
    """What each candidate simulates (the cost knobs; defaults as ``bimodal reproduce``).

    Attributes
    ----------
    phases : int
        Initial eccentric phases per condition (ensemble size).
    vib_duration : float
        Simulated time of a vibration run (s): ramp 1.73 s, settling 2 s, then the window.
    hop_duration : float
        Simulated time of a hopping run (s).
    gravities, forces, torques : tuple of float
        The Fig. 8 / Fig. 3 gravities (G) and forces (N), the Fig. 15 torques (N m).
    map_torque : float
        T_Md (N m) of the map-boundary proxy: the Fig. 17 grid's row just below 5 mN m.
    map_forces : tuple of float
        F_Md (N) of the proxy's cells (every fifth column of the 0:10:0.5 grid).
    """

    phases: int = 8
    vib_duration: float = 20.0
    hop_duration: float = 1.5
    gravities: tuple[float, ...] = (7.5e-4, 1.0e-3, 1.25e-3, 1.5e-3)
    forces: tuple[float, ...] = (0.092, 0.164, 0.219)
    torques: tuple[float, ...] = (0.0526, 0.0789, 0.105, 0.132)
    map_torque: float = 0.0045
    map_forces: tuple[float, ...] = (2.5, 5.0, 7.5, 10.0)

    def validate(self, vib_base: Config) -> None:
        """Raise :class:`ConfigError` for settings no candidate could be scored with."""
        if isinstance(self.phases, bool) or not isinstance(self.phases, int) \
                or not 1 <= self.phases <= 4096:
            raise ConfigError(f"phases = {self.phases!r} is out of range: must be an integer"
                              " from 1 to 4096")
        need = vib_base.command.t_start + vib_base.ramp_time + vib_base.sim.settle_time + 0.5
        if not self.vib_duration >= need:
            raise ConfigError(f"vib_duration = {self.vib_duration!r} is out of range: must be"
                              f" >= {need:.3g} s (ramp, settling and a 0.5 s window)")
        if not 0.5 <= self.hop_duration <= 60:
            raise ConfigError(f"hop_duration = {self.hop_duration!r} is out of range: must be"
                              " between 0.5 and 60 s (the corner strikes at about 0.28 s)")
        if not self.map_forces or any(not (0 < f <= 100) for f in self.map_forces):
            raise ConfigError(f"map_forces = {list(self.map_forces)!r} is out of range: each"
                              " must be > 0 and <= 100 N")
        if 0.219 not in self.forces or 1.0e-3 not in self.gravities:
            raise ConfigError("settings must keep F_Md = 0.219 N and g = 1e-3 G (the claims)")

    def to_json(self) -> dict[str, Any]:
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}


@dataclass(frozen=True)
class CandidateTask:
    """One candidate for a worker (picklable): its number, geometry and what to run."""

    flat: int
    x: tuple[float, ...]
    vib_base: Config
    hop_base: Config
    settings: Settings


def _vib_config(base: Config, F: float, g: float, duration: float) -> Config:
    return base.with_force(F).replace(**{"environment.gravity": g, "sim.duration": duration})


def _ensemble(cfg: Config, phases: int) -> tuple[Any, str]:
    from bimodal.simulation.engine import SimulationDiverged
    from bimodal.simulation.ensemble import simulate_ensemble

    try:
        return simulate_ensemble(cfg, phases), ""
    except SimulationDiverged as exc:  # that condition scores as failed, the search goes on
        return None, str(exc)


def map_cell_modes(hop_base: Config, settings: Settings) -> list[str | None]:
    """Modes of the proxy cells (T_Md = ``settings.map_torque``, each map force, each phase),
    run exactly as ``bimodal sweep`` runs a cell (:func:`bimodal.sweep.cell.run_cell`)."""
    from bimodal.simulation.ensemble import phases_over_a_turn
    from bimodal.sweep.cell import CellTask, DurationPolicy, run_cell

    out = []
    for F in settings.map_forces:
        for phase in phases_over_a_turn(settings.phases):
            base = hop_base.replace(**{"motor.theta_M0": phase})
            rec = run_cell(CellTask(0, base, (("command.F_Md", F),
                                              ("command.T_Md", settings.map_torque)),
                                    DurationPolicy()))
            out.append(rec["mode"] if rec["status"] == "ok" else None)
    return out


def evaluate(task: CandidateTask) -> dict[str, Any]:
    """Run one candidate and score it: the record the checkpoint stores (JSON-ready).

    Never raises for a failing simulation: a condition with a diverged member gets NaN
    values (its claims fail) and its message in ``errors``. Any other error gives status
    ``error`` and the worst score.
    """
    t0 = time.perf_counter()
    rec: dict[str, Any] = {"flat": task.flat, "x": [float(v) for v in task.x]}
    try:
        s = task.settings
        vib_base = apply_geometry(task.vib_base, task.x)
        hop_base = apply_geometry(task.hop_base, task.x)
        errors = []
        vib = {}
        for F, g in itertools.product(s.forces, s.gravities):
            vib[(F, g)], err = _ensemble(_vib_config(vib_base, F, g, s.vib_duration), s.phases)
            if err:
                errors.append(err)
        hop = {}
        for T in s.torques:
            cfg = hop_base.replace(**{"command.T_Md": T, "sim.duration": s.hop_duration})
            hop[T], err = _ensemble(cfg, s.phases)
            if err:
                errors.append(err)
        modes = map_cell_modes(hop_base, s)
        claims = claims_from_ensembles(vib, hop, modes, s)
        rec.update({"status": "ok", "errors": errors, "claims": claims,
                    "score": objective(claims)})
    except Exception as exc:  # a failing candidate must not stop the search
        rec.update({"status": "error", "errors": [f"{type(exc).__name__}: {exc}"],
                    "claims": {}, "score": float(len(SCORED) + 1)})
    rec["wall_time"] = time.perf_counter() - t0
    return rec


# --- claims on ensemble means -------------------------------------------------------------

def _mean_sd(ens: Any, name: str, rod: int | None = None, scale: float = 1.0
             ) -> tuple[float, float]:
    if ens is None:
        return math.nan, math.nan
    st = ens.metric_stats()[name]
    m, sd = (st["mean"], st["sd"]) if rod is None else (st["mean"][rod], st["sd"][rod])
    return m * scale, sd * scale


def _hop_mean_sd(ens: Any, name: str) -> tuple[float, float, int]:
    hs = None if ens is None else ens.hop_stats()
    if not hs:
        return math.nan, math.nan, 0
    return hs[name]["mean"], hs[name]["sd"], hs["n_hopped"]


def _claim(key: str, value: float, sd: float | None, detail: str) -> dict[str, Any]:
    from bimodal.analysis.paper import CLAIMS

    c = CLAIMS[key]
    return {"value": float(value), "sd": None if sd is None else float(sd),
            "holds": c.holds(value), "distance": band_distance(key, value), "detail": detail}


def _fmt(pairs: Sequence[tuple[float, float]], digits: int = 2) -> str:
    return ", ".join(f"{m:.{digits}f}+-{s:.{digits}f}" for m, s in pairs)


def _worst_index(key: str, values: Sequence[float]) -> int:
    """Index of the value farthest from the band's middle (all must hold), as
    ``bimodal reproduce`` picks it; -1 if any is NaN."""
    from bimodal.analysis.paper import CLAIMS

    c = CLAIMS[key]
    if any(math.isnan(v) for v in values):
        return -1
    mid = 0.5 * (c.lo + c.hi)
    return max(range(len(values)), key=lambda i: abs(values[i] - mid))


def claims_from_ensembles(vib: dict[tuple[float, float], Any], hop: dict[float, Any],
                          map_modes: Sequence[str | None], settings: Settings
                          ) -> dict[str, dict[str, Any]]:
    """Every scored claim (:data:`SCORED`) from the ensembles of one candidate.

    Each claim is measured as ``bimodal reproduce`` measures it (src/bimodal/reproduce/
    steps.py), on the ensemble means instead of one run. ``sd`` is the ensemble standard
    deviation where the claim is one metric at one condition, else None.
    """
    from bimodal.analysis.claims import r_squared
    from bimodal.model.vocabulary import VIBRATION_MODES

    s = settings
    out: dict[str, dict[str, Any]] = {}
    v = {F: [_mean_sd(vib[(F, g)], "velocity_x", scale=1e3) for g in s.gravities]
         for F in s.forces}
    v219 = v[0.219]
    if any(math.isnan(m) for m, _ in v219):
        vmin, vsd = math.nan, None
    else:
        vmin, vsd = min(v219, key=lambda p: p[0])
    out["velocity_positive"] = _claim("velocity_positive", vmin, vsd, _fmt(v219) + " mm/s")
    for F in s.forces:
        key = f"decreasing_in_g_{F}"
        if key in SCORED:
            rise = max(b[0] - a[0] for a, b in itertools.pairwise(v[F]))
            out[key] = _claim(key, rise, None, _fmt(v[F]) + " mm/s")
    r2 = r_squared(s.gravities, [m for m, _ in v219])
    out["linear_in_g"] = _claim("linear_in_g", r2, None, f"R^2 = {r2:.3f} of the means")
    gi = s.gravities.index(1.0e-3)
    at1 = [v[F][gi] for F in s.forces]
    step = min(b[0] - a[0] for a, b in itertools.pairwise(at1))
    out["increasing_in_force"] = _claim("increasing_in_force", step, None, _fmt(at1) + " mm/s")
    crawl = vib.get((0.219, 1.25e-3))
    cf = [_mean_sd(crawl, "contact_fraction", rod) for rod in range(2)]
    r = min(range(2), key=lambda i: cf[i][0] if not math.isnan(cf[i][0]) else -1)
    mode = "none" if crawl is None else f"{crawl.mode_fraction()}"
    out["crawling_contact"] = _claim("crawling_contact", cf[r][0], cf[r][1],
                                     f"contact {_fmt(cf, 3)} (rods); modes {mode}")
    ss = _mean_sd(crawl, "stick_slip_hz", 0)
    out["stick_slip_hz"] = _claim("stick_slip_hz", ss[0], ss[1], f"{_fmt([ss])} Hz")
    micro = vib.get((0.219, 7.5e-4))
    frac = math.nan if micro is None else micro.mode_fraction().get("micro-hopping", 0.0)
    out["micro_hopping"] = _claim("micro_hopping", frac, None, "modes " + (
        "none" if micro is None else f"{micro.mode_fraction()}"))
    h = _mean_sd(micro, "max_tip_height", scale=1e3)
    out["micro_hop_height"] = _claim("micro_hop_height", h[0], h[1], f"{_fmt([h])} mm")
    hv = [_hop_mean_sd(hop[T], "velocity") for T in s.torques]
    r2h = r_squared(s.torques, [m for m, _, _ in hv])
    hopped = ", ".join(str(n) for _, _, n in hv)
    out["hop_velocity_linear"] = _claim("hop_velocity_linear", r2h, None,
                                        f"R^2 = {r2h:.4f}; {_fmt([(m, sd) for m, sd, _ in hv], 4)}"
                                        f" m/s; hopped {hopped} of {s.phases}")
    for key, name in (("hop_angle", "angle_deg"), ("contact_angle", "contact_angle_deg")):
        a = [_hop_mean_sd(hop[T], name) for T in s.torques]
        i = _worst_index(key, [m for m, _, _ in a])
        out[key] = _claim(key, a[i][0] if i >= 0 else math.nan, a[i][1] if i >= 0 else None,
                          _fmt([(m, sd) for m, sd, _ in a], 1) + " deg")
    tc = _hop_mean_sd(hop[max(s.torques)], "contact_time")
    out["contact_time"] = _claim("contact_time", tc[0], tc[1], f"{_fmt([tc[:2]], 3)} s")
    vib_cells = [m in VIBRATION_MODES for m in map_modes]
    frac = sum(vib_cells) / len(vib_cells)
    out["map_vibration_below_5mNm"] = _claim(
        "map_vibration_below_5mNm", frac, None,
        f"{sum(vib_cells)} of {len(vib_cells)} cells at T_Md = {s.map_torque * 1e3:g} mN m,"
        f" F_Md = {', '.join(f'{f:g}' for f in s.map_forces)} N")
    return out


# --- the objective ------------------------------------------------------------------------

def band_scale(key: str) -> float:
    """Distance at which a claim's squashed distance reaches 1/2 (the claim's unit).

    Two-sided band: its width. One-sided band in mm/s: 1 mm/s. One-sided band of a
    fraction or R^2 (unit ``-``): the room from the edge up to 1 (``1 - lo``), or 1 if the
    edge is 1 itself.
    """
    from bimodal.analysis.paper import CLAIMS

    c = CLAIMS[key]
    if math.isfinite(c.lo) and math.isfinite(c.hi):
        return c.hi - c.lo
    if c.unit == "-" and math.isfinite(c.lo):
        return 1.0 - c.lo if c.lo < 1.0 else 1.0
    return 1.0


def band_distance(key: str, value: float) -> float:
    """How far ``value`` lies outside the claim's band (0 inside or on an edge; NaN for NaN)."""
    from bimodal.analysis.paper import CLAIMS

    c = CLAIMS[key]
    if value is None or math.isnan(value):
        return math.nan
    if value < c.lo:
        return c.lo - value
    if value > c.hi:
        return value - c.hi
    return 0.0


def objective(claims: dict[str, dict[str, Any]]) -> float:
    """What DE minimises: failed claims + mean over :data:`SCORED` of d / (d + s).

    ``d`` is :func:`band_distance`, ``s`` :func:`band_scale`; a claim that could not be
    measured (NaN) counts as failed with the term 1. The mean is below 1, so a candidate
    with fewer failed claims always scores lower; among equals the distance decides.
    """
    failed = 0
    terms = []
    for key in SCORED:
        c = claims.get(key)
        if c is None or not c["holds"]:
            failed += 1
        d = math.nan if c is None else c["distance"]
        terms.append(1.0 if d is None or math.isnan(d) else d / (d + band_scale(key)))
    return float(failed + sum(terms) / len(terms))


def n_failed(record: dict[str, Any]) -> int:
    """Failed scored claims of a record."""
    return sum(1 for k in SCORED if not record["claims"].get(k, {}).get("holds", False))


# --- checkpoint ---------------------------------------------------------------------------

FORMAT = "bimodal-identify-geometry-checkpoint"
FORMAT_VERSION = 1


def make_header(vib_base: Config, hop_base: Config, settings: Settings, seed: int,
                popsize: int, box: Sequence[tuple[float, float]], x0: Sequence[float] | None,
                version: str) -> dict[str, Any]:
    """Header of a checkpoint; its fingerprint is what must match for ``--resume``.

    The budget is not part of it: DE proposes the same candidates whatever the budget,
    so a run can be resumed with a larger one.
    """
    from bimodal.model.config_io import to_toml

    h: dict[str, Any] = {"format": FORMAT, "format_version": FORMAT_VERSION,
                         "bimodal_version": version, "vibration_config": to_toml(vib_base),
                         "hopping_config": to_toml(hop_base), "settings": settings.to_json(),
                         "seed": seed, "popsize": popsize, "bounds": [list(b) for b in box],
                         "x0": None if x0 is None else list(x0), "names": list(NAMES)}
    # what the candidates' scores depend on: the physics the core sees and the run settings,
    # not the TOML text (a new config section at its neutral default must not void a resume)
    key = {k: v for k, v in h.items()
           if k not in ("format", "vibration_config", "hopping_config", "bimodal_version")}
    from bimodal.core import source_digest

    key["core"] = source_digest()  # the kernels themselves: changed code, new scores
    # the searched keys and the initial phase are set by each candidate and member, so the
    # base's own values of them change no score (a preset adopting a result keeps resumes)
    key["vibration_physics"] = physics_fingerprint(searched_out(vib_base, box))
    key["hopping_physics"] = physics_fingerprint(searched_out(hop_base, box))
    h["fingerprint"] = hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()
    return h


def searched_out(config: Config, box: Sequence[tuple[float, float]]) -> Config:
    """``config`` with what a candidate sets replaced by neutral values: the geometry by the
    middle of the search box, the initial phase by 0."""
    mid = [0.5 * (lo + hi) for lo, hi in box]
    return apply_geometry(config, mid).replace(**{"motor.theta_M0": 0.0})


def physics_fingerprint(config: Config) -> str:
    """SHA-256 of what a run of ``config`` depends on: the core's packed arrays (SI units,
    algorithm codes, the ground profile) and the run settings that are not packed."""
    import numpy as np

    from bimodal.simulation.engine import pack

    inp = pack(config)
    d = hashlib.sha256()
    for a in (inp.p, inp.rods, inp.corners, inp.prof):
        d.update(np.ascontiguousarray(a, dtype=np.float64).tobytes())
    extra = {"sim": config.to_dict()["sim"], "command": config.to_dict()["command"],
             "theta_M0": config.motor.theta_M0}
    d.update(json.dumps(extra, sort_keys=True, default=str).encode())
    return d.hexdigest()


class Checkpoint:
    """Append-only JSON lines: the header, then one record per evaluated candidate.

    Each line is written whole, flushed and fsynced before the candidate counts as done; a
    torn last line (killed mid-write) is dropped on resume; an exclusive ``flock`` keeps a
    second run from appending to the same file.
    """

    def __init__(self, path: str | Path, header: dict[str, Any], *, resume: bool = False,
                 overwrite: bool = False):
        p = Path(path)
        if p.exists() and not (resume or overwrite):
            raise CheckpointError(f"a checkpoint exists: {p}; pass --resume to go on from it, or"
                              " --overwrite to start again")
        self.path = p
        self.records: list[dict[str, Any]] = []
        self._fh = open(p, "a+b")  # noqa: SIM115 - kept open for appends; closed by close()
        try:
            try:
                fcntl.flock(self._fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                raise ConfigError(f"checkpoint {p} is in use by another running"
                                  " identification") from None
            self._fh.seek(0)
            data = self._fh.read()
            if overwrite or not data.strip():
                self._fh.truncate(0)
                self._write(header)
            else:
                lines = data.split(b"\n")
                good = len(data) - len(lines[-1])
                try:
                    old = json.loads(lines[0])
                    recs = [json.loads(line) for line in lines[1:-1]]
                except (json.JSONDecodeError, IndexError):
                    raise ConfigError(f"checkpoint {p} is corrupt: delete it, or pass"
                                      " --overwrite") from None
                if old.get("format") != FORMAT:
                    raise ConfigError(f"{p} is not an identify-geometry checkpoint")
                if old.get("fingerprint") != header["fingerprint"]:
                    diff = [k for k in header if k != "fingerprint" and old.get(k) != header[k]]
                    raise ConfigError(f"checkpoint {p} belongs to a different identification"
                                      f" (differs in {', '.join(diff) or 'fingerprint'});"
                                      " refusing to resume: pass --overwrite to start again")
                self.records = recs
                if good != len(data):
                    self._fh.truncate(good)
                    os.fsync(self._fh.fileno())
            self._fh.seek(0, os.SEEK_END)
        except BaseException:
            self._fh.close()
            raise

    def _write(self, obj: dict[str, Any]) -> None:
        from bimodal.sweep.checkpoint import write_durable_line

        write_durable_line(self._fh, obj)

    def append(self, record: dict[str, Any]) -> None:
        """Write one evaluated candidate durably."""
        self._write(record)
        self.records.append(record)

    def close(self) -> None:
        from bimodal.sweep.checkpoint import release_and_close

        self._fh = release_and_close(self._fh)


def checkpoint_path(out: str | Path) -> Path:
    """The checkpoint beside the output TOML: ``OUT.toml.checkpoint.jsonl``."""
    p = Path(out)
    return p.with_name(p.name + ".checkpoint.jsonl")


# --- the driver ---------------------------------------------------------------------------

def population_size(popsize: int) -> int:
    """Members of one DE generation (scipy: ``max(5, popsize * len(NAMES))``)."""
    return max(5, popsize * len(NAMES))


class Interrupted(Exception):
    """The identification stopped early (Ctrl-C, SIGTERM); the checkpoint keeps every
    evaluated candidate."""

    def __init__(self, done: int, path: Path):
        super().__init__(f"interrupted after {done} candidates; they are kept in {path}: run"
                         " the same command with --resume to go on")


class _Evaluations:
    """The map callable handed to DE as ``workers``: each generation's candidates come from
    the checkpoint when it has them (a resumed run) or run on the sweep executors."""

    def __init__(self, ck: Checkpoint, make_task: Callable[[int, tuple], CandidateTask],
                 executor: Any, max_workers: int | None, scheduler: str | None, bar: Any):
        self.ck = ck
        self.cache = {tuple(r["x"]): r for r in ck.records}
        self.make_task = make_task
        self.executor, self.max_workers, self.scheduler = executor, max_workers, scheduler
        self.bar = bar
        self.counter = 0
        self.order: list[dict[str, Any]] = []

    def __call__(self, func: Any, iterable: Any) -> list[float]:
        from bimodal.sweep.executors import iter_records

        xs = [tuple(float(v) for v in x) for x in iterable]
        recs: list[dict[str, Any] | None] = [None] * len(xs)
        tasks, slot = [], {}
        for i, x in enumerate(xs):
            k = self.counter
            self.counter += 1
            rec = self.cache.get(x)   # a resumed run (or a repeated proposal)
            if rec is not None:
                recs[i] = rec
                self.bar.update(1)
            else:
                tasks.append(self.make_task(k, x))
                slot[k] = i
        gen = iter_records(tasks, self.executor, max_workers=self.max_workers,
                           scheduler=self.scheduler, fn=evaluate)
        with contextlib.closing(gen):
            for rec in gen:   # completion order: each one durable before it counts
                self.ck.append(rec)
                self.cache.setdefault(tuple(rec["x"]), rec)
                recs[slot[rec["flat"]]] = rec
                self.bar.update(1)
        self.order.extend(recs)  # type: ignore[arg-type]  # proposal order
        return [float(r["score"]) for r in recs]  # type: ignore[index]


@dataclass
class Identification:
    """The outcome: the best candidate and every evaluated one, in proposal order."""

    best: dict[str, Any]
    records: list[dict[str, Any]]
    settings: Settings
    seed: int
    budget: int
    popsize: int
    bounds: list[tuple[float, float]]
    generations: int
    wall_time: float
    evaluated_now: int
    x0: tuple[float, ...] | None = None
    message: str = field(default="")

    def geometry(self) -> dict[str, float]:
        return dict(zip(NAMES, self.best["x"], strict=True))


def _objective_unused(x: Any) -> float:  # DE's func; the map callable never calls it
    raise RuntimeError("identify geometry evaluates candidates through its workers map")


def identify(vib_base: Config, hop_base: Config, *, seed: int, budget: int = 200,
             popsize: int = 4, settings: Settings | None = None,
             x0: Sequence[float] | None = None, checkpoint: str | Path,
             resume: bool = False, overwrite: bool = False, executor: Any = "process",
             max_workers: int | None = None, scheduler: str | None = None,
             progress: bool = True) -> Identification:
    """Identify the geometry by differential evolution; see the module docstring.

    Parameters
    ----------
    vib_base, hop_base : Config
        The vibration (Sec. 3) and hopping (Sec. 4, 5) setups each candidate's geometry is
        put into (usually :func:`~bimodal.model.params.vibration_preset` and
        :func:`~bimodal.model.params.hopping_preset`, with any user overrides).
    seed : int
        Seed of DE; the same seed gives the same candidates and result.
    budget : int
        Most candidates evaluated: ``budget // population`` generations of the population
        (``population_size(popsize)``), the first the Latin-hypercube start.
    popsize : int
        scipy's ``popsize`` (population = popsize x 5).
    settings : Settings, optional
        What each candidate runs (default :class:`Settings`).
    x0 : sequence of float, optional
        A starting geometry (replaces one member of the first generation).
    checkpoint : path
        JSON-lines file of every evaluated candidate.
    resume, overwrite : bool
        Go on from an existing checkpoint of the same identification / discard it.
    executor, max_workers, scheduler
        As for :func:`bimodal.sweep.sweep`.
    progress : bool
        tqdm bar on stderr.

    Raises
    ------
    ConfigError
        For bad input, before anything runs. :class:`Interrupted` on Ctrl-C.
    """
    import numpy as np
    from scipy.optimize import differential_evolution
    from tqdm.auto import tqdm

    from bimodal import __version__

    settings = settings or Settings()
    settings.validate(vib_base)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ConfigError(f"seed = {seed!r} is out of range: must be an integer >= 0")
    if isinstance(popsize, bool) or not isinstance(popsize, int) or not 1 <= popsize <= 100:
        raise ConfigError(f"popsize = {popsize!r} is out of range: must be an integer from 1"
                          " to 100")
    pop = population_size(popsize)
    if isinstance(budget, bool) or not isinstance(budget, int) or budget < pop:
        raise ConfigError(f"budget = {budget!r} is out of range: must be an integer >= {pop}"
                          f" (one generation of the population, popsize {popsize} x"
                          f" {len(NAMES)})")
    if resume and overwrite:
        raise ConfigError("--resume and --overwrite exclude each other")
    from bimodal.sweep.executors import check_executor

    check_executor(executor, max_workers, scheduler)   # before the checkpoint exists
    box = bounds(vib_base)
    if x0 is not None:
        x0 = tuple(float(v) for v in x0)
        check_in_bounds(x0, box)
        apply_geometry(vib_base, x0)
    generations = budget // pop
    header = make_header(vib_base, hop_base, settings, seed, popsize, box, x0, __version__)
    ck = Checkpoint(checkpoint, header, resume=resume, overwrite=overwrite)
    had = len(ck.records)

    def make_task(k: int, x: tuple) -> CandidateTask:
        return CandidateTask(k, x, vib_base, hop_base, settings)

    t0 = time.perf_counter()
    bar = tqdm(total=generations * pop, disable=not progress, unit="cand",
               desc="identify geometry")
    ev = _Evaluations(ck, make_task, executor, max_workers, scheduler, bar)
    try:
        res = differential_evolution(
            _objective_unused, box, rng=np.random.default_rng(seed), popsize=popsize,
            maxiter=generations - 1, polish=False, updating="deferred", workers=ev,
            x0=None if x0 is None else np.array(x0), init="latinhypercube")
    except KeyboardInterrupt:
        raise Interrupted(len(ck.records), ck.path) from None
    finally:
        bar.close()
        ck.close()
    records = ev.order
    # the lowest score, the earliest on ties: DE's best member (its selection is greedy)
    best = min(records, key=lambda r: (r["score"], r["flat"]))
    return Identification(best, records, settings, seed, budget, popsize, box,
                          int(res.nit) + 1, time.perf_counter() - t0,
                          len(ck.records) - had, x0, str(res.message))


# --- results: TOML, trade-off, report -----------------------------------------------------

def geometry_toml(ident: Identification, height: float) -> str:
    """The identified keys only, so the file goes over either preset with ``--config``."""
    import tomli_w

    root_x, com_x, com_y, axis_x, axis_y = ident.best["x"]
    y = -0.5 * height
    data = {"body": {"com_x": com_x, "com_y": com_y},
            "motor": {"axis_x": axis_x, "axis_y": axis_y},
            "elastic": {"roots": [[root_x, y], [-root_x, y]]}}
    head = (f"# bimodal identify geometry: seed {ident.seed}, popsize {ident.popsize},"
            f" budget {ident.budget}, {len(ident.records)} candidates, phases"
            f" {ident.settings.phases}\n# score {ident.best['score']:.6g}:"
            f" {len(SCORED) - n_failed(ident.best)} of {len(SCORED)} scored claims hold"
            " on ensemble means (see the report)\n")
    return head + tomli_w.dumps(data)


def _vector(rec: dict[str, Any]) -> list[float]:
    out = []
    for k in SCORED:
        d = rec["claims"].get(k, {}).get("distance", math.nan)
        out.append(math.inf if d is None or math.isnan(d) else d)
    return out


def non_dominated(records: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Candidates no other candidate beats on every per-claim band distance (NaN = inf);
    one per distinct distance vector (the earliest), by score."""
    seen, uniq = set(), []
    for r in sorted(records, key=lambda r: (r["score"], r["flat"])):
        v = tuple(_vector(r))
        if v not in seen:
            seen.add(v)
            uniq.append((r, v))
    front = []
    for r, v in uniq:
        dominated = any(all(a <= b for a, b in zip(w, v, strict=True)) and w != v
                        for _, w in uniq)
        if not dominated:
            front.append(r)
    return front


def best_per_claim(records: Sequence[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """For each scored claim, the candidate nearest its band (ties: lower score, earlier)."""
    out = {}
    for i, k in enumerate(SCORED):
        out[k] = min(records, key=lambda r: (_vector(r)[i], r["score"], r["flat"]))
    return out


def _ours(c: dict[str, Any]) -> str:
    v = c["value"]
    if v is None or math.isnan(v):
        return "n/a"
    return f"{v:.4g}" + ("" if c["sd"] is None or math.isnan(c["sd"]) else f" +- {c['sd']:.2g}")


def claims_rows(record: dict[str, Any]) -> list[tuple[str, ...]]:
    """(claim, source, paper, ours mean +- sd, band, pass, detail) per scored claim."""
    from bimodal.analysis.paper import CLAIMS

    rows = []
    for k in SCORED:
        c, pc = record["claims"].get(k), CLAIMS[k]
        if c is None:
            rows.append((k, pc.source, pc.paper, "n/a", pc.band, "FAIL", ""))
            continue
        rows.append((k, pc.source, pc.paper, _ours(c), pc.band,
                     "pass" if c["holds"] else "FAIL", c["detail"]))
    return rows


def _geom_text(x: Sequence[float]) -> str:
    return ", ".join(f"{n} {v * 1e3:.2f}" for n, v in zip(NAMES, x, strict=True)) + " mm"


def report_data(ident: Identification) -> dict[str, Any]:
    """Everything the report shows, JSON-ready (no wall times: the report of a resumed run
    is byte for byte that of an uninterrupted one)."""
    front = non_dominated(ident.records)
    per = best_per_claim(ident.records)
    return {
        "seed": ident.seed, "budget": ident.budget, "popsize": ident.popsize,
        "population": population_size(ident.popsize), "generations": ident.generations,
        "candidates": len(ident.records), "settings": ident.settings.to_json(),
        "bounds": {n: list(b) for n, b in zip(NAMES, ident.bounds, strict=True)},
        "x0": None if ident.x0 is None else list(ident.x0),
        "best": {"flat": ident.best["flat"], "score": ident.best["score"],
                 "geometry": ident.geometry(), "passed": len(SCORED) - n_failed(ident.best),
                 "scored": len(SCORED), "claims": ident.best["claims"],
                 "errors": ident.best.get("errors", [])},
        "not_scored": NOT_SCORED,
        "best_per_claim": {k: {"flat": r["flat"], "score": r["score"],
                               "distance": r["claims"].get(k, {}).get("distance"),
                               "passed": len(SCORED) - n_failed(r), "x": r["x"]}
                           for k, r in per.items()},
        "non_dominated": [{"flat": r["flat"], "score": r["score"],
                           "passed": len(SCORED) - n_failed(r), "x": r["x"],
                           "failed": [k for k in SCORED
                                      if not r["claims"].get(k, {}).get("holds", False)]}
                          for r in front],
    }


def report_markdown(ident: Identification) -> str:
    """The report as Markdown."""
    d = report_data(ident)
    b = d["best"]
    lines = ["# Geometry identification (bimodal identify geometry)", "",
             f"seed {d['seed']}, popsize {d['popsize']} (population {d['population']}),"
             f" budget {d['budget']}: {d['candidates']} candidates in {d['generations']}"
             f" generations; {ident.settings.phases} initial phases per condition.", "",
             f"Best candidate #{b['flat']}, score {b['score']:.6g}: **{b['passed']} of"
             f" {b['scored']} scored claims hold** on ensemble means.", "",
             "| key | value (mm) | search box (mm) |", "|---|---|---|"]
    for n in NAMES:
        lo, hi = d["bounds"][n]
        lines.append(f"| {KEYS[n]} ({n}) | {b['geometry'][n] * 1e3:.3f} |"
                     f" {lo * 1e3:.1f} to {hi * 1e3:.1f} |")
    lines += ["", "## Claims on ensemble means (best candidate)", "",
              "| claim | source | paper | ours mean +- sd | band | pass | detail |",
              "|---|---|---|---|---|---|---|"]
    for row in claims_rows(ident.best):
        lines.append("| " + " | ".join(c.replace("|", "/") for c in row) + " |")
    if b["errors"]:
        lines += ["", "Errors: " + "; ".join(b["errors"])]
    lines += ["", "Not scored: " + "; ".join(f"`{k}` ({v})" for k, v in NOT_SCORED.items()),
              "", "## Trade-off: the best candidate per claim", "",
              "| claim | candidate | band distance | its score | claims it passes | geometry |",
              "|---|---|---|---|---|---|"]
    for k, r in d["best_per_claim"].items():
        dist = r["distance"]
        ds = "n/a" if dist is None or math.isnan(dist) else f"{dist:.4g}"
        lines.append(f"| {k} | #{r['flat']} | {ds} | {r['score']:.4g} | {r['passed']} |"
                     f" {_geom_text(r['x'])} |")
    nd = d["non_dominated"]
    lines += ["", f"## Non-dominated candidates over the per-claim band distances"
              f" ({len(nd)} of {d['candidates']}; the 15 lowest scores)", "",
              "| candidate | score | passes | fails | geometry |", "|---|---|---|---|---|"]
    for r in nd[:15]:
        lines.append(f"| #{r['flat']} | {r['score']:.4g} | {r['passed']} |"
                     f" {', '.join(r['failed']) or '-'} | {_geom_text(r['x'])} |")
    lines += ["", "Objective: failed claims + mean over the scored claims of d / (d + s), d"
              " the distance outside the band, s its scale (docs/identification.md).", ""]
    return "\n".join(lines)


def _finite(o: Any) -> Any:
    """NaN and infinities as null, so the JSON report is standard JSON."""
    if isinstance(o, float):
        return o if math.isfinite(o) else None
    if isinstance(o, dict):
        return {k: _finite(v) for k, v in o.items()}
    if isinstance(o, list | tuple):
        return [_finite(v) for v in o]
    return o


def write_atomic(path: str | Path, text: str) -> None:
    """Write ``text`` through a temporary file in the same folder and ``os.replace``."""
    p = Path(path)
    tmp = p.with_name(f".{p.name}.{os.getpid()}.tmp")
    try:
        with open(tmp, "w") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, p)
    finally:
        tmp.unlink(missing_ok=True)


def write_outputs(ident: Identification, out: str | Path, report: str | Path,
                  height: float) -> None:
    """The geometry TOML and the report (``.md`` or ``.json``), each written atomically."""
    write_atomic(out, geometry_toml(ident, height))
    if Path(report).suffix == ".json":
        write_atomic(report, json.dumps(_finite(report_data(ident)), indent=1) + "\n")
    else:
        write_atomic(report, report_markdown(ident))
