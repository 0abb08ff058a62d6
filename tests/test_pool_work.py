"""The process pool's share of issue 21: workers fork from a fork server that has loaded the
compiled core, and the kernel work done in workers is counted in the sweep's process."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from bimodal.model.params import hopping_preset
from bimodal.simulation import kernel_work
from bimodal.sweep import sweep
from bimodal.sweep.executors import warm_up

SRC = Path(__file__).resolve().parents[1] / "src"

# a pool without the sweep's initializer (which would warm the core itself): whatever the
# worker finds loaded, it inherited from the fork server
LOADED_IN_WORKER = """
import concurrent.futures as cf
from bimodal.sweep.executors import _mp_context

def loaded():
    from bimodal.core.integrator import run
    return len(run.overloads)

if __name__ == "__main__":
    ctx = _mp_context()
    if ctx.get_start_method() != "forkserver":
        print("no forkserver")
    else:
        with cf.ProcessPoolExecutor(1, mp_context=ctx) as ex:
            print("overloads", ex.submit(loaded).result())
"""


def test_pool_workers_inherit_the_core_loaded_in_the_fork_server(tmp_path):
    script = tmp_path / "loaded.py"
    script.write_text(LOADED_IN_WORKER)
    proc = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                          timeout=600, env={**os.environ, "PYTHONPATH": str(SRC)})
    assert proc.returncode == 0, proc.stderr[-2000:]
    out = proc.stdout.strip()
    if out == "no forkserver":
        return
    assert out.startswith("overloads ") and int(out.split()[1]) >= 1, out


def test_the_kernel_work_of_pool_workers_is_counted_in_the_sweep_process():
    cfg = hopping_preset().replace(**{"environment.gravity": 1.25e-3, "sim.dt": 2e-4})
    grid = {"force": [2.0, 10.0], "torque": [0.0, 0.015]}
    warm_up()
    before = kernel_work.totals()
    warm_up()   # once per process
    assert kernel_work.totals() == before
    serial = sweep(cfg, grid, "serial", cap=4.0)
    mid = kernel_work.totals()
    pooled = sweep(cfg, grid, "process", max_workers=2, cap=4.0)
    after = kernel_work.totals()
    # the same runs, the same steps, whether they ran here or in the workers (a worker's
    # warm-up, in the fork server, is not sent back)
    assert (after - mid).steps > 0
    assert (mid - before).steps == (after - mid).steps
    assert serial["mode"].values.tolist() == pooled["mode"].values.tolist()
