"""Can ``map_hopping_above_vibration`` pass at edition 2's candidates? An exact verdict for
each from some columns of the full map (docs/identification.md, "Interior agreement at every
candidate of edition 2").

    python benchmarks/hopping_above_scan.py --run FILE.jsonl [--limit N] [--print]

The run of docs/identification.md is docs/identification/hopping_scan.jsonl (committed).

The claim asks, at every force F_Md > 0 of the full 21 x 21 map (8 phases), hopping cells,
vibration cells and every hopping cell's torque above every vibration cell's; each force is
tested on its own column, so one failing column is a witness of the claim's failure
(:mod:`bimodal.lab.hopping_witness`). The columns are run one at a time, lowest force first
(the candidates of docs/identification/edition2_full_map.jsonl lack hopping cells at the
lowest forces), each cell as the full mode runs it (:func:`bimodal.lab.interior_witness.
cell_runner`); after the first :data:`ALONE` columns the rest of the map is run a torque row
at a time (sharing motor ramps) and its columns tested in turn. With no failing column the
claim is measured on all the columns F_Md > 0.
Candidates whose proxy verdict in the log passes the claim first, by their log count of
passed claims, then the others; each record appended durably to ``--run`` (a rerun skips the
candidates done). One process: run it under ``nice``.
"""

from __future__ import annotations

import argparse
import collections
import sys
import time
from pathlib import Path

from interior_agreement_scan import (
    LOG,
    PHASES,
    ROOT,
    doc_marker,
    full_report,
    full_score,
    open_run,
    read_jsonl,
)

KEY = "map_hopping_above_vibration"
ALONE = 4
"""Columns run one by one before the rest of the map is run a torque row at a time (the
0.5-2 N columns, where the candidates run on the full map fail)."""


def candidates() -> list[dict]:
    from bimodal.lab import geometry_claims as gc

    logged = [r for r in read_jsonl(LOG) if r.get("status") == "ok"]
    n = len(gc.SCORED)
    return sorted(logged, key=lambda r: (not r["claims"][KEY]["holds"],
                                         -(n - gc.n_failed(r)), r["score"], r["flat"]))


def header() -> dict:
    from bimodal.core import source_digest
    from bimodal.model.params import presets_digest

    return {"core": source_digest(), "presets": presets_digest(), "phases": PHASES,
            "claim": KEY, "columns": "increasing force", "alone": ALONE}


def scan_one(rec: dict) -> dict:
    from bimodal.lab import geometry_claims as gc
    from bimodal.lab import hopping_witness as hw
    from bimodal.lab import interior_witness as iw
    from bimodal.lab.geometry_space import apply_geometry
    from bimodal.model.params import hopping_preset

    t0, c0 = time.perf_counter(), time.process_time()
    run = iw.cell_runner(apply_geometry(hopping_preset(), rec["x"]), PHASES)
    res = hw.search((len(run.force), len(run.torque)), run, run.force, run.torque,
                    alone=ALONE)
    n = len(gc.SCORED)
    out = {"flat": rec["flat"], "x": rec["x"], "log_passed": n - gc.n_failed(rec),
           "proxy_holds": bool(rec["claims"][KEY]["holds"]), "verdict": res.verdict,
           "witness_F_Md": None if res.witness is None else run.force[res.witness],
           "value": res.value, "text": res.text, "columns": len(res.columns),
           "cells": len(res.known), "runs": run.runs,
           "cpu_time": time.process_time() - c0, "wall_time": time.perf_counter() - t0}
    return out


def run_all(path: Path, limit: int | None) -> None:
    from bimodal.sweep.checkpoint import write_durable_line

    head = header()
    done = {r["flat"] for r in read_jsonl(path)}
    todo = [r for r in candidates() if r["flat"] not in done][:limit]
    with open_run(path, head) as fh:
        if fh.tell() == 0:
            write_durable_line(fh, head)
        for r in todo:
            out = scan_one(r)
            write_durable_line(fh, out)
            print(f"#{out['flat']}: {out['verdict']} ({out['text']}); {out['columns']} columns,"
                  f" {out['runs']} runs, cpu {out['cpu_time']:.1f} s", flush=True)


def _reason(text: str) -> str:
    """Why a column fails, from the claim's text on it."""
    if "no hopping cell" in text:
        return "no hopping cell"
    if "no vibration cell" in text:
        return "no vibration cell"
    return "a hopping cell at or below a vibration cell's torque"


def full_map_verdicts() -> dict[int, tuple[bool, str | None]]:
    """The claim on the full map where a run of it is kept: candidate -> (holds, detail or
    None): edition2_full_map.jsonl, interior_scan.full.jsonl, and the rerank's table in
    docs/identification.md (values only)."""
    import re

    from bimodal.analysis.paper import CLAIMS

    out: dict[int, tuple[bool, str | None]] = {}
    text = (ROOT / "docs/identification.md").read_text()
    for block in text.split("<!-- measured: benchmarks/map_claims_rerank.py --top 24")[1:2]:
        rows = block.split("\n\n")[0].splitlines()
        cols = [c.strip() for c in rows[1].strip("|").split("|")]
        at = cols.index("hopping_above_vibration")
        for row in rows[3:]:
            cells = [c.strip() for c in row.strip("|").split("|")]
            value = float(re.match(r"[\d.]+", cells[at])[0])
            out[int(cells[0].lstrip("#"))] = (CLAIMS[KEY].holds(value), None)
    for name in ("edition2_full_map.jsonl", "interior_scan.full.jsonl"):
        for r in read_jsonl(ROOT / "docs/identification" / name):
            if r.get("status") == "ok" and r.get("mode", "full") == "full":
                c = r["claims"][KEY]
                out[r["flat"]] = (bool(c["holds"]), c["detail"])
    return out


def _failing_forces(detail: str) -> set[float]:
    import re

    return {float(f) for f in re.findall(r"([\d.]+) N:", detail)}


def report(path: Path) -> None:

    recs = read_jsonl(path)
    mark = doc_marker("hopping_above_scan.py", path)
    print(mark)
    print("| candidates | scanned | fail (a failing column) | pass | failing column's force"
          " (N): candidates | CPU s a candidate (min / median / max) | CPU s in all |")
    print("|---|---|---|---|---|---|---|")
    for name, part in (("proxy passes the claim", [r for r in recs if r["proxy_holds"]]),
                       ("proxy fails the claim", [r for r in recs if not r["proxy_holds"]]),
                       ("all", recs)):
        cpu = sorted(r["cpu_time"] for r in part)
        at = collections.Counter(r["witness_F_Md"] for r in part if r["verdict"] == "fail")
        print(f"| {name} | {len(part)} | {sum(r['verdict'] == 'fail' for r in part)} |"
              f" {sum(r['verdict'] == 'pass' for r in part)} | "
              + (", ".join(f"{f:g}: {k}" for f, k in sorted(at.items())) or "-") + " | "
              + (f"{cpu[0]:.1f} / {cpu[len(cpu) // 2]:.1f} / {cpu[-1]:.1f}" if cpu else "-")
              + f" | {sum(cpu):.0f} |")
    why = collections.Counter(_reason(r["text"]) for r in recs if r["verdict"] == "fail")
    print(f"\n{len(recs)} of 252 candidates scanned. Why the failing column fails: "
          + ", ".join(f"{k} {v}" for k, v in why.most_common()) + ".")
    known = full_map_verdicts()
    both = [r for r in recs if r["flat"] in known]
    same = sum((r["verdict"] == "pass") == known[r["flat"]][0] for r in both)
    told = [r for r in both if r["verdict"] == "fail" and known[r["flat"]][1]]
    among = sum(r["witness_F_Md"] in _failing_forces(known[r["flat"]][1]) for r in told)
    print(f"Against the {len(both)} candidates scanned whose full map was run (the rerank's"
          " 24, edition2_full_map.jsonl's 20, interior_scan.full.jsonl's 5): the same verdict"
          f" at {same} of {len(both)}; the failing column one of the forces the full map lists"
          f" as failing at {among} of the {len(told)} with the full map's detail.")
    ok = [r for r in recs if r["verdict"] == "pass"]
    by_count = collections.defaultdict(list)
    for r in ok:
        by_count[r["log_passed"]].append(f"#{r['flat']}" + ("*" if r["flat"] in known else ""))
    if ok:
        cpu = sorted(r["cpu_time"] for r in ok)
        print(f"The {len(ok)} that pass (all 20 columns run, {cpu[0]:.0f}-{cpu[-1]:.0f} CPU-s"
              " each), by their count of passed claims in the log (* their full map was run"
              " before): " + "; ".join(f"{k}: {', '.join(v)}"
                                       for k, v in sorted(by_count.items(), reverse=True))
              + ".")
    full_report(path, mark)


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--run", type=Path, required=True, help="JSON-lines file of the verdicts")
    ap.add_argument("--limit", type=int, default=None, help="scan at most this many now")
    ap.add_argument("--full-score", action="store_true",
                    help="score the candidates that pass (and were not run on the full map"
                         " before) on the full map, all 23 claims")
    ap.add_argument("--print", action="store_true", help="only print the tables")
    a = ap.parse_args(argv)
    if a.limit is not None and a.limit < 0:
        raise SystemExit(f"--limit = {a.limit} is out of range: must be >= 0")
    if a.full_score:
        full_score(a.run, header(), set(full_map_verdicts()))
    elif not a.print:
        run_all(a.run, a.limit)
    report(a.run)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

