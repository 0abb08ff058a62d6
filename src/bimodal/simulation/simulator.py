"""Step the model in pieces, changing the motor command between pieces (closed-loop control).

>>> sim = Simulator(hopping_preset().with_force(4.0))
>>> sim.step(5.0)                                         # the config's own command
>>> sim.step(2.0, MotorCommand(F_Md=8.0, T_Md=0.005))     # a new command from t = 5 s
>>> snap = sim.state                                      # a frozen, copyable snapshot
>>> res = sim.result()                                    # everything stepped so far

Stepping is the same computation as :func:`bimodal.simulate`: the compiled core keeps
a global step count (t = step * dt) and a piece leaves its last step to the next one,
so ``100 x step(0.2)`` equals one 20 s run bit for bit (tests/test_simulator.py).

**Commands.** A :class:`MotorCommand` reshapes the Fig. 1(b) profile from the moment
it is given, starting from the current reference speed: a higher speed is reached by
a ramp at T_Md (the reaction torque of Eq. 6), a lower one by braking at T_Md and then
holding it, ``brake=True`` brakes at T_Md to rest; T_Md = 0 changes the speed at once
(as ``command.T_Md = 0`` does). The ideal motor follows the profile exactly, the PID
motor tracks it.

``sim.stop_after_hop`` and ``sim.stop_after_landing`` are ignored: a stepped run ends when
its caller says so.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from bimodal.core import layout as L
from bimodal.core.motor import ideal_speed
from bimodal.model.params import Config, ConfigError, require_config
from bimodal.simulation.chunked import run
from bimodal.simulation.engine import (
    _STATUS_TEXT,
    CoreInputs,
    SimulationDiverged,
    accuracy_warnings,
    initial_state,
    pack,
)
from bimodal.simulation.result import SimulationResult

_MOTOR_SLOTS = (L.P_WD, L.P_TMD, L.P_TSTART, L.P_TBRAKE)


@dataclass(frozen=True)
class MotorCommand:
    """A motor command for the next piece of a stepped run.

    Give the speed as ``omega_Md`` (rad/s) or as the effective centrifugal force
    ``F_Md`` (N, Sec. 3.1.1: F_Md = m_e r_e omega_Md^2, through omega_Md), or set
    ``brake``. ``T_Md`` (N m) is the ramp and braking torque; 0 changes the speed at once.
    """

    omega_Md: float | None = None
    F_Md: float | None = None
    T_Md: float = 0.0
    brake: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.brake, bool | np.bool_):
            # brake="no" is truthy: it would brake
            raise ConfigError(f"MotorCommand.brake = {self.brake!r} is not allowed: expected"
                              " True or False")
        for name in ("omega_Md", "F_Md", "T_Md"):
            v = getattr(self, name)
            if v is None:
                continue
            if isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(v):
                raise ConfigError(f"MotorCommand.{name} = {v!r} is not allowed: expected a"
                                  " finite number")
            hi = 100.0 if name == "T_Md" else 1e4
            if not 0.0 <= v <= hi:
                raise ConfigError(f"MotorCommand.{name} = {v!r} is out of range: must be"
                                  f" between 0 and {hi:g}")
        if self.omega_Md is not None and self.F_Md is not None:
            raise ConfigError("MotorCommand: give omega_Md or F_Md, not both")
        if not self.brake and self.omega_Md is None and self.F_Md is None:
            raise ConfigError("MotorCommand: give omega_Md or F_Md (or brake=True)")

    def speed(self, config: Config) -> float:
        """Target motor speed (rad/s) for this robot; 0 when braking."""
        if self.brake:
            return 0.0
        if self.omega_Md is not None:
            return float(self.omega_Md)
        return math.sqrt(float(self.F_Md) / (config.motor.m_e * config.motor.r_e))


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=np.float64, copy=True)
    a.flags.writeable = False
    return a


def _check_state(state: object, n_rods: int, n_corners: int) -> None:
    """ConfigError unless ``state`` is a finite :class:`SimState` of a robot with these rods
    and corners (a snapshot of another robot read the core's arrays out of their rows)."""
    if not isinstance(state, SimState):
        raise ConfigError(f"state = {type(state).__name__} is not allowed: expected a"
                          " SimState (Simulator.state or Simulator.reset's return)")
    want = {"q": (L.NQ,), "rods": (n_rods, L.NRS), "corners": (n_corners, L.NCS),
            "motor": (6,)}
    for name, shape in want.items():
        arr = np.asarray(getattr(state, name))
        if arr.shape != shape:
            what = (f" (a snapshot of a robot with {arr.shape[0]} rods; this config has"
                    f" {n_rods})" if name == "rods" and arr.ndim == 2 else "")
            raise ConfigError(f"state.{name} has shape {arr.shape}: this config needs"
                              f" {shape}{what}")
        if not np.isfinite(arr).all():
            raise ConfigError(f"state.{name} holds a NaN or infinite value: a state must be"
                              " finite")


@dataclass(frozen=True)
class SimState:
    """A snapshot of a stepped run: everything the next step depends on (read-only copies).

    ``q`` holds the body and motor (layout ``Q_*`` of :mod:`bimodal.core.layout`), ``rods``
    one row per rod (``S_*``: contact mode, tip position, knee angle, ...), ``corners``
    one row per corner (``C_*``: contact flag, slider anchor x_c, ...), ``motor`` the
    current command profile (omega_Md, T_Md, t_start, t_brake, the step at which a
    lower speed is held or -1, that speed).
    """

    q: np.ndarray
    rods: np.ndarray
    corners: np.ndarray
    motor: np.ndarray = field(repr=False)

    @property
    def t(self) -> float:
        """Time (s)."""
        return float(self.q[L.Q_T])

    @property
    def step(self) -> int:
        """Steps taken since the start."""
        return int(self.q[L.Q_STEP])

    @property
    def x(self) -> float:
        """CoM x (m)."""
        return float(self.q[L.Q_X])

    @property
    def y(self) -> float:
        """CoM height (m)."""
        return float(self.q[L.Q_Y])

    @property
    def theta(self) -> float:
        """Attitude (rad, counter-clockwise)."""
        return float(self.q[L.Q_TH])

    @property
    def velocity(self) -> tuple[float, float, float]:
        """(vx, vy, omega): CoM velocity (m/s) and body rate (rad/s)."""
        return float(self.q[L.Q_VX]), float(self.q[L.Q_VY]), float(self.q[L.Q_W])

    @property
    def omega_M(self) -> float:
        """Motor speed relative to the body (rad/s)."""
        return float(self.q[L.Q_WM])

    @property
    def rod_contact(self) -> np.ndarray:
        """Contact mode of each rod: 0 air, 1 stick, 2 slip forward, 3 slip backward."""
        return self.rods[:, L.S_MODE].astype(np.int8)

    @property
    def corner_contact(self) -> np.ndarray:
        """1 for each corner touching the ground."""
        return self.corners[:, L.C_ON].astype(np.int8)

    def copy(self) -> SimState:
        """An independent copy (the snapshot is immutable, so this is for clarity only)."""
        return SimState(_frozen(self.q), _frozen(self.rods), _frozen(self.corners),
                        _frozen(self.motor))


class Simulator:
    """A run that advances piece by piece: ``reset``, ``step``, ``state``, ``result``.

    Parameters
    ----------
    config : Config
        The robot and the initial command (``command.*``, used until a step gives
        another). ``sim.dt`` and ``sim.output_dt`` apply; ``sim.duration`` does not.
    """

    def __init__(self, config: Config):
        self.config = require_config(config, "Simulator")
        self.warnings = accuracy_warnings(config)
        self._dt = config.sim.dt
        self._stride = max(1, round(config.sim.output_dt / self._dt))
        self._packed: tuple[Config, CoreInputs] | None = None
        self.reset()

    # --- life cycle -------------------------------------------------------------
    def reset(self, state: SimState | None = None, seed: int | None = None) -> SimState:
        """Start again: from ``state`` if given, else from the static equilibrium.

        ``seed`` draws the initial eccentric phase theta_M0 uniformly in [0, 2 pi)
        (the phase ensembles of the sweeps); None keeps ``motor.theta_M0``; with a
        ``state`` the seed is not used. The same seed gives the same run bit for bit. The
        recorded history is cleared: ``result()`` then starts at the restored state.
        The core's inputs packed for a config are kept for the next reset under the same
        config (a profile's file is read once per Simulator and config).
        """
        cfg = self.config
        if seed is not None and state is None:
            if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
                raise ConfigError(f"seed = {seed!r} is not allowed: expected an integer >= 0")
            phase = float(np.random.default_rng(int(seed)).uniform(0.0, 2.0 * math.pi))
            cfg = cfg.replace(**{"motor.theta_M0": phase})
        self._cfg = cfg
        if self._packed is None or self._packed[0] != cfg:
            # packing a profile ground builds its terrain tables (about 1 s for the 24001
            # knots of a course profile): a reset to a state under the same config (the
            # stall probes, planning/stall.py) reuses them; the kernel gets copies
            self._packed = (cfg, pack(cfg))
        inp = self._packed[1]
        inp = dataclasses.replace(inp, p=inp.p.copy(), rods=inp.rods.copy(),
                                  corners=inp.corners.copy(), prof=inp.prof.copy())
        p = inp.p.copy()
        p[L.P_STOPHOP] = -1.0
        p[L.P_STOPLAND] = -1.0
        p[L.P_CHUNK] = 1.0
        self._inp = dataclasses.replace(inp, p=p)   # every other input as packed
        if state is None:
            q, rs, cs = initial_state(cfg, inp)
        else:
            _check_state(state, inp.rods.shape[0], inp.corners.shape[0])
            q, rs, cs = (np.array(state.q), np.array(state.rods), np.array(state.corners))
            p[list(_MOTOR_SLOTS)] = state.motor[:4]
        self._q, self._rs, self._cs = q, rs, cs
        self._hold_at, self._hold_target = -1, 0.0
        if state is not None:
            self._hold_at, self._hold_target = int(state.motor[4]), float(state.motor[5])
        self._rows: list[np.ndarray] = []
        self._status = L.ST_OK
        return self.state

    @property
    def state(self) -> SimState:
        """The current state, as an immutable copy."""
        motor = np.append(self._inp.p[list(_MOTOR_SLOTS)], [self._hold_at, self._hold_target])
        return SimState(_frozen(self._q), _frozen(self._rs), _frozen(self._cs), _frozen(motor))

    @property
    def t(self) -> float:
        """Current time (s)."""
        return float(self._q[L.Q_T])

    # --- stepping -----------------------------------------------------------------
    def step(self, duration: float, command: MotorCommand | Mapping[str, Any] | None = None
             ) -> SimState:
        """Advance by ``duration`` seconds (rounded to whole steps), under ``command``
        from now on (a :class:`MotorCommand` or a dict of its fields; None: keep the current
        one). Returns the new state.

        Raises :class:`~bimodal.simulation.engine.SimulationDiverged` (with the result so far)
        if the state becomes impossible.
        """
        if (isinstance(duration, bool) or not isinstance(duration, numbers.Real)
                or not math.isfinite(duration) or not 0.0 <= duration <= 1e5):
            raise ConfigError(f"duration = {duration!r} is out of range: must be between 0 and"
                              " 1e5 s")
        if self._status != L.ST_OK:
            from bimodal.errors import SimulationError

            raise SimulationError("the run has diverged: reset() before stepping again")
        n = round(duration / self._dt)
        self._check_history(n, duration)
        if isinstance(command, Mapping):   # {"F_Md": 2.0, "T_Md": 0.003}
            command = MotorCommand(**command)
        if command is not None and not isinstance(command, MotorCommand):
            raise TypeError(f"step: command must be a MotorCommand (or a dict of its fields),"
                            f" not {type(command).__name__}")
        if command is not None:
            self._apply(command)
        while n > 0:
            if self._hold_at < 0:
                self._advance(n)
                break
            # a lower speed: brake at T_Md for whole steps, then hold the speed
            n1 = min(n, self._hold_at - int(self._q[L.Q_STEP]))
            self._advance(n1)
            n -= n1
            if int(self._q[L.Q_STEP]) >= self._hold_at:
                self._hold()
        return self.state

    def _check_history(self, n: int, duration: float) -> None:
        """Refuse a step whose history (kept from t = 0) would not fit in memory: step(1e5)
        used to ask for 39.5 GiB at once."""
        from bimodal.simulation.resources import RUN_COPIES, human, memory_budget

        rows = (int(self._q[L.Q_STEP]) + n) // self._stride + 1
        need = rows * (L.NO_BASE + L.NOR * self._inp.rods.shape[0]) * 8 * RUN_COPIES
        if need > 2**26 and need > (budget := memory_budget()):   # cheap below 64 MiB
            raise ConfigError(f"step({duration!r}) would keep about {human(need)} of history"
                              f" from t = 0 (every sim.output_dt = {self._cfg.sim.output_dt:g}"
                              f" s), more than the {human(budget)} available: step less, or"
                              " use a larger sim.output_dt")

    def _reference(self) -> float:
        p = self._inp.p
        if self._cfg.motor.model == "ideal":
            return float(self._q[L.Q_WM])
        return float(ideal_speed(self.t, p))

    def _apply(self, cmd: MotorCommand) -> None:
        """Set the profile for ``cmd`` from now (and when to hold a lower speed)."""
        p = self._inp.p
        t = self.t
        w_ref = self._reference()
        target = cmd.speed(self._cfg)
        T = float(cmd.T_Md)
        self._hold_at, self._hold_target = -1, 0.0
        if T <= 0.0:
            p[L.P_WD], p[L.P_TMD], p[L.P_TSTART], p[L.P_TBRAKE] = target, 0.0, 0.0, -1.0
            return
        alpha = T / self._cfg.motor.J_M
        p[L.P_TMD] = T
        p[L.P_TSTART] = t - w_ref / alpha  # the ramp continues from the current speed
        if target >= w_ref:
            p[L.P_WD] = target
            p[L.P_TBRAKE] = -1.0
            return
        p[L.P_WD] = w_ref
        p[L.P_TBRAKE] = t
        if target > 0.0:
            self._hold_at = int(self._q[L.Q_STEP]) + math.ceil((w_ref - target) / alpha
                                                               / self._dt)
            self._hold_target = target

    def _hold(self) -> None:
        p = self._inp.p
        alpha = p[L.P_TMD] / self._cfg.motor.J_M
        p[L.P_WD] = self._hold_target
        p[L.P_TSTART] = self.t - self._hold_target / alpha
        p[L.P_TBRAKE] = -1.0
        self._hold_at, self._hold_target = -1, 0.0

    def _advance(self, n: int) -> None:
        if n <= 0:
            return
        inp = self._inp
        out = np.zeros((n // self._stride + 2, L.NO_BASE + L.NOR * inp.rods.shape[0]))
        rows, status, _ = run(inp.p, inp.rods, inp.corners, inp.prof, self._q, self._rs,
                              self._cs, n, self._stride, out)
        self._rows.append(out[:rows])
        if status != L.ST_OK:
            self._status = int(status)
            res = self.result()
            msg = (f"simulation diverged at t = {self.t:.6g} s: {_STATUS_TEXT[status]};"
                   f" try a smaller time step than sim.dt = {self._dt:g} s")
            raise SimulationDiverged(msg, res.with_message(msg), self.t)

    # --- output -----------------------------------------------------------------------
    def result(self, since: float | None = None) -> SimulationResult:
        """Everything stepped so far as a :class:`~bimodal.simulation.result.SimulationResult`.

        The last sample is evaluated on copies of the state (the next step will
        evaluate it again), exactly as a single run records its final sample.
        ``since`` (s) keeps only the samples at t >= since: the cost then does not grow
        with the history (a frame of a long run, ``BimodalEnv.render``).
        """
        blocks = list(self._rows)
        if since is not None:
            keep = []
            for b in reversed(blocks):  # the newest blocks only
                keep.append(b[b[:, L.O_T] >= since])
                if len(b) and b[0, L.O_T] < since:
                    break
            blocks = keep[::-1]
        if self._status == L.ST_OK:
            inp = self._inp
            p = inp.p.copy()
            p[L.P_CHUNK] = 0.0
            out = np.zeros((1, L.NO_BASE + L.NOR * inp.rods.shape[0]))
            rows, _, _ = run(p, inp.rods, inp.corners, inp.prof, self._q.copy(), self._rs.copy(),
                             self._cs.copy(), 0, self._stride, out)
            blocks.append(out[:rows])
        ncol = L.NO_BASE + L.NOR * self._inp.rods.shape[0]
        data = np.concatenate(blocks) if blocks else np.zeros((0, ncol))
        # a duration the config accepts even at t = 0 (>= dt and >= output_dt)
        cfg = self._cfg.replace(**{"sim.duration": max(self.t, self._dt,
                                                       self._cfg.sim.output_dt)})
        return SimulationResult.from_core(cfg, data, status=int(self._status))
