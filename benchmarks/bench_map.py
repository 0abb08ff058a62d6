"""Wall time and peak memory of the Fig. 17 map (21 x 21 cells at g = 1.25e-3 G).

Run:  python benchmarks/bench_map.py            # the full map, process pool and Dask
      python benchmarks/bench_map.py --quick    # 5 x 5 cells, also serially
      python benchmarks/bench_map.py --executors serial,process,dask
      python benchmarks/bench_map.py --phases 8 --executors process   # 8 phases per cell
      python benchmarks/bench_map.py --reproduce   # also time `bimodal reproduce` (8 phases)

Each executor runs in a fresh Python process, so its numbers are its own: the wall time
of ``bimodal.sweep`` (worker start-up and numba cache loading included), and the peak
memory as ``resource.getrusage`` reports it (max RSS of the process itself, and the
largest of its reaped children), plus the peak of the summed RSS of the process and all
its descendants sampled from /proc every 0.2 s (pool workers under the forkserver are
grandchildren, which getrusage does not see). Nothing is asserted.

Measured on an idle 2-core machine with the identified robot (docs/sweeps.md, "Cells that
share their ramp"): ``--phases 8 --executors process`` 117.1 s before the shared ramps and
65.6 s after; ``bimodal reproduce`` 167 s / 110 s wall.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import threading
import time
from pathlib import Path

FULL = {"force": "0:10:0.5", "torque": "0:0.03:0.0015"}
QUICK = {"force": "0:10:2.5", "torque": "0:0.03:0.0075"}


def _children_of() -> dict[int, list[int]]:
    kids: dict[int, list[int]] = {}
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            stat = (d / "stat").read_text()
        except OSError:
            continue
        ppid = int(stat.rpartition(")")[2].split()[1])
        kids.setdefault(ppid, []).append(int(d.name))
    return kids


def _rss_kb(pid: int) -> int:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    except OSError:
        pass
    return 0


class TreeMemory(threading.Thread):
    """Peak of the summed RSS of this process and its descendants (kB), sampled."""

    def __init__(self, period: float = 0.2):
        super().__init__(daemon=True)
        self.period, self.peak_kb, self.peak_procs = period, 0, 0
        self._halt = threading.Event()

    def run(self) -> None:
        if not Path("/proc/self/status").exists():
            return
        while not self._halt.is_set():
            kids = _children_of()
            todo, tree = [os.getpid()], []
            while todo:
                p = todo.pop()
                tree.append(p)
                todo.extend(kids.get(p, []))
            total = sum(_rss_kb(p) for p in tree)
            if total > self.peak_kb:
                self.peak_kb, self.peak_procs = total, len(tree)
            self._halt.wait(self.period)

    def stop(self) -> None:
        self._halt.set()
        self.join()


def child(executor: str, quick: bool, workers: int | None, phases: int | None = None) -> None:
    """Run one map with one executor and print one JSON line of figures."""
    from bimodal.model.params import hopping_preset
    from bimodal.sweep import decode, sweep

    cfg = hopping_preset().replace(**{"environment.gravity": 1.25e-3})
    mem = TreeMemory()
    mem.start()
    t0 = time.perf_counter()
    ds = sweep(cfg, QUICK if quick else FULL, executor, max_workers=workers, phases=phases)
    wall = time.perf_counter() - t0
    mem.stop()
    me = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    kids = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    modes = decode(ds["mode"]).values.ravel().tolist()
    print(json.dumps({
        "executor": executor, "cells": int(ds["velocity"].size), "wall_s": wall,
        "cell_wall_sum_s": float(ds["wall_time"].sum()),
        "sim_time_sum_s": float(ds["duration"].sum()),
        "end_time_sum_s": float(ds["end_time"].sum()) if "end_time" in ds else float("nan"),
        "max_cell_wall_s": float(ds["wall_time"].max()),
        "maxrss_self_mb": me / 1024, "maxrss_children_mb": kids / 1024,
        "tree_peak_mb": mem.peak_kb / 1024, "tree_procs": mem.peak_procs,
        "modes": {m: modes.count(m) for m in sorted(set(modes))},
        "status": {s: int((decode(ds["status"]).values == s).sum()) for s in ("ok", "diverged",
                                                                               "error")},
    }), flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="5 x 5 cells instead of 21 x 21")
    ap.add_argument("--executors", default=None,
                    help="comma-separated (default: serial,process,dask with --quick, else"
                         " process,dask)")
    ap.add_argument("--workers", type=int, default=None, help="workers (default: cores)")
    ap.add_argument("--phases", type=int, default=None,
                    help="initial eccentric phases per cell (an ensemble map)")
    ap.add_argument("--reproduce", action="store_true",
                    help="also time `bimodal reproduce` (default 8 phases) in a fresh process")
    ap.add_argument("--child", default=None, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.child:
        child(a.child, a.quick, a.workers, a.phases)
        return
    names = (a.executors or ("serial,process,dask" if a.quick else "process,dask")).split(",")
    grid = QUICK if a.quick else FULL
    print(f"map {grid} at g = 1.25e-3 G (preset hopping), {a.phases or 1} phase(s) per cell,"
          f" cores {os.cpu_count()}")
    rows = []
    for name in names:
        cmd = [sys.executable, __file__, "--child", name]
        cmd += ["--quick"] if a.quick else []
        cmd += ["--workers", str(a.workers)] if a.workers else []
        cmd += ["--phases", str(a.phases)] if a.phases else []
        out = subprocess.run(cmd, capture_output=True, text=True)
        if out.returncode != 0:
            print(f"{name}: failed\n{out.stderr[-2000:]}")
            continue
        rows.append(json.loads(out.stdout.strip().splitlines()[-1]))
    print(f"{'executor':<9} {'cells':>5} {'wall s':>8} {'sum cell s':>10} {'max cell s':>10}"
          f" {'self MB':>8} {'child MB':>8} {'tree MB':>8}  modes / status")
    for r in rows:
        print(f"{r['executor']:<9} {r['cells']:>5} {r['wall_s']:>8.2f}"
              f" {r['cell_wall_sum_s']:>10.2f} {r['max_cell_wall_s']:>10.2f}"
              f" {r['maxrss_self_mb']:>8.0f} {r['maxrss_children_mb']:>8.0f}"
              f" {r['tree_peak_mb']:>8.0f}  {r['modes']} {r['status']}")
    if rows:
        print(f"simulated time summed over cells: {rows[0]['sim_time_sum_s']:.0f} s planned,"
              f" {rows[0]['end_time_sum_s']:.0f} s to each run's end (a shared ramp counted"
              " in every cell that shares it)")
    if a.reproduce:
        import tempfile

        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            out = subprocess.run([sys.executable, "-m", "bimodal", "reproduce", "--out", tmp],
                                 capture_output=True, text=True)
            wall = time.perf_counter() - t0
        last = (out.stdout.strip().splitlines() or ["(no output)"])[-1]
        print(f"bimodal reproduce (8 phases): {wall:.1f} s wall; {last}")


if __name__ == "__main__":
    main()
