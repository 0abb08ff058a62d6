"""Parameter sweeps: run a grid of configurations and collect one map (Fig. 17 of the paper).

>>> import bimodal.sweep
>>> ds = bimodal.sweep(hopping_preset(), {"force": "0:10:0.5", "torque": "0:0.03:0.0015"})

``bimodal.sweep`` is this module and is callable as :func:`sweep` itself, so both
``bimodal.sweep(...)`` and ``from bimodal.sweep import sweep`` work.

Modules: :mod:`.grid` (axes and their syntax), :mod:`.cell` (duration policy and the
cell runner), :mod:`.executors` (serial, process pool, Dask), :mod:`.checkpoint`
(durable JSON-lines record of finished cells), :mod:`.dataset` (the result Dataset and
its files). The user guide is ``docs/sweeps.md``.
"""

from __future__ import annotations

import contextlib
import sys
import types
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from bimodal.errors import InputFileError, MissingDependencyError, SimulationError
from bimodal.model.params import Config, ConfigError, require_config

if TYPE_CHECKING:
    import xarray as xr

from bimodal.model.vocabulary import MODES, VIBRATION_MODES, decode

from .cell import (
    DEFAULT_CAP,
    STATUSES,
    WINDOW_MIN,
    WINDOW_PERIODS,
    CellGroup,
    CellTask,
    DurationPolicy,
    cell_config,
    cell_duration,
    run_cell,
    run_cells,
)
from .checkpoint import (
    Checkpoint,
    CheckpointError,
    InputWatch,
    input_digests,
    make_header,
    read_checkpoint,
)
from .dataset import build_dataset, load_map, mode_names, save_map
from .executors import EXECUTORS, iter_records, prestart
from .grid import SHORT_NAMES, Axis, Grid, apply_assignments, check_cells
from .members import majority_view, reduce_members, with_phase_axis

FORCE_KEY = "command.F_Md"

__all__ = [
    "DEFAULT_CAP",
    "EXECUTORS",
    "MODES",
    "SHORT_NAMES",
    "STATUSES",
    "VIBRATION_MODES",
    "WINDOW_MIN",
    "WINDOW_PERIODS",
    "Axis",
    "CellGroup",
    "CellTask",
    "Checkpoint",
    "CheckpointError",
    "DurationPolicy",
    "Grid",
    "SweepFailed",
    "SweepInterrupted",
    "apply_assignments",
    "build_dataset",
    "cell_config",
    "cell_duration",
    "checkpoint_path",
    "decode",
    "load_map",
    "majority_view",
    "mode_names",
    "read_checkpoint",
    "reduce_members",
    "run_cell",
    "run_cells",
    "save_map",
    "sweep",
    "sweep_fingerprint",
    "with_phase_axis",
]


class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C (or SIGTERM in the CLI) stopped a sweep; finished cells are in the checkpoint.

    Attributes
    ----------
    done, total : int
        Finished cells (including resumed ones) and all cells.
    checkpoint : Path or None
        Where the finished cells are kept.
    """

    def __init__(self, done: int, total: int, checkpoint: Path | None):
        self.done, self.total, self.checkpoint = done, total, checkpoint
        msg = f"sweep interrupted: {done} of {total} cells finished"
        if checkpoint is not None and done == 0:
            msg += "; nothing to keep"
        elif checkpoint is not None:
            msg += (f" and saved in {checkpoint}; run the same command again with --resume"
                    f" (API: resume=True) to compute the remaining {total - done}")
        else:
            msg += "; nothing was saved (pass checkpoint= to keep finished cells)"
        super().__init__(msg)

    def __str__(self) -> str:
        return str(self.args[0])


class SweepFailed(SimulationError):
    """The executor failed (a lost cluster, a broken pool, an unreachable scheduler).

    ``done`` cells are kept in ``checkpoint`` (which is removed when it holds none);
    ``cause`` is the executor's exception.
    """

    def __init__(self, done: int, total: int, checkpoint: Path | None, cause: BaseException):
        self.done, self.total, self.checkpoint, self.cause = done, total, checkpoint, cause
        text = (str(cause).strip().splitlines() or [""])[0][:300]
        msg = f"the sweep stopped: {type(cause).__name__}: {text}"
        if done and checkpoint is not None:
            msg += (f"; {done} of {total} cells are kept in {checkpoint}: once the cause is"
                    " fixed, run the same command with --resume to compute the rest")
        else:
            msg += "; no cell was finished"
        super().__init__(msg)


def checkpoint_path(out: str | Path) -> Path:
    """The checkpoint file kept beside an output file: ``map.nc`` -> ``map.nc.checkpoint.jsonl``."""
    p = Path(out)
    return p.with_name(p.name + ".checkpoint.jsonl")


def sweep_fingerprint(config: Config, grid: Mapping[str, Any] | Grid,
                      policy: DurationPolicy | None = None) -> str:
    """The fingerprint a sweep's checkpoint and result carry (SHA-256 hex of grid, base
    config, duration policy and package version)."""
    from bimodal import __version__
    from bimodal.model.config_io import to_toml

    g = Grid.from_mapping(grid)
    pol = policy or DurationPolicy()
    return make_header(g.to_json(), to_toml(config), pol.to_json(), __version__,
                       g.shape, input_digests(config, g.to_json()))["fingerprint"]


def _cell_config(task: CellTask, built: Mapping[int, Config]) -> Config | None:
    """The cell's config as :func:`check_cells` built it (or built now); None if refused."""
    cfg = built.get(task.flat)
    if cfg is not None:
        return cfg
    try:
        return apply_assignments(task.base, task.assignments)
    except Exception:  # the runner will record the error; it costs nothing to run
        return None


def _groups(cells: list[CellTask]) -> list[CellGroup]:
    """One task per set of cells that differ only in F_Md: they share their motor ramp
    (:mod:`bimodal.simulation.shared_ramp`), and a worker takes them in one piece."""
    by_rest: dict[tuple, list[CellTask]] = {}
    for t in cells:
        rest = tuple((k, repr(v)) for k, v in t.assignments if k != FORCE_KEY)
        by_rest.setdefault(rest, []).append(t)
    return [CellGroup(ts[0].flat, tuple(ts)) for ts in by_rest.values()]


def _group_estimate(group: CellGroup, built: Mapping[int, Config]) -> float:
    """Simulated time of a group (s): the longest ramp once, and what follows each ramp."""
    ramps, rest = [0.0], 0.0
    for t in group.cells:
        cfg = _cell_config(t, built)
        if cfg is None:
            continue
        try:
            d = cell_duration(cfg, t.policy)[0]
            ramp = min(d, cfg.ramp_time)
        except Exception:
            continue
        ramps.append(ramp)
        rest += d - ramp
    return max(ramps) + rest


def sweep(config: Config, grid: Mapping[str, str | Sequence[Any]] | Grid,
          executor: str | Any = "process", *, max_workers: int | None = None,
          scheduler: str | None = None, checkpoint: str | Path | None = None,
          resume: bool = False, overwrite: bool = False, progress: bool | None = None,
          cap: float = DEFAULT_CAP, window_min: float = WINDOW_MIN,
          window_periods: float = WINDOW_PERIODS, duration: float | None = None,
          on_record: Callable[[dict[str, Any]], None] | None = None,
          phases: int | None = None, hop_tail: float = 2.0,
          steady_stop: bool = True) -> xr.Dataset:
    """Run every cell of a grid and return the map as an :class:`xarray.Dataset`.

    Parameters
    ----------
    config : Config
        Base configuration; each cell changes only its axes' fields and ``sim.duration``.
    grid : dict or Grid
        Axis name -> values: a sequence, or text as on the command line
        (``"0:10:0.5"`` inclusive range, ``"7.5e-4,1e-3"`` list). Names are ``force``
        (F_Md in N, via :meth:`Config.with_force`), ``torque`` (``command.T_Md``, N m),
        ``gravity`` (``environment.gravity``, G) or any dotted config key.
    executor : {"process", "serial", "dask"} or Executor or distributed.Client
        Where cells run (see :mod:`bimodal.sweep.executors`); results are the same bit
        for bit whichever runs them. The cells that differ only in the force go to a
        worker as one task and share their motor ramp
        (:mod:`bimodal.simulation.shared_ramp`; each result is its own run's bit for bit).
    max_workers : int, optional
        Processes of the pool or Dask ``LocalCluster`` (default: usable cores).
    scheduler : str, optional
        ``tcp://HOST:PORT`` of a running Dask scheduler (implies ``executor="dask"``).
    checkpoint : str or Path, optional
        JSON-lines file where each finished cell is stored durably as it finishes.
    resume : bool
        Take the finished cells from ``checkpoint`` and run only the missing ones; a
        checkpoint of another grid, base config or duration policy is refused.
    overwrite : bool
        Discard an existing ``checkpoint``.
    progress : bool, optional
        Show a tqdm progress bar with ETA on stderr (in a notebook, under the cell). None
        (the default): when a person is watching, i.e. stderr is a terminal or this runs in
        a Jupyter kernel.
    cap : float
        Longest simulated time of a cell (s).
    window_min : float
        Shortest steady window (s).
    window_periods : float
        Steady window in motor periods (-).
    duration : float, optional
        Simulate every cell for this long (s) instead of the adaptive duration.
    on_record : callable, optional
        Called with each newly finished cell's record (after it is saved).
    phases : int, optional
        Run every cell from this many initial eccentric phases, evenly spaced over a turn
        (:mod:`bimodal.sweep.members`): the result gets a ``member`` dimension and the
        per-cell ``<var>_mean``, ``<var>_sd``, ``mode_fraction``, ``mode_majority`` and
        ``mode_probability``.
    hop_tail : float
        A hopping cell ends this many motor periods after lift-off
        (:class:`DurationPolicy`); < 0 runs every cell for its whole duration.
    steady_stop : bool
        End a cell once its steady state has converged (:class:`DurationPolicy`,
        ``docs/sweeps.md``, "Ending converged cells early"); False runs every cell that
        does not hop for its whole duration.

    Returns
    -------
    xarray.Dataset
        One dimension per axis; see ``docs/sweeps.md`` for the variables.

    Raises
    ------
    SweepInterrupted
        On Ctrl-C; finished cells stay in ``checkpoint``.
    bimodal.model.params.ConfigError
        For a bad grid, duration setting or unusable checkpoint (:class:`CheckpointError`).
    """
    from tqdm.auto import tqdm

    from bimodal import __version__
    from bimodal.model.config_io import to_toml
    from bimodal.simulation.resources import check_grid_memory

    require_config(config, "sweep")
    if progress is None:
        progress = someone_watching()
    if phases is not None:
        grid = with_phase_axis(grid, phases)
    g = Grid.from_mapping(grid)
    policy = DurationPolicy(cap=cap, window_min=window_min, window_periods=window_periods,
                            fixed=duration, hop_tail=hop_tail, steady_stop=steady_stop)
    check_grid_memory(g.n_cells)
    # the pool's fork server loads the core while the cells are checked
    prestart(executor if scheduler is None else "dask")
    built = check_cells(config, g)
    inputs = input_digests(config, g.to_json())
    header = make_header(g.to_json(), to_toml(config), policy.to_json(), __version__, g.shape,
                         inputs)
    watch = InputWatch(inputs) if inputs else None
    records: dict[int, dict[str, Any]] = {}
    ck: Checkpoint | None = None
    if checkpoint is not None:
        ck = Checkpoint.open(checkpoint, header, resume=resume, overwrite=overwrite,
                             rods=_rod_counts(config, g))
        records = dict(ck.records)
    try:
        index_of = {}
        cells = []
        for idx in g.indices():
            flat = g.flat(idx)
            index_of[flat] = idx
            if flat not in records:
                cells.append(CellTask(flat, config, g.assignments(idx), policy))
        tasks = _groups(cells)
        # longest first, so the last cells to finish are short ones (better load balance)
        est = {t.flat: _group_estimate(t, built) for t in tasks}
        del built
        tasks.sort(key=lambda t: (-est[t.flat], t.flat))
        bad = {"diverged": 0, "error": 0}
        for r in records.values():
            if r.get("status") in bad:
                bad[r["status"]] += 1
        bar = tqdm(total=g.n_cells, initial=len(records), disable=not progress, unit="cell",
                   desc="sweep", file=sys.stderr, dynamic_ncols=True, smoothing=0.1)
        try:
            with contextlib.closing(iter_records(tasks, executor, max_workers=max_workers,
                                                 scheduler=scheduler, fn=run_cells)) as it:
                for rec in it:
                    rec["index"] = list(index_of[rec["flat"]])
                    changed = watch.changed() if watch is not None else None
                    if changed is not None:   # this cell may have read the new contents
                        where = (f"; the {len(records)} cells finished before are kept in"
                                 f" {checkpoint}: restore the file and --resume, or"
                                 " --overwrite" if ck is not None and records else "")
                        raise CheckpointError(f"the contents of {changed} changed while the"
                                              " sweep ran: its cells would mix two inputs"
                                              + where)
                    if ck is not None:
                        ck.append(rec)
                    records[rec["flat"]] = rec
                    if rec["status"] in bad:
                        bad[rec["status"]] += 1
                        bar.set_postfix(bad, refresh=False)
                    bar.update(1)
                    if on_record is not None:
                        on_record(rec)
        except KeyboardInterrupt:
            raise SweepInterrupted(_done(records, ck), g.n_cells,
                                   Path(checkpoint) if checkpoint is not None else None) from None
        except (CheckpointError, ConfigError, InputFileError, MissingDependencyError):
            raise
        except Exception as exc:
            raise SweepFailed(_done(records, ck), g.n_cells,
                              Path(checkpoint) if checkpoint is not None else None, exc) from exc
        finally:
            bar.close()
    finally:
        if ck is not None:
            ck.close()
            if _header_only(Path(checkpoint)):
                # it holds no finished cell, and would block a plain rerun
                Path(checkpoint).unlink(missing_ok=True)
    ds = build_dataset(g, records, config, policy, header["fingerprint"])
    return reduce_members(ds) if phases is not None else ds


def _rod_counts(config: Config, g: Grid) -> Callable[[int], int]:
    """Cell number -> its rod count (a checkpoint's records are checked against it)."""
    if not any(a.key.startswith("elastic.") for a in g.axes):
        return lambda flat: config.elastic.n
    counts = {g.flat(idx): apply_assignments(config, g.assignments(idx)).elastic.n
              for idx in g.indices()}
    return counts.__getitem__


def someone_watching() -> bool:
    """True when stderr is a terminal or this process is a Jupyter kernel (a notebook)."""
    try:
        if sys.stderr is not None and sys.stderr.isatty():
            return True
    except (AttributeError, ValueError):  # a replaced or closed stderr
        pass
    ipython = sys.modules.get("IPython")
    shell = ipython.get_ipython() if ipython is not None else None
    return shell is not None and "IPKernelApp" in getattr(shell, "config", {})


def _done(records: dict[int, Any], ck: Checkpoint | None) -> int:
    # a record is on disk before it is counted: Ctrl-C in between must not lose it
    return max(len(records), len(ck.records) if ck is not None else 0,
               _records_on_disk(ck.path) if ck is not None else 0)


def _records_on_disk(path: Path) -> int:
    try:
        return max(0, path.read_bytes().count(b"\n") - 1)
    except OSError:
        return 0


def _header_only(path: Path) -> bool:
    """True when the checkpoint file exists and holds no finished cell."""
    try:
        data = path.read_bytes()
    except OSError:
        return False
    return data.count(b"\n") <= 1


class _CallableModule(types.ModuleType):
    """Lets ``bimodal.sweep(...)`` call :func:`sweep` although ``bimodal.sweep`` is this
    package (the module name the issue asks for, and the function name too)."""

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        return sweep(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
