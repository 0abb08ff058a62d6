"""Can ``map_interior_agreement`` pass anywhere in edition 2's search box? An exact verdict
for each of its 252 candidates from a few cells of the full map (docs/identification.md,
"Interior agreement at every candidate of edition 2").

    python benchmarks/interior_agreement_scan.py --run FILE.jsonl [--limit N] [--print]
    python benchmarks/interior_agreement_scan.py --validate 127,44,213 --run FILE.jsonl

The run of docs/identification.md is docs/identification/interior_scan.jsonl (committed).

The claim fails when one cell of the full 21 x 21 map (8 phases) is interior (its in-grid
neighbours on its majority mode) with an agreement below 0.75: a *witness*, which needs that
cell and its neighbours only (:mod:`bimodal.lab.interior_witness`). For each candidate of the
search's log (its geometry in today's hopping preset, as ``--map-claims full`` runs it) the
cells are tried in a priority order: first the cells listed as failing in the "detail"
strings of the 20 candidates of docs/identification/edition2_full_map.jsonl, most often
failing first; then the other cells at 1-5 N and 7.5-30 mN m (where those lie), highest
torque first; then the rest of the map a torque row at a time. The first witness ends the
candidate (verdict ``fail``, exact); with none in the whole map the claim is measured on the
completed map by ``interior_agreement`` itself. Candidates whose proxy verdict in the log
passes the claim come first (by their count of passed claims in the log, most first), then
the others. Each record is appended durably to ``--run`` (a rerun skips the candidates done;
stop it any time). One process: run it under ``nice``.

``--validate`` runs, for each candidate named, the full map as the full mode does
(:func:`bimodal.lab.geometry_claims.map_runs`) and the scan keeping its runs, and checks that
every run the scan made is the full map's bit for bit (all fields but ``wall_time``) and that
the witness is one of the full map's interior cells below 0.75; the records go to the
``--run`` file's ``.validation.jsonl`` sibling. ``--print`` prints the marked tables.
"""

from __future__ import annotations

import argparse
import collections
import json
import re
import sys
import time
from pathlib import Path

from measured import marker

ROOT = Path(__file__).resolve().parents[1]
LOG = ROOT / "docs/identification/geometry.toml.checkpoint.jsonl"
KNOWN = ROOT / "docs/identification/edition2_full_map.jsonl"
KEY = "map_interior_agreement"
PHASES = 8
CELL = re.compile(r"\(([\d.]+) N, ([\d.]+) mN m\) ([\w-]+) ([\d.]+)")


def doc_marker(script: str, path: Path) -> str:
    """The docs' marker of a table this script's ``--run PATH --print`` printed."""

    try:
        shown = path.resolve().relative_to(ROOT)
    except ValueError:
        shown = path
    return marker(f"{script} --run {shown} --print")


def read_jsonl(path: Path) -> list[dict]:
    from bimodal.sweep.checkpoint import read_durable_lines

    return read_durable_lines(path)


def targets() -> list[tuple[int, int]]:
    """The priority order of the cells (module docstring)."""
    from bimodal.lab.interior_witness import full_axes

    force, torque = full_axes()
    fi = {round(f, 6): i for i, f in enumerate(force)}
    tj = {round(t * 1e3, 6): j for j, t in enumerate(torque)}
    count: collections.Counter = collections.Counter()
    for r in read_jsonl(KNOWN):
        if r.get("mode") == "full" and r.get("status") == "ok":
            for m in CELL.finditer(r["claims"][KEY]["detail"]):
                count[(fi[round(float(m[1]), 6)], tj[round(float(m[2]), 6)])] += 1
    first = sorted(count, key=lambda c: (-count[c], -c[1], c[0]))
    box = sorted(((i, j) for i, f in enumerate(force) for j, t in enumerate(torque)
                  if 1.0 <= f <= 5.0 and t >= 0.0075 and (i, j) not in count),
                 key=lambda c: (-c[1], c[0]))
    return first + box


def candidates() -> list[dict]:
    """The log's candidates: the proxy passing the claim first, each part by the log's count
    of passed claims (most first), then score, then number."""
    from bimodal.lab import geometry_claims as gc

    logged = [r for r in read_jsonl(LOG) if r.get("status") == "ok"]
    n = len(gc.SCORED)

    def key(r: dict) -> tuple:
        return (not r["claims"][KEY]["holds"], -(n - gc.n_failed(r)), r["score"], r["flat"])

    return sorted(logged, key=key)


def scan_one(rec: dict, order: list[tuple[int, int]], keep: bool = False,
             threshold: float | None = None):
    """(record, runner, result) of one candidate's scan (``threshold`` 0: no cell can be a
    witness, so every cell is run and the claim measured on the completed map)."""
    from bimodal.lab import geometry_claims as gc
    from bimodal.lab import interior_witness as iw
    from bimodal.lab.geometry_space import apply_geometry
    from bimodal.model.params import hopping_preset

    t0, c0 = time.perf_counter(), time.process_time()
    hop = apply_geometry(hopping_preset(), rec["x"])
    run = iw.cell_runner(hop, PHASES, keep=keep)
    res = iw.search((len(run.force), len(run.torque)), order, run,
                    iw.AGREEMENT if threshold is None else threshold,
                    force=run.force, torque=run.torque)
    n = len(gc.SCORED)
    out = {"flat": rec["flat"], "x": rec["x"], "log_passed": n - gc.n_failed(rec),
           "proxy_holds": bool(rec["claims"][KEY]["holds"]), "verdict": res.verdict,
           "cells": len(res.order), "runs": run.runs}
    if res.witness is not None:
        i, j = res.witness
        out["witness"] = {"index": [i, j], "F_Md": run.force[i], "T_Md": run.torque[j],
                          "mode": res.known[res.witness][0],
                          "agreement": res.known[res.witness][1],
                          "neighbour_modes": res.neighbour_modes((len(run.force),
                                                                  len(run.torque))),
                          "rank": order.index(res.witness) if res.witness in order else None}
    else:
        out.update({"value": res.value, "text": res.text, "mode_counts": dict(
            collections.Counter(m for m, _a in res.known.values()).most_common())})
    out["cpu_time"] = time.process_time() - c0
    out["wall_time"] = time.perf_counter() - t0
    return out, run, res


def header() -> dict:
    from bimodal.core import source_digest
    from bimodal.model.params import presets_digest

    return {"core": source_digest(), "presets": presets_digest(), "phases": PHASES,
            "targets": targets()}


def open_run(path: Path, head: dict):
    if path.exists() and path.stat().st_size:
        old = json.loads(path.read_text().splitlines()[0])
        if old != json.loads(json.dumps(head)):
            raise SystemExit(f"{path} was run on another core, presets or cell order: "
                             f"core {old.get('core', '?')[:12]}")
    return open(path, "ab")


def run_all(path: Path, limit: int | None) -> None:
    from bimodal.sweep.checkpoint import write_durable_line

    head = header()
    order = [tuple(c) for c in head["targets"]]
    done = {r["flat"] for r in read_jsonl(path)}
    todo = [r for r in candidates() if r["flat"] not in done][:limit]
    with open_run(path, head) as fh:
        if fh.tell() == 0:
            write_durable_line(fh, head)
        for r in todo:
            out, _run, _res = scan_one(r, order)
            write_durable_line(fh, out)
            w = out.get("witness")
            print(f"#{out['flat']}: {out['verdict']}"
                  + (f" at ({w['F_Md']:g} N, {w['T_Md'] * 1e3:g} mN m) {w['mode']}"
                     f" {w['agreement']:.3f}" if w else f" {out.get('text', '')}")
                  + f"; {out['cells']} cells, {out['runs']} runs, cpu {out['cpu_time']:.1f} s",
                  flush=True)


def _same_runs(full, part) -> list[str]:
    """Fields of ``part``'s runs that differ from the same cells' runs of ``full``."""
    import numpy as np

    sub = full.sel({d: part[d].values for d in part.dims})
    bad = []
    for name in part.data_vars:
        if name == "wall_time":
            continue
        a, b = np.asarray(sub[name].values), np.asarray(part[name].values)
        same = (np.array_equal(a, b, equal_nan=True) if a.dtype.kind == "f"
                else np.array_equal(a, b))
        if not same:
            bad.append(str(name))
    return bad


def validate(path: Path, flats: list[int], complete: bool = False) -> None:
    import numpy as np

    from bimodal.analysis import map_claims as mc
    from bimodal.lab import geometry_claims as gc
    from bimodal.lab.geometry_space import apply_geometry
    from bimodal.model.params import hopping_preset
    from bimodal.sweep import reduce_members
    from bimodal.sweep.checkpoint import write_durable_line

    vpath = path.with_suffix(".validation.jsonl")
    head = header()
    order = [tuple(c) for c in head["targets"]]
    done = {(r["flat"], r.get("complete", False)) for r in read_jsonl(vpath)}
    by_flat = {r["flat"]: r for r in candidates()}
    with open_run(vpath, head) as fh:
        if fh.tell() == 0:
            write_durable_line(fh, head)
        for flat in flats:
            if (flat, complete) in done:
                continue
            rec = by_flat[flat]
            out, run, res = scan_one(rec, order, keep=True, threshold=0.0 if complete else None)
            c0 = time.process_time()
            hop = apply_geometry(hopping_preset(), rec["x"])
            full = gc.map_runs(hop, {"force": gc.FULL_GRID[0], "torque": gc.FULL_GRID[1]},
                               PHASES)
            cpu_full = time.process_time() - c0
            bad = sorted({f for part in run.kept for f in _same_runs(full, part)})
            _f, _t, modes, agree, *_ = mc._grid(reduce_members(full))
            low = mc.interior(modes) & (agree < mc.AGREEMENT)
            claim = mc.interior_agreement(reduce_members(full))
            w = out.get("witness")
            cells_same = all(
                (str(modes[i, j]), float(agree[i, j])) == res.known[(i, j)]
                for i, j in res.known)
            v = {"flat": flat, "complete": complete, "scan": out, "full_cpu_time": cpu_full,
                 "full_value": claim.value, "full_below": int(low.sum()),
                 "witness_in_full_failing": bool(w and low[tuple(w["index"])]),
                 "runs_compared": run.runs, "fields_differing": bad,
                 "cells_same": cells_same,
                 "full_failing_cells": [[int(i), int(j)] for i, j in np.argwhere(low)]}
            write_durable_line(fh, v)
            print(f"#{flat}: {'complete map ' + str(res.value) if complete else ''} witness"
                  f" {w and w['index']} in the full map's failing cells:"
                  f" {v['witness_in_full_failing']} ({v['full_below']} of them; full value"
                  f" {claim.value:.3f}); {run.runs} runs compared, fields differing: {bad};"
                  f" cells' mode/agreement same: {cells_same}; cpu scan"
                  f" {out['cpu_time']:.1f} s, full map {cpu_full:.1f} s", flush=True)


def report(path: Path) -> None:

    recs = read_jsonl(path)
    vals = read_jsonl(path.with_suffix(".validation.jsonl"))
    mark = doc_marker("interior_agreement_scan.py", path)
    n = len(recs)
    fails = [r for r in recs if r["verdict"] == "fail" and "witness" in r]
    full_fail = [r for r in recs if r["verdict"] == "fail" and "witness" not in r]
    passes = [r for r in recs if r["verdict"] == "pass"]

    def dist(xs: list[float], fmt: str = "{:.0f}") -> str:
        if not xs:
            return "-"
        xs = sorted(xs)
        return (f"{fmt.format(xs[0])} / {fmt.format(xs[len(xs) // 2])} /"
                f" {fmt.format(xs[-1])}")

    print(mark)
    print("| candidates | scanned | fail with a witness | fail on the completed map |"
          " pass | runs a candidate (min / median / max) | CPU s a candidate (min / median /"
          " max) | CPU s in all |")
    print("|---|---|---|---|---|---|---|---|")
    for name, part in (("proxy passes the claim", [r for r in recs if r["proxy_holds"]]),
                       ("proxy fails the claim", [r for r in recs if not r["proxy_holds"]]),
                       ("all", recs)):
        print(f"| {name} | {len(part)} | {sum('witness' in r for r in part)} |"
              f" {sum(r['verdict'] == 'fail' and 'witness' not in r for r in part)} |"
              f" {sum(r['verdict'] == 'pass' for r in part)} |"
              f" {dist([r['runs'] for r in part])} |"
              f" {dist([r['cpu_time'] for r in part], '{:.1f}')} |"
              f" {sum(r['cpu_time'] for r in part):.0f} |")
    print(f"\n{mark}")
    print("| witness's mode | candidates | agreement (least / most) | F_Md (N) | T_Md (mN m) |"
          " its neighbours' count (edge cells fewer) |")
    print("|---|---|---|---|---|---|")
    by_mode: dict[str, list[dict]] = collections.defaultdict(list)
    for r in fails:
        by_mode[r["witness"]["mode"]].append(r["witness"])
    for mode, ws in sorted(by_mode.items(), key=lambda kv: -len(kv[1])):
        fs = sorted({w["F_Md"] for w in ws})
        ts = sorted({w["T_Md"] * 1e3 for w in ws})
        nn = collections.Counter(len(w["neighbour_modes"]) for w in ws)
        print(f"| {mode} | {len(ws)} | {min(w['agreement'] for w in ws):.3f} /"
              f" {max(w['agreement'] for w in ws):.3f} | {fs[0]:g}-{fs[-1]:g} |"
              f" {ts[0]:g}-{ts[-1]:g} | "
              + ", ".join(f"{k}: {v}" for k, v in sorted(nn.items())) + " |")
    ranks = [r["witness"]["rank"] for r in fails if r["witness"]["rank"] is not None]
    top = collections.Counter((w["witness"]["F_Md"], w["witness"]["T_Md"]) for w in fails)
    print(f"\n{n} of 252 candidates scanned; {len(fails)} fail with a witness,"
          f" {len(full_fail)} fail on the completed map, {len(passes)} pass.")
    if fails:
        inside = sum(1.5 <= r["witness"]["F_Md"] <= 4.5 and r["witness"]["T_Md"] >= 0.0075
                     for r in fails)
        print(f"{inside} of the {len(fails)} witnesses lie at 1.5-4.5 N and 7.5-30 mN m.")
    if ranks:
        print(f"The witness is the target cell number {dist(ranks)} (least / median / most) of"
              " the priority order; the most frequent witnesses: " + ", ".join(
                  f"({f:g} N, {t * 1e3:g} mN m) {k}" for (f, t), k in top.most_common(5))
              + ".")
    if full_fail + passes:
        print(f"\n{mark}")
        print("| candidate | passed in the log | verdict on the completed map | the claim's"
              " text | the map's majority modes (cells) | CPU s |")
        print("|---|---|---|---|---|---|")
    for r in full_fail + passes:
        counts = ", ".join(f"{m} {k}" for m, k in r.get("mode_counts", {}).items())
        print(f"| #{r['flat']} | {r['log_passed']} of 23 | {r['verdict']} | {r['text']} |"
              f" {counts or '-'} | {r['cpu_time']:.1f} |")
    if vals:
        print(f"\n{mark}")
        print("| candidate | witness | in the full map's interior cells below 0.75 |"
              " the full map's value | runs compared bit for bit | fields differing |"
              " CPU s scan / full map |")
        print("|---|---|---|---|---|---|---|")
        for v in vals:
            s = v["scan"]
            w = s.get("witness")
            where = (f"({w['F_Md']:g} N, {w['T_Md'] * 1e3:g} mN m) {w['mode']}"
                     f" {w['agreement']:.3f}" if w else "none")
            found = (f"{'yes' if v['witness_in_full_failing'] else 'no'} (of {v['full_below']})"
                     if w else f"- ({v['full_below']})")
            if v.get("complete"):
                same = "the same as" if s["value"] == v["full_value"] else "NOT"
                where = (f"none sought: all {s['cells']} cells run, the claim on them"
                         f" {s['value']:.3f}, {same} the full map's")
            print(f"| #{v['flat']} | {where} | {found} | {v['full_value']:.3f} |"
                  f" {v['runs_compared']} |"
                  f" {', '.join(v['fields_differing']) or 'none'} |"
                  f" {s['cpu_time']:.1f} / {v['full_cpu_time']:.1f} |")
    full_report(path, mark)


def full_score(path: Path, head: dict | None = None, skip: set[int] | frozenset = frozenset()
               ) -> None:
    """Score every candidate of ``path`` that passes on the full map (but those in ``skip``),
    all 23 claims as ``--map-claims full`` does, into the ``.full.jsonl`` sibling
    (resumable; ``head``: the scan's header, default this script's)."""
    from bimodal.lab import geometry_claims as gc
    from bimodal.model.params import hopping_preset, vibration_preset
    from bimodal.sweep.checkpoint import write_durable_line

    fpath = path.with_suffix(".full.jsonl")
    head = (head or header()) | {"settings": gc.Settings(map_claims="full").to_json()}
    done = {r["flat"] for r in read_jsonl(fpath)} | set(skip)
    todo = [r for r in read_jsonl(path) if r["verdict"] == "pass" and r["flat"] not in done]
    with open_run(fpath, head) as fh:
        if fh.tell() == 0:
            write_durable_line(fh, head)
        for r in todo:
            rec = gc.evaluate(gc.CandidateTask(r["flat"], tuple(r["x"]), vibration_preset(),
                                               hopping_preset(), gc.Settings(map_claims="full")))
            write_durable_line(fh, rec)
            print(f"#{rec['flat']} full map: {len(gc.SCORED) - gc.n_failed(rec)} of"
                  f" {len(gc.SCORED)} pass; cpu {rec['cpu_time']:.0f} s", flush=True)


def full_report(path: Path, mark: str) -> None:
    from bimodal.lab import geometry_claims as gc

    recs = [r for r in read_jsonl(path.with_suffix(".full.jsonl")) if r["status"] == "ok"]
    if not recs:
        return
    print(f"\n{mark}")
    print("| claim | " + " | ".join(f"#{r['flat']}" for r in recs) + " |")
    print("|---|" + "---|" * len(recs))
    for k in gc.SCORED:
        print(f"| {k} | " + " | ".join(
            f"{r['claims'][k]['value']:.3g} {'pass' if r['claims'][k]['holds'] else '**FAIL**'}"
            for r in recs) + " |")
    n = len(gc.SCORED)
    print("| passed | " + " | ".join(f"{n - gc.n_failed(r)} of {n}" for r in recs) + " |")
    print("| CPU s | " + " | ".join(f"{r['cpu_time']:.0f}" for r in recs) + " |")


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--run", type=Path, required=True, help="JSON-lines file of the verdicts")
    ap.add_argument("--limit", type=int, default=None, help="scan at most this many now")
    ap.add_argument("--validate", default="", help="candidates to check against full maps")
    ap.add_argument("--complete", action="store_true",
                    help="with --validate: run every cell (no witness) and compare them all")
    ap.add_argument("--full-score", action="store_true",
                    help="score the candidates that pass on the full map, all 23 claims")
    ap.add_argument("--print", action="store_true", help="only print the tables")
    a = ap.parse_args(argv)
    if a.limit is not None and a.limit < 0:
        raise SystemExit(f"--limit = {a.limit} is out of range: must be >= 0")
    try:
        flats = [int(v) for v in a.validate.split(",") if v.strip()]
    except ValueError:
        raise SystemExit(f"--validate = {a.validate!r}: expected candidate numbers like"
                         " 127,44") from None
    if flats:
        known = {r["flat"] for r in candidates()}
        if bad := [f for f in flats if f not in known]:
            raise SystemExit(f"--validate: candidate {bad[0]} is not in the log (0-251)")
        validate(a.run, flats, a.complete)
    elif a.full_score:
        full_score(a.run)
    elif not a.print:
        run_all(a.run, a.limit)
    report(a.run)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
