"""The identification's best candidates scored on the full map (docs/identification.md,
"The best candidates on the full map").

    python benchmarks/map_claims_rerank.py [--top 8] [--log LOG.jsonl]

The search scored the nine map claims on a proxy that is optimistic for the two about the
regions' edges (benchmarks/map_proxy_validation.py). Here the ``--top`` candidates of the
search's log (fewest failed claims, then the lowest score) are scored again on today's core:
the 14 ensemble claims as the search scores them (:func:`bimodal.lab.geometry_claims.evaluate`)
and the nine map claims on what ``bimodal reproduce`` runs (the 21 x 21 Fig. 17(b) grid and
the experiment's 25 conditions, 8 phases each). Does any candidate of the search pass the
region-edge claims, and at what price in the other claims? Prints two markdown tables, each
first line the marker a doc carries: the candidates, and each map claim's verdicts on the
proxy against the full map over them (is the proxy valid where the search ranked?). About
60 CPU-s per candidate.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from measured import marker

ROOT = Path(__file__).resolve().parents[1]
EDGE = ("map_interior_agreement", "map_hopping_above_vibration")


def main(argv: list[str]) -> int:
    from bimodal.analysis import map_claims as mc
    from bimodal.analysis.paper import CLAIMS
    from bimodal.lab import geometry_claims as gc
    from bimodal.lab import geometry_space as gs
    from bimodal.model.params import hopping_preset, vibration_preset
    from bimodal.sweep import majority_view, sweep

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--top", type=int, default=8)
    ap.add_argument("--log", default=str(ROOT / "docs/identification"
                                         / "geometry.toml.checkpoint.jsonl"))
    a = ap.parse_args(argv)
    logged = [json.loads(line) for line in Path(a.log).read_text().splitlines()[1:]]
    ok = [r for r in logged if r.get("status") == "ok"]
    ok.sort(key=lambda r: (gc.n_failed(r), r["score"], r["flat"]))
    best = ok[:a.top]
    vib, hop = vibration_preset(), hopping_preset()
    tasks = [gc.CandidateTask(r["flat"], tuple(r["x"]), vib, hop, gc.Settings()) for r in best]
    t0 = time.perf_counter()
    with ProcessPoolExecutor(2) as pool:
        recs = list(pool.map(gc.evaluate, tasks))
    rows = []
    for r in recs:
        h = gs.apply_geometry(hop, r["x"])
        full = sweep(h, {"force": "0:10:0.5", "torque": "0:0.03:0.0015"}, phases=8,
                     progress=False)
        exp = sweep(h, {"force": list(mc.EXPERIMENT_FORCES),
                        "torque": list(mc.EXPERIMENT_TORQUES)}, phases=8, progress=False)
        m = mc.measure_map(full, majority_view(full))
        m.update(mc.measure_experiment(exp))
        claims = dict(r["claims"])
        for key, meas in m.items():
            if key in claims:
                claims[key] = {"value": meas.value, "holds": CLAIMS[key].holds(meas.value)}
        rows.append((r, claims))
    wall = time.perf_counter() - t0
    map_keys = [k for k in gc.SCORED if k in mc.MAP_CLAIMS or k in mc.EXPERIMENT_CLAIMS]
    print(marker(f"map_claims_rerank.py --top {a.top}"))
    print("| candidate | roots s (mm) | passed on the proxy | passed, map claims on the full map |"
          " " + " | ".join(k.replace("map_", "").replace("exp_", "exp ") for k in map_keys)
          + " | ensemble claims failed |")
    print("|---|---|---|---|" + "---|" * len(map_keys) + "---|")
    n = len(gc.SCORED)
    for (r, claims) in rows:
        passed_full = sum(bool(claims[k]["holds"]) for k in gc.SCORED)
        cells = []
        for k in map_keys:
            c = claims[k]
            cells.append(f"{c['value']:.3g} {'pass' if c['holds'] else '**FAIL**'}")
        vib_fail = [k for k in gc.SCORED if k not in map_keys and not claims[k]["holds"]]
        print(f"| #{r['flat']} | {r['x'][0] * 1e3:.1f} | {n - gc.n_failed(r)} of {n} |"
              f" {passed_full} of {n} | " + " | ".join(cells) + " | "
              + (", ".join(vib_fail) or "none") + " |")
    # the proxy's verdicts (re-scored here) against the full map's, claim by claim: is the
    # proxy valid over the candidates the search ranked best?
    print("\n" + marker(f"map_claims_rerank.py --top {a.top}"))
    print("| map claim | pass on the proxy | pass on the full map |"
          " same verdict |")
    print("|---|---|---|---|")
    for k in map_keys:
        proxy = [bool(r["claims"][k]["holds"]) for r, _c in rows]
        on_full = [bool(c[k]["holds"]) for _r, c in rows]
        same = sum(x == y for x, y in zip(proxy, on_full, strict=True))
        print(f"| {k} | {sum(proxy)} of {len(rows)} | {sum(on_full)} of {len(rows)} |"
              f" {'**' if same < len(rows) else ''}{same} of {len(rows)}"
              f"{'**' if same < len(rows) else ''} |")
    both = [r["flat"] for r, c in rows if all(c[k]["holds"] for k in EDGE)]
    print(f"\n{len(rows)} candidates in {wall:.0f} s wall (2 workers for the ensemble claims,"
          " the process pool for the maps); passing both region-edge claims on the full map: "
          + (", ".join(f"#{f}" for f in both) if both else "none") + ".")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
