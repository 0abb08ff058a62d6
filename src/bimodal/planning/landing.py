"""Landing attitude control: the eccentric motor's rotor as a reaction wheel in flight.

In flight the only actuator is the motor. No external torque acts about the robot's true
centre of mass G (gravity is uniform and acts there), so the angular momentum about G is
conserved, and changing the rotor's speed hands angular momentum between rotor and body.
From the kinetic energy of docs/model.md ("Eccentric weight"),

    T = 1/2 M |C'|^2 + 1/2 (I - J_M) w^2 + 1/2 J_M Omega^2 + s Omega (C'.u_p + w (v.u)),

with w = theta', Omega = w + omega_M, s = m_e r_e, v = R(theta) v_M and
G = C + (s / M) u, the angular momentum about G is (the C' terms cancel)

    L_G = (I + 2 s (v.u) - s^2 / M) w + (J_M + s (v.u) - s^2 / M) omega_M.        (L)

So at a fixed L_G a change of rotor speed d omega_M changes the body's rate by

    dw = -(J_M + s (v.u) - s^2 / M) / (I + 2 s (v.u) - s^2 / M) d omega_M,

whose mean over a turn of the weight (v.u averages to zero) is
-(J_M - s^2 / M) / (I - s^2 / M) (:func:`rate_per_rotor_speed`): 0.0163 rad/s per rad/s on
the hopping preset's robot, so stopping its rotor from 157 rad/s turns the body by
2.56 rad/s the other way (counter-clockwise: the rotor turns counter-clockwise).

**The controller** (:class:`LandingControl`, :func:`controlled_hop`). Every ``period`` s of
a flight (no corner and no rod tip on the ground) it measures the attitude theta, the rate
w, the rotor speed omega_M and the height, computes L_G by (L), the time left to touch-down
(the CoM falling ballistically to its rest height above the ground under it) and asks for
a body rate that brings the attitude to upright on the local ground (theta = ground angle
+ 2 pi k, the nearest k; the ground's tangent under the CoM, or with ``ground_window`` the
least-squares line of the ground over that width, which on rough ground is what the body
stands on) with a time constant of a quarter of the time left (clipped to
``tau_min``-``tau_max``)::

    w_des = -wrap(theta - theta_up) / tau,
    omega_cmd = (L_G - (I - s^2/M) w_des) / (J_M - s^2/M),  clipped to [0, omega_max],

a command the motor follows at ``T_max`` (its ramp and braking torque). On the ground it
brakes the rotor to rest at ``ground_T`` (a gentle torque: braking is a reaction torque
the contacts must hold); a later flight (a bounce) is controlled again.

Limits: the rotor turns one way only (omega_M >= 0), so the reachable body rates are
(L_G - (J_M - s^2/M) omega_M) / (I - s^2/M) for omega_M in [0, omega_max]; a
body that must turn faster than that cannot be brought upright. The rotor at landing
holds the angular momentum the body does not, so it lands spinning (its eccentric force
s omega_M^2 shakes the robot on the ground until the gentle brake has stopped it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from bimodal.core import layout as L
from bimodal.model.params import Config, ConfigError
from bimodal.simulation.simulator import MotorCommand, SimState, Simulator

__all__ = ["LandingControl", "LandingRecord", "angular_momentum_G", "controlled_hop",
           "flight_command", "landing_ground", "rate_for_rotor_speed", "rate_per_rotor_speed",
           "rotor_speed_for_rate", "time_to_touchdown"]


def _s(config: Config) -> float:
    return config.motor.m_e * config.motor.r_e


def _vu(config: Config, theta: float, theta_M: float) -> float:
    """v.u: the motor axis offset (world frame) along the eccentric weight's direction (m)."""
    ax, ay = config.motor_axis
    phi = theta + theta_M
    c, sn = math.cos(theta), math.sin(theta)
    return (ax * c - ay * sn) * math.cos(phi) + (ax * sn + ay * c) * math.sin(phi)


def angular_momentum_G(config: Config, state: SimState) -> float:
    """Angular momentum of body, rotor and eccentric weight about the true CoM (N m s),
    Eq. (L) of the module docstring, from the state's attitude, rate and rotor speed."""
    s, m = _s(config), config.body.M
    vu = _vu(config, state.theta, float(state.q[L.Q_THM]))
    w = state.velocity[2]
    wm = state.omega_M
    return ((config.body.I + 2.0 * s * vu - s * s / m) * w
            + (config.motor.J_M + s * vu - s * s / m) * wm)


def rate_per_rotor_speed(config: Config, vu: float = 0.0) -> float:
    """dw / d omega_M at a fixed angular momentum about the true CoM (dimensionless,
    negative): -(J_M + s vu - s^2/M) / (I + 2 s vu - s^2/M); ``vu`` = 0 is its mean over a
    turn of the eccentric weight."""
    s, m = _s(config), config.body.M
    return -(config.motor.J_M + s * vu - s * s / m) / (config.body.I + 2.0 * s * vu - s * s / m)


def rotor_speed_for_rate(config: Config, L_G: float, rate: float) -> float:
    """The rotor speed (rad/s) at which the body turns at ``rate`` (rad/s) with angular
    momentum ``L_G`` about the true CoM (mean over a turn of the weight; unclipped)."""
    s, m = _s(config), config.body.M
    return (L_G - (config.body.I - s * s / m) * rate) / (config.motor.J_M - s * s / m)


def rate_for_rotor_speed(config: Config, L_G: float, omega_M: float) -> float:
    """The body's rate (rad/s) at rotor speed ``omega_M`` with angular momentum ``L_G``
    about the true CoM (mean over a turn of the weight): the inverse of
    :func:`rotor_speed_for_rate`."""
    s, m = _s(config), config.body.M
    return (L_G - (config.motor.J_M - s * s / m) * omega_M) / (config.body.I - s * s / m)


FLIP_ANGLE = 0.3
"""An attitude error beyond this (rad) that the body cannot turn to (the rate it needs has
a sign no rotor speed gives) is approached the other way round, through a turn."""
RATE_EPS = 0.05
"""Body rates (rad/s) smaller than this do not count as a direction the body can turn."""


def wrap(a: float) -> float:
    """An angle modulo a turn, in [-pi, pi)."""
    return float(np.remainder(a + math.pi, 2.0 * math.pi) - math.pi)


@dataclass(frozen=True)
class LandingControl:
    """Parameters of the in-flight attitude controller (module docstring).

    ``T_max`` (N m) and ``omega_max`` (rad/s) bound the motor: None takes the hop's own
    T_Md and omega_Md. ``rest_height`` (m): the CoM's height above the ground at
    touch-down for the time-to-go (None: the height at the start of the hop). A new speed
    within ``deadband`` (rad/s) of the one in force is not commanded: the body's attitude
    wobbles with the eccentric weight's turn (about 5e-4 rad on the preset), and following
    it re-spins the rotor every period (measured on the preset's hop: +-0.15 rad/s of
    command at the weight's period, 1.4 J of positive work in one flight). ``ground_T``
    (N m): the brake on the ground. ``respin``: in a flight after the first touch-down (a
    bounce) the rotor may be sped up again to hold the attitude (True) or only held or
    slowed (False: the command is capped at the rotor's present speed).
    ``ground_window`` (m): upright is taken on the least-squares line of the ground over
    this width (0: the ground's tangent at one point; on 2 mm RMS rough ground with a 10 mm
    correlation length the tangent's angle has an RMS of 0.26 rad, the line over the body's
    0.15 m width 0.015 rad). ``aim_landing``: the ground is taken under the CoM's predicted
    touch-down point (x + x' t_go, the time left to touch-down from the present height),
    not under its present x.
    """

    period: float = 0.02
    deadband: float = 0.5
    tau_min: float = 0.25
    tau_max: float = 2.0
    ground_T: float = 1.5e-3
    respin: bool = True
    ground_window: float = 0.0
    aim_landing: bool = False
    T_max: float | None = None
    omega_max: float | None = None
    rest_height: float | None = None

    def __post_init__(self) -> None:
        if not (isinstance(self.ground_window, int | float)
                and math.isfinite(self.ground_window) and 0.0 <= self.ground_window <= 1.0):
            raise ConfigError(f"LandingControl.ground_window = {self.ground_window!r} is not"
                              " allowed: expected 0 <= ground_window <= 1 m")
        for name in ("period", "deadband", "tau_min", "tau_max", "ground_T"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ConfigError(f"LandingControl.{name} = {v!r} is not allowed: expected a"
                                  " positive number")
        for name in ("respin", "aim_landing"):
            if not isinstance(getattr(self, name), bool):
                raise ConfigError(f"LandingControl.{name} = {getattr(self, name)!r} is not"
                                  " allowed: expected True or False")
        if self.tau_min > self.tau_max:
            raise ConfigError(f"LandingControl.tau_min = {self.tau_min!r} is above tau_max ="
                              f" {self.tau_max!r}")


@dataclass
class LandingRecord:
    """What a controlled hop did: lift-off and first touch-down (time, attitude, rate and
    rotor speed), and when the rotor stopped on the ground (``t_stopped``)."""

    lifted: bool = False
    t_liftoff: float = math.nan
    theta_liftoff: float = math.nan
    rate_liftoff: float = math.nan
    omega_M_liftoff: float = math.nan
    L_G_liftoff: float = math.nan
    t_touchdown: float = math.nan
    t_stopped: float = math.nan
    theta_touchdown: float = math.nan
    rate_touchdown: float = math.nan
    omega_M_touchdown: float = math.nan
    flights: int = 0
    commands: list[tuple[float, float]] = field(default_factory=list, repr=False)


def _airborne(state: SimState) -> bool:
    return bool((state.rod_contact == 0).all() and (state.corner_contact == 0).all())


def _ground(config: Config, x: float) -> tuple[float, float]:
    """(height, angle) of the ground under x."""
    t = config.terrain
    if t.kind == "flat":
        return 0.0, 0.0
    from bimodal.model.terrain import ground_angle, heights

    return float(heights(t, np.array([x]))[0]), float(ground_angle(t, x))


def _ground_line(config: Config, x: float, window: float) -> tuple[float, float]:
    """(height, angle) at x of the least-squares line of the ground over ``window`` m
    centred on x (the tangent at x when ``window`` is 0)."""
    if window <= 0.0 or config.terrain.kind == "flat":
        return _ground(config, x)
    from bimodal.model.terrain import heights

    u = np.linspace(x - 0.5 * window, x + 0.5 * window, 21)
    slope, h0 = np.polyfit(u - x, heights(config.terrain, u), 1)
    return float(h0), math.atan(float(slope))


def _fall_time(config: Config, state: SimState, h: float, rest_height: float) -> float:
    g = config.environment.g
    dy = state.y - (h + rest_height)
    vy = state.velocity[1]
    if g <= 0.0:
        return math.inf if vy >= 0 else max(dy, 0.0) / -vy
    disc = vy * vy + 2.0 * g * dy
    return max((vy + math.sqrt(disc)) / g, 0.0) if disc > 0 else 0.0


def time_to_touchdown(config: Config, state: SimState, rest_height: float) -> float:
    """Seconds until the CoM, falling ballistically, is ``rest_height`` above the ground
    under its present x (0 when it already is below)."""
    h, _ = _ground(config, state.x)
    return _fall_time(config, state, h, rest_height)


def landing_ground(config: Config, state: SimState, ctl: LandingControl,
                   rest_height: float) -> tuple[float, float, float]:
    """(time to touch-down s, ground height m, ground angle rad) the controller aims at:
    under the present x or the predicted touch-down point (``ctl.aim_landing``, two
    fixed-point passes), on the ground's line over ``ctl.ground_window``."""
    x = state.x
    h, a = _ground_line(config, x, ctl.ground_window)
    t = _fall_time(config, state, h, rest_height)
    if ctl.aim_landing:
        for _ in range(2):
            if not math.isfinite(t):
                break
            h, a = _ground_line(config, state.x + state.velocity[0] * t, ctl.ground_window)
            t = _fall_time(config, state, h, rest_height)
    return t, h, a


def flight_command(config: Config, state: SimState, ctl: LandingControl, omega_max: float,
                   T_max: float, rest_height: float) -> MotorCommand:
    """The motor command for one control period in flight (module docstring)."""
    L_G = angular_momentum_G(config, state)
    t_go, _, up = landing_ground(config, state, ctl, rest_height)
    e = wrap(state.theta - up)
    # the body rates the rotor's speeds [0, omega_max] allow: turn the other way round to
    # the next upright when the nearest one needs a rate of a sign it cannot have
    w_lo = rate_for_rotor_speed(config, L_G, omega_max)
    w_hi = rate_for_rotor_speed(config, L_G, 0.0)
    if e < -FLIP_ANGLE and w_hi < RATE_EPS:
        e += 2.0 * math.pi
    elif e > FLIP_ANGLE and w_lo > -RATE_EPS:
        e -= 2.0 * math.pi
    tau = min(max(0.25 * t_go, ctl.tau_min), ctl.tau_max)
    w_cmd = rotor_speed_for_rate(config, L_G, -e / tau)
    w_cmd = min(max(w_cmd, 0.0), omega_max)
    if w_cmd <= 0.0:
        return MotorCommand(brake=True, T_Md=T_max)
    return MotorCommand(omega_Md=w_cmd, T_Md=T_max)


def controlled_hop(sim: Simulator, F: float, T: float, t_brake: float, settle: float,
                   ctl: LandingControl | None = None, lift_wait: float = 2.0,
                   max_time: float = 60.0) -> LandingRecord:
    """A hop segment from rest with the landing controller: the ramp at (F, T) for
    ``t_brake`` s and then the speed held until lift-off (at most ``lift_wait`` s more:
    without a lift-off the rotor is braked at T, as an uncontrolled segment); in flight the
    controller of :class:`LandingControl`; on the ground the rotor braked at ``ground_T``.
    Ends ``settle`` s after the rotor has stopped on the ground with the body at rest (or
    after ``max_time`` s). Deterministic: the same state and arguments give the same run."""
    from bimodal.planning.executor import _settle
    from bimodal.planning.surrogate import omega_of, stop_time

    ctl = ctl or LandingControl()
    cfg = sim.config
    omega_max = ctl.omega_max if ctl.omega_max is not None else omega_of(cfg, F)
    T_max = ctl.T_max if ctl.T_max is not None else T
    if ctl.rest_height is not None:
        rest_h = ctl.rest_height
    else:
        h0, _ = _ground_line(cfg, sim.state.x, ctl.ground_window)
        rest_h = sim.state.y - h0
    rec = LandingRecord()
    t0 = sim.t
    dt = ctl.period
    st = sim.step(t_brake, MotorCommand(F_Md=F, T_Md=T)) if t_brake > 0 else sim.state
    # hold the speed until lift-off
    while not _airborne(st) and sim.t < t0 + t_brake + lift_wait:
        st = sim.step(dt)
    if not _airborne(st):
        sim.step(stop_time(cfg, F, T, t_brake) + settle, MotorCommand(brake=True, T_Md=T))
        _settle(sim)
        return rec
    rec.lifted = True
    rec.t_liftoff, rec.theta_liftoff = st.t, st.theta
    rec.rate_liftoff, rec.omega_M_liftoff = st.velocity[2], st.omega_M
    rec.L_G_liftoff = angular_momentum_G(cfg, st)
    air = True
    rec.flights = 1
    ground_cmd = MotorCommand(brake=True, T_Md=ctl.ground_T)
    held = math.nan     # the speed commanded in flight and still in force
    while sim.t < t0 + max_time:
        if air:
            cap = omega_max
            if not ctl.respin and not math.isnan(rec.t_touchdown):
                cap = min(omega_max, max(st.omega_M, 0.0))
            cmd = flight_command(cfg, st, ctl, cap, T_max, rest_h)
            w = cmd.speed(cfg)
            if abs(w - held) < ctl.deadband:
                cmd = None
            else:
                held = w
                rec.commands.append((st.t, w))
            st = sim.step(dt, cmd)
        else:
            held = math.nan
            st = sim.step(dt, ground_cmd)
        now = _airborne(st)
        if air and not now and math.isnan(rec.t_touchdown):
            rec.t_touchdown, rec.theta_touchdown = st.t, st.theta
            rec.rate_touchdown, rec.omega_M_touchdown = st.velocity[2], st.omega_M
        if now and not air:
            rec.flights += 1
        air = now
        if not air and st.omega_M <= 0.0:
            rec.t_stopped = st.t
            break
    sim.step(settle, ground_cmd)
    _settle(sim)
    return rec
