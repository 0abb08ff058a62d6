"""Issue 21's test-suite row: the README's test command timed, with what it costs and how
fast the host was while it ran.

Run:  python benchmarks/bench_suite.py              # one run of the default suite
      python benchmarks/bench_suite.py --runs 3     # three, one after another

Each run is ``python -m pytest -n 2 -q -p no:cacheprovider`` (the README's second line
without the install; pyproject.toml's options: the slow tests deselected) from the
project's root, in a fresh process tree. Columns: wall time; CPU time of the whole tree
(user + system of pytest, its two xdist workers and every descendant: CLI subprocesses,
pools, Chromium; this process is their subreaper, as in ``bench_speed.py``); the kernel's
steps and CPU time counted in the two workers (their in-process runs and their sweep
pools', :mod:`bimodal.simulation.kernel_work`, through ``suite_kernel_plugin.py``; the
command-line subprocesses' runs are not counted); the floor ``CPU / 2 cores`` (the wall
time the tree's CPU needs on two cores kept busy) and wall / floor; the host probe before
and after (a fixed pure-Python loop, ``sum(i * i for i in range(2 * 10**7))`` in a fresh
interpreter, best of 3: the same code takes longer when the host is slower); the 1-minute
load average before; and pytest's summary. Nothing is asserted.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

from bench_speed import CORES, _children, _reap_orphans, _subreaper
from measured import marker

ROOT = Path(__file__).resolve().parents[1]
GOAL = "<= 4 min wall"
PROBE = "import time; t = time.perf_counter(); sum(i * i for i in range(2 * 10**7));" \
        " print(time.perf_counter() - t)"


def probe() -> float:
    """Seconds of the fixed loop in a fresh interpreter, best of 3."""
    return min(float(subprocess.run([sys.executable, "-c", PROBE], capture_output=True,
                                    text=True, check=True).stdout) for _ in range(3))


class Reaper(threading.Thread):
    """Reaps the orphans reparented to this process (its subreaper) while the suite runs, as
    init would: a test that checks that a stopped sweep's workers are gone (no process left
    in the group) would otherwise see them as zombies. Leaves pytest itself to ``wait``."""

    def __init__(self, keep: int):
        super().__init__(daemon=True)
        self.keep, self._halt = keep, threading.Event()

    def run(self) -> None:
        while not self._halt.is_set():
            try:
                info = os.waitid(os.P_ALL, 0, os.WEXITED | os.WNOHANG | os.WNOWAIT)
            except ChildProcessError:
                info = None
            if info is not None and info.si_pid != self.keep:
                os.waitpid(info.si_pid, 0)   # counted in RUSAGE_CHILDREN from now on
                continue
            self._halt.wait(0.02)

    def stop(self) -> None:
        self._halt.set()
        self.join()


def run_suite(extra: list[str]) -> dict:
    with tempfile.TemporaryDirectory(prefix="bench-suite-") as kdir:
        env = {**os.environ, "BENCH_SUITE_KERNEL_DIR": kdir,
               "PYTHONPATH": os.pathsep.join(filter(None, [str(ROOT / "benchmarks"),
                                                           os.environ.get("PYTHONPATH")]))}
        cmd = [sys.executable, "-m", "pytest", "-n", str(CORES), "-q", "-p", "no:cacheprovider",
               "-p", "suite_kernel_plugin", *extra]
        before, load = probe(), os.getloadavg()[0]
        c0, t0 = _children(), time.perf_counter()
        with tempfile.TemporaryFile("w+") as out:
            proc = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=out,
                                    stderr=subprocess.STDOUT, text=True)
            reaper = Reaper(proc.pid)
            reaper.start()
            proc.wait()
            wall = time.perf_counter() - t0
            reaper.stop()
            out.seek(0)
            stdout = out.read()
        _reap_orphans()
        cpu = _children() - c0
        after = probe()
        work = [json.loads(p.read_text()) for p in sorted(Path(kdir).glob("gw*.json"))]
    lines = [x for x in stdout.splitlines() if x.strip()]
    return {"wall_s": wall, "cpu_s": cpu, "kernel_s": sum(w["seconds"] for w in work),
            "steps": sum(w["steps"] for w in work), "workers": len(work),
            "probe_before": before, "probe_after": after, "load": load,
            "summary": lines[-1].strip("= ") if lines else "", "returncode": proc.returncode,
            "failed": [x for x in lines if x.startswith(("FAILED", "ERROR"))]}


HEADER = ("| run | wall s | CPU-s tree | kernel CPU-s (workers) | kernel M steps |"
          " floor s (CPU / 2 cores) | wall / floor | probe s before / after | load |"
          " goal | pytest |\n|---|---|---|---|---|---|---|---|---|---|---|")


def table_line(i: int, r: dict) -> str:
    floor = r["cpu_s"] / CORES
    status = "" if r["returncode"] == 0 else f" (exit {r['returncode']})"
    return (f"| {i} | {r['wall_s']:.1f} | {r['cpu_s']:.1f} | {r['kernel_s']:.1f} |"
            f" {r['steps'] / 1e6:.1f} | {floor:.1f} | {r['wall_s'] / floor:.2f} |"
            f" {r['probe_before']:.2f} / {r['probe_after']:.2f} | {r['load']:.2f} | {GOAL} |"
            f" {r['summary']}{status} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=1, help="runs, one after another")
    ap.add_argument("--json", default=None, help="also write the figures to this file")
    ap.add_argument("pytest_args", nargs="*", help="more pytest arguments (e.g. test files)")
    a = ap.parse_args()
    if not 1 <= a.runs <= 20:
        raise SystemExit(f"--runs = {a.runs} is out of range: must be from 1 to 20")
    if a.json and not Path(a.json).resolve().parent.is_dir():
        raise SystemExit(f"--json = {a.json}: its folder does not exist")
    reaper = _subreaper()
    print(f"root {ROOT}, cores {os.cpu_count()}, subreaper {reaper}")
    args = "".join(f" {x}" for x in (["--runs", str(a.runs)] if a.runs > 1 else [])
                   + a.pytest_args)
    print(marker(f"bench_suite.py{args}"))
    print(HEADER, flush=True)
    results = []
    for i in range(1, a.runs + 1):
        r = run_suite(a.pytest_args)
        results.append(r)
        print(table_line(i, r), flush=True)
        for x in r["failed"]:
            print(f"  {x}", file=sys.stderr, flush=True)
    if a.json:
        Path(a.json).write_text(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
