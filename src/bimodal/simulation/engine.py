"""Run the model: pack a :class:`~bimodal.model.params.Config` for the compiled core, start from
the static equilibrium, integrate, and wrap the output in a :class:`SimulationResult`.

This is the one place where the typed configuration meets the plain arrays of
:mod:`bimodal.core`; units are already SI in the config (gravity is converted
from G here, once).
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal, overload

import numpy as np

from bimodal.core import layout as L
from bimodal.core.integrator import run as core_run
from bimodal.core.rod import natural_tip, root_position, tip_force
from bimodal.core.statics import rest_wrench
from bimodal.core.terrain import height
from bimodal.errors import ConvergenceError, SimulationError
from bimodal.model.params import Config, ConfigError, require_config
from bimodal.model.registry import code
from bimodal.model.terrain import build_terrain

from .chunked import run
from .result import SimulationResult
from .run_arrays import RunArrays
from .steady import SteadyStop, continue_run

DT_TESTED = (2.5e-5, 1.0e-4)
"""Range of sim.dt (s) that the convergence tests cover (docs/model.md, "Convergence")."""


class AccuracyWarning(UserWarning):
    """A setting outside the range in which the results were checked for convergence."""


def accuracy_warnings(config: Config) -> list[str]:
    """One-line warnings for settings outside the tested range (empty when none)."""
    dt = config.sim.dt
    lo, hi = DT_TESTED
    if dt > hi:
        return [f"sim.dt = {dt:g} s is above the range the convergence tests cover"
                f" ({lo:g} to {hi:g} s): results may change with the step; use sim.dt <= {hi:g}"]
    return []


class SimulationDiverged(SimulationError):
    """The integration produced an impossible state; ``result`` holds what was computed."""

    def __init__(self, message: str, result: SimulationResult, time: float):
        super().__init__(message)
        self.result = result
        self.time = time


@dataclass(frozen=True)
class CoreInputs:
    """The arrays the compiled core takes (layout in :mod:`bimodal.core.layout`)."""

    p: np.ndarray
    rods: np.ndarray
    corners: np.ndarray
    prof: np.ndarray
    """Ground profile knots (:mod:`bimodal.model.terrain`); unused on flat ground and slopes.
    No default: a copy of the inputs that left it out ran the rod tips on flat ground over a
    profile (the Simulator did, issue 24); change a copy with ``dataclasses.replace``."""


def pack(config: Config) -> CoreInputs:
    """Flatten a configuration into the core's parameter arrays (SI units)."""
    b, m, e, g, env, c, s = (config.body, config.motor, config.elastic, config.ground,
                             config.environment, config.command, config.sim)
    p = np.zeros(L.NP)
    p[L.P_M] = b.M
    p[L.P_I] = b.I
    p[L.P_G] = env.g
    p[L.P_GX] = env.g_x
    p[L.P_MERE] = m.m_e * m.r_e
    p[L.P_JM] = m.J_M
    p[L.P_AXX], p[L.P_AXY] = config.motor_axis
    p[L.P_THM0] = m.theta_M0
    p[L.P_WD] = c.omega_Md
    p[L.P_TMD] = c.T_Md
    p[L.P_TSTART] = c.t_start
    p[L.P_TBRAKE] = -1.0 if c.t_brake == "none" else c.t_brake  # < 0: no braking
    p[L.P_KY] = g.k_y
    p[L.P_DY] = config.d_y
    p[L.P_KX] = g.k_x
    p[L.P_DX] = g.d_x
    p[L.P_MUES] = g.mu_es
    p[L.P_MUED] = g.mu_ed
    p[L.P_DT] = s.dt
    p[L.P_MOTOR] = code("motor.model", m.model)
    p[L.P_KT] = m.K_T
    p[L.P_RM] = m.R_M
    p[L.P_VMAX] = m.V_max
    p[L.P_KP] = m.kp
    p[L.P_KI] = m.ki
    p[L.P_KD] = m.kd
    p[L.P_CTRL_DT] = 1.0 / m.control_rate
    p[L.P_VLIMIT] = s.max_speed
    p[L.P_STOPHOP] = -1.0 if s.stop_after_hop == "none" else s.stop_after_hop  # < 0: never
    p[L.P_STOPLAND] = -1.0 if s.stop_after_landing == "none" else s.stop_after_landing
    p[L.P_INERTIAL] = code("motor.inertial_force", m.inertial_force)
    p[L.P_RLOAD] = code("motor.rotor_load", m.rotor_load)
    p[L.P_CSLIP] = code("ground.corner_slip", g.corner_slip)
    rods = np.zeros((e.n, L.NRP))
    for i, (rx, ry) in enumerate(config.rod_roots):
        rods[i, L.R_RX] = rx
        rods[i, L.R_RY] = ry
        rods[i, L.R_H0] = e.h0
        rods[i, L.R_PHI0] = e.phi0
        rods[i, L.R_K1] = e.k1
        rods[i, L.R_D1] = e.d1
        rods[i, L.R_K2] = e.k2
        rods[i, L.R_D2] = e.d2
        rods[i, L.R_MUS] = e.mu_s
        rods[i, L.R_MUD] = e.mu_d
        # the printed rod is inextensible: a stiff penalty; the wire its own EA/h0
        rods[i, L.R_KA] = e.k_rigid if e.rod == "inextensible" else e.k_a
        rods[i, L.R_FRIC] = code("elastic.friction", e.friction)
        rods[i, L.R_CAP] = e.apparent_cap
        rods[i, L.R_C0] = math.cos(e.phi0)
        rods[i, L.R_S0] = math.sin(e.phi0)
    corners = np.array(b.corners, dtype=np.float64)
    ground = build_terrain(config.terrain)
    for i, v in ground.params.items():
        p[i] = v
    return CoreInputs(p, rods, corners, ground.prof)


# --- initial state ---------------------------------------------------------------

def _lowest_rest_height(config: Config, th: float) -> float:
    """CoM height at which the lowest natural rod tip or corner just touches the ground."""
    e = config.elastic
    heights = []
    for rx, ry in config.rod_roots:
        _, ny = natural_tip(0.0, 0.0, th, rx, ry, e.h0, e.phi0)
        heights.append(-ny)
    c, s = math.cos(th), math.sin(th)
    for cx, cy in config.body.corners:
        heights.append(-(cx * s + cy * c))
    return max(heights)


def _residual(z: np.ndarray, tips: list[tuple[int, float]], inp: CoreInputs, config: Config,
              b_guess: np.ndarray, g: float, g_x: float) -> tuple[np.ndarray, np.ndarray]:
    """Scaled net force and moment at rest at pose z, from the core's rest balance."""
    tip_rod = np.array([i for i, _ in tips], dtype=np.int64)
    tip_px = np.array([px for _, px in tips], dtype=np.float64)
    bs = b_guess.copy()
    fx, fy, tq, ok = rest_wrench(inp.p, inp.rods, inp.corners, float(z[0]), float(z[1]),
                                 float(z[2]), config.motor.theta_M0, g, g_x, tip_rod, tip_px,
                                 b_guess, bs, inp.prof)
    if not ok:
        raise ConfigError("the static equilibrium puts a rod root below the ground: check"
                          " elastic.roots, elastic.h0 and elastic.phi0")
    scale = config.body.M * max(g, 1e-9)
    return np.array([fx / scale, fy / scale, tq / (scale * 0.1)]), bs


FORCE_FLOOR = 1e-12
"""Net force (N) below which the rest balance counts as solved whatever the weight: the
knee solve inside it leaves about 2e-13 N, which at 1e-7 G is 3e-8 of the weight, above
the relative tolerance (1e-8) the solve uses at ordinary gravity."""


def _finite_or_fail(values: np.ndarray, what: str) -> None:
    # a NaN reaching lstsq makes LAPACK print on stdout and may never return
    if not np.all(np.isfinite(values)):
        raise ConvergenceError(f"the static equilibrium met a non-finite {what}: check the rod"
                               " and body parameters (elastic.h0, elastic.k1, elastic.k2,"
                               " body.M, body.I)")


K_SOFT = 1.0e6
"""Axial stiffness (N/m) up to which the rest balance is solved directly. A stiffer rod
(the inextensible default) is solved by continuation in k_a from this value, a decade a
step: from the level start every rod is straight, where an inextensible rod's stiffness
along its chord diverges (as 1 / sin^2 b), and Newton's iterates at k_a >= 1e9 jumped
between a straight and a bent knee without converging."""


def _force_noise(inp: CoreInputs, config: Config) -> float:
    """Net force (N) the rest balance can resolve: a rod's axial force is k_a times the
    difference of lengths of about the body's size, which carry round-off of about eps
    times that size; never below :data:`FORCE_FLOOR`."""
    size = max(config.body.width, config.body.height, config.elastic.h0)
    k_a = float(inp.rods[:, L.R_KA].max()) if inp.rods.size else 0.0
    return max(FORCE_FLOOR, 16.0 * k_a * float(np.finfo(float).eps) * size)


def _newton(z, b_guess, tips, inp, config, g, g_x):
    """Newton's method on the static balance from z; returns (z, knee angles, |residual|),
    the residual 0 once the net force is below what round-off lets the balance resolve
    (:func:`_force_noise`, at least :data:`FORCE_FLOOR`). Stiff rods go by continuation
    in their axial stiffness (:data:`K_SOFT`)."""
    k_a = inp.rods[:, L.R_KA]
    top = float(k_a.max()) if k_a.size else 0.0
    if top <= K_SOFT:
        return _newton_at(z, b_guess, tips, inp, config, g, g_x)
    steps = int(math.ceil(math.log10(top / K_SOFT))) + 1
    res = math.inf
    for k in np.geomspace(K_SOFT, top, steps):
        soft = dataclasses.replace(inp, rods=inp.rods.copy())
        soft.rods[:, L.R_KA] = np.minimum(k_a, k)
        z, b_guess, res = _newton_at(z, b_guess, tips, soft, config, g, g_x)
        if res > 1e-8:
            break   # the caller's continuation in gravity takes over
    return z, b_guess, res


def _newton_at(z, b_guess, tips, inp, config, g, g_x):
    """:func:`_newton` at the rods' own stiffness."""
    r, b_guess = _residual(z, tips, inp, config, b_guess, g, g_x)
    _finite_or_fail(r, "force")
    for _ in range(60):
        jac = np.empty((3, 3))
        for j, hstep in enumerate((1e-8, 1e-8, 1e-7)):
            zp = z.copy()
            zp[j] += hstep
            rp_, _ = _residual(zp, tips, inp, config, b_guess, g, g_x)
            jac[:, j] = (rp_ - r) / hstep
        _finite_or_fail(jac, "stiffness")
        dz = np.linalg.lstsq(jac, -r, rcond=None)[0]
        # plain Newton, steps clipped: the rods stiffen steeply once they carry load
        z = z + np.clip(dz, [-1e-3, -1e-3, -1e-2], [1e-3, 1e-3, 1e-2])
        r, b_guess = _residual(z, tips, inp, config, b_guess, g, g_x)
        _finite_or_fail(r, "force")
        if np.linalg.norm(r) < 1e-11:
            break
    res = float(np.linalg.norm(r))
    scale = config.body.M * max(g, 1e-9)   # as in _residual
    return z, b_guess, 0.0 if res * scale < _force_noise(inp, config) else res


def static_equilibrium(config: Config, inp: CoreInputs | None = None) -> dict:
    """Body pose at rest on its stuck rod tips (net force and moment zero).

    The tips are planted where they first touch when the level body is lowered;
    then (x, y, theta) are solved by Newton's method so that the rods carry the
    weight (docs/model.md, "initial state"). Returns x, y, theta, tips (rod index
    -> tip x) and the knee angles.
    """
    inp = inp or pack(config)
    if config.terrain.kind != "flat":
        from .terrain_rest import static_equilibrium_on_terrain

        return static_equilibrium_on_terrain(config, inp, _newton)
    e = config.elastic
    y0 = _lowest_rest_height(config, 0.0)
    tips = []
    for i, (rx, ry) in enumerate(config.rod_roots):
        nx, ny = natural_tip(0.0, y0, 0.0, rx, ry, e.h0, e.phi0)
        if ny <= 1e-9:
            tips.append((i, nx))
    b_guess = np.zeros(e.n)
    z = np.array([0.0, y0, 0.0])
    if config.environment.g <= 0.0 and config.environment.g_x == 0.0:
        return {"x": 0.0, "y": y0, "theta": 0.0, "tips": dict(tips), "b": b_guess}
    if not tips:
        raise ConfigError("no rod tip reaches the ground at rest (a corner is lower): check"
                          " elastic.roots, elastic.h0 and elastic.phi0")
    g, g_x = config.environment.g, config.environment.g_x
    z1, b1, res = _newton(z, b_guess, tips, inp, config, g, g_x)
    if res > 1e-8:
        # continuation in gravity: the rods' force rises steeply with compression, so walk
        # the load up from a small fraction, each solve starting from the last
        for frac in np.geomspace(0.01, 1.0, 15):
            z, b_guess, res = _newton(z, b_guess, tips, inp, config, g * frac, g_x * frac)
        z1, b1 = z, b_guess
    if res > 1e-8:
        raise ConvergenceError(f"the static equilibrium did not converge (residual {res:.3g});"
                          " check the rod and body parameters, and whether the rods can carry"
                          f" environment.gravity = {config.environment.gravity:g} G")
    z, b_guess = z1, b1
    return {"x": float(z[0]), "y": float(z[1]), "theta": float(z[2]), "tips": dict(tips),
            "b": b_guess}


_COMMAND_SLOTS = [L.P_WD, L.P_TMD, L.P_TSTART, L.P_TBRAKE, L.P_STOPHOP, L.P_STOPLAND]
"""Slots of ``p`` the rest balance never reads: a map's cells differ in them only."""

_REST_CACHE: dict[tuple, dict] = {}
_REST_CACHE_SIZE = 256


def _rest(config: Config, inp: CoreInputs) -> dict:
    """:func:`static_equilibrium`, remembered per process for flat ground: a sweep's cells
    differ in the motor command, which the rest balance does not read, so a map of 441 x 8
    runs has 8 equilibria (the Newton solve is the same computation, so the same numbers)."""
    if config.terrain.kind != "flat":
        return static_equilibrium(config, inp)
    p = inp.p.copy()
    p[_COMMAND_SLOTS] = 0.0
    e, b, env = config.elastic, config.body, config.environment
    key = (p.tobytes(), inp.rods.tobytes(), inp.corners.tobytes(), inp.prof.tobytes(),
           e.n, e.h0, e.phi0, tuple(map(tuple, config.rod_roots)),
           tuple(map(tuple, b.corners)), b.M, env.g, env.g_x, env.gravity,
           config.motor.theta_M0)
    eq = _REST_CACHE.get(key)
    if eq is None:
        if len(_REST_CACHE) >= _REST_CACHE_SIZE:
            _REST_CACHE.clear()
        eq = _REST_CACHE[key] = static_equilibrium(config, inp)
    return {**eq, "tips": dict(eq["tips"]), "b": eq["b"].copy()}


def initial_state(config: Config,
                  inp: CoreInputs | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(q, rod states, corner states) at rest in the static equilibrium, lifted by
    ``sim.drop_height`` if set (then every tip starts in the air)."""
    inp = inp or pack(config)
    eq = _rest(config, inp)
    # on a profile the equilibrium is solved in place, at sim.x0 (it is not translation-free)
    x0 = config.sim.x0 if config.terrain.kind == "flat" else 0.0
    q = np.zeros(L.NQ)
    q[L.Q_X] = eq["x"] + x0
    q[L.Q_Y] = eq["y"] + config.sim.drop_height
    q[L.Q_TH] = eq["theta"]
    q[L.Q_THM] = config.motor.theta_M0
    q[L.Q_T] = 0.0
    q[L.Q_TLIFT] = -1.0
    q[L.Q_TAIR] = -1.0
    q[L.Q_TLAND] = -1.0
    q[L.Q_WM] = config.command.omega_Md if (config.command.T_Md == 0.0
                                            and config.command.t_start == 0.0) else 0.0
    q[L.Q_NEXTCTRL] = config.command.t_start  # PID: first update (the ideal motor has none)
    e = config.elastic
    rs = np.zeros((e.n, L.NRS))
    for i, (rx, ry) in enumerate(config.rod_roots):
        nx, ny = natural_tip(q[L.Q_X], q[L.Q_Y], q[L.Q_TH], rx, ry, e.h0, e.phi0)
        rs[i, L.S_NX] = nx
        rs[i, L.S_NY] = ny
        rs[i, L.S_PHI1] = e.phi0
        rs[i, L.S_PHI1P] = e.phi0
        if i in eq["tips"] and config.sim.drop_height == 0.0:
            rs[i, L.S_MODE] = L.CONTACT_STICK
            rs[i, L.S_PX] = eq["tips"][i] + x0
            rs[i, L.S_B] = eq["b"][i]
            rs[i, L.S_BP] = eq["b"][i]
            rootx, rooty = root_position(q[L.Q_X], q[L.Q_Y], q[L.Q_TH], rx, ry)
            rooty -= height(rs[i, L.S_PX], inp.p, inp.prof)   # the tip on the ground profile
            _, _, _, phi1, _, _, _ = tip_force(rs[i, L.S_PX], rootx, rooty, q[L.Q_TH],
                                               inp.rods[i], eq["b"][i], 0.0, 0.0, math.inf)
            rs[i, L.S_PHI1] = phi1
            rs[i, L.S_PHI1P] = phi1
    cs = np.zeros((inp.corners.shape[0], L.NCS))
    return q, rs, cs


_STATUS_TEXT = {
    L.ST_NONFINITE: "the state became NaN or infinite",
    L.ST_BELOW_GROUND: "the centre of mass went below the ground",
    L.ST_RUNAWAY: "the body's speed exceeded sim.max_speed (energy is being created)",
    L.ST_ROD: "a rod reached an impossible shape (root at or below the ground, or the knee"
              " did not converge)",
}


class SimulationInterrupted(KeyboardInterrupt):
    """SIGINT/SIGTERM stopped an interruptible run; ``result`` holds the rows computed
    (its ``interrupted`` attribute is 1) and ``time`` the last recorded time (s)."""

    def __init__(self, message: str, result: SimulationResult, time: float, signum: int):
        super().__init__(message)
        self.result = result
        self.time = time
        self.signum = signum

    def __str__(self) -> str:
        return str(self.args[0])


@overload
def simulate(config: Config, *, interruptible: bool = False,
             progress: Callable[[float], None] | None = None,
             steady: SteadyStop | None = None, arrays: Literal[False] = False
             ) -> SimulationResult: ...


@overload
def simulate(config: Config, *, interruptible: bool = False,
             progress: Callable[[float], None] | None = None,
             steady: SteadyStop | None = None, arrays: Literal[True]) -> RunArrays: ...


def simulate(config: Config, *, interruptible: bool = False,
             progress: Callable[[float], None] | None = None,
             steady: SteadyStop | None = None, arrays: bool = False
             ) -> SimulationResult | RunArrays:
    """Run one simulation of ``config`` and return its time series.

    With ``interruptible`` (the CLI), Ctrl-C or SIGTERM stops the run within
    about 0.1 s and raises :class:`SimulationInterrupted` with the part computed;
    ``progress`` is then called with the simulated time reached, several times a
    second. The results are the same bit for bit either way.

    With ``steady`` (sweeps, :mod:`.steady`) the run ends at the first motor period at which
    its steady state has converged; the result then carries that analysis window in its
    ``steady_window`` attribute. Not with ``interruptible``.

    With ``arrays`` (sweeps, and the CLI when it saves nothing: they analyse a run once) a
    finished run is returned as :class:`~.run_arrays.RunArrays`, the same series without the
    Dataset, which the analysis reads alike (a diverged or interrupted one still carries a
    full result).

    Raises :class:`SimulationDiverged` (with the partial result) if the state
    becomes impossible; warns (:class:`AccuracyWarning`) when ``sim.dt`` is above
    the tested range.
    """
    require_config(config, "simulate")
    for msg in accuracy_warnings(config):
        warnings.warn(msg, AccuracyWarning, stacklevel=2)
    inp = pack(config)
    q, rs, cs = initial_state(config, inp)
    dt = config.sim.dt
    n_steps = round(config.sim.duration / dt)
    stride = max(1, round(config.sim.output_dt / dt))
    if steady is not None and not interruptible:
        out = np.zeros((n_steps // stride + 2, L.NO_BASE + L.NOR * inp.rods.shape[0]))
        rows, status, step, window = continue_run(run, inp, q, rs, cs, out, 0, n_steps, stride,
                                                  steady)
        return finish_run(config, out, rows, status, step, window, arrays=arrays)
    out, rows, status, step, signum = _integrate(inp, q, rs, cs, n_steps, stride,
                                                 interruptible, progress)
    if signum is None and not interruptible:
        return finish_run(config, out, rows, status, step, arrays=arrays)
    from bimodal.util import stopping

    # a stop signal while the result is built does not lose the run: a finished run is
    # then returned as interrupted (at its end), for the caller to save
    with stopping.holding() as came:
        if signum is None:
            result = finish_run(config, out, rows, status, step, arrays=arrays)
            if came and isinstance(result, RunArrays):
                result = result.to_result()    # returned as interrupted: a result to save
        else:
            result = SimulationResult.from_core(config, out[:rows], status=int(status))
    if signum is None:
        if not came:
            return result
        signum = came[0]
        stopping.note_stop()
    if signum is not None:
        t = step * dt
        msg = (f"interrupted at t = {t:.6g} s of sim.duration = {config.sim.duration:g} s"
               f" (step {step}); the result holds the {rows} samples computed")
        partial = result.with_message(msg)
        partial.data.attrs["interrupted"] = 1
        raise SimulationInterrupted(msg, partial, t, signum)
    return result


def finish_run(config: Config, out: np.ndarray, rows: int, status: int, step: int,
               window: tuple[float, float] | None = None, *, arrays: bool = False
               ) -> SimulationResult | RunArrays:
    """The result of a run from the core's output (its first ``rows`` rows), with the
    converged analysis ``window`` if it stopped at one; raises :class:`SimulationDiverged`
    for a run the core stopped as impossible. With ``arrays``, a finished run's result is
    :class:`~.run_arrays.RunArrays` (no Dataset)."""
    if arrays and status == L.ST_OK:
        light = RunArrays.from_core(config, out[:rows], status=int(status))
        if window is not None:
            light.data.attrs["steady_window"] = np.array(window)
        return light
    result = SimulationResult.from_core(config, out[:rows], status=int(status))
    if window is not None:
        result.data.attrs["steady_window"] = np.array(window)
    if status != L.ST_OK:
        dt = config.sim.dt
        t = step * dt
        msg = (f"simulation diverged at t = {t:.6g} s (step {step}): {_STATUS_TEXT[status]};"
               f" try a smaller time step than sim.dt = {dt:g} s")
        raise SimulationDiverged(msg, result.with_message(msg), t)
    return result


def _integrate(inp: CoreInputs, q: np.ndarray, rs: np.ndarray, cs: np.ndarray, n_steps: int,
               stride: int, interruptible: bool, progress: Callable[[float], None] | None
               ) -> tuple[np.ndarray, int, int, int, int | None]:
    """Run the core from (q, rs, cs): (out, rows, status, step, stopping signal or None)."""
    n_rows = n_steps // stride + 1
    ncol = L.NO_BASE + L.NOR * inp.rods.shape[0]
    if interruptible:
        from .interruptible import can_interrupt, run_core

        if can_interrupt():
            return run_core(core_run, (inp.p, inp.rods, inp.corners, inp.prof, q, rs, cs, n_steps,
                                  stride), n_rows, ncol, progress=progress)
    out = np.zeros((n_rows, ncol))
    rows, status, step = run(inp.p, inp.rods, inp.corners, inp.prof, q, rs, cs, n_steps, stride,
                             out)
    return out, rows, status, step, None
