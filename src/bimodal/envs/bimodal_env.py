"""``bimodal/Bimodal-v0``: drive the robot to a target distance along +X.

**Episode.** The robot starts at rest in the static equilibrium (the initial eccentric
phase drawn from the episode's seed). Each step applies one motor command for
``decision_interval`` seconds of simulated time on :class:`~bimodal.simulation.simulator.Simulator`.

**Action** (``Box(3)``, float32). By default normalized, each entry in [-1, 1] (what
RL libraries' policies output and their checkers expect)::

    F_Md  = max_force  * (a[0] + 1) / 2      N, sets the motor speed (through omega_Md)
    T_Md  = max_torque * (a[1] + 1) / 2      N m, the ramp and braking torque
    brake = a[2] > 0                         brake to rest at T_Md instead

T_Md is the reaction torque of Eq. 6: low values crawl, high values hop (Fig. 17).
``action_units="physical"`` takes ``[F_Md (N) in [0, max_force], T_Md (N m) in [0,
max_torque], brake in [0, 1] (> 0.5 brakes)]`` instead; :meth:`BimodalEnv.physical_action`
and :meth:`BimodalEnv.normalized_action` convert between the two.

**Observation** (``Box``, float32), in this order:

====================  ======  =================================================
remaining distance    m       target - (x - x0): positive while short of it
y                     m       CoM height
theta                 rad     attitude
vx, vy                m/s     CoM velocity
omega                 rad/s   body rate
omega_M               rad/s   motor speed relative to the body
rod contact (N rods)  -       0 air, 1 stick, 2 slip forward, 3 slip backward
corner contact (4)    -       1 touching the ground
====================  ======  =================================================

**Reward** (``reward=``): ``"progress"`` the decrease of the distance to the target (m);
``"energy"`` progress minus ``energy_weight`` x energy drawn in the step (J,
docs/energy.md); ``"time"`` progress minus ``time_weight`` x the step's duration (s).
Reaching the target adds ``goal_bonus``.

**Termination.** ``terminated``: the target is reached (|remaining| <= ``tolerance``),
the robot tipped over (|theta| > 0.6 rad) or left the surface (CoM higher than
``max_height``), or the simulation diverged; ``truncated``: ``max_time`` reached.
``info`` carries t, x, energy_J and the reason. The registration adds Gymnasium's
``TimeLimit`` at 600 steps (300 s at the default 0.5 s per step).

**Rendering** (``render_mode=``): ``"rgb_array"`` returns the current instant as an RGB
frame (480 x 320, the run viewer's drawing: :mod:`bimodal.envs.render`); ``"human"``
shows the frames in a window, offered only where a display exists.
"""

from __future__ import annotations

import math
import numbers
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from bimodal.envs import render as _render
from bimodal.model.params import Config, ConfigError, hopping_preset
from bimodal.planning.surrogate import planning_config, tipped_over
from bimodal.simulation.engine import SimulationDiverged
from bimodal.simulation.simulator import MotorCommand, Simulator

REWARDS = ("progress", "energy", "time")
ACTION_UNITS = ("normalized", "physical")
RENDER_MODES = ["rgb_array", "human"] if _render.has_display() else ["rgb_array"]
"""``"human"`` only where a window can open (Gymnasium's checker makes every declared mode)."""


class BimodalEnv(gym.Env):
    """The bimodal robot as a Gymnasium environment (see the module docstring)."""

    metadata: ClassVar[dict[str, Any]] = {"render_modes": RENDER_MODES, "render_fps": 2.0}

    def __init__(self, config: Config | None = None, *, target: float = 1.0,
                 decision_interval: float = 0.5, max_time: float = 300.0,
                 reward: str = "progress", energy_weight: float = 0.1,
                 time_weight: float = 1e-4, goal_bonus: float = 1.0,
                 tolerance: float = 5e-3, max_force: float = 10.0, max_torque: float = 0.03,
                 max_height: float = 0.5, action_units: str = "normalized",
                 render_mode: str | None = None):
        cfg = config if config is not None else hopping_preset()
        checks = {"target": (target, 0.0, 100.0), "decision_interval": (decision_interval,
                                                                        1e-3, 100.0),
                  "max_time": (max_time, 1e-3, 1e5), "tolerance": (tolerance, 0.0, 1.0),
                  "max_force": (max_force, 0.0, 1e3), "max_torque": (max_torque, 0.0, 100.0),
                  "max_height": (max_height, 0.0, 1e3)}
        for name, (v, lo, hi) in checks.items():
            if not (isinstance(v, numbers.Real) and math.isfinite(v) and lo < v <= hi):
                raise ConfigError(f"{name} = {v!r} is out of range: must be > {lo:g} and"
                                  f" <= {hi:g}")
        for name, v in (("energy_weight", energy_weight), ("time_weight", time_weight),
                        ("goal_bonus", goal_bonus)):
            # a NaN weight makes every reward NaN; a negative one rewards what it should cost
            if (isinstance(v, bool) or not isinstance(v, int | float | np.number)
                    or not (math.isfinite(v) and 0.0 <= v <= 1e6)):
                raise ConfigError(f"{name} = {v!r} is out of range: must be finite, >= 0 and"
                                  " <= 1e+06")
        if reward not in REWARDS:
            raise ConfigError(f"reward = {reward!r} is not known: choose one of"
                              f" {', '.join(REWARDS)}")
        if action_units not in ACTION_UNITS:
            raise ConfigError(f"action_units = {action_units!r} is not known: choose one of"
                              f" {', '.join(ACTION_UNITS)}")
        if render_mode is not None and render_mode not in ("rgb_array", "human"):
            raise ConfigError(f"render_mode = {render_mode!r} is not known: choose one of"
                              " rgb_array, human, or None")
        if render_mode == "human" and not _render.has_display():
            raise ConfigError("render_mode = 'human' needs a display (DISPLAY and"
                              " WAYLAND_DISPLAY are unset): use 'rgb_array'")
        self.render_mode = render_mode
        self.action_units = action_units
        # one frame per step is real time
        self.metadata = {**self.metadata, "render_fps": 1.0 / decision_interval}
        self._window: _render.Window | None = None
        self.config = planning_config(cfg)
        self.target = float(target)
        self.decision_interval = float(decision_interval)
        self.max_time = float(max_time)
        self.reward_kind = reward
        self.energy_weight = float(energy_weight)
        self.time_weight = float(time_weight)
        self.goal_bonus = float(goal_bonus)
        self.tolerance = float(tolerance)
        self.max_height = float(max_height)
        self._sim = Simulator(self.config)
        n_rods = self.config.elastic.n
        n_corners = len(self.config.body.corners)
        self.max_force, self.max_torque = float(max_force), float(max_torque)
        self._physical_box = spaces.Box(np.zeros(3, dtype=np.float32),
                                        np.array([max_force, max_torque, 1.0], dtype=np.float32),
                                        dtype=np.float32)
        self.action_space = (self._physical_box if action_units == "physical" else
                             spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32))
        big = np.float32(1e6)
        lo = np.concatenate([np.full(7, -big), np.zeros(n_rods + n_corners)]).astype(np.float32)
        hi = np.concatenate([np.full(7, big), np.full(n_rods, 3.0),
                             np.ones(n_corners)]).astype(np.float32)
        self.observation_space = spaces.Box(lo, hi, dtype=np.float32)
        self._x0 = 0.0
        self._energy = 0.0

    # --- actions ---------------------------------------------------------------------
    def physical_action(self, action: Any) -> tuple[float, float, bool]:
        """``(F_Md (N), T_Md (N m), brake)`` of an action of this environment's space,
        clipped to the space first."""
        try:
            raw = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError):   # text, None inside a list, ragged lists
            raw = np.full(1, np.nan)
        # a scalar or a short action would broadcast ([5.0] -> [5, 5, 5] clipped: a brake)
        if raw.shape != self.action_space.shape or not np.isfinite(raw).all():
            what = ("[F_Md (N), T_Md (N m), brake (> 0.5 brakes)]"
                    if self.action_units == "physical" else
                    "in [-1, 1]: [F_Md, T_Md, brake (> 0 brakes)]")
            raise ConfigError(f"action = {action!r} is not allowed: expected 3 finite numbers"
                              f" {what}")
        a = np.clip(raw, self.action_space.low, self.action_space.high)
        if self.action_units == "physical":
            return float(a[0]), float(a[1]), bool(a[2] > 0.5)
        return (self.max_force * 0.5 * (a[0] + 1.0), self.max_torque * 0.5 * (a[1] + 1.0),
                bool(a[2] > 0.0))

    def normalized_action(self, F_Md: float, T_Md: float, brake: bool = False) -> np.ndarray:
        """The normalized action (float32, in [-1, 1]) for a physical command: the inverse
        of :meth:`physical_action` (a scripted policy written in newtons, fed to a
        normalized environment)."""
        a = [2.0 * F_Md / self.max_force - 1.0, 2.0 * T_Md / self.max_torque - 1.0,
             1.0 if brake else -1.0]
        return np.clip(np.array(a, dtype=np.float32), -1.0, 1.0)

    # --- helpers ---------------------------------------------------------------------
    def _obs(self) -> np.ndarray:
        s = self._sim.state
        vx, vy, w = s.velocity
        body = [self.target - (s.x - self._x0), s.y, s.theta, vx, vy, w, s.omega_M]
        obs = np.concatenate([body, s.rod_contact, s.corner_contact]).astype(np.float32)
        return np.clip(obs, self.observation_space.low, self.observation_space.high)

    def _energy_now(self) -> float:
        # the cumulative energy drawn (state slot, docs/energy.md)
        from bimodal.core import layout as L

        return float(self._sim.state.q[L.Q_EDRAWN])

    def _info(self, reason: str = "") -> dict[str, Any]:
        s = self._sim.state
        return {"t": s.t, "x": s.x - self._x0, "energy_J": self._energy_now() - self._energy,
                "reason": reason}

    # --- the Gymnasium API -------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        if options:   # None or {} (vector envs pass {}); anything else would be ignored
            raise ConfigError(f"options = {options!r} is not allowed: this environment takes"
                              " no reset options; configure it in gym.make(..., config=...,"
                              " target=..., ...)")
        super().reset(seed=seed)
        phase_seed = int(self.np_random.integers(0, 2**31 - 1))
        self._sim.reset(seed=phase_seed)
        self._x0 = self._sim.state.x
        self._energy = self._energy_now()
        if self.render_mode == "human":
            self.render()
        return self._obs(), self._info()

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        F, T, brake = self.physical_action(action)
        cmd = MotorCommand(brake=True, T_Md=T) if brake else MotorCommand(F_Md=F, T_Md=T)
        before = abs(self.target - (self._sim.state.x - self._x0))
        e0 = self._energy_now()
        reason = ""
        try:
            self._sim.step(self.decision_interval, cmd)
        except SimulationDiverged:
            reason = "diverged"
        s = self._sim.state
        after = abs(self.target - (s.x - self._x0))
        reward = before - after
        if self.reward_kind == "energy":
            reward -= self.energy_weight * (self._energy_now() - e0)
        elif self.reward_kind == "time":
            reward -= self.time_weight * self.decision_interval
        if not reason:
            if after <= self.tolerance:
                reason = "reached"
                reward += self.goal_bonus
            elif tipped_over(s.theta):
                reason = "tipped"
            elif s.y > self.max_height:
                reason = "left-surface"
        terminated = reason != ""
        truncated = not terminated and s.t >= self.max_time - 1e-9
        if self.render_mode == "human":
            self.render()
        return self._obs(), float(reward), terminated, truncated, self._info(reason)

    def render(self) -> np.ndarray | None:
        """The current instant as an RGB frame (``"rgb_array"``), shown in a window
        (``"human"``, called by reset and step; returns None), or None (no render mode)."""
        if self.render_mode is None:
            return None
        img = _render.frame(self._sim)
        if self.render_mode == "rgb_array":
            return img
        if self._window is None:
            self._window = _render.Window(self.metadata["render_fps"])
        self._window.show(img)
        return None

    def close(self) -> None:
        if self._window is not None:
            self._window.close()
            self._window = None
