"""Model parameters as immutable, validated value types.

Every parameter of the paper's model lives in one frozen dataclass per physical
concept (body, motor, elastic bodies, ground, environment, command, simulation),
gathered in :class:`Config`. Keys use the paper's symbols (Tables 1 and 2) so a
config file can be held against the paper. Values are SI, except gravity, which
is given in G at the interface (1 G = 9.80665 m/s^2, :data:`G0`).

Fields are validated when an object is made: a bad value raises
:class:`ConfigError` (a ``ValueError``) naming the field, the value and the
allowed range, before any compiled code runs. Derived quantities (``F_Md``,
the ramp time, ``d_y`` from Eq. 25, ...) are properties, never stored twice.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from dataclasses import dataclass, field
from typing import Any

from bimodal.errors import ConfigError
from bimodal.model.gravity import G0
from bimodal.model.registry import names

from . import physical
from .fields import _choice, _int, _num, _num_or, _short, _text, _Validated


@dataclass(frozen=True)
class Body(_Validated):
    """The rigid main body: a square seen in the X-Y plane (Sec. 2.2.2, Table 1)."""

    _section = "body"
    M: float = _num(4.32, 1e-3, 1e4, unit="kg", doc="robot mass (Table 1)")
    I: float = _num(0.0154, 1e-7, 1e4, unit="kg m^2", doc="moment of inertia (Table 1)")
    width: float = _num(0.15, 0.01, 10.0, unit="m", doc="square side along body X")
    height: float = _num(0.15, 0.01, 10.0, unit="m", doc="square side along body Y")
    com_x: float = _num(-0.0014965207084194575, -1.0, 1.0, unit="m",
                        doc="CoM position relative to the square's centre, body X")
    com_y: float = _num(-0.0042813587012323785, -1.0, 1.0, unit="m",
                        doc="CoM position relative to the square's centre, body Y")

    @property
    def corners(self) -> tuple[tuple[float, float], ...]:
        """Corner positions relative to the CoM in the body frame (m): FB, FT, RT, RB."""
        hw, hh = 0.5 * self.width, 0.5 * self.height
        cx, cy = -self.com_x, -self.com_y
        return ((cx + hw, cy - hh), (cx + hw, cy + hh), (cx - hw, cy + hh), (cx - hw, cy - hh))


@dataclass(frozen=True)
class Motor(_Validated):
    """The eccentric motor (Sec. 3.2.2, Eqs. 4-6; Table 1; brushed DC motor of Sec. 2.2.2)."""

    _section = "motor"
    m_e: float = _num(0.634, 0.0, 1e4, lo_open=True, unit="kg", doc="eccentric mass (Table 1)")
    r_e: float = _num(2.16e-3, 0.0, 1.0, lo_open=True, unit="m",
                      doc="distance of the eccentric weight's CoM from the axle (Table 1)")
    J_M: float = _num(2.75e-4, 1e-9, 1e2, unit="kg m^2",
                      doc="rotor plus eccentric weight inertia (Table 1)")
    K_T: float = _num(0.0195, 1e-6, 1e2, unit="N m/A", doc="torque constant (Table 1)")
    R_M: float = _num(0.165, 1e-4, 1e4, unit="ohm", doc="armature resistance (Table 1)")
    axis_x: float = _num(0.013533280400412422, -1.0, 1.0, unit="m",
                         doc="motor axis from the square's centre, body X (Eq. 3)")
    axis_y: float = _num(-0.00891027821132906, -1.0, 1.0, unit="m",
                         doc="motor axis from the square's centre, body Y")
    theta_M0: float = _num(0.0, -10.0, 10.0, unit="rad",
                           doc="initial eccentric phase, from body +X, counter-clockwise")
    model: str = _choice("ideal", names("motor.model"),
                         doc="ideal: Fig. 1(b) profile; pid: DC motor under PID speed control")
    inertial_force: str = _choice(
        "momentum", names("motor.inertial_force"),
        doc="momentum: the eccentric weight as a point mass on the body (conserves momentum);"
            " eq4: Eq. 4 as printed (docs/model.md)")
    rotor_load: str = _choice(
        "coupled", names("motor.rotor_load"),
        doc="pid: coupled: the rotor carries the eccentric weight's load (Eq. 5 with T_r);"
            " none: T_r = 0 as the paper approximates (docs/model.md)")
    V_max: float = _num(24.0, 0.0, 1e3, lo_open=True, unit="V", doc="supply voltage limit (pid)")
    kp: float = _num(0.15, 0.0, 1e3, unit="V s/rad", doc="PID proportional gain on speed error")
    ki: float = _num(5.0, 0.0, 1e5, unit="V/rad", doc="PID integral gain")
    kd: float = _num(0.0, 0.0, 1e3, unit="V s^2/rad", doc="PID derivative gain")
    control_rate: float = _num(100.0, 1.0, 1e6, unit="Hz", doc="PID control cycle (Sec. 4.2.1)")


@dataclass(frozen=True)
class Elastic(_Validated):
    """The surface elastic bodies: two-link viscoelastic rods (Sec. 3.2.3, Fig. 7, Table 1).

    All rods share these properties; ``roots`` lists one attachment point per rod
    (body frame, relative to the square's centre, like the corners), so its length
    is the number of rods N. ``Config.rod_roots`` gives them relative to the CoM (r_i).
    """

    _section = "elastic"
    h0: float = _num(0.02, 1e-3, 1.0, unit="m", doc="natural length (Table 1)")
    phi0: float = _num(7 * math.pi / 18, 0.0, math.pi / 2, lo_open=True, hi_open=True,
                       unit="rad", doc="natural inclination (Table 1, 70 deg)")
    k1: float = _num(7.20e-3, 1e-6, 1e3, unit="N m/rad", doc="joint 1 stiffness")
    d1: float = _num(7.20e-7, 0.0, 1.0, unit="N m s/rad", doc="joint 1 damping")
    k2: float = _num(1.20e-3, 1e-6, 1e3, unit="N m/rad", doc="joint 2 stiffness")
    d2: float = _num(1.20e-7, 0.0, 1.0, unit="N m s/rad", doc="joint 2 damping")
    mu_s: float = _num(0.54, 0.0, 10.0, unit="-", doc="static friction coefficient (Table 1)")
    mu_d: float = _num(0.19, 0.0, 10.0, unit="-", doc="kinetic friction coefficient (Table 1)")
    rod: str = _choice("inextensible", ("inextensible", "extensible"),
                       doc="inextensible: the two rigid links of Eqs. 7-12, held by the axial"
                           " penalty elastic.k_rigid; extensible: a wire of axial stiffness"
                           " elastic.k_a (docs/model.md)")
    k_rigid: float = _num(1.0e6, 1.0e5, 1e12, unit="N/m",
                          doc="axial penalty of the inextensible rod: at 10 times it every"
                              " ensemble statistic changes by < 1 % (docs/model.md)")
    k_a: float = _num(1.5e4, 1.0, 1e12, unit="N/m",
                      doc="axial stiffness EA/h0 of the extensible wire (not in the paper;"
                          " docs/model.md)")
    friction: str = _choice("apparent-capped", names("elastic.friction"),
                            doc="friction law at the tip (Eqs. 13-16; docs/model.md)")
    apparent_cap: float = _num(1.0, 1.0, 1e6, unit="-",
                               doc="cap of the apparent coefficient, as a multiple of mu")
    roots: tuple[tuple[float, float], ...] = ((0.06578858870318069, -0.075),
                                              (-0.06578858870318069, -0.075))

    def __post_init__(self) -> None:
        super().__post_init__()
        roots = self.roots
        try:
            if isinstance(roots, str | bytes) or any(
                    isinstance(r, str | bytes) or len(r) != 2
                    or any(isinstance(v, str | bytes | bool) for v in r) for r in roots):
                raise TypeError  # "01" would unpack as ("0", "1")
            roots = tuple((float(a), float(b)) for a, b in roots)
        except (TypeError, ValueError, OverflowError):
            raise ConfigError(f"elastic.roots = {self.roots!r} has the wrong type: expected a list"
                              " of [x, y] pairs (m)") from None
        if not 1 <= len(roots) <= 16:
            raise ConfigError(f"elastic.roots has {len(roots)} rods: must be between 1 and 16")
        for r in roots:
            if not all(math.isfinite(v) and abs(v) <= 1.0 for v in r):
                raise ConfigError(f"elastic.roots = {self.roots!r} is out of range: each"
                                  " coordinate must be finite with |value| <= 1 (m)")
        object.__setattr__(self, "roots", roots)
        if self.mu_d > self.mu_s:
            raise ConfigError(f"elastic.mu_d = {self.mu_d!r} is out of range: must be <= "
                              f"elastic.mu_s = {self.mu_s!r}")

    @property
    def n(self) -> int:
        """Number of elastic bodies N."""
        return len(self.roots)

    @property
    def buckling_force(self) -> float:
        """Load that starts to buckle a straight rod, (k1 + 4 k2) / h0 (N)."""
        return (self.k1 + 4.0 * self.k2) / self.h0


@dataclass(frozen=True)
class Ground(_Validated):
    """Rigid-edge contact of the body's corners (Sec. 4.3.2, Eqs. 23-25, Table 2)."""

    _section = "ground"
    k_y: float = _num(1.0e4, 1.0, 1e9, unit="N/m", doc="normal stiffness (Table 2)")
    R_ey: float = _num(0.296, 0.0, 1.0, lo_open=True, unit="-",
                       doc="normal restitution coefficient (Sec. 4.3.3)")
    d_y: float | str = _num_or("auto", 0.0, 1e6, unit="N s/m",
                               doc="normal damping; auto (default) derives it from R_ey by"
                                   " Eq. 25")
    k_x: float = _num(6308.143322188679, 1.0, 1e9, unit="N/m",
                      doc="tangential stiffness: identified, 0.631 k_y (Table 2 assumes 0.5 k_y ="
                          " 5000; docs/identification.md)")
    d_x: float = _num(190.47397958868822, 0.0, 1e6, unit="N s/m",
                      doc="tangential damping: identified, 0.577 of critical (Table 2: 0.5;"
                          " docs/identification.md)")
    mu_es: float = _num(0.7, 0.0, 10.0, unit="-", doc="corner static friction (Table 2)")
    mu_ed: float = _num(0.3, 0.0, 10.0, unit="-", doc="corner kinetic friction (Table 2)")
    corner_slip: str = _choice(
        "sustained", names("ground.corner_slip"),
        doc="sustained: the spring-dashpot in series with a Coulomb slider, which slides on"
            " while they push it harder than kinetic friction; literal: Eq. 24 as printed,"
            " anchor fixed at first contact (docs/model.md)")

    def damping_y(self, M: float) -> float:
        """Normal damping d_y (N s/m): as given, or Eq. 25 from R_ey with d_0y = 2 sqrt(M k_y)."""
        if self.d_y != "auto":
            return float(self.d_y)
        return damping_from_restitution(self.R_ey, M, self.k_y)

    def __post_init__(self) -> None:
        super().__post_init__()
        physical.check_ground(self)


def damping_from_restitution(R_ey: float, M: float, k_y: float) -> float:
    """Eq. 25: d_y = |ln R| d_0y / sqrt(pi^2 + ln^2 R), d_0y = 2 sqrt(M k_y) (N s/m)."""
    ln_r = math.log(R_ey)
    return abs(ln_r) * 2.0 * math.sqrt(M * k_y) / math.sqrt(math.pi**2 + ln_r**2)


@dataclass(frozen=True)
class Environment(_Validated):
    """Planar microgravity: g acts along -Y (Sec. 2.2.1); given in G (1 G = 9.80665 m/s^2)."""

    _section = "environment"
    gravity: float = field(default=1.25e-3, metadata={
        "kind": "float", "lo": 0.0, "hi": 10.0, "lo_open": False, "hi_open": False,
        "unit": "G", "bodies": True,
        "doc": "gravity along -Y; a small body's name (ryugu, itokawa, bennu, 67p) is accepted"})
    gravity_x: float = _num(0.0, -1.0, 1.0, unit="G",
                            doc="residual gravity along +X (Sec. 2.2.3: about 1e-5 G on the rig)")

    @property
    def g(self) -> float:
        """Gravity along -Y in m/s^2."""
        return self.gravity * G0

    @property
    def g_x(self) -> float:
        """Gravity along +X in m/s^2."""
        return self.gravity_x * G0


@dataclass(frozen=True)
class Command(_Validated):
    """The motor command of Fig. 1(b): a constant-torque ramp to omega_Md, then constant speed."""

    _section = "command"
    omega_Md: float = _num(4 * math.pi, 0.0, 1e4, unit="rad/s", doc="effective motor speed")
    T_Md: float = _num(0.002, 0.0, 100.0, unit="N m",
                       doc="effective reaction torque; 0 means at omega_Md from the start")
    t_start: float = _num(0.0, 0.0, 1e6, unit="s", doc="motor start time")
    t_brake: float | str = _num_or("none", 0.0, 1e6, unit="s",
                                   doc="start of a braking ramp at -T_Md to rest; none: no"
                                       " braking")
    force_via: str = _choice("m_e", ("m_e", "omega_Md"),
                             doc="how command.F_Md / --force is applied")

    def __post_init__(self) -> None:
        super().__post_init__()
        physical.check_command(self)


@dataclass(frozen=True)
class Sim(_Validated):
    """Fixed-step integration settings."""

    _section = "sim"
    dt: float = _num(1.0e-4, 1e-7, 1e-2, unit="s", doc="time step")
    duration: float = _num(20.0, 0.0, 1e5, lo_open=True, unit="s", doc="simulated time")
    output_dt: float = _num(1.0e-3, 1e-7, 10.0, unit="s",
                            doc="sample interval of the recorded time series")
    settle_time: float = _num(2.0, 0.0, 1e5, unit="s",
                              doc="time after the motor ramp before the analysis window opens")
    drop_height: float = _num(0.0, 0.0, 1.0, unit="m",
                              doc="start this far above the static equilibrium height")
    x0: float = _num(0.0, -1e3, 1e3, unit="m", doc="initial CoM x")
    max_speed: float = _num(5.0, 0.0, 1e6, lo_open=True, unit="m/s",
                            doc="a body faster than this has diverged (hops are cm/s)")
    stop_after_hop: float | str = _num_or("none", 0.0, 1e5, unit="s",
                                          doc="end the run this long after a hop's lift-off;"
                                              " none: never")
    stop_after_landing: float | str = _num_or(
        "none", 0.0, 1e5, unit="s",
        doc="end the run this long after a hop's landing (first touch after a flight of"
            " >= 0.2 s that followed a corner strike); none: never. sim.duration is the cap")

    def __post_init__(self) -> None:
        super().__post_init__()
        physical.check_sim(self)


@dataclass(frozen=True)
class Terrain(_Validated):
    """The ground profile the rods and corners touch (docs/terrain.md); flat is the paper's."""

    _section = "terrain"
    kind: str = _choice("flat", ("flat", "slope", "step", "rough", "profile"),
                        doc="flat: the line y = 0 (the paper); slope: terrain.slope_deg; step:"
                            " terrain.step_height at terrain.step_x; rough: seeded random"
                            " profile; profile: (x, y) points from terrain.file")
    slope_deg: float = _num(0.0, -60.0, 60.0, unit="deg",
                            doc="slope angle, positive uphill toward +X (kind = slope)")
    step_height: float = _num(0.005, -0.5, 0.5, unit="m",
                              doc="height of the step, positive up (kind = step)")
    step_x: float = _num(0.05, -10.0, 10.0, unit="m",
                         doc="x of the step's face, from the start's CoM x = 0 (kind = step)")
    step_width: float = _num(1.0e-3, 1.0e-4, 0.05, unit="m",
                             doc="horizontal run of the step's face: a smooth ramp this wide"
                                 " (kind = step)")
    rms: float = _num(1.0e-3, 0.0, 0.02, unit="m", doc="RMS height of the rough profile")
    correlation_length: float = _num(0.01, 2.0e-4, 1.0, unit="m",
                                     doc="Gaussian correlation length of the rough profile")
    seed: int = _int(0, 0, 2**32 - 1, doc="random seed of the rough profile")
    x_min: float = _num(-0.5, -100.0, 100.0, unit="m",
                        doc="rough profile: the generated ground starts here (straight beyond)")
    x_max: float = _num(2.5, -100.0, 100.0, unit="m",
                        doc="rough profile: the generated ground ends here (straight beyond)")
    file: str = _text("", doc="CSV of x,y points in m, sorted in x (kind = profile)")

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.x_max <= self.x_min:
            raise ConfigError(f"terrain.x_max = {self.x_max!r} is out of range: must be >"
                              f" terrain.x_min = {self.x_min!r} (m)")
        knots = (self.x_max - self.x_min) / (self.correlation_length / 8.0)
        if self.kind == "rough" and knots > 2e6:
            raise ConfigError(f"terrain.correlation_length = {self.correlation_length!r} is out"
                              " of range: the rough profile from terrain.x_min to terrain.x_max"
                              " would need more than 2e6 knots; shorten the extent or lengthen"
                              " the correlation length")


SECTIONS = ("body", "motor", "elastic", "ground", "environment", "command", "sim", "terrain")


@dataclass(frozen=True)
class Config:
    """The whole configuration of one run. Build variants with :meth:`replace`."""

    body: Body = field(default_factory=Body)
    motor: Motor = field(default_factory=Motor)
    elastic: Elastic = field(default_factory=Elastic)
    ground: Ground = field(default_factory=Ground)
    environment: Environment = field(default_factory=Environment)
    command: Command = field(default_factory=Command)
    sim: Sim = field(default_factory=Sim)
    terrain: Terrain = field(default_factory=Terrain)

    def __post_init__(self) -> None:
        for s in SECTIONS:   # a section of the wrong type would fail far from here
            want = type(self).__dataclass_fields__[s].default_factory
            if not isinstance(getattr(self, s), want):  # type: ignore[arg-type]
                raise ConfigError(f"Config.{s} = {_short(getattr(self, s))} has the wrong"
                                  f" type: expected a {want.__name__}")  # type: ignore[union-attr]
        physical.check_geometry(self)
        physical.check_ramp(self)

    # --- derived quantities -------------------------------------------------
    @property
    def F_Md(self) -> float:
        """Effective centrifugal force m_e r_e omega_Md^2 (N), Sec. 3.1.1."""
        return self.motor.m_e * self.motor.r_e * self.command.omega_Md**2

    @property
    def ramp_time(self) -> float:
        """Duration of the constant-torque ramp J_M omega_Md / T_Md (s); 0 when T_Md = 0."""
        if self.command.T_Md == 0.0:
            return 0.0
        return self.motor.J_M * self.command.omega_Md / self.command.T_Md

    @property
    def d_y(self) -> float:
        """Normal ground damping (N s/m), Eq. 25 unless given."""
        return self.ground.damping_y(self.body.M)

    @property
    def rod_roots(self) -> tuple[tuple[float, float], ...]:
        """Rod attachment points r_i relative to the CoM, body frame (m), Eqs. 8-9 and 15."""
        cx, cy = self.body.com_x, self.body.com_y
        return tuple((rx - cx, ry - cy) for rx, ry in self.elastic.roots)

    @property
    def motor_axis(self) -> tuple[float, float]:
        """Motor axis v_M relative to the CoM, body frame (m), Eq. 3."""
        return self.motor.axis_x - self.body.com_x, self.motor.axis_y - self.body.com_y

    @property
    def motor_period(self) -> float:
        """Period of the motor at omega_Md (s); inf when it does not turn."""
        w = self.command.omega_Md
        return 2.0 * math.pi / w if w > 0 else math.inf

    # --- variants -----------------------------------------------------------
    def replace(self, **changes: Any) -> Config:
        """Return a copy with fields changed by dotted key, e.g. ``replace(**{"body.M": 4.0})``.

        ``command.F_Md`` is accepted and applied through ``command.force_via``.
        """
        # All changes at once, command.F_Md last (it reads r_e, m_e and omega_Md): the
        # cross-field checks (mu_ed <= mu_es, the geometry, ...) see the final values only,
        # so changing both fields of a coupled pair never trips on the state in between.
        by_section: dict[str, dict[str, Any]] = {}
        force = None
        for key, value in changes.items():
            section, _, name = key.partition(".")
            if section == "command" and name == "F_Md":
                force = (value,)
                continue
            if section not in SECTIONS or not name:
                raise ConfigError(f"unknown key {key!r}{did_you_mean(key)}: sections are"
                                  f" {', '.join(SECTIONS)}")
            names = {f.name for f in dataclasses.fields(getattr(self, section))}
            if name not in names:
                raise ConfigError(f"unknown key {key!r}{did_you_mean(key)}: {section} has"
                                  f" {', '.join(sorted(names))}")
            by_section.setdefault(section, {})[name] = value
        cfg = self
        if by_section:
            cfg = dataclasses.replace(self, **{
                s: dataclasses.replace(getattr(self, s), **kv) for s, kv in by_section.items()})
        return cfg.with_force(force[0]) if force is not None else cfg

    def with_force(self, F_Md: float) -> Config:
        """Set F_Md (N) as the paper does: through m_e (Sec. 3.1.1) or omega_Md (Sec. 5)."""
        if isinstance(F_Md, bool) or not isinstance(F_Md, numbers.Real):
            raise ConfigError(f"command.F_Md = {_short(F_Md)} is not allowed: expected a finite"
                              " number (N)")
        try:
            finite = math.isfinite(F_Md)
        except OverflowError:   # an int beyond any float (10**400): finite, but out of range
            finite = True
        if not finite:
            raise ConfigError(f"command.F_Md = {_short(F_Md)} is not allowed: expected a finite"
                              " number (N)")
        if F_Md > MAX_F_MD:
            # 1e308 is finite: say what is wrong with it (it used to read "not finite")
            raise ConfigError(f"command.F_Md = {_short(F_Md)} is out of range: must be <="
                              f" {MAX_F_MD:g} (N)")
        if self.command.force_via == "m_e":
            if F_Md <= 0:
                raise ConfigError(f"command.F_Md = {F_Md!r} is out of range: must be > 0 (N) when"
                                  " set through the eccentric mass")
            w = self.command.omega_Md
            if w <= 0:
                raise ConfigError("command.F_Md cannot be set through m_e while command.omega_Md"
                                  " = 0")
            return self.replace(**{"motor.m_e": F_Md / (self.motor.r_e * w * w)})
        if F_Md < 0:
            raise ConfigError(f"command.F_Md = {F_Md!r} is out of range: must be >= 0 (N)")
        mr = self.motor.m_e * self.motor.r_e
        return self.replace(**{"command.omega_Md": math.sqrt(F_Md / mr)})

    # --- plain data ---------------------------------------------------------
    def to_dict(self) -> dict[str, dict[str, Any]]:
        """Nested plain dict (TOML-ready): section -> key -> value."""
        out: dict[str, dict[str, Any]] = {}
        for s in SECTIONS:
            sub = getattr(self, s)
            d = {}
            for f in dataclasses.fields(sub):
                v = getattr(sub, f.name)
                d[f.name] = [list(r) for r in v] if f.name == "roots" else v
            out[s] = d
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any], base: Config | None = None) -> Config:
        """Build from a nested dict; missing keys keep ``base`` (default: :class:`Config`)."""
        cfg = base if base is not None else cls()
        if not isinstance(data, dict):
            raise ConfigError(f"config must be a table of sections, got {type(data).__name__}")
        flat = {}
        for section, table in data.items():
            if section not in SECTIONS:
                hint = did_you_mean(section, SECTIONS)
                raise ConfigError(f"unknown section {section!r}{hint}: sections are"
                                  f" {', '.join(SECTIONS)}")
            if not isinstance(table, dict):
                raise ConfigError(f"section {section!r} must be a table of keys")
            for k, v in table.items():
                flat[f"{section}.{k}"] = v
        return cfg.replace(**flat)   # command.F_Md last, after the force_via it relies on


def config_keys() -> list[str]:
    """Every dotted key a configuration takes (``command.F_Md`` included)."""
    keys = [f"{s}.{f.name}" for s in SECTIONS
            for f in dataclasses.fields(Config.__dataclass_fields__[s].default_factory())]
    return [*keys, "command.F_Md"]


def did_you_mean(key: str, choices: list[str] | tuple[str, ...] | None = None) -> str:
    """``": did you mean 'body.M'?"``-style hint for a mistyped key ('' when none is near)."""
    import difflib

    choices = list(choices) if choices is not None else config_keys()
    lower = {c.lower(): c for c in choices}
    name = key.rpartition(".")[2]
    same_name = [c for c in choices if c.rpartition(".")[2].lower() == name.lower()]
    near = same_name or [lower[m] for m in difflib.get_close_matches(key.lower(), lower, 1, 0.6)]
    return f" (did you mean {near[0]!r}?)" if near else ""


MAX_F_MD = 1.0e4
"""Largest centrifugal force amplitude accepted (N): the Fig. 17 map spans 0-10 N for a
4.32 kg body; 1e4 N is 200 times the body's weight at 1 G."""


def require_config(config: object, where: str) -> Config:
    """``config`` if it is a :class:`Config`, else a TypeError in one sentence that says what
    to pass (``simulate(None)`` or ``simulate("vibration")`` used to fail deep inside with an
    AttributeError)."""
    if isinstance(config, Config):
        return config
    hint = (f"; for a preset use bimodal.preset({config!r})" if isinstance(config, str)
            else "; for a dict use bimodal.Config().replace(**{...}) with dotted keys"
            if isinstance(config, dict) else "")
    raise TypeError(f"{where}: config must be a bimodal.Config (for example"
                    f" bimodal.vibration_preset()), not {type(config).__name__}{hint}")


# the presets live in .presets; they are re-exported here, where most callers find them
from .presets import HOP_AFTER_LANDING as HOP_AFTER_LANDING  # noqa: E402
from .presets import HOP_CAP as HOP_CAP  # noqa: E402
from .presets import PRESETS as PRESETS  # noqa: E402
from .presets import hopping_preset as hopping_preset  # noqa: E402
from .presets import preset as preset  # noqa: E402
from .presets import presets_digest as presets_digest  # noqa: E402
from .presets import vibration_preset as vibration_preset  # noqa: E402
