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
from typing import TYPE_CHECKING, Any

from bimodal.model.params import Config
from bimodal.model.vocabulary import (
    HOP_QUANTITIES,
    ROD_QUANTITIES,
    RUN_QUANTITIES,
    Mode,
    fields,
)

from .grid import apply_assignments

if TYPE_CHECKING:
    from bimodal.simulation.steady import SteadyStop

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

MESSAGE_CHARS = 2000
"""A cell's message is cut to this many characters (an exception may print an array)."""
STATUSES = ("ok", "diverged", "error")
"""Run status codes 0, 1, 2."""

HOP_FIELDS: dict[str, tuple[str, str]] = fields(HOP_QUANTITIES)
"""Keys of ``Metrics.hop`` (:data:`~bimodal.model.vocabulary.HOP_QUANTITIES`) stored as
``hop_<key>``; NaN when the analysis found no hop (or left the key out). Other numeric
keys of the hop dict are stored too, as ``hop_<key>`` without units."""

SCALAR_FIELDS: dict[str, tuple[str, str]] = {
    "velocity": ("m/s", "Fig. 17 locomotion velocity along X: steady velocity_x in"
                        " stationary and vibration modes, hop vx in rotational hopping"),
    **fields(RUN_QUANTITIES),
    "wall_time": ("s", "wall-clock time of the cell (simulation and analysis)"),
    "duration": ("s", "simulated time of the cell"),
    "end_time": ("s", "time at which the cell's run ended: its duration, or earlier when a"
                      " hop's tail or a converged steady state (steady_stop) ended it"),
    "ramp_time": ("s", "motor ramp time J_M omega_Md / T_Md (0 when T_Md = 0)"),
    "window_start": ("s", "start of the analysis window"),
    "window_end": ("s", "end of the analysis window"),
    "F_Md": ("N", "effective centrifugal force of the cell"),
    "T_Md": ("N m", "effective reaction torque of the cell"),
    "displacement": ("m", "x(end) - x(0) of the CoM over the cell's run"),
    "theta_end": ("rad", "attitude at the end of the cell's run (|theta| ~ pi/2: on a side)"),
}
"""Per-cell numbers (SI units)."""

ROD_FIELDS: dict[str, tuple[str, str]] = fields(ROD_QUANTITIES)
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
    steady_stop : bool
        End a cell once its steady state has converged (:mod:`bimodal.simulation.steady`):
        velocity, contact fractions, highest tip and stick-slip agree between the two
        halves of the last window-long span after the ramp, their change extrapolated to
        the full window, and the body touches the ground every period. The window then
        lies before the settling time has passed; a cell that does not converge runs its
        whole duration. Not with ``fixed`` (a fixed duration is run as asked) nor on a
        non-flat ground. On the 8-phase Fig. 17 map only its 168 stationary runs
        (F_Md = 0) converge, 1.9 s early each, with unchanged metrics (docs/sweeps.md,
        "Ending converged cells early").
    """

    cap: float = DEFAULT_CAP
    window_min: float = WINDOW_MIN
    window_periods: float = WINDOW_PERIODS
    fixed: float | None = None
    hop_tail: float = 2.0
    steady_stop: bool = True

    def stop_after_hop(self, config: Config) -> float:
        """``sim.stop_after_hop`` for a cell (s)."""
        if self.hop_tail < 0:
            return -1.0
        period = config.motor_period
        return max(0.2, self.hop_tail * period) if math.isfinite(period) else 0.2

    def steady(self, config: Config) -> SteadyStop | None:
        """The convergence test of a cell (None: run its whole duration)."""
        from bimodal.simulation.steady import SteadyStop

        if not self.steady_stop or self.fixed is not None or config.terrain.kind != "flat":
            return None
        period = config.motor_period
        if math.isfinite(period):
            window = max(self.window_min, self.window_periods * period)
            # the halves are whole periods, so the motor's own oscillation averages out
            k = math.floor(window / period + 1e-9) // 2
            if k < 1:
                return None
            # a test every half half-window (whole periods): a test costs about as much as
            # simulating 15 ms, and most cells never converge
            half, every, slot = k * period, max(1, k // 2) * period, period
        else:   # the motor does not turn: tests every eighth of the window
            half, every, slot = self.window_min / 2.0, self.window_min / 8.0, self.window_min / 20
        start = config.command.t_start + config.ramp_time
        until = cell_duration(config, self)[0]
        return SteadyStop(first=start + 2.0 * half, until=until, half=half, every=every,
                          period=slot, periodic=math.isfinite(period))

    def __post_init__(self) -> None:
        from bimodal.model.params import ConfigError

        for name in ("cap", "window_min"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ConfigError(f"{name} = {v!r} must be a positive number of seconds")
        # sim.duration's own limit: a longer cell would fail in every cell, after the fact
        for name, v in (("--cap", self.cap), ("--duration", self.fixed)):
            if v is not None and v > MAX_DURATION:
                raise ConfigError(f"{name} = {v:g} is out of range: must be <= {MAX_DURATION:g}"
                                  " s (the limit of sim.duration)")
        if not isinstance(self.steady_stop, bool):
            raise ConfigError(f"steady_stop = {self.steady_stop!r} is not allowed: expected"
                              " true or false")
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
    """Copy :class:`~bimodal.analysis.metrics.Metrics` into a record (in place)."""
    rec["mode"] = str(metrics.mode)
    for q in RUN_QUANTITIES:
        rec[q.name] = float(getattr(metrics, q.name))
    for q in ROD_QUANTITIES:
        rec[q.name] = [float(v) for v in getattr(metrics, q.name)]
    rec["window_start"] = float(metrics.window.start)
    rec["window_end"] = float(metrics.window.end)
    hop = metrics.hop or {}
    for k in HOP_FIELDS:
        rec[f"hop_{k}"] = _float(hop.get(k))
    for k, v in hop.items():
        if k not in HOP_FIELDS and (v is None or isinstance(v, int | float)):
            rec[f"hop_{k}"] = _float(v)
    # Fig. 17: the horizontal hop velocity in rotational hopping, the steady one otherwise
    rec["velocity"] = (rec["hop_vx"] if rec["mode"] == Mode.ROTATIONAL_HOPPING.value
                       else rec["velocity_x"])


@dataclass(frozen=True)
class CellGroup:
    """Cells a worker runs together (picklable): cells of one sweep that differ only in
    F_Md, so that they share their motor ramp (:mod:`bimodal.simulation.shared_ramp`).

    Attributes
    ----------
    flat : int
        The first cell's number (executors name a task by it).
    cells : tuple of CellTask
        The cells.
    """

    flat: int
    cells: tuple[CellTask, ...]


def _prepared(task: CellTask, rec: dict[str, Any]) -> Config:
    """The cell's configuration to simulate; fills the record's settings (in place)."""
    cfg = apply_assignments(task.base, task.assignments)
    rec["F_Md"] = float(cfg.F_Md)
    rec["T_Md"] = float(cfg.command.T_Md)
    rec["ramp_time"] = float(cfg.ramp_time)
    duration, capped = cell_duration(cfg, task.policy)
    rec["duration"] = duration
    rec["capped"] = capped
    # the duration policy decides when a cell ends, not the preset's landing stop
    return cfg.replace(**{"sim.duration": duration,
                          "sim.stop_after_hop": task.policy.stop_after_hop(cfg),
                          "sim.stop_after_landing": "none"})


def _finished(rec: dict[str, Any], outcome: Any) -> dict[str, Any]:
    """The record of a run's outcome (a result, or the exception it raised)."""
    from bimodal.analysis.metrics import analyse
    from bimodal.simulation.engine import SimulationDiverged

    try:
        if isinstance(outcome, BaseException):
            raise outcome
        done = dict(rec)
        metrics_record(analyse(outcome), done)
        done["displacement"] = float(outcome["x"].values[-1] - outcome["x"].values[0])
        done["theta_end"] = float(outcome["theta"].values[-1])
        done["end_time"] = float(outcome.time[-1])
        rec = done  # only a complete analysis replaces the NaNs
        rec["status"] = "ok"
    except SimulationDiverged as exc:
        rec["status"] = "diverged"
        rec["message"] = str(exc)[:MESSAGE_CHARS]
    except Exception as exc:  # a failing cell must not stop the sweep
        rec["status"] = "error"
        rec["message"] = f"{type(exc).__name__}: {exc}"[:MESSAGE_CHARS]
    return rec


def run_cell(task: CellTask) -> dict[str, Any]:
    """Run one cell and return its record; never raises for a failing cell.

    A :class:`~bimodal.simulation.engine.SimulationDiverged` gives status ``diverged`` with its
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
    from bimodal.simulation.engine import simulate

    t0 = time.perf_counter()
    rec = _nan_record()
    rec["flat"] = task.flat
    try:
        cfg = _prepared(task, rec)
        # analysed from the arrays, without a Dataset (the same record bit for bit)
        outcome: Any = simulate(cfg, steady=task.policy.steady(cfg), arrays=True)
    except Exception as exc:
        outcome = exc
    rec = _finished(rec, outcome)
    rec["wall_time"] = time.perf_counter() - t0
    return rec


def run_cells(group: CellGroup) -> list[dict[str, Any]]:
    """Run a group of cells, sharing their ramps; the records are those of :func:`run_cell`
    bit for bit (``wall_time`` aside: a shared piece of ramp counts for the cell whose own
    ramp ends with it)."""
    from bimodal.simulation.shared_ramp import simulate_shared

    recs, configs, todo = [], [], []
    for task in group.cells:
        rec = _nan_record()
        rec["flat"] = task.flat
        try:
            configs.append(_prepared(task, rec))
            todo.append(len(recs))
        except Exception as exc:
            rec = _finished(rec, exc)
            rec["wall_time"] = 0.0
        recs.append(rec)
    if not todo:
        return recs
    steady = [group.cells[i].policy.steady(c) for i, c in zip(todo, configs, strict=True)]

    def analysed(j: int, outcome: Any, seconds: float) -> None:
        # each run is analysed and dropped as it finishes
        t0 = time.perf_counter()
        rec = _finished(recs[todo[j]], outcome)
        rec["wall_time"] = seconds + time.perf_counter() - t0
        recs[todo[j]] = rec

    try:
        simulate_shared(configs, steady, on_result=analysed, arrays=True)
    except Exception:   # a cell that fails to start: each on its own, as run_cell does
        for i in todo:
            recs[i] = run_cell(group.cells[i])
    return recs
