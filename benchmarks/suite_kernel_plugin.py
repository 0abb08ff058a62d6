"""pytest plugin of ``bench_suite.py``: each xdist worker writes the kernel work it counted
(its in-process runs and its sweep pools' workers, :mod:`bimodal.simulation.kernel_work`)
to ``$BENCH_SUITE_KERNEL_DIR/<worker>.json`` when it ends. Changes nothing in a test."""

from __future__ import annotations

import json
import os
from pathlib import Path


def pytest_unconfigure(config) -> None:
    folder = os.environ.get("BENCH_SUITE_KERNEL_DIR")
    worker = os.environ.get("PYTEST_XDIST_WORKER", "controller")
    if not folder:
        return
    from bimodal.simulation import kernel_work

    work = kernel_work.totals()
    Path(folder, f"{worker}.json").write_text(json.dumps({"steps": work.steps,
                                                         "seconds": work.seconds}))
