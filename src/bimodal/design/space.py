"""Design variables, their bounds, and the design TOML (issue 25, first version).

A design is one robot (eccentric weight, rods) and two stated commands: a vibration
command and a hop command. Each variable names the configuration key it sets and the runs
it applies to: the hardware (``m_e``, ``r_e``, ``k1``, ``k2``, ``h0``, ``phi0``) to both, a
motor speed to its own run. Everything not searched keeps the value of the run's base
configuration: the preset, the design file's ``[vibration]`` / ``[hop]`` overrides, and the
target gravity. The default bounds and the reasoning behind them: docs/design.md.

Every check here runs before any simulation: a bad file or argument raises
:class:`~bimodal.errors.ConfigError` with one line naming the field.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from bimodal.errors import ConfigError
from bimodal.model.gravity import SMALL_BODIES, parse_gravity
from bimodal.model.params import (
    HOP_AFTER_LANDING,
    HOP_CAP,
    Config,
    did_you_mean,
    hopping_preset,
    vibration_preset,
)

RUNS = ("vibration", "hop")
"""The two runs that score a design: the vibration command and the hop command."""

# the 65 mm x 23 mm eccentric weight of the paper's testbed (Sec. 2.2.2, Fig. 2c)
ENVELOPE_DIAMETER = 0.065
"""Diameter of the eccentric weight's envelope (m)."""
ENVELOPE_HEIGHT = 0.023
"""Height of the eccentric weight's envelope (m)."""
STEEL_DENSITY = 7850.0
"""kg/m^3: the bound of m_e is a full steel disc of the envelope."""
ENVELOPE_MASS = STEEL_DENSITY * math.pi * (ENVELOPE_DIAMETER / 2) ** 2 * ENVELOPE_HEIGHT
"""A full steel disc filling the envelope: 0.600 kg (kg)."""
HALF_DISC_RADIUS = 4.0 * (ENVELOPE_DIAMETER / 2) / (3.0 * math.pi)
"""CoM offset of a half disc filling the envelope, 13.8 mm: the largest r_e (m)."""
MAX_UNBALANCE = 0.5 * ENVELOPE_MASS * HALF_DISC_RADIUS
"""m_e r_e of a steel half disc filling the envelope, 4.14e-3 kg m: no weight that fits the
envelope (in steel) has a larger unbalance; a design above it is infeasible (kg m)."""
MIN_J_M = 0.5 * ENVELOPE_MASS * HALF_DISC_RADIUS ** 2
"""The half disc's point-mass inertia m_e r_e^2, 5.7e-5 kg m^2, the largest of any weight
within :data:`MAX_UNBALANCE`: the least J_M searched, so that no design's rotor is lighter
than its own weight (kg m^2)."""


@dataclass(frozen=True)
class Variable:
    """One design variable: the key it sets, the runs it applies to, its bounds."""

    name: str
    key: str
    """The configuration key (``section.field``)."""
    runs: tuple[str, ...]
    lo: float
    hi: float
    log: bool
    unit: str
    doc: str
    kind: str = "value"
    """How the value reaches the key: ``value`` sets it; ``inertia_ratio`` sets body.I to the
    value times M (w^2 + h^2) / 12 of the run's own mass; ``root_s`` places both roots at
    that outline distance (:func:`bimodal.lab.geometry_space.roots_at`), clipped to the
    highest side-face root the run's rod allows."""

    def with_bounds(self, lo: float, hi: float) -> Variable:
        return dataclasses.replace(self, lo=float(lo), hi=float(hi))


CATALOG: dict[str, Variable] = {v.name: v for v in (
    Variable("m_e", "motor.m_e", RUNS, 0.01, round(ENVELOPE_MASS, 3), True, "kg",
             "eccentric mass: 10 g to a full steel disc of the 65 mm x 23 mm envelope"),
    Variable("r_e", "motor.r_e", RUNS, 1.0e-4, round(HALF_DISC_RADIUS, 4), True, "m",
             "eccentric radius: 0.1 mm to a half disc's CoM in the envelope (13.8 mm)"),
    Variable("k1", "elastic.k1", RUNS, 1.0e-3, 5.0e-2, True, "N m/rad",
             "rod joint 1 stiffness: about 1/7 to 7 times the paper's 7.2e-3"),
    Variable("k2", "elastic.k2", RUNS, 2.0e-4, 1.0e-2, True, "N m/rad",
             "rod joint 2 stiffness: about 1/6 to 8 times the paper's 1.2e-3"),
    Variable("h0", "elastic.h0", RUNS, 0.01, 0.04, False, "m",
             "rod natural length: 10 to 40 mm (the paper's 20 mm)"),
    Variable("phi0", "elastic.phi0", RUNS, math.radians(45.0), math.radians(85.0), False, "rad",
             "rod inclination: 45 to 85 deg (the paper's 70 deg)"),
    Variable("omega_vib", "command.omega_Md", ("vibration",), math.pi, 8.0 * math.pi, False,
             "rad/s", "motor speed of the vibration command: 0.5 to 4 Hz (the paper's 2 Hz)"),
    Variable("omega_hop", "command.omega_Md", ("hop",), 2 * math.pi * 10.0,
             2 * math.pi * 40.0, False, "rad/s",
             "motor speed of the hop command: 10 to 40 Hz (the paper's 25 Hz)"),
    Variable("T_hop", "command.T_Md", ("hop",), 0.02, 0.3, True, "N m",
             "motor torque of the hop command (the motor's torque limit): 0.15 to 2.3 times"
             " the preset's 0.132 N m"),
    Variable("J_M", "motor.J_M", RUNS, MIN_J_M, 1.0e-3, True, "kg m^2",
             "rotor and eccentric weight inertia: from the point-mass inertia of the largest"
             " unbalance the envelope allows (5.7e-5) to 3.6 times the presets' 2.75e-4"),
    Variable("M", "body.M", RUNS, 2.0, 8.0, False, "kg",
             "robot mass: about half to twice the paper's 4.32 kg"),
    Variable("I_ratio", "body.I", RUNS, 0.5, 2.0, False, "1",
             "moment of inertia over a uniform square's M (w^2 + h^2) / 12 (the paper's 0.95);"
             " 3 is all the mass at the corners", kind="inertia_ratio"),
    Variable("root_s", "elastic.roots", RUNS, 0.02, 0.0888, False, "m",
             "root placement: outline distance from the bottom face's middle, 20 mm to the"
             " corner (75 mm) and up a side face to 13.8 mm (clipped per design to"
             " h0 sin(phi0) - 5 mm)", kind="root_s"),
)}
"""Every variable a design may search, with its default bounds (docs/design.md)."""

DEFAULT_VARIABLES = ("m_e", "r_e", "k1", "k2", "h0", "phi0", "omega_vib")
"""Searched when the design file names none."""

OBJECTIVES: dict[str, tuple[str, str, str]] = {
    "vibration_speed": ("maximize", "m/s", "mean steady velocity along the ground of the"
                        " vibration ensemble"),
    "hop_distance": ("maximize", "m", "progress along the ground from the hop's lift-off to its"
                     " landing"),
    "vibration_cot": ("minimize", "J/m", "energy drawn per metre of the vibration run (ensemble"
                      " mean)"),
    "hop_cot": ("minimize", "J/m", "energy drawn by the hop run over its hop distance (lift-off"
                " to landing)"),
    "controllability": ("maximize", "m/s", "span of the vibration speeds over the vibration"
                        " command at 1/4, 1/2 and all of its centrifugal force (the levels"
                        " that vibrate)"),
    "robustness": ("maximize", "1", "fraction of the runs over initial phases (and [robustness]"
                   " parameter draws) that give the intended mode, the two commands weighted"
                   " alike"),
}
"""Objective name -> (direction, unit, meaning)."""

DEFAULT_OBJECTIVES = ("vibration_speed", "hop_distance")

PAPER_GRAVITY = 1.25e-3
"""The presets' gravity (G): the hop cap scales from it."""


def hop_cap(gravity: float) -> float:
    """sim.duration of the hop run (s): the preset's 30 s cap scaled by 2 x 1.25e-3 G / g.

    A ballistic flight lasts 2 v sin(angle) / g: at Ryugu's 1.5e-5 G the paper's hop flies
    1222 s (measured), so the 30 s of the preset would never see it land."""
    if gravity <= 0:
        return HOP_CAP
    return max(HOP_CAP, 2.0 * HOP_CAP * PAPER_GRAVITY / gravity)


def base_configs(gravity: float, overrides: dict[str, dict[str, Any]] | None = None
                 ) -> dict[str, Config]:
    """The base configuration of each run at ``gravity`` (G), before any variable is set.

    vibration: the vibration preset with ``command.T_Md = 0`` (the motor at omega_Md from
    the start: at Ryugu gravity the preset's 2 mN m ramp throws the robot into a ballistic
    flight, measured in docs/design.md) and ``sim.duration = 20`` s. hop: the hopping preset
    with ``sim.duration`` from :func:`hop_cap`. Then the design file's overrides.
    """
    overrides = overrides or {}
    vib = vibration_preset().replace(**{"environment.gravity": gravity, "command.T_Md": 0.0,
                                        "sim.duration": 20.0})
    hop = hopping_preset().replace(**{"environment.gravity": gravity,
                                      "sim.duration": hop_cap(gravity),
                                      "sim.stop_after_landing": HOP_AFTER_LANDING})
    out = {"vibration": vib, "hop": hop}
    for run in RUNS:
        table = overrides.get(run) or {}
        if table:
            try:
                out[run] = out[run].replace(**table)
            except ConfigError as exc:
                raise ConfigError(f"[{run}]: {exc}") from None
    return out


@dataclass(frozen=True)
class DesignSpec:
    """Everything a search needs: target gravity, variables, objectives, runs, seed, budget."""

    gravity: float
    body: str | None = None
    variables: tuple[Variable, ...] = ()
    objectives: tuple[str, ...] = DEFAULT_OBJECTIVES
    overrides: dict[str, dict[str, Any]] = field(default_factory=dict)
    phases: int = 2
    population: int = 6
    perturb: dict[str, float] = field(default_factory=dict)
    """``[robustness]``: standard deviation of each drawn parameter (the key's unit)."""
    draws: int = 1
    """``[robustness]``: parameter draws, each run at every phase (needs ``perturb``)."""
    draw_seed: int = 0
    """``[robustness]``: seed of the draws."""
    margin: float = 0.0
    """``[constraints]``: the relative band around each command over which its mode must hold
    (0: at the commands only)."""

    @property
    def constraints(self) -> tuple[str, ...]:
        """The constraint names of this search, in their order (``mode_margin`` with a
        margin)."""
        from .objectives import CONSTRAINTS

        return CONSTRAINTS + (("mode_margin",) if self.margin > 0 else ())

    def configs(self) -> dict[str, Config]:
        return base_configs(self.gravity, self.overrides)

    def apply(self, params: dict[str, float]) -> dict[str, Config]:
        """The two run configurations of a design (variable name -> value)."""
        cfgs = self.configs()
        for run in RUNS:
            mine = [v for v in self.variables if run in v.runs]
            changes = {v.key: params[v.name] for v in mine if v.kind == "value"}
            if changes:
                cfgs[run] = cfgs[run].replace(**changes)
            # derived keys after the plain ones: they read the run's mass and rod
            derived = {v.key: derived_value(v, params[v.name], cfgs[run])
                       for v in mine if v.kind != "value"}
            if derived:
                cfgs[run] = cfgs[run].replace(**derived)
        return cfgs

    def identity(self) -> dict[str, Any]:
        """What a resumed search must share with the one it continues (JSON-ready)."""
        out = {"gravity": self.gravity,
               "variables": [[v.name, v.lo, v.hi, v.log] for v in self.variables],
               "objectives": list(self.objectives), "overrides": self.overrides,
               "phases": self.phases, "population": self.population}
        from bimodal.sweep.checkpoint import input_digests

        # the contents of every input file (a terrain profile), not only its name
        inputs = {f"{run}: {k}": d for run, cfg in self.configs().items()
                  for k, d in input_digests(cfg, []).items()}
        if inputs:
            out["inputs"] = inputs
        if self.perturb:   # absent otherwise, so that older searches still resume
            out["robustness"] = {"perturb": self.perturb, "draws": self.draws,
                                 "seed": self.draw_seed}
        if self.margin > 0:   # likewise
            out["margin"] = self.margin
        return out


def derived_value(var: Variable, x: float, cfg: Config) -> Any:
    """The config value a derived variable gives in the run ``cfg`` (its plain keys set)."""
    b = cfg.body
    if var.kind == "inertia_ratio":
        return x * b.M * (b.width ** 2 + b.height ** 2) / 12.0
    if var.kind == "root_s":
        from bimodal.lab.geometry_space import roots_at, side_limit

        return roots_at(cfg, min(x, 0.5 * b.width + side_limit(cfg)))
    raise ValueError(f"unknown variable kind {var.kind!r}")


def _number(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or \
            not math.isfinite(float(value)):
        raise ConfigError(f"{where} = {value!r} has the wrong type: expected a finite number")
    return float(value)


def _schema_range(key: str) -> tuple[float, float, bool, bool]:
    section, _, name = key.partition(".")
    sub = getattr(Config(), section)
    m = {f.name: f for f in dataclasses.fields(sub)}[name].metadata
    return m["lo"], m["hi"], m["lo_open"], m["hi_open"]


KIND_RANGE = {"inertia_ratio": (0.0, 3.0, True, False), "root_s": (0.0, 0.15, True, False)}
"""Physical ranges of the derived variables (lo, hi, lo open, hi open): an inertia ratio of 3
puts all the mass at the square's corners; a root at outline distance 0.15 m sits at the top
corner of the 150 mm square (the per-design clip keeps it lower)."""


def check_bounds(var: Variable, lo: Any, hi: Any, where: str) -> Variable:
    """``var`` with bounds [lo, hi], checked: numbers, lo < hi, inside the schema's range."""
    lo = _number(lo, f"{where} lower bound")
    hi = _number(hi, f"{where} upper bound")
    if not lo < hi:
        raise ConfigError(f"{where} = [{lo!r}, {hi!r}]: the lower bound must be below the upper"
                          " bound")
    s_lo, s_hi, lo_open, hi_open = (KIND_RANGE[var.kind] if var.kind in KIND_RANGE
                                    else _schema_range(var.key))
    for b in (lo, hi):
        bad = (b <= s_lo if lo_open else b < s_lo) or (b >= s_hi if hi_open else b > s_hi)
        if bad:
            raise ConfigError(f"{where} = [{lo!r}, {hi!r}] is outside the physical range of"
                              f" {var.key}: {'>' if lo_open else '>='} {s_lo:g} and"
                              f" {'<' if hi_open else '<='} {s_hi:g} ({var.unit})")
    if var.log and lo <= 0:
        raise ConfigError(f"{where} lower bound = {lo!r} must be > 0 (searched on a log scale)")
    return var.with_bounds(lo, hi)


def variable(name: str, where: str = "variable") -> Variable:
    try:
        return CATALOG[name]
    except KeyError:
        raise ConfigError(f"{where} {name!r} is not a design variable"
                          f"{did_you_mean(name, list(CATALOG))}: choose from"
                          f" {', '.join(CATALOG)}") from None


def check_objectives(names: Any, where: str = "objectives") -> tuple[str, ...]:
    if isinstance(names, str):
        names = [n.strip() for n in names.split(",") if n.strip()]
    if not isinstance(names, list | tuple) or not names:
        raise ConfigError(f"{where} must name at least one objective: choose from"
                          f" {', '.join(OBJECTIVES)}")
    for n in names:
        if n not in OBJECTIVES:
            raise ConfigError(f"{where}: {n!r} is not an objective"
                              f"{did_you_mean(str(n), list(OBJECTIVES))}: choose from"
                              f" {', '.join(OBJECTIVES)}")
    if len(set(names)) != len(names):
        raise ConfigError(f"{where} = {list(names)!r} names an objective twice")
    return tuple(names)


def resolve_gravity(body: str | None, gravity: float | str | None) -> tuple[float, str | None]:
    """Target gravity in G from a body name or a number (exactly one of them)."""
    if body is not None and gravity is not None:
        raise ConfigError("give --body or --gravity, not both")
    if body is None and gravity is None:
        raise ConfigError(f"give the target: --body ({', '.join(SMALL_BODIES)}) or --gravity G")
    if body is not None:
        key = str(body).strip().lower()
        if key not in SMALL_BODIES:
            raise ConfigError(f"--body {body!r} is not a known body"
                              f"{did_you_mean(key, list(SMALL_BODIES))}: choose one of"
                              f" {', '.join(SMALL_BODIES)}")
        return SMALL_BODIES[key], key
    g = parse_gravity(gravity)  # type: ignore[arg-type]
    if not 0.0 < g <= 10.0:
        raise ConfigError(f"--gravity = {g!r} is out of range: must be > 0 and <= 10 (G)")
    return g, None


_TOP_KEYS = ("variables", "objectives", "vibration", "hop", "search", "robustness",
             "constraints")

MAX_MARGIN = 0.9
"""The largest band: the vibration command's F_Md at 1 - 0.9 of itself is still a force."""


def parse_design(data: dict[str, Any], *, gravity: float, body: str | None = None,
                 objectives: Any = None, where: str = "design",
                 robustness: dict[str, Any] | None = None,
                 terrain: dict[str, Any] | None = None,
                 margin: float | None = None) -> DesignSpec:
    """A :class:`DesignSpec` from the design file's tables (see docs/design.md).

    ``[variables]``: ``name = [lo, hi]`` (or ``name = true`` for the default bounds);
    ``objectives = [...]``; ``[vibration]`` / ``[hop]``: dotted config keys that override the
    run's base; ``[search]``: ``phases``, ``population``; ``[robustness]``: ``perturb =
    {KEY = SD}``, ``draws``, ``seed``; ``[constraints]``: ``margin``. ``objectives``,
    ``robustness`` and ``margin`` given here (the command line) win over the file's;
    ``terrain`` (a ``[terrain]`` table, ``--terrain``) sets the ground of both runs over the
    file's.
    """
    if not isinstance(data, dict):
        raise ConfigError(f"{where} must be a table")
    for k in data:
        if k not in _TOP_KEYS:
            raise ConfigError(f"{where}: unknown table {k!r}{did_you_mean(k, list(_TOP_KEYS))}:"
                              f" a design file has {', '.join(_TOP_KEYS)}")
    table = data.get("variables")
    if table is None:
        vars_ = tuple(CATALOG[n] for n in DEFAULT_VARIABLES)
    else:
        if not isinstance(table, dict) or not table:
            raise ConfigError(f"{where} [variables] must name at least one variable, as"
                              " name = [lo, hi]")
        out = []
        for name, bounds in table.items():
            var = variable(name, f"{where} [variables]")
            w = f"{where} variables.{name}"
            if bounds is True:
                out.append(var)
                continue
            if not isinstance(bounds, list) or len(bounds) != 2:
                raise ConfigError(f"{w} = {bounds!r} must be [lo, hi] (or true for the default"
                                  f" bounds [{var.lo:g}, {var.hi:g}] {var.unit})")
            out.append(check_bounds(var, bounds[0], bounds[1], w))
        vars_ = tuple(out)
        seen: dict[tuple[str, tuple[str, ...]], str] = {}
        for v in vars_:
            for run in v.runs:
                other = seen.setdefault((v.key, (run,)), v.name)
                if other != v.name:
                    raise ConfigError(f"{where}: {v.name} and {other} both set {v.key}")
    objs = check_objectives(objectives if objectives is not None
                            else data.get("objectives", list(DEFAULT_OBJECTIVES)),
                            "--objectives" if objectives is not None else f"{where} objectives")
    overrides: dict[str, dict[str, Any]] = {}
    for run in RUNS:
        t = data.get(run, {})
        if not isinstance(t, dict):
            raise ConfigError(f"{where} [{run}] must be a table of config keys")
        overrides[run] = _flatten(t)
        if terrain:
            overrides[run].update({f"terrain.{k}": v for k, v in terrain.items()})
        searched = {v.key for v in vars_ if run in v.runs}
        for key in overrides[run]:
            if key in searched:
                raise ConfigError(f"{where} [{run}] sets {key}, which the search varies")
    search = data.get("search", {})
    if not isinstance(search, dict):
        raise ConfigError(f"{where} [search] must be a table")
    for k in search:
        if k not in ("phases", "population"):
            raise ConfigError(f"{where} search.{k}: unknown key: [search] has phases, population")
    phases = search.get("phases", 2)
    population = search.get("population", 6)
    for name, value, lo, hi in (("phases", phases, 1, 64), ("population", population, 2, 1000)):
        if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
            raise ConfigError(f"{where} search.{name} = {value!r} is out of range: must be an"
                              f" integer from {lo} to {hi}")
    if robustness is not None:
        perturb, draws, draw_seed = _robustness(robustness, "--perturb/--draws")
    else:
        perturb, draws, draw_seed = _robustness(data.get("robustness", {}), where)
    if margin is not None:
        band = check_margin(margin, "--margin")
    else:
        band = _margin_table(data.get("constraints", {}), where)
    spec = DesignSpec(gravity=gravity, body=body, variables=vars_, objectives=objs,
                      overrides=overrides, phases=phases, population=population,
                      perturb=perturb, draws=draws, draw_seed=draw_seed, margin=band)
    # the runs must build, at both corners of the box, before anything runs
    spec.configs()
    for corner in ("lo", "hi"):
        try:
            cfgs = spec.apply({v.name: getattr(v, corner) for v in vars_})
        except ConfigError as exc:
            raise ConfigError(f"{where}: the design at every variable's {corner} bound is not a"
                              f" valid configuration: {exc}") from None
        if perturb:   # the draws' keys and values, checked as the ensemble checks them
            from bimodal.simulation.ensemble import plan_members

            for run in RUNS:
                try:
                    plan_members(cfgs[run], spec.phases, perturb, draws, draw_seed)
                except ConfigError as exc:
                    raise ConfigError(f"{where} [robustness]: {exc}") from None
    return spec


def check_margin(value: Any, where: str) -> float:
    """The both-modes band's relative half-width, 0 to :data:`MAX_MARGIN`."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or \
            not 0.0 <= float(value) <= MAX_MARGIN:
        raise ConfigError(f"{where} = {value!r} is out of range: must be a number from 0 to"
                          f" {MAX_MARGIN:g} (the band F_Md and T_Md x (1 -+ margin) around the"
                          " commands)")
    return float(value)


def _margin_table(table: Any, where: str) -> float:
    """``[constraints]``: ``margin``."""
    if not isinstance(table, dict):
        raise ConfigError(f"{where} [constraints] must be a table")
    for k in table:
        if k != "margin":
            raise ConfigError(f"{where} constraints.{k}: unknown key: [constraints] has margin")
    return check_margin(table.get("margin", 0.0), f"{where} constraints.margin")


def _robustness(table: Any, where: str) -> tuple[dict[str, float], int, int]:
    """``[robustness]``: ``perturb = {KEY = SD, ...}``, ``draws``, ``seed``."""
    if not isinstance(table, dict):
        raise ConfigError(f"{where} [robustness] must be a table")
    for k in table:
        if k not in ("perturb", "draws", "seed"):
            raise ConfigError(f"{where} robustness.{k}: unknown key: [robustness] has perturb,"
                              " draws, seed")
    perturb = _flatten(table.get("perturb", {})) if isinstance(table.get("perturb", {}), dict) \
        else None
    if perturb is None:
        raise ConfigError(f"{where} robustness.perturb must be a table of KEY = SD")
    for key, sd in perturb.items():
        _number(sd, f"{where} robustness.perturb.{key}")
    draws = table.get("draws", 4 if perturb else 1)
    seed = table.get("seed", 0)
    for name, value, lo, hi in (("draws", draws, 1, 64), ("seed", seed, 0, 2**63 - 1)):
        if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
            raise ConfigError(f"{where} robustness.{name} = {value!r} is out of range: must be"
                              f" an integer from {lo} to {hi}")
    if draws > 1 and not perturb:
        raise ConfigError(f"{where} robustness.draws = {draws} needs robustness.perturb to draw"
                          " from")
    return {k: float(v) for k, v in perturb.items()}, draws, seed


def _flatten(table: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """``{"command": {"T_Md": 0}}`` or ``{"command.T_Md": 0}`` -> ``{"command.T_Md": 0}``."""
    out = {}
    for k, v in table.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flatten(v, f"{key}."))
        else:
            out[key] = v
    return out


def load_design(path: str | Path | None, *, gravity: float, body: str | None = None,
                objectives: Any = None, robustness: dict[str, Any] | None = None,
                terrain: dict[str, Any] | None = None,
                margin: float | None = None) -> DesignSpec:
    """Read and check a design TOML (None: the defaults)."""
    if path is None:
        return parse_design({}, gravity=gravity, body=body, objectives=objectives,
                            robustness=robustness, terrain=terrain, margin=margin)
    from bimodal.model.config_io import read_toml_file

    where = f"--design {str(Path(path))!r}"
    data = read_toml_file(path, "--design", "give a design TOML file")
    return parse_design(data, gravity=gravity, body=body, objectives=objectives, where=where,
                        robustness=robustness, terrain=terrain, margin=margin)
