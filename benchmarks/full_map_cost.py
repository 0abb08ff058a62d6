"""Where one candidate's full Fig. 17(b) map spends its time, and what could be left out
without changing the claims it measures (docs/identification.md, "What the full map costs").

    python benchmarks/full_map_cost.py [--candidate 127]

Runs the 21 x 21 map at 8 phases of one candidate of edition 2's log serially in this
process (as a worker of ``identify geometry --map-claims full`` does) and prints a marked
table: per majority mode of the runs, how many runs, their simulated seconds (deterministic)
and their share of the cells' wall time (a share: the machine is shared). Then the checks
of two savings: whether the F_Md = 0 column's 21 torques are the same run at each phase (bit
for bit, every numeric field but the wall time and the cell's own settings), and whether
the proxy's 54 cells at 4 phases, read off these runs, give the proxy run's claims bit for
bit. About 30 CPU-s for the map and 6 for the proxy.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from measured import marker

ROOT = Path(__file__).resolve().parents[1]
LOG = ROOT / "docs/identification/geometry.toml.checkpoint.jsonl"
OWN = {"wall_time", "T_Md", "ramp_time", "duration", "capped", "flat", "index",
       "window_start", "window_end", "end_time"}


def main(argv: list[str]) -> int:
    import numpy as np

    from bimodal.lab import geometry_claims as gc
    from bimodal.lab import geometry_space as gs
    from bimodal.model.params import hopping_preset
    from bimodal.model.vocabulary import decode
    from bimodal.sweep import reduce_members, sweep, with_phase_axis

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--candidate", type=int, default=127)
    a = ap.parse_args(argv)
    log = {r["flat"]: r for r in map(json.loads, LOG.read_text().splitlines()[1:])}
    if a.candidate not in log:
        raise SystemExit(f"--candidate {a.candidate}: not in the log (0 to {len(log) - 1})")
    hop = gs.apply_geometry(hopping_preset(), log[a.candidate]["x"])
    grid = {"force": gc.FULL_GRID[0], "torque": gc.FULL_GRID[1]}
    c0, t0 = time.process_time(), time.perf_counter()
    runs = sweep(hop, with_phase_axis(grid, 8), executor="serial", progress=False)
    cpu, wall = time.process_time() - c0, time.perf_counter() - t0
    pdim = next(d for d in runs.dims if runs[d].attrs.get("key") == "motor.theta_M0")
    runs = runs.transpose("force", "torque", pdim, ...)
    modes = decode(runs["mode"]).values.astype(str)
    sim = runs["end_time"].values
    wt = runs["wall_time"].values
    print(marker(f"full_map_cost.py --candidate {a.candidate}"))
    print("| mode of the run | runs | simulated s | share of the cells' wall time |")
    print("|---|---|---|---|")
    for m in sorted(set(modes.ravel()), key=lambda m: -sim[modes == m].sum()):
        s = modes == m
        print(f"| {m} | {int(s.sum())} | {sim[s].sum():.0f} | {wt[s].sum() / wt.sum():.0%} |")
    print(f"| all | {modes.size} | {sim.sum():.0f} | 100% |")
    rows = sim.sum(axis=(0, 2))
    tq = runs["torque"].values
    low = tq <= 0.009 + 1e-12
    print(f"\nCPU {cpu:.1f} s, wall {wall:.1f} s in one process; the torques 0 to 9 mN m:"
          f" {rows[low].sum() / rows.sum():.0%} of the simulated time,"
          f" {wt[:, low].sum() / wt.sum():.0%} of the wall time.")
    # F_Md = 0: is each phase one run whatever the torque?
    zero = runs.isel(force=0)
    same = True
    for name, da in zero.data_vars.items():
        if name in OWN or da.dtype.kind not in "fi":
            continue
        v = da.values
        same &= bool(np.array_equal(v, np.broadcast_to(v[:1], v.shape), equal_nan=True))
    print(f"F_Md = 0: {zero.sizes['torque']} torques x 8 phases; each phase's runs bit for bit"
          f" the same over the torques: {'yes' if same else 'no'}; their simulated time"
          f" {sim[0].sum():.0f} s ({sim[0].sum() / sim.sum():.1%}), wall share"
          f" {wt[0].sum() / wt.sum():.1%}.")
    # the proxy read off the full map against a proxy run
    sub = gc._subset(runs, {"force": gc.PROXY_GRID[0], "torque": gc.PROXY_GRID[1]}, 8, 4)
    c1 = time.process_time()
    proxy = sweep(hop, {"force": gc.PROXY_GRID[0], "torque": gc.PROXY_GRID[1]},
                  executor="serial", progress=False, phases=4)
    pcpu = time.process_time() - c1
    from bimodal.analysis import map_claims as mc
    from bimodal.sweep import majority_view

    full_m = mc.measure_map(reduce_members(runs), majority_view(reduce_members(runs)))
    sub_m = mc.measure_map(sub, majority_view(sub))
    run_m = mc.measure_map(proxy, majority_view(proxy))
    ident = all(json.dumps(vars(sub_m[k]), sort_keys=True, default=str)
                == json.dumps(vars(run_m[k]), sort_keys=True, default=str) for k in run_m)
    print(f"The proxy (54 cells x 4 phases, {pcpu:.1f} CPU-s run on its own) read off the full"
          f" map's runs: its six map claims {'identical' if ident else 'DIFFERENT'} to the"
          " proxy run's, bit for bit; on the full map: " + "; ".join(
              f"{k.replace('map_', '')} {full_m[k].value:.3g}" for k in full_m) + ".")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
