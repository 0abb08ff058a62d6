"""Cross-field checks of a configuration: the couplings a single field's range cannot express.

Each field of :mod:`.params` carries its own physical range; this module checks the pairs
(and groups) that only make sense together: kinetic friction at most static friction, the
brake after the start, the CoM, the motor axis with the eccentric weight's circle and every
rod root inside the body, and a run long enough to record two samples. Every message names
the field, its value and the allowed range, on one line (:class:`~bimodal.errors.ConfigError`).

Layer 2: called from the sections' and :class:`~.params.Config`'s ``__post_init__``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from bimodal.errors import ConfigError

if TYPE_CHECKING:
    from .params import Command, Config, Ground, Sim

COUPLINGS = (
    "`ground.mu_ed` <= `ground.mu_es` and `elastic.mu_d` <= `elastic.mu_s` (kinetic friction"
    " at most static)",
    "`command.t_brake` >= `command.t_start` (or `none`)",
    "`sim.duration` >= `sim.dt` and >= `sim.output_dt` (at least one step, two samples)",
    "|`body.com_x`| < `body.width`/2 and |`body.com_y`| < `body.height`/2 (the CoM inside"
    " the body)",
    "|`motor.axis_x`| + `motor.r_e` <= `body.width`/2, |`motor.axis_y`| + `motor.r_e` <="
    " `body.height`/2 (the eccentric weight's circle inside the body)",
    "every root of `elastic.roots` inside or on the body: |x| <= `body.width`/2, |y| <="
    " `body.height`/2",
    "`command.T_Md` = 0 or a motor ramp `motor.J_M` `command.omega_Md` / `command.T_Md` of at"
    " most 1e5 s",
)
"""The cross-field rules, as docs/config.md lists them (``bimodal config docs``)."""

MAX_RAMP = 1.0e5
"""Longest motor ramp J_M omega_Md / T_Md (s): the longest run (sim.duration's bound). A
T_Md of 5e-324 N m made it infinite, and the step count an OverflowError."""

ROOT_TOL = 1e-9
"""A rod root may sit this far outside the square (m): roots are written on its surface."""


def _at_most(name: str, value: float, other: str, limit: float, unit: str) -> None:
    if value > limit:
        raise ConfigError(f"{name} = {value!r} is out of range: must be <= {other} ="
                          f" {limit!r} ({unit}; set both in one --set list or replace call)")


def check_ground(g: Ground) -> None:
    """Corner friction: the kinetic coefficient cannot exceed the static one."""
    _at_most("ground.mu_ed", g.mu_ed, "ground.mu_es", g.mu_es, "-")


def check_command(c: Command) -> None:
    """A braking ramp cannot start before the motor does."""
    if c.t_brake != "none" and c.t_brake < c.t_start:
        raise ConfigError(f"command.t_brake = {c.t_brake!r} is out of range: must be >="
                          f" command.t_start = {c.t_start!r} (s), or none")


def check_sim(s: Sim) -> None:
    """A run records at least two samples (t = 0 and one more): duration >= dt, output_dt."""
    if s.duration < s.dt:
        raise ConfigError(f"sim.duration = {s.duration!r} is out of range: must be >= sim.dt ="
                          f" {s.dt!r} (s; a run takes at least one step)")
    if s.duration < s.output_dt:
        raise ConfigError(f"sim.duration = {s.duration!r} is out of range: must be >="
                          f" sim.output_dt = {s.output_dt!r} (s; a run records at least two"
                          " samples)")


def check_geometry(cfg: Config) -> None:
    """The CoM strictly inside the square, the eccentric weight's circle (radius r_e about
    the motor axis) inside it, every rod root inside or on it."""
    b, m = cfg.body, cfg.motor
    hw, hh = 0.5 * b.width, 0.5 * b.height
    for name, value, half, side in (("body.com_x", b.com_x, hw, "body.width"),
                                    ("body.com_y", b.com_y, hh, "body.height")):
        if not abs(value) < half:
            raise ConfigError(f"{name} = {value!r} puts the CoM outside the body: must be"
                              f" between {-half:.6g} and {half:.6g}, exclusive (m; half of"
                              f" {side} = {2 * half:g})")
    for name, value, half, side in (("motor.axis_x", m.axis_x, hw, "body.width"),
                                    ("motor.axis_y", m.axis_y, hh, "body.height")):
        lim = half - m.r_e
        if lim < 0:
            raise ConfigError(f"motor.r_e = {m.r_e!r} is out of range: the eccentric weight's"
                              f" circle must fit in the body, r_e <= {half:.6g} (m; half of"
                              f" {side} = {2 * half:g})")
        if abs(value) > lim:
            raise ConfigError(f"{name} = {value!r} puts the eccentric weight outside the body:"
                              f" must be between {-lim:.6g} and {lim:.6g} (m; half of {side}"
                              f" minus motor.r_e = {m.r_e:g})")
    for i, (x, y) in enumerate(cfg.elastic.roots):
        if abs(x) > hw + ROOT_TOL or abs(y) > hh + ROOT_TOL:
            raise ConfigError(f"elastic.roots[{i}] = [{x!r}, {y!r}] lies outside the body: must"
                              f" have |x| <= {hw:.6g} and |y| <= {hh:.6g} (m; half of body.width"
                              " and body.height)")


def check_ramp(cfg: Config) -> None:
    """The motor ramp J_M omega_Md / T_Md (Fig. 1(b)) lasts at most :data:`MAX_RAMP`."""
    T, w, J = cfg.command.T_Md, cfg.command.omega_Md, cfg.motor.J_M
    if T > 0.0 and not J * w / T <= MAX_RAMP:
        raise ConfigError(f"command.T_Md = {T!r} is out of range: the motor ramp J_M omega_Md /"
                          f" T_Md would last {J * w / T:.3g} s; must be 0 (no ramp) or >="
                          f" {J * w / MAX_RAMP:.3g} (N m; a ramp of at most {MAX_RAMP:g} s)")
