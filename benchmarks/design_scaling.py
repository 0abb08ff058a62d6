"""Wall time of a design search one design at a time and a generation at a time on workers.

Run: python benchmarks/design_scaling.py [--body ryugu] [--budget 12] [--seed 0]
         [--executors serial,process,dask] [--workers 2]
Each executor runs ``bimodal.design`` in a fresh Python process (so its pool start-up and
numba cache loading are its own) on the same search, and the outputs are compared byte for
byte with the serial one's (trials.csv, pareto.csv, pareto.nc). Prints the wall time, the
summed per-design time, the speed-up over serial and the machine's load average beside each.
Nothing is asserted.
"""

import argparse
import filecmp
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from measured import marker

CHILD = """
import json, sys, time
import bimodal
a = json.loads(sys.argv[1])
t0 = time.perf_counter()
r = bimodal.design(body=a["body"], budget=a["budget"], seed=a["seed"], out=a["out"],
                   executor=a["executor"], max_workers=a["workers"])
wall = time.perf_counter() - t0
times = [float(x.split(",")[1]) for x in
         open(a["out"] + "/timing.csv").read().splitlines()[1:]]
print(json.dumps({"wall": wall, "sum": sum(times), "n": len(r.trials)}))
"""


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--body", default="ryugu")
    ap.add_argument("--budget", type=int, default=12)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--executors", default="serial,process,dask")
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for ex in a.executors.split(","):
            out = str(Path(tmp) / ex)
            arg = json.dumps({"body": a.body, "budget": a.budget, "seed": a.seed, "out": out,
                              "executor": ex, "workers": a.workers})
            load = os.getloadavg()[0]
            t0 = time.perf_counter()
            proc = subprocess.run([sys.executable, "-c", CHILD, arg], capture_output=True,
                                  text=True, check=True)
            total = time.perf_counter() - t0
            res = json.loads(proc.stdout.strip().splitlines()[-1])
            same = all(filecmp.cmp(Path(tmp) / "serial" / f, Path(out) / f, shallow=False)
                       for f in ("trials.csv", "pareto.csv", "pareto.nc")) \
                if (Path(tmp) / "serial").exists() else None
            rows.append((ex, res, total, load, same))
    base = next((r[1]["wall"] for r in rows if r[0] == "serial"), None)

    print(f"{a.body}, budget {a.budget}, seed {a.seed}, {a.workers} workers")
    argv = "".join(f" --{k} {v}" for k, v, d in (("body", a.body, "ryugu"),
                                                  ("budget", a.budget, 12), ("seed", a.seed, 0),
                                                  ("executors", a.executors,
                                                   "serial,process,dask"),
                                                  ("workers", a.workers, 2)) if v != d)
    print(marker(f"design_scaling.py{argv}"))
    print("| executor | designs | wall (s) | process incl. start (s) | summed design time (s) |"
          " speed-up | load before | outputs as serial |")
    print("|---|---|---|---|---|---|---|---|")
    for ex, res, total, load, same in rows:
        up = f"{base / res['wall']:.2f}" if base else ""
        print(f"| {ex} | {res['n']} | {res['wall']:.1f} | {total:.1f} | {res['sum']:.1f} | {up} |"
              f" {load:.2f} | {'' if same is None else ('yes' if same else 'NO')} |")


if __name__ == "__main__":
    main()
