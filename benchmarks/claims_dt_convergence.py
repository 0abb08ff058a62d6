"""Every scored claim at the default step and at half and a quarter of it (docs/model.md,
"Claims at a converged step").

    python benchmarks/claims_dt_convergence.py [GEOMETRY.toml] [--workers 3]

The presets' robot (or GEOMETRY.toml over both presets) is scored as ``bimodal identify
geometry`` scores a candidate (:func:`bimodal.lab.geometry_claims.evaluate`: 8 phases, the
map proxy) with ``sim.dt`` = 1e-4, 5e-5 and 2.5e-5 s in both presets. Prints a markdown table
(first line: the marker a doc carries): each claim's value at the three steps, the change of
each halving relative to the finer value and relative to the claim's band scale
(:func:`~bimodal.lab.geometry_claims.band_scale`), and its verdict at each step. About
30 + 50 + 90 CPU-s.
"""

from __future__ import annotations

import argparse
import sys
import time
from concurrent.futures import ProcessPoolExecutor

from measured import marker

STEPS = (1e-4, 5e-5, 2.5e-5)


def main(argv: list[str]) -> int:
    from bimodal.lab import geometry_claims as gc
    from bimodal.lab import geometry_space as gs

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("geometry", nargs="?")
    ap.add_argument("--workers", type=int, default=3)
    a = ap.parse_args(argv)
    vib, hop = gc.presets_with(a.geometry)
    x = gs.geometry_of(vib)
    tasks = [gc.CandidateTask(k, x, vib.replace(**{"sim.dt": dt}),
                              hop.replace(**{"sim.dt": dt}), gc.Settings())
             for k, dt in enumerate(STEPS)]
    t0 = time.perf_counter()
    with ProcessPoolExecutor(a.workers) as pool:
        recs = list(pool.map(gc.evaluate, tasks))
    wall = time.perf_counter() - t0
    if any(r["status"] != "ok" for r in recs):
        print("failed:", [r["errors"] for r in recs], file=sys.stderr)
        return 1
    src = f" {a.geometry}" if a.geometry else ""
    print(marker(f"claims_dt_convergence.py{src}"))
    print("| claim | dt 1e-4 | 5e-5 | 2.5e-5 | halving 1: % / band scale | halving 2:"
          " % / band scale | verdicts |")
    print("|---|---|---|---|---|---|---|")
    over = []
    for key in gc.SCORED:
        c = [r["claims"][key] for r in recs]
        v = [ci["value"] for ci in c]
        cells = []
        for i in range(2):
            d = v[i + 1] - v[i]
            rel = abs(d) / abs(v[i + 1]) * 100 if v[i + 1] != 0 else (0.0 if d == 0
                                                                       else float("inf"))
            cells.append(f"{rel:.1f} % / {abs(d) / gc.band_scale(key):.3f}")
            if rel > 5:
                over.append(f"{key} ({i + 1})")
        verdicts = " ".join("pass" if ci["holds"] else "FAIL" for ci in c)
        print(f"| {key} | {v[0]:.4g} | {v[1]:.4g} | {v[2]:.4g} | {cells[0]} | {cells[1]} |"
              f" {verdicts} |")
    same = sum(len({ci["holds"] for ci in (r["claims"][k] for r in recs)}) == 1
               for k in gc.SCORED)
    print(f"\nSame verdict at all three steps: {same} of {len(gc.SCORED)}. Changes over 5 %:"
          f" {', '.join(over) or 'none'}. {wall:.0f} s wall on {a.workers} workers.")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
