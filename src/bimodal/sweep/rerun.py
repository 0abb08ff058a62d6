"""One cell of a saved map, run again exactly as the sweep ran it.

A map records, beside its cells, everything a cell's run depends on: the base configuration
(``config``), the axes (``grid``) and the duration policy (``duration_policy``: duration,
hop tail, early stop on convergence). :func:`rerun_cell` rebuilds the cell's task from them
and runs it with the same steady-state test the sweep used, so the run's metrics are the
cell's record (velocity, window, mode), bit for bit: `bimodal simulate --from-map MAP
--cell I,J` (issue 23, item 4: the viewer's "rerun this cell" command used to return another
window and another velocity).
"""

from __future__ import annotations

import json
import tomllib
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from bimodal.errors import ConfigError, InputFileError
from bimodal.model.params import Config

from .cell import CellTask, DurationPolicy, _prepared
from .grid import Grid

if TYPE_CHECKING:
    import xarray as xr

    from bimodal.simulation.result import SimulationResult


def parse_cell(text: str) -> tuple[int, ...]:
    """``"12,8"`` -> (12, 8): a cell's index along each axis of the map, in axis order."""
    try:
        index = tuple(int(p) for p in str(text).split(","))
    except ValueError:
        raise ConfigError(f"--cell {text!r} is not a cell: give its index along each axis,"
                          " comma-separated, e.g. 12,8") from None
    return index


def cell_task(ds: xr.Dataset, index: Sequence[int]) -> CellTask:
    """The task the sweep ran for the cell at ``index`` (one index per axis of the map's grid,
    the phase axis of an ensemble map included)."""
    try:
        axes = json.loads(ds.attrs["grid"])
        policy = DurationPolicy(**json.loads(ds.attrs["duration_policy"]))
        base = Config.from_dict(tomllib.loads(ds.attrs["config"]))
    except (KeyError, TypeError, ValueError, RecursionError) as exc:
        raise InputFileError(f"the map does not record how its cells were run ({exc}): it was"
                             " not written by bimodal sweep") from None
    grid = Grid.from_mapping({a["name"]: a["values"] for a in axes})
    names = [a.name for a in grid.axes]
    index = tuple(index)
    if len(index) != len(grid.axes):
        raise ConfigError(f"--cell {','.join(map(str, index))}: this map has {len(names)} axes"
                          f" ({', '.join(names)}): give one index for each")
    for i, (k, axis) in enumerate(zip(index, grid.axes, strict=True)):
        if not 0 <= k < axis.size:
            raise ConfigError(f"--cell index {i} ({axis.name}) = {k} is out of range: must be"
                              f" 0 to {axis.size - 1}")
    return CellTask(grid.flat(index), base, grid.assignments(index), policy)


def cell_config(task: CellTask) -> Config:
    """The configuration the cell ran with (its duration and hop tail set by the policy)."""
    rec: dict[str, Any] = {}
    return _prepared(task, rec)


def rerun_cell(ds: xr.Dataset, index: Sequence[int]) -> SimulationResult:
    """Run the cell at ``index`` of the map ``ds`` as the sweep ran it (same config, duration,
    hop tail and early stop): its metrics are the cell's record."""
    from bimodal.simulation.engine import simulate

    task = cell_task(ds, index)
    cfg = cell_config(task)
    return simulate(cfg, steady=task.policy.steady(cfg))
