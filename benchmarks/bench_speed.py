"""Issue 21's table: where the time of each command goes, against the kernel's own time.

Run:  python benchmarks/bench_speed.py                    # every row
      python benchmarks/bench_speed.py --rows map8,quick   # some rows
      python benchmarks/bench_speed.py --rows map8 --json after.json

Rows (each in a fresh Python process, so its numbers are its own):

- ``map8``: the 21 x 21 Fig. 17 map at g = 1.25e-3 G, 8 phases a cell, process pool (what
  ``bench_map.py --phases 8 --executors process`` runs);
- ``reproduce``, ``quick``: ``bimodal reproduce`` and ``bimodal reproduce --quick`` (the CLI,
  in the child process, into a temporary folder);
- ``import``, ``help``: ``python -c "import bimodal"`` and ``python -m bimodal --help``, best
  of 5 (and whether numba was imported);
- ``clone``: a 10 ms run from a fresh copy of the package with an empty cache folder (it
  compiles the core), then from a second copy at another path with that cache (it must
  load it: the cache is keyed by the core's source digest, not the checkout's path);
- ``terrain``: the kernel's per-step cost on the flat motion with each profile kind's code
  (a 0 deg slope, a rough ground of RMS 0, a level CSV profile) against flat ground;
- ``kernel``: for reference, the kernel's rate (steps per CPU-s inside its calls) on a
  micro-hopping cell of the map, the run type of most of its steps.

Columns: wall time; CPU time of the whole process tree (user + system of the child and
every descendant, the fork server's workers included: this process makes itself the
children's subreaper, so the fork server, which outlives its parent, is reparented here
and reaped, and ``RUSAGE_CHILDREN`` then holds it and the workers it reaped; a sampled sum
over /proc is printed beside it as a check); kernel steps and the kernel's CPU time as
:mod:`bimodal.simulation.kernel_work` counts them (the runs of the process and of its sweep
workers); the kernel rate (steps per kernel CPU-s, measured on the row's own runs); the
kernel-time limit ``steps / rate / 2 cores``; and the ratios wall / limit and CPU / kernel.
A tree without the counter (an older checkout) prints n/a there. Each row also prints the
load average before it, and a digest of its results (the map's variables but its wall
times, ``reproduce``'s claims.json), to compare two checkouts (``BENCH_MAP_OUT=map.nc`` saves
the map too). Nothing is asserted.
"""

from __future__ import annotations

import argparse
import ctypes
import hashlib
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

from measured import marker

CORES = 2
"""Cores the limit is computed for (issue 21's machine)."""

FULL = {"force": "0:10:0.5", "torque": "0:0.03:0.0015"}
ROWS = ("map8", "reproduce", "quick", "import", "help", "clone", "terrain", "kernel")
GOALS = {
    "map8": "<= 40 s wall; CPU <= 1.2x kernel",
    "reproduce": "<= 80 s wall",
    "quick": "<= 25 s wall",
    "import": "<= 0.15 s",
    "help": "<= 0.3 s",
    "clone": "compile once per machine and core",
    "terrain": "<= +25 % per step",
    "kernel": "(reference)",
}


# --- in the child -------------------------------------------------------------------

def _kernel() -> dict[str, Any]:
    try:
        from bimodal.simulation import kernel_work
    except ImportError:     # a checkout without the counter
        return {"steps": None, "kernel_s": None}
    w = kernel_work.totals()
    return {"steps": w.steps, "kernel_s": w.seconds}


def _digest_map(ds: Any) -> str:
    h = hashlib.sha256()
    for name in sorted(ds.data_vars):
        if name.startswith("wall_time"):   # and its ensemble mean and sd
            continue
        h.update(name.encode())
        h.update(ds[name].values.astype(str if ds[name].dtype == object else
                                        ds[name].dtype).tobytes())
    return h.hexdigest()[:16]


def child_map8() -> dict[str, Any]:
    from bimodal.model.params import hopping_preset
    from bimodal.sweep import decode, sweep

    cfg = hopping_preset().replace(**{"environment.gravity": 1.25e-3})
    t0 = time.perf_counter()
    ds = sweep(cfg, FULL, "process", phases=8)
    inner = time.perf_counter() - t0
    if os.environ.get("BENCH_MAP_OUT"):   # to compare two checkouts variable by variable
        from bimodal.sweep import save_map

        save_map(ds, os.environ["BENCH_MAP_OUT"])
    modes = decode(ds["mode"]).values.ravel().tolist()
    return {"inner_wall_s": inner, "runs": int(ds["velocity"].size), "digest": _digest_map(ds),
            "modes": {m: modes.count(m) for m in sorted(set(modes))}}


def child_reproduce(quick: bool) -> dict[str, Any]:
    from bimodal.cli import main

    with tempfile.TemporaryDirectory() as tmp:
        sys.argv = ["bimodal", "reproduce", "--out", tmp, *(["--quick"] if quick else [])]
        code: Any = 0
        try:
            main()
        except SystemExit as exc:
            code = exc.code
        claims = Path(tmp, "claims.json")
        digest = (hashlib.sha256(claims.read_bytes()).hexdigest()[:16] if claims.exists()
                  else "none")
    return {"exit": code, "digest": digest}


def child_tiny() -> dict[str, Any]:
    from bimodal.model.params import vibration_preset
    from bimodal.simulation.engine import simulate

    simulate(vibration_preset().replace(**{"sim.duration": 0.01}))
    return {}


def child_terrain() -> dict[str, Any]:
    import numpy as np

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from bench_core import core_rate

    from bimodal.model.params import vibration_preset

    base = vibration_preset(0.219)
    tmp = Path(tempfile.mkdtemp())
    level = tmp / "level.csv"
    level.write_text("x,y\n" + "".join(f"{x:.6f},0\n" for x in np.linspace(-0.5, 2.5, 3001)))
    cases = {"flat": {}, "slope 0 deg": {"terrain.kind": "slope", "terrain.slope_deg": 0.0},
             "rough RMS 0": {"terrain.kind": "rough", "terrain.rms": 0.0},
             "level CSV": {"terrain.kind": "profile", "terrain.file": str(level)}}
    rates = {}
    for changes in cases.values():
        core_rate(base.replace(**changes), 1)   # compile or load
    # interleaved, best of 5 each: the load moves less between kinds than between passes
    for _ in range(5):
        for label, changes in cases.items():
            rates[label] = max(rates.get(label, 0.0), core_rate(base.replace(**changes), 1))
    shutil.rmtree(tmp, ignore_errors=True)
    cost = {k: rates["flat"] / v - 1.0 for k, v in rates.items() if k != "flat"}
    # the kernel is called directly here (bench_core.core_rate): no step count
    return {"rates": rates, "cost": cost, "worst": max(cost.values()), "no_count": True}


def child_kernel() -> dict[str, Any]:
    """The kernel alone (its CPU time inside its calls, by the counter) on a micro-hopping
    cell of the map, best of 3."""
    from bimodal.model.params import hopping_preset
    from bimodal.simulation import kernel_work
    from bimodal.simulation.engine import simulate

    cfg = hopping_preset().replace(**{"environment.gravity": 1.25e-3, "command.T_Md": 0.0045,
                                      "sim.duration": 10.0}).with_force(5.0)
    simulate(cfg.replace(**{"sim.duration": 0.01}))   # load the core
    best = 0.0
    for _ in range(3):
        w0 = kernel_work.totals()
        simulate(cfg)
        best = max(best, (kernel_work.totals() - w0).rate)
    return {"rate": best, "no_count": True}


def child(name: str) -> None:
    out: dict[str, Any]
    if name == "map8":
        out = child_map8()
    elif name in ("reproduce", "quick"):
        out = child_reproduce(name == "quick")
    elif name == "tiny":
        out = {**child_tiny(), "no_count": True}   # 100 steps: start-up is the point
    elif name == "terrain":
        out = child_terrain()
    elif name == "kernel":
        out = child_kernel()
    else:
        raise SystemExit(f"unknown child {name}")
    if not out.pop("no_count", False):
        out.update(_kernel())
    me = resource.getrusage(resource.RUSAGE_SELF)
    out["self_cpu_s"] = me.ru_utime + me.ru_stime   # this process alone, not its workers
    print("BENCH " + json.dumps(out), flush=True)


# --- in the parent ------------------------------------------------------------------

def _subreaper() -> bool:
    """Make orphaned descendants (a fork server outliving its parent) children of this
    process, so that they are reaped here and counted in RUSAGE_CHILDREN (Linux)."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        return libc.prctl(36, 1, 0, 0, 0) == 0   # PR_SET_CHILD_SUBREAPER
    except (OSError, AttributeError):
        return False


def _children() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


class TreeCPU(threading.Thread):
    """utime + stime of every descendant of ``pid``, sampled from /proc (a check of the
    rusage figure: a process's last 0.1 s before it exits are missed)."""

    def __init__(self, pid: int, period: float = 0.1):
        super().__init__(daemon=True)
        self.pid, self.period, self.seen = pid, period, {}
        self.tick = os.sysconf("SC_CLK_TCK")
        self._halt = threading.Event()

    def run(self) -> None:
        me = os.getpid()
        while not self._halt.is_set():
            kids: dict[int, list[int]] = {}
            stats: dict[int, list[str]] = {}
            for d in Path("/proc").iterdir():
                if not d.name.isdigit():
                    continue
                try:
                    f = (d / "stat").read_text().rpartition(")")[2].split()
                except OSError:
                    continue
                stats[int(d.name)] = f
                kids.setdefault(int(f[1]), []).append(int(d.name))
            todo = [p for p in kids.get(me, [])]
            while todo:
                p = todo.pop()
                if p in stats:
                    f = stats[p]
                    self.seen[p] = (int(f[11]) + int(f[12])) / self.tick
                todo.extend(kids.get(p, []))
            self._halt.wait(self.period)

    def stop(self) -> float:
        self._halt.set()
        self.join()
        return sum(self.seen.values())


def _reap_orphans(timeout: float = 60.0) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        try:
            pid, _ = os.waitpid(-1, os.WNOHANG)
        except ChildProcessError:
            return
        if pid == 0:
            time.sleep(0.05)


def measure(cmd: list[str], env: dict[str, str] | None = None, cwd: str | None = None
            ) -> dict[str, Any]:
    """Wall, tree CPU (rusage and sampled) and the child's BENCH line of one command."""
    load = os.getloadavg()[0]
    c0 = _children()
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=env, cwd=cwd)
    sampler = TreeCPU(os.getpid())
    sampler.start()
    stdout, stderr = proc.communicate()
    wall = time.perf_counter() - t0
    _reap_orphans()
    cpu = _children() - c0
    sampled = sampler.stop()
    info: dict[str, Any] = {}
    for line in stdout.splitlines():
        if line.startswith("BENCH "):
            info = json.loads(line[6:])
    return {"wall_s": wall, "cpu_s": cpu, "cpu_sampled_s": sampled, "load": load,
            "returncode": proc.returncode, "stderr": stderr[-3000:], "stdout": stdout[-3000:],
            **info}


def _self(name: str) -> list[str]:
    return [sys.executable, str(Path(__file__).resolve()), "--child", name]


def _best(cmd: list[str], n: int = 5) -> dict[str, Any]:
    runs = [measure(cmd) for _ in range(n)]
    best = min(runs, key=lambda r: r["wall_s"])
    best["cpu_s"] = min(r["cpu_s"] for r in runs)
    return best


def row_clone() -> dict[str, Any]:
    """Cold compile from a fresh copy, then a second copy at another path on that cache."""
    import bimodal

    src = Path(bimodal.__file__).resolve().parent
    root = Path(tempfile.mkdtemp(prefix="bench-clone-"))
    try:
        ignore = shutil.ignore_patterns("__pycache__", "*.pyc")
        a, b = root / "first" / "src", root / "second-clone" / "deeper" / "src"
        for dst in (a, b):
            shutil.copytree(src, dst / "bimodal", ignore=ignore)
        env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR",)}
        env["XDG_CACHE_HOME"] = str(root / "cache")
        cold = measure(_self("tiny"), env={**env, "PYTHONPATH": str(a)}, cwd=str(root))
        warm = measure(_self("tiny"), env={**env, "PYTHONPATH": str(b)}, cwd=str(root))
        folders = sorted(p.name for p in (root / "cache").rglob("*") if p.is_dir()
                         and p.parent.name == "bimodal") if (root / "cache").exists() else []
        cache_files = len(list((root / "cache").rglob("*.nbc")))
    finally:
        shutil.rmtree(root, ignore_errors=True)
    return {**warm, "cold": cold, "cache_folders": folders, "cache_files": cache_files}


def run_row(name: str) -> dict[str, Any]:
    if name in ("map8", "reproduce", "quick", "terrain", "kernel"):
        return measure(_self(name))
    if name == "import":
        r = _best([sys.executable, "-c", "import bimodal"])
        numba = subprocess.run([sys.executable, "-c", "import sys, bimodal;"
                                " print('numba' in sys.modules)"], capture_output=True,
                               text=True).stdout.strip()
        return {**r, "numba_imported": numba}
    if name == "help":
        return _best([sys.executable, "-m", "bimodal", "--help"])
    if name == "clone":
        return row_clone()
    raise SystemExit(f"unknown row {name}")


def _f(v: Any, fmt: str) -> str:
    return "n/a" if v is None else format(v, fmt)


def table_line(name: str, r: dict[str, Any]) -> str:
    steps, kern = r.get("steps"), r.get("kernel_s")
    rate = steps / kern if steps and kern else None
    limit = kern / CORES if kern else None
    ratio_wall = r["wall_s"] / limit if limit else None
    ratio_cpu = r["cpu_s"] / kern if kern else None
    extra = ""
    if name == "clone":
        c = r["cold"]
        extra = (f"cold {c['wall_s']:.1f} s wall / {c['cpu_s']:.1f} CPU-s; second clone"
                 f" {r['wall_s']:.2f} s / {r['cpu_s']:.2f} CPU-s; cache folders"
                 f" {r['cache_folders']}, {r['cache_files']} .nbc")
    elif name == "terrain":
        extra = ", ".join(f"{k} {v:+.1%}" for k, v in r.get("cost", {}).items())
        extra += f"; worst {r.get('worst', float('nan')):+.1%}"
    elif name == "import":
        extra = f"numba imported: {r.get('numba_imported')}"
    elif name == "kernel":
        extra = (f"kernel alone, micro-hopping cell (F_Md 5 N, T_Md 4.5 mN m, 10 s):"
                 f" {r.get('rate', float('nan')) / 1e6:.2f} M steps per CPU-s")
    elif "digest" in r:
        extra = f"digest {r['digest']}"
    if r.get("returncode"):
        extra += f" FAILED (exit {r['returncode']})"
    return (f"| {name} | {r['wall_s']:.2f} | {r['cpu_s']:.2f} ({r['cpu_sampled_s']:.1f}) |"
            f" {_f(steps and steps / 1e6, '.2f')} | {_f(kern, '.2f')} |"
            f" {_f(rate and rate / 1e6, '.2f')} | {_f(limit, '.2f')} | {_f(ratio_wall, '.2f')} |"
            f" {_f(ratio_cpu, '.2f')} | {r['load']:.2f} | {GOALS[name]} | {extra} |")


HEADER = ("| row | wall s | CPU-s tree (sampled) | kernel M steps | kernel CPU-s |"
          " M steps / CPU-s | limit s (2 cores) | wall / limit | CPU / kernel | load |"
          " goal | notes |\n|---|---|---|---|---|---|---|---|---|---|---|---|")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", default=",".join(ROWS), help=f"comma-separated of {ROWS}")
    ap.add_argument("--json", default=None, help="also write the figures to this file")
    ap.add_argument("--child", default=None, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.child:
        child(a.child)
        return
    reaper = _subreaper()
    import bimodal

    print(f"bimodal from {Path(bimodal.__file__).resolve().parent}, cores {os.cpu_count()},"
          f" subreaper {reaper}")
    args = "" if a.rows == ",".join(ROWS) else f" --rows {a.rows}"
    print(marker(f"bench_speed.py{args}"))
    print(HEADER, flush=True)
    results = {}
    for name in a.rows.split(","):
        r = run_row(name)
        results[name] = r
        print(table_line(name, r), flush=True)
        if r.get("returncode"):
            print(r["stderr"], file=sys.stderr)
    print(f"load average after: {os.getloadavg()[0]:.2f}")
    if a.json:
        Path(a.json).write_text(json.dumps(results, indent=1, default=str))


if __name__ == "__main__":
    main()
