"""One sweep cell: its simulated duration, its run and its record.

A cell's record is a plain dict of JSON-ready values (see :data:`SCALAR_FIELDS`,
:data:`ROD_FIELDS`, :data:`HOP_FIELDS`), so the same dict goes to the checkpoint
file, crosses process boundaries and builds the result dataset; floats survive
JSON exactly (shortest round-trip repr), which keeps resumed sweeps bit-identical.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass
from typing import Any

from ..params import Config
from .grid import apply_assignments

DEFAULT_CAP = 60.0
"""Longest simulated time of a cell (s). The longest motor ramp of the Fig. 17 grid is
J_M omega_Md / T_Md = 2.51e-4 * 131 / 0.0015 = 22 s (F_Md = 10 N, T_Md = 1.5 mN m), so the
cap leaves that grid untouched; it only stops a pathological cell (tiny T_Md) running
for hours."""

MAX_DURATION = 1e5
"""Longest cell (s): the upper limit of ``sim.duration``."""

WINDOW_MIN = 1.0
"""Shortest steady window after the ramp and settling time (s)."""

WINDOW_PERIODS = 10.0
"""The steady window spans at least this many motor periods."""

MODES = ("stationary", "crawling", "micro-hopping", "rotational-hopping", "ballistic")
"""Locomotion modes known to the sweep, in code order (0, 1, ...); code -1 is ``none``
(the cell diverged or failed). A mode the analysis reports that is not listed here gets
the next code when the dataset is built."""

VIBRATION_MODES = ("crawling", "micro-hopping")
"""The vibration-propulsion modes: the region outlined in the Fig. 17 map."""

STATUSES = ("ok", "diverged", "error")
"""Run status codes 0, 1, 2."""

HOP_FIELDS: dict[str, tuple[str, str]] = {
    "contact_time": ("s", "duration of the take-off contact"),
    "time": ("s", "time of lift-off"),
    "velocity": ("m/s", "hop velocity at lift-off"),
    "vx": ("m/s", "hop velocity along X at lift-off"),
    "vy": ("m/s", "hop velocity along Y at lift-off"),
    "angle_deg": ("deg", "hop angle from the ground"),
    "contact_angle_deg": ("deg", "body attitude at the take-off contact"),
    "apex_height": ("m", "apex height of the hop"),
    "apex_reached": ("-", "1 when the apex came before the run ended"),
    "landing_time": ("s", "time of landing (NaN if the run ended in flight)"),
    "landing_x": ("m", "CoM x at landing"),
}
"""Keys of ``Metrics.hop`` (rotational hopping, :mod:`bimodal.hop`) stored as
``hop_<key>``; NaN when the analysis found no hop (or left the key out). Other numeric
keys of the hop dict are stored too, as ``hop_<key>`` without units."""

SCALAR_FIELDS: dict[str, tuple[str, str]] = {
    "velocity": ("m/s", "Fig. 17 locomotion velocity along X: steady velocity_x in"
                        " stationary and vibration modes, hop vx in rotational hopping"),
    "velocity_x": ("m/s", "steady mean CoM velocity along X over the analysis window"),
    "velocity_ground": ("m/s", "steady mean velocity along the ground over the analysis window"
                               " (docs/terrain.md; velocity_x on flat ground)"),
    "hop_distance": ("m", "progress along the ground from a hop's lift-off to its landing"),
    "max_tip_height": ("m", "highest rod tip above the ground in the window"),
    "wall_time": ("s", "wall-clock time of the cell (simulation and analysis)"),
    "duration": ("s", "simulated time of the cell"),
    "ramp_time": ("s", "motor ramp time J_M omega_Md / T_Md (0 when T_Md = 0)"),
    "window_start": ("s", "start of the analysis window"),
    "window_end": ("s", "end of the analysis window"),
    "F_Md": ("N", "effective centrifugal force of the cell"),
    "T_Md": ("N m", "effective reaction torque of the cell"),
}
"""Per-cell numbers (SI units)."""

ROD_FIELDS: dict[str, tuple[str, str]] = {
    "contact_fraction": ("-", "fraction of the window each rod tip touches the ground"),
    "stick_slip_hz": ("Hz", "stick phases per second of each rod"),
}
"""Per-cell, per-rod numbers."""


@dataclass(frozen=True)
class DurationPolicy:
    """How long each cell is simulated.

    ``duration = min(cap, t_start + ramp_time + settle_time + window)`` with
    ``window = max(window_min, window_periods * motor_period)``; ``settle_time`` is the
    config's ``sim.settle_time``. With ``fixed`` set, every cell runs ``fixed`` seconds.

    Attributes
    ----------
    cap : float
        Longest duration (s).
    window_min : float
        Shortest steady window (s).
    window_periods : float
        Steady window in motor periods (-).
    fixed : float or None
        Fixed duration for every cell (s), or None to adapt.
    hop_tail : float
        A cell that hops ends this many motor periods (at least 0.2 s) after lift-off,
        enough for the hop velocity (one motor period); < 0 runs the whole duration.
        Hop cells are most of the map, so this is most of the map's speed.
    """

    cap: float = DEFAULT_CAP
    window_min: float = WINDOW_MIN
    window_periods: float = WINDOW_PERIODS
    fixed: float | None = None
    hop_tail: float = 2.0

    def stop_after_hop(self, config: Config) -> float:
        """``sim.stop_after_hop`` for a cell (s)."""
        if self.hop_tail < 0:
            return -1.0
        period = config.motor_period
        return max(0.2, self.hop_tail * period) if math.isfinite(period) else 0.2

    def __post_init__(self) -> None:
        from ..params import ConfigError

        for name in ("cap", "window_min"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ConfigError(f"{name} = {v!r} must be a positive number of seconds")
        # sim.duration's own limit: a longer cell would fail in every cell, after the fact
        for name, v in (("--cap", self.cap), ("--duration", self.fixed)):
            if v is not None and v > MAX_DURATION:
                raise ConfigError(f"{name} = {v:g} is out of range: must be <= {MAX_DURATION:g}"
                                  " s (the limit of sim.duration)")
        if not (math.isfinite(self.window_periods) and self.window_periods >= 0):
            raise ConfigError(f"window_periods = {self.window_periods!r} must be >= 0")
        if self.fixed is not None and not (math.isfinite(self.fixed) and self.fixed > 0):
            raise ConfigError(f"duration = {self.fixed!r} must be a positive number of seconds")

    def to_json(self) -> dict[str, Any]:
        return asdict(self)


def cell_duration(config: Config, policy: DurationPolicy) -> tuple[float, bool]:
    """Simulated time of a cell (s) and whether the cap shortened it.

    Parameters
    ----------
    config : Config
        The cell's configuration.
    policy : DurationPolicy
        Cap and window settings.

    Returns
    -------
    duration : float
        Seconds to simulate.
    capped : bool
        True when ``policy.cap`` cut the adaptive duration.
    """
    if policy.fixed is not None:
        return float(policy.fixed), False
    period = config.motor_period
    window = policy.window_min
    if math.isfinite(period):
        window = max(window, policy.window_periods * period)
    c = config.command
    # T_Md = 0 gives ramp_time 0: the motor turns at omega_Md from the start
    wanted = c.t_start + config.ramp_time + config.sim.settle_time + window
    if wanted > policy.cap:
        return float(policy.cap), True
    return float(wanted), False


@dataclass(frozen=True)
class CellTask:
    """What a worker needs to run one cell (picklable).

    Attributes
    ----------
    flat : int
        C-order cell number.
    base : Config
        Base configuration of the sweep.
    assignments : tuple
        ``(dotted key, value)`` pairs of the cell.
    policy : DurationPolicy
        Duration settings.
    """

    flat: int
    base: Config
    assignments: tuple[tuple[str, Any], ...]
    policy: DurationPolicy


def cell_config(task: CellTask) -> Config:
    """The configuration a cell simulates, duration included."""
    cfg = apply_assignments(task.base, task.assignments)
    duration, _ = cell_duration(cfg, task.policy)
    return cfg.replace(**{"sim.duration": duration})


def _nan_record() -> dict[str, Any]:
    rec: dict[str, Any] = {name: math.nan for name in SCALAR_FIELDS}
    rec.update({name: [] for name in ROD_FIELDS})
    rec.update({f"hop_{k}": math.nan for k in HOP_FIELDS})
    rec.update({"status": "error", "message": "", "mode": None, "capped": False})
    return rec


def _float(v: Any) -> float:
    try:
        return float(v) if v is not None else math.nan
    except (TypeError, ValueError):
        return math.nan


def metrics_record(metrics: Any, rec: dict[str, Any]) -> None:
    """Copy :class:`~bimodal.analysis.Metrics` into a record (in place)."""
    rec["mode"] = str(metrics.mode)
    rec["velocity_x"] = float(metrics.velocity_x)
    rec["velocity_ground"] = float(getattr(metrics, "velocity_ground", math.nan))
    rec["hop_distance"] = float(getattr(metrics, "hop_distance", math.nan))
    rec["max_tip_height"] = float(metrics.max_tip_height)
    rec["contact_fraction"] = [float(v) for v in metrics.contact_fraction]
    rec["stick_slip_hz"] = [float(v) for v in metrics.stick_slip_hz]
    rec["window_start"] = float(metrics.window.start)
    rec["window_end"] = float(metrics.window.end)
    hop = metrics.hop or {}
    for k in HOP_FIELDS:
        rec[f"hop_{k}"] = _float(hop.get(k))
    for k, v in hop.items():
        if k not in HOP_FIELDS and (v is None or isinstance(v, int | float)):
            rec[f"hop_{k}"] = _float(v)
    # Fig. 17: the horizontal hop velocity in rotational hopping, the steady one otherwise
    rec["velocity"] = rec["hop_vx"] if rec["mode"] == "rotational-hopping" else rec["velocity_x"]


def run_cell(task: CellTask) -> dict[str, Any]:
    """Run one cell and return its record; never raises for a failing cell.

    A :class:`~bimodal.simulation.SimulationDiverged` gives status ``diverged`` with its
    message; any other exception (a bad value for this cell, an analysis failure)
    gives ``error`` with ``ExceptionType: message``. Numbers that were not computed
    are NaN. ``KeyboardInterrupt`` and ``SystemExit`` pass through.

    Parameters
    ----------
    task : CellTask
        The cell.

    Returns
    -------
    dict
        The record (JSON-ready), with ``flat`` set to the cell number.
    """
    from ..analysis import analyse
    from ..simulation import SimulationDiverged, simulate

    t0 = time.perf_counter()
    rec = _nan_record()
    rec["flat"] = task.flat
    try:
        cfg = apply_assignments(task.base, task.assignments)
        rec["F_Md"] = float(cfg.F_Md)
        rec["T_Md"] = float(cfg.command.T_Md)
        rec["ramp_time"] = float(cfg.ramp_time)
        duration, capped = cell_duration(cfg, task.policy)
        rec["duration"] = duration
        rec["capped"] = capped
        cfg = cfg.replace(**{"sim.duration": duration,
                             "sim.stop_after_hop": task.policy.stop_after_hop(cfg)})
        result = simulate(cfg)
        done = dict(rec)
        metrics_record(analyse(result), done)
        rec = done  # only a complete analysis replaces the NaNs
        rec["status"] = "ok"
    except SimulationDiverged as exc:
        rec["status"] = "diverged"
        rec["message"] = str(exc)
    except Exception as exc:  # a failing cell must not stop the sweep
        rec["status"] = "error"
        rec["message"] = f"{type(exc).__name__}: {exc}"
    rec["wall_time"] = time.perf_counter() - t0
    return rec
