"""What one candidate of ``bimodal identify geometry`` runs, and how it is scored.

A candidate (a vector of :mod:`~bimodal.lab.geometry_space`) goes into both presets and
runs, each over ``phases`` initial eccentric phases:

- the vibration conditions of Fig. 3 and 8 (3 forces x 4 gravities) and the hops of Fig. 15
  (4 torques), as ensembles (:func:`~bimodal.simulation.ensemble.simulate_ensemble`), with
  their statistics over each run's steady window;
- a **proxy of the Fig. 17(b) map**: the grid of ``bimodal reproduce --quick`` (6 forces x
  9 torques) with ``map_phases`` phases per cell, run as ``bimodal sweep`` runs a cell;
- the experiment's 25 conditions (Fig. 17(a), Sec. 5.1) with ``map_phases`` phases.

With ``Settings(map_claims="full")`` the map claims are measured on what ``bimodal
reproduce`` runs instead: the full 21 x 21 Fig. 17(b) grid (:data:`FULL_GRID`) and the 25
conditions, both at ``phases`` phases; the proxy is not run (its cells and phases are a
subset of the full map's runs), and its claims are read off that subset for the record
(``proxy_claims``), bit for bit those a proxy run gives.

Every claim of :data:`~bimodal.analysis.paper.CLAIMS` but ``damping_eq25`` (no geometry in
it) is measured from those as ``bimodal reproduce`` measures it, on ensemble means; the map
claims by the functions reproduce itself calls (:mod:`bimodal.analysis.map_claims`). The
score (:func:`objective`): failed claims plus the mean squashed distance outside the bands.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any

from bimodal.lab.geometry_space import apply_geometry
from bimodal.model.params import Config, ConfigError

SCORED = ("velocity_positive", "decreasing_in_g_0.092", "decreasing_in_g_0.164",
          "decreasing_in_g_0.219", "linear_in_g", "increasing_in_force", "crawling_contact",
          "stick_slip_hz", "micro_hopping", "micro_hop_height", "hop_velocity_linear",
          "hop_angle", "contact_angle", "contact_time", "map_vibration_below_5mNm",
          "map_velocity_proportional", "map_hop_velocity_flat", "map_regions_connected",
          "map_interior_agreement", "map_hopping_above_vibration", "exp_crawling_not_rising",
          "exp_crawling_at_0.37N", "exp_micro_hopping_at_5.86_9.16N")
"""Claims the objective scores (keys of :data:`bimodal.analysis.paper.CLAIMS`)."""

PROXY = {k: "the map proxy" for k in SCORED if k.startswith("map_")} | {
    k: "the 25 conditions at map_phases phases" for k in SCORED if k.startswith("exp_")}
"""Claims measured on a cheaper map than ``bimodal reproduce`` runs, and on which."""

NOT_SCORED = {"damping_eq25": "does not depend on the geometry (Eq. 25 from R_ey, M and k_y)"}
"""Claims of the table left out of the objective, and why."""

PROXY_GRID = ("0:10:2", "0,0.0015,0.003,0.0045,0.006,0.012,0.018,0.024,0.03")
"""The map proxy's F_Md (N) and T_Md (N m): the grid of ``bimodal reproduce --quick``."""

FULL_GRID = ("0:10:0.5", "0:0.03:0.0015")
"""The full Fig. 17(b) map's F_Md (N) and T_Md (N m): the grid of ``bimodal reproduce``."""

MAP_CLAIMS_MODES = ("proxy", "full")
"""Where the map claims are measured: the proxy (``map_grid``, ``map_phases``; the 25
conditions at ``map_phases``) or the full map (:data:`FULL_GRID` and the 25 conditions, at
``phases``), as ``bimodal reproduce`` measures them."""


def measured_on(settings: Settings) -> dict[str, str]:
    """Claims measured on a cheaper map than ``bimodal reproduce`` runs, and on which (none
    with ``map_claims = "full"``)."""
    return dict(PROXY) if settings.map_claims == "proxy" else {}


@dataclass(frozen=True)
class Settings:
    """What each candidate simulates (the cost knobs; defaults as ``bimodal reproduce``).

    Attributes
    ----------
    phases : int
        Initial eccentric phases per vibration and hopping condition (ensemble size).
    vib_duration : float
        Simulated time of a vibration run (s): ramp 1.73 s, settling, then the window.
    hop_duration : float
        Simulated time of a hopping run (s).
    gravities, forces, torques : tuple of float
        The Fig. 8 / Fig. 3 gravities (G) and forces (N), the Fig. 15 torques (N m).
    map_grid : tuple of str
        F_Md (N) and T_Md (N m) of the map proxy, as ``bimodal sweep --grid`` writes them.
    map_phases : int
        Initial phases per cell of the map proxy and of the 25 experiment conditions.
    map_claims : {"proxy", "full"}
        Where the map claims are measured (:data:`MAP_CLAIMS_MODES`). ``"full"`` ignores
        ``map_grid`` and ``map_phases`` for the score (they still name the proxy read off the
        full map for the record).
    """

    phases: int = 8
    vib_duration: float = 20.0
    hop_duration: float = 1.5
    gravities: tuple[float, ...] = (7.5e-4, 1.0e-3, 1.25e-3, 1.5e-3)
    forces: tuple[float, ...] = (0.092, 0.164, 0.219)
    torques: tuple[float, ...] = (0.0526, 0.0789, 0.105, 0.132)
    map_grid: tuple[str, str] = PROXY_GRID
    map_phases: int = 4
    map_claims: str = "proxy"

    def validate(self, vib_base: Config) -> None:
        """Raise :class:`ConfigError` for settings no candidate could be scored with."""
        from bimodal.sweep.grid import Grid

        for name in ("phases", "map_phases"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= 4096:
                raise ConfigError(f"{name} = {v!r} is out of range: must be an integer from 1"
                                  " to 4096")
        need = vib_base.command.t_start + vib_base.ramp_time + vib_base.sim.settle_time + 0.5
        if not self.vib_duration >= need:
            raise ConfigError(f"vib_duration = {self.vib_duration!r} is out of range: must be"
                              f" >= {need:.3g} s (ramp, settling and a 0.5 s window)")
        if not 0.5 <= self.hop_duration <= 60:
            raise ConfigError(f"hop_duration = {self.hop_duration!r} is out of range: must be"
                              " between 0.5 and 60 s (the corner strikes at about 0.28 s)")
        if self.map_claims not in MAP_CLAIMS_MODES:
            raise ConfigError(f"map_claims = {self.map_claims!r} is not allowed: expected"
                              f" {' or '.join(MAP_CLAIMS_MODES)}")
        if 0.219 not in self.forces or 1.0e-3 not in self.gravities:
            raise ConfigError("settings must keep F_Md = 0.219 N and g = 1e-3 G (the claims)")
        try:
            g = Grid.from_mapping({"force": self.map_grid[0], "torque": self.map_grid[1]})
        except (ConfigError, ValueError, IndexError) as exc:
            raise ConfigError(f"map_grid = {self.map_grid!r}: {exc}") from None
        if g.n_cells < 4 or len(g.shape) != 2 or min(g.shape) < 2:
            raise ConfigError(f"map_grid = {self.map_grid!r} has shape {g.shape}: must have at"
                              " least 2 forces x 2 torques")

    def to_json(self) -> dict[str, Any]:
        """The settings, JSON-ready; ``map_claims`` only when it is not the proxy, so the
        checkpoints of the proxy's searches (edition 2) keep their fingerprint."""
        d = {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}
        if d["map_claims"] == "proxy":
            del d["map_claims"]
        return d


@dataclass(frozen=True)
class CandidateTask:
    """One candidate for a worker (picklable): its number, vector and what to run."""

    flat: int
    x: tuple[float, ...]
    vib_base: Config
    hop_base: Config
    settings: Settings


def presets_with(geometry: str | None = None) -> tuple[Config, Config]:
    """The vibration and hopping presets, with a geometry TOML (``identify geometry --out``)
    over both when one is given: the two bases a candidate is put into."""
    from bimodal.model.config_io import load_config
    from bimodal.model.params import hopping_preset, vibration_preset

    vib, hop = vibration_preset(), hopping_preset()
    if geometry:
        vib, hop = load_config(geometry, vib), load_config(geometry, hop)
    return vib, hop


def _vib_config(base: Config, F: float, g: float, duration: float) -> Config:
    return base.with_force(F).replace(**{"environment.gravity": g, "sim.duration": duration})


def _ensemble(cfg: Config, phases: int) -> tuple[Any, str]:
    from bimodal.simulation.engine import SimulationDiverged
    from bimodal.simulation.ensemble import simulate_ensemble

    try:
        return simulate_ensemble(cfg, phases), ""
    except SimulationDiverged as exc:  # that condition scores as failed, the search goes on
        return None, str(exc)


def run_maps(hop_base: Config, settings: Settings) -> tuple[Any, Any]:
    """The map the map claims are measured on and the experiment's 25 conditions, as
    ensemble maps (serial: a candidate runs in one worker): the proxy at ``map_phases``, or
    with ``map_claims = "full"`` the full map and the 25 conditions at ``phases``."""
    maps = _run_maps(hop_base, settings)
    return maps[0], maps[1]


def _run_maps(hop_base: Config, settings: Settings) -> tuple[Any, Any, Any, Any]:
    """(map, experiment, proxy map or None, proxy experiment or None): in full mode the
    proxy's maps are the subset of the full maps' runs (when its grid and phases are one)."""
    from bimodal.analysis.map_claims import EXPERIMENT_FORCES, EXPERIMENT_TORQUES
    from bimodal.sweep import reduce_members, sweep

    exp_grid = {"force": list(EXPERIMENT_FORCES), "torque": list(EXPERIMENT_TORQUES)}
    proxy_grid = {"force": settings.map_grid[0], "torque": settings.map_grid[1]}
    if settings.map_claims == "proxy":
        kw = {"executor": "serial", "progress": False, "phases": settings.map_phases}
        return sweep(hop_base, proxy_grid, **kw), sweep(hop_base, exp_grid, **kw), None, None
    full_grid = {"force": FULL_GRID[0], "torque": FULL_GRID[1]}
    runs = [map_runs(hop_base, g, settings.phases) for g in (full_grid, exp_grid)]
    maps = [reduce_members(r) for r in runs]
    subs = [_subset(runs[0], proxy_grid, settings.phases, settings.map_phases),
            _subset(runs[1], exp_grid, settings.phases, settings.map_phases)]
    return maps[0], maps[1], subs[0], subs[1]


def map_runs(hop_base: Config, grid: dict[str, Any], phases: int) -> Any:
    """The unreduced runs of a map in full mode: every cell of ``grid`` from ``phases``
    initial phases, serially, as ``sweep(phases=)`` runs them before ``reduce_members``.
    A part of the full map (some of its forces and torques) gives each of its runs bit for
    bit (:mod:`bimodal.lab.interior_witness` relies on it)."""
    from bimodal.sweep import sweep, with_phase_axis

    return sweep(hop_base, with_phase_axis(grid, phases), executor="serial", progress=False)


def _subset(runs: Any, grid: dict[str, Any], phases: int, sub_phases: int) -> Any:
    """The ensemble map of ``grid`` at ``sub_phases`` phases from the unreduced runs of a
    larger map at ``phases`` (its cells and phases a subset of those runs), or None when it
    is not one. The phases 2 pi k / n are bit for bit 2 pi (k s) / (n s)."""
    from bimodal.sweep import Grid, reduce_members
    from bimodal.sweep.members import PHASE_KEY

    if phases % sub_phases:
        return None
    pdim = next(d for d in runs.dims if runs[d].attrs.get("key") == PHASE_KEY)
    sel = {}
    for axis in Grid.from_mapping(grid).axes:
        dim = next(d for d in runs.dims if runs[d].attrs.get("key") == axis.key)
        have = {float(v): i for i, v in enumerate(runs[dim].values)}
        if any(float(v) not in have for v in axis.values):
            return None
        sel[dim] = [have[float(v)] for v in axis.values]
    sel[pdim] = list(range(0, phases, phases // sub_phases))
    return reduce_members(runs.isel(sel))


def evaluate(task: CandidateTask) -> dict[str, Any]:
    """Run one candidate and score it: the record the checkpoint stores (JSON-ready).

    Never raises for a failing simulation: a condition with a diverged member gets NaN
    values (its claims fail) and its message in ``errors``. Any other error gives status
    ``error`` and the worst score.
    """
    t0, c0 = time.perf_counter(), time.process_time()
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
        claims = claims_from_ensembles(vib, hop, s)
        c1 = time.process_time()
        the_map, exp, proxy, proxy_exp = _run_maps(hop_base, s)
        rec["cpu_maps"] = time.process_time() - c1
        claims.update(claims_from_maps(the_map, exp))
        rec.update({"status": "ok", "errors": errors, "claims": claims,
                    "score": objective(claims)})
        if proxy is not None and proxy_exp is not None:   # full: what the proxy said
            rec["proxy_claims"] = claims_from_maps(proxy, proxy_exp)
    except Exception as exc:  # a failing candidate must not stop the search
        rec.update({"status": "error", "errors": [f"{type(exc).__name__}: {exc}"],
                    "claims": {}, "score": float(len(SCORED) + 1)})
    rec["wall_time"] = time.perf_counter() - t0
    rec["cpu_time"] = time.process_time() - c0   # this worker's CPU: the cost on a shared host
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
                          settings: Settings) -> dict[str, dict[str, Any]]:
    """The vibration and hopping claims from the ensembles of one candidate.

    Each claim is measured as ``bimodal reproduce`` measures it (apps/reproduce/steps.py),
    on the ensemble means. ``sd`` is the ensemble standard deviation where the claim is one
    metric at one condition, else None.
    """
    from bimodal.analysis.claims import r_squared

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
    return out


def claims_from_maps(proxy: Any, experiment: Any) -> dict[str, dict[str, Any]]:
    """The map claims on the proxy map and the experiment's conditions (ensemble maps), by
    the functions ``bimodal reproduce`` calls; a claim the map cannot measure is NaN."""
    from bimodal.analysis import map_claims as mc
    from bimodal.sweep import majority_view

    measures = mc.measure_map(proxy, majority_view(proxy))
    measures.update(mc.measure_experiment(experiment))
    out = {}
    for key in SCORED:
        if key in mc.MAP_CLAIMS or key in mc.EXPERIMENT_CLAIMS:
            m = measures.get(key)
            out[key] = (_claim(key, m.value, None, m.text) if m is not None
                        else _claim(key, math.nan, None, "too few cells to measure"))
    return out


# --- the objective ------------------------------------------------------------------------

def band_scale(key: str) -> float:
    """Distance at which a claim's squashed distance reaches 1/2 (the claim's unit).

    Two-sided band: its width. One-sided band in mm/s: 1 mm/s. One-sided band of a
    fraction or R^2 (unit ``-``): the room from the edge up to 1 (``1 - lo``), or 1 if the
    edge is 1 itself (or the band has no lower edge).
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
