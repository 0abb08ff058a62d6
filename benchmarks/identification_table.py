"""The identification's result table (docs/identification.md): every scored claim on the
edition-1 robot with Table 2's corner and on the presets' robot (the adopted candidate).

    python benchmarks/identification_table.py [--log LOG.jsonl]

(default log: docs/identification/geometry.toml.checkpoint.jsonl)

Both robots are scored now, as the search scores a candidate
(:func:`bimodal.lab.geometry_claims.evaluate`, 8 phases, the map proxy); each record is
then compared with the log's record of the same vector (the search's members #0 and the
best), which must be equal claim for claim. Prints a markdown table whose first line is the
marker a doc carries. About 50 CPU-s.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from measured import marker

ROOT = Path(__file__).resolve().parents[1]


def _cell(c: dict) -> str:
    v, sd = c["value"], c["sd"]
    text = "n/a" if v is None or math.isnan(v) else f"{v:.4g}" + (
        "" if sd is None else f" +- {sd:.2g}")
    return ("pass " if c["holds"] else "**FAIL** ") + text


def _same(a: dict, b: dict) -> bool:
    # through JSON, as the log stores them: NaN equals NaN there
    return json.dumps(a, sort_keys=True) == json.dumps(json.loads(json.dumps(b)), sort_keys=True)


def main(argv: list[str]) -> int:
    from bimodal.analysis.paper import CLAIMS
    from bimodal.lab import geometry_claims as gc
    from bimodal.lab import geometry_space as gs
    from bimodal.model.config_io import apply_overrides, load_config
    from bimodal.model.params import hopping_preset, vibration_preset

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--log", default=str(ROOT / "docs/identification"
                                         / "geometry.toml.checkpoint.jsonl"))
    a = ap.parse_args(argv)
    old = ROOT / "docs/identification/edition1/geometry.toml"
    table2 = ["ground.k_x=5000", "ground.d_x=0.5"]
    vib, hop = vibration_preset(), hopping_preset()
    robots = {"edition 1 robot, Table 2 corner": (
        apply_overrides(load_config(old, vib), table2), apply_overrides(load_config(old, hop),
                                                                        table2)),
        "presets (adopted)": (vib, hop)}
    tasks = [gc.CandidateTask(k, gs.geometry_of(v), v, h, gc.Settings())
             for k, (v, h) in enumerate(robots.values())]
    with ProcessPoolExecutor(2) as pool:
        recs = list(pool.map(gc.evaluate, tasks))
    logged = [json.loads(line) for line in Path(a.log).read_text().splitlines()[1:]]
    same = []
    for t, r in zip(tasks, recs, strict=True):
        # DE hands its start member back through its [0, 1] scaling: equal to a few ulp
        near = [lr for lr in logged
                if max(abs(u - v) for u, v in zip(lr["x"], t.x, strict=True)) < 1e-12]
        if not near:
            same.append("not in the log")
            continue
        lr = near[0]
        exact = tuple(lr["x"]) == tuple(t.x)
        if _same(lr["claims"], r["claims"]):
            same.append(f"#{lr['flat']} of the log: equal" + ("" if exact else
                        " (its vector differs by at most 1e-12 from this one)"))
        else:
            verdicts = all(lr["claims"][k]["holds"] == r["claims"][k]["holds"] for k in gc.SCORED)
            worst = max(abs(lr["claims"][k]["value"] - r["claims"][k]["value"])
                        / max(abs(r["claims"][k]["value"]), 1e-12) for k in gc.SCORED
                        if not math.isnan(r["claims"][k]["value"]))
            same.append(f"#{lr['flat']} of the log{'' if exact else ' (vector within 1e-12)'}:"
                        f" {'the same verdicts' if verdicts else '**other verdicts**'}, values"
                        f" within {worst:.2g} (relative)" + ("" if exact or verdicts else
                                                             " **DIFFERS**"))
    print(marker("identification_table.py"))
    print("| claim | paper | " + " | ".join(robots) + " | band |")
    print("|---|---|---|---|---|")
    for key in gc.SCORED:
        print(f"| {key} | {CLAIMS[key].paper} | "
              + " | ".join(_cell(r["claims"][key]) for r in recs) + f" | {CLAIMS[key].band} |")
    print("| | **passed** | " + " | ".join(
        f"**{len(gc.SCORED) - gc.n_failed(r)} of {len(gc.SCORED)}**" for r in recs) + " | |")
    print()
    print("Against the search's log: " + "; ".join(
        f"{name}: {s}" for name, s in zip(robots, same, strict=True)) + ".")
    return 0 if all("DIFFERS" not in s and "other verdicts" not in s for s in same) else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
