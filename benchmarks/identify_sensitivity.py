"""How each scored claim moves with each number ``bimodal identify geometry`` searches, at a
candidate (docs/identification.md, "Sensitivity").

    python benchmarks/identify_sensitivity.py [GEOMETRY.toml] [--step 0.05] [--workers 2]

The candidate is the presets' own robot (or GEOMETRY.toml over both presets). Each of the
seven numbers is moved by ``step`` of its search box's width down and up (clipped to the
box), one at a time, and the candidate is scored exactly as the search scores it
(:func:`bimodal.lab.geometry_claims.evaluate`, 8 phases). Prints a markdown table, one row per
claim: its value at the candidate and, per number, the change of the value from the lower to
the upper point (the claim's unit); ``*`` marks a claim whose pass/fail differs at either
point from the candidate's. Then the claims each move flips. The first line is the marker a
doc carries above the table. 15 candidates: about 4 CPU-min per number.
"""

from __future__ import annotations

import argparse
import sys
import time
from concurrent.futures import ProcessPoolExecutor

from measured import marker


def main(argv: list[str]) -> int:
    from bimodal.lab import geometry_claims as gc
    from bimodal.lab import geometry_space as gs

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("geometry", nargs="?")
    ap.add_argument("--step", type=float, default=0.05)
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args(argv)
    vib, hop = gc.presets_with(a.geometry)
    x = gs.geometry_of(vib)
    box = gs.bounds(vib)
    points = [x]
    for i, (lo, hi) in enumerate(box):
        d = a.step * (hi - lo)
        for v in (max(lo, x[i] - d), min(hi, x[i] + d)):
            points.append(tuple(v if j == i else x[j] for j in range(len(x))))
    tasks = [gc.CandidateTask(k, p, vib, hop, gc.Settings()) for k, p in enumerate(points)]
    t0 = time.perf_counter()
    with ProcessPoolExecutor(a.workers) as pool:
        recs = list(pool.map(gc.evaluate, tasks))
    wall = time.perf_counter() - t0
    bad = [r for r in recs if r["status"] != "ok"]
    if bad:
        print("failed:", [r["errors"] for r in bad], file=sys.stderr)
        return 1
    base = recs[0]["claims"]
    src = f" {a.geometry}" if a.geometry else ""
    print(marker(f"identify_sensitivity.py{src} --step {a.step:g}"))
    print("| claim | at the candidate | " + " | ".join(
        f"{n} +-{a.step * (hi - lo) * (1e3 if gs.UNITS[n] == 'mm' else 1):.3g}"
        f"{' mm' if gs.UNITS[n] == 'mm' else ''}" for n, (lo, hi) in zip(gs.NAMES, box,
                                                                          strict=True)) + " |")
    print("|---|---|" + "---|" * len(gs.NAMES))
    flips = {n: [] for n in gs.NAMES}
    for key in gc.SCORED:
        c = base[key]
        cells = []
        for i, n in enumerate(gs.NAMES):
            lo_c, hi_c = recs[1 + 2 * i]["claims"][key], recs[2 + 2 * i]["claims"][key]
            delta = hi_c["value"] - lo_c["value"]
            flip = lo_c["holds"] != c["holds"] or hi_c["holds"] != c["holds"]
            if flip:
                flips[n].append(key)
            cells.append(f"{delta:+.3g}{' *' if flip else ''}")
        print(f"| {key} | {c['value']:.4g} ({'pass' if c['holds'] else 'FAIL'}) | "
              + " | ".join(cells) + " |")
    print()
    for n in gs.NAMES:
        print(f"- {n}: flips {len(flips[n])} ({', '.join(flips[n]) or 'none'})")
    print(f"\n{len(recs)} candidates in {wall:.0f} s wall on {a.workers} workers;"
          f" the candidate passes {len(gc.SCORED) - gc.n_failed(recs[0])} of {len(gc.SCORED)}.")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
