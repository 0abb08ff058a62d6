"""A sweep analyses its runs from the core's arrays without building a Dataset
(bimodal.simulation.run_arrays, issue 21): the analysis and each cell's record must be the
same bit for bit as from the full result."""

from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr

from bimodal.analysis import analyse
from bimodal.model.params import hopping_preset, vibration_preset
from bimodal.simulation import kernel_work
from bimodal.simulation.engine import SimulationDiverged, simulate
from bimodal.simulation.result import SimulationResult
from bimodal.simulation.run_arrays import RunArrays
from bimodal.sweep.cell import (
    CellTask,
    DurationPolicy,
    _finished,
    _nan_record,
    _prepared,
)

BASE = hopping_preset().replace(**{"environment.gravity": 1.25e-3})

CELLS = [(0.0, 0.0015), (2.0, 0.0), (4.5, 0.0045), (6.5, 0.009), (3.0, 0.015),
         (10.0, 0.03)]
"""(F_Md, T_Md): stationary (a steady stop), micro-hopping (constant speed and ramped),
rotational hops, tumbling on the Fig. 17 grid."""


def _same(a, b) -> bool:
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, list | tuple):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, float) and math.isnan(a):
        return isinstance(b, float) and math.isnan(b)
    return type(a) is type(b) and a == b


def _outcome(cfg, steady, arrays):
    try:
        return simulate(cfg, steady=steady, arrays=arrays)
    except SimulationDiverged as exc:
        return exc


@pytest.mark.parametrize("force,torque", CELLS)
def test_a_cells_record_from_the_arrays_is_the_one_from_the_full_result(force, torque):
    policy = DurationPolicy()
    task = CellTask(0, BASE, (("command.F_Md", force), ("command.T_Md", torque)), policy)
    rec = _nan_record()
    cfg = _prepared(task, rec)
    light = _outcome(cfg, policy.steady(cfg), True)
    full = _outcome(cfg, policy.steady(cfg), False)
    assert isinstance(light, RunArrays) and isinstance(full, SimulationResult)
    assert _same(_finished(dict(rec), light), _finished(dict(rec), full))
    assert _same(analyse(light).to_dict(), analyse(full).to_dict())
    # and the full result is one call away, the same dataset
    assert light.to_result().data.identical(full.data)


def test_vibration_run_analysed_alike_and_its_dataset_rebuilt():
    cfg = vibration_preset(0.219).replace(**{"sim.duration": 3.0})
    light, full = simulate(cfg, arrays=True), simulate(cfg)
    assert _same(analyse(light).to_dict(), analyse(full).to_dict())
    xr.testing.assert_identical(light.to_result().data, full.data)
    assert light.n_rods == full.n_rods and np.array_equal(light.time, full.time)
    assert "s" in light.data and "nothing" not in light.data


def test_the_kernel_work_of_a_run_is_counted():
    cfg = vibration_preset(0.219).replace(**{"sim.duration": 0.5})
    before = kernel_work.totals()
    simulate(cfg)
    work = kernel_work.totals() - before
    assert work.steps == round(0.5 / cfg.sim.dt)
    assert work.seconds >= 0.0


def test_the_cli_prints_the_same_metrics_without_the_dataset(tmp_path):
    # with nothing to save, `simulate` analyses the core's arrays; with --out, the full result
    from inprocess import run_main

    args = ["simulate", "--json", "--duration", "1.5", "--torque", "0.004"]
    code_a, light, err_a = run_main(args)
    code_b, full, err_b = run_main([*args, "--out", str(tmp_path / "run.nc")])
    assert (code_a, code_b) == (0, 0), err_a + err_b
    assert (tmp_path / "run.nc").is_file()
    assert light == full


SIMULATE_PROBE = """
import sys
from bimodal.cli import main
sys.argv = ["bimodal", "simulate", "--json", "--duration", "0.2"]
try:
    main()
except SystemExit as exc:
    assert not exc.code, exc.code
print(sorted(m for m in ("xarray", "pandas", "dask", "matplotlib") if m in sys.modules))
"""


def test_simulate_json_imports_no_xarray_pandas_or_dask():
    # half of a short `simulate`'s CPU was importing them and xarray's first Dataset (issue 21)
    import os
    import subprocess
    import sys
    from pathlib import Path

    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1] / "src")}
    proc = subprocess.run([sys.executable, "-c", SIMULATE_PROBE], capture_output=True,
                          text=True, env=env, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert proc.stdout.splitlines()[-1] == "[]"
