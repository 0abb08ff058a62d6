"""Edition 2's candidates that could still pass as many claims on the full map as its best,
scored on the full map (docs/identification.md, "Which candidates of edition 2 could pass
more on the full map").

    python benchmarks/map_claims_full_rescore.py --run FILE.jsonl [--workers 2] [--print]

The run of docs/identification.md is docs/identification/edition2_full_map.jsonl (committed).

The bound. On the 24 candidates ``map_claims_rerank.py --top 24`` scored on the full map,
every disagreement of the proxy with the full map was optimistic (the proxy passes, the full
map fails): this script reads that run's validity table from docs/identification.md and
checks it (for a claim, proxy passes P_p, full passes P_f and same verdicts S of N give the
pessimistic disagreements (N - S - (P_p - P_f)) / 2, which must be 0). Where that holds, a
candidate's full-map count of passed claims is at most its count in the search's log, so
only the candidates the log credits with at least the best full-map count (``--best``, 18 of
23) can reach it. Those not yet scored on the full map are scored here by
:func:`bimodal.lab.geometry_claims.evaluate` with ``Settings(map_claims="full")`` (the 14
ensemble claims as the search scores them, the nine map claims on the 21 x 21 map and the
25 conditions at 8 phases, as ``bimodal reproduce``), each record appended durably to
``--run`` as it finishes; a rerun with the same file scores only the missing ones (stop it
any time). The first two are also scored in proxy mode, to check that the proxy's claims
read off the full map (``proxy_claims``) are bit for bit a proxy run's, and to measure the
two modes' CPU time on the same candidates.

``--print`` prints, from the file, the marked tables: the candidates, and the proxy (as the
full map's subset, today's core) against the full map per map claim.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

from measured import marker

ROOT = Path(__file__).resolve().parents[1]
LOG = ROOT / "docs/identification/geometry.toml.checkpoint.jsonl"
DOC = ROOT / "docs/identification.md"
REGION = ("map_regions_connected", "map_interior_agreement", "map_hopping_above_vibration")
RERANK = "benchmarks/map_claims_rerank.py --top 24"


def rerank_validity() -> dict[str, tuple[int, int, int, int]]:
    """The rerank's validity table in the doc: claim -> (proxy passes, full passes, same, N)."""
    text = DOC.read_text()
    out = {}
    for block in text.split("<!-- measured: ")[1:]:
        if not block.startswith(RERANK) or "| map claim |" not in block.split("\n\n")[0]:
            continue
        for line in block.split("\n\n")[0].splitlines():
            m = re.match(r"\| ([\w.]+) \| (\d+) of (\d+) \| (\d+) of \d+ \| \**(\d+) of \d+\** \|",
                         line)
            if m:
                out[m[1]] = (int(m[2]), int(m[4]), int(m[5]), int(m[3]))
    if not out:
        raise SystemExit(f"no validity table of {RERANK} in {DOC}")
    return out


def pessimistic(p_proxy: int, p_full: int, same: int, n: int) -> float:
    """Disagreements where the proxy fails and the full map passes."""
    return (n - same - (p_proxy - p_full)) / 2


def candidates(best: int) -> tuple[list[dict], list[dict]]:
    """(the log's candidates crediting at least ``best`` passes, in rank order; those of them
    the rerank's top 24 did not score)."""
    from bimodal.lab import geometry_claims as gc

    logged = [json.loads(line) for line in LOG.read_text().splitlines()[1:]]
    ok = sorted((r for r in logged if r.get("status") == "ok"),
                key=lambda r: (gc.n_failed(r), r["score"], r["flat"]))
    n = len(gc.SCORED)
    can = [r for r in ok if n - gc.n_failed(r) >= best]
    return can, [r for r in can if r not in ok[:24]]


def read_run(path: Path) -> list[dict]:
    from bimodal.sweep.checkpoint import read_durable_lines

    return read_durable_lines(path)


def run(path: Path, todo: list[dict], workers: int) -> None:
    from bimodal.core import source_digest
    from bimodal.lab import geometry_claims as gc
    from bimodal.model.params import hopping_preset, presets_digest, vibration_preset
    from bimodal.sweep.checkpoint import write_durable_line

    header = {"core": source_digest(), "presets": presets_digest(),
              "settings": gc.Settings(map_claims="full").to_json()}
    if path.exists():
        old = json.loads(path.read_text().splitlines()[0])
        if old != header:
            raise SystemExit(f"{path} was run on another core, presets or settings: {old}")
    done = {(r["mode"], r["flat"]) for r in read_run(path)}
    vib, hop = vibration_preset(), hopping_preset()
    tasks = []
    for i, r in enumerate(todo):
        modes = ("full", "proxy") if i < 2 else ("full",)
        for mode in modes:
            if (mode, r["flat"]) not in done:
                tasks.append((mode, gc.CandidateTask(r["flat"], tuple(r["x"]), vib, hop,
                                                     gc.Settings(map_claims=mode))))
    with open(path, "ab") as fh:
        if fh.tell() == 0:
            write_durable_line(fh, header)
        with ProcessPoolExecutor(workers) as pool:
            futures = {pool.submit(gc.evaluate, t): mode for mode, t in tasks}
            for fut in as_completed(futures):   # each durable as it finishes
                rec = fut.result()
                rec["mode"] = futures[fut]
                write_durable_line(fh, rec)
                print(f"{rec['mode']} #{rec['flat']}: cpu {rec['cpu_time']:.1f} s (maps"
                      f" {rec.get('cpu_maps', float('nan')):.1f} s), wall"
                      f" {rec['wall_time']:.1f} s", flush=True)


def _same(a: dict, b: dict) -> bool:
    """Equal claim records, NaN equal to NaN (as the JSON writes them)."""
    return json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)


def report(path: Path, can: list[dict], todo: list[dict], best: int) -> None:
    from bimodal.analysis import map_claims as mc
    from bimodal.lab import geometry_claims as gc

    recs = read_run(path)
    full = {r["flat"]: r for r in recs if r["mode"] == "full" and r["status"] == "ok"}
    proxy = {r["flat"]: r for r in recs if r["mode"] == "proxy" and r["status"] == "ok"}
    map_keys = [k for k in gc.SCORED if k in mc.MAP_CLAIMS or k in mc.EXPERIMENT_CLAIMS]
    n = len(gc.SCORED)
    try:
        shown = path.resolve().relative_to(ROOT)
    except ValueError:
        shown = path
    mark = marker(f"map_claims_full_rescore.py --run {shown} --print")
    print(mark)
    print("| candidate | roots s (mm) | passed in the log | passed, full map |"
          " " + " | ".join(k.replace("map_", "").replace("exp_", "exp ") for k in map_keys)
          + " | ensemble claims failed |")
    print("|---|---|---|---|" + "---|" * len(map_keys) + "---|")
    done = [r for r in todo if r["flat"] in full]
    for lr in done:
        r = full[lr["flat"]]
        c = r["claims"]
        cells = [f"{c[k]['value']:.3g} {'pass' if c[k]['holds'] else '**FAIL**'}"
                 for k in map_keys]
        ens_fail = [k for k in gc.SCORED if k not in map_keys and not c[k]["holds"]]
        print(f"| #{r['flat']} | {r['x'][0] * 1e3:.1f} | {n - gc.n_failed(lr)} of {n} |"
              f" {n - gc.n_failed(r)} of {n} | " + " | ".join(cells) + " | "
              + (", ".join(ens_fail) or "none") + " |")
    print(f"\n{mark}")
    print("| map claim | pass on the proxy | pass on the full map | same verdict |"
          " proxy fails, full passes |")
    print("|---|---|---|---|---|")
    rows = [full[r["flat"]] for r in done]
    for k in map_keys:
        p = [bool(r["proxy_claims"][k]["holds"]) for r in rows]
        f = [bool(r["claims"][k]["holds"]) for r in rows]
        same = sum(a == b for a, b in zip(p, f, strict=True))
        pess = sum((not a) and b for a, b in zip(p, f, strict=True))
        m = len(rows)
        print(f"| {k} | {sum(p)} of {m} | {sum(f)} of {m} | {same} of {m} | {pess} |")
    # the check: proxy claims read off the full map == a proxy run's, bit for bit
    checks = []
    for flat, pr in proxy.items():
        if flat in full:
            fr = full[flat]
            maps_same = all(_same(fr["proxy_claims"][k], pr["claims"][k]) for k in map_keys)
            ens_same = all(_same(fr["claims"][k], pr["claims"][k]) for k in gc.SCORED
                           if k not in map_keys)
            checks.append(f"#{flat}: proxy claims read off the full map"
                          f" {'identical to' if maps_same else 'DIFFER from'} a proxy run's,"
                          f" ensemble claims {'identical' if ens_same else 'DIFFER'};"
                          f" CPU {fr['cpu_time']:.0f} s full (maps {fr['cpu_maps']:.0f} s)"
                          f" against {pr['cpu_time']:.0f} s proxy (maps {pr['cpu_maps']:.0f} s)")
    # the log's 23 verdicts (search's core, proxy) against today's core's (the proxy read off
    # the full map): the bound assumes the core's changes since flipped none
    logged = {r["flat"]: r for r in can}
    kept = sum(all(bool(logged[r["flat"]]["claims"][k]["holds"])
                   == bool((r["proxy_claims"] if k in map_keys else r["claims"])[k]["holds"])
                   for k in gc.SCORED) for r in rows)
    cpu = sorted(r["cpu_time"] for r in rows)
    maps = sorted(r["cpu_maps"] for r in rows)
    counts = sorted((n - gc.n_failed(r) for r in rows), reverse=True)
    most = counts[0] if counts else None
    print(f"\n{len(can)} candidates of the log pass at least {best} of {n} (the bound); the"
          f" rerank's top 24 scored {len(can) - len(todo)} of them; {len(rows)} of the other"
          f" {len(todo)} scored here on the full map" + (
              f": they pass {', '.join(map(str, counts))} of {n}, at most {most}"
              if rows else "") + ".")
    if rows:
        print(f"The log's 23 verdicts (the proxy, the search's core) given again by today's"
              f" core (the proxy read off the full map): {kept} of {len(rows)} candidates.")
        print(f"CPU per candidate, full mode: {cpu[0]:.0f}-{cpu[-1]:.0f} s (median"
              f" {cpu[len(cpu) // 2]:.0f}), of it the maps {maps[0]:.0f}-{maps[-1]:.0f} s.")
    for line in checks:
        print(line + ".")


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--run", type=Path, required=True, help="JSON-lines file of the scores")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--best", type=int, default=18, help="best full-map count so far")
    ap.add_argument("--print", action="store_true", help="only print the tables")
    a = ap.parse_args(argv)
    v = rerank_validity()
    for k in v:   # the three region claims give the bound; the other six are checked too
        bad = pessimistic(*v[k])
        print(f"{k}: proxy {v[k][0]}, full {v[k][1]}, same {v[k][2]} of {v[k][3]}:"
              f" {bad:g} pessimistic", file=sys.stderr)
        if bad:
            raise SystemExit(f"{k}: the proxy was pessimistic {bad:g} times: no bound")
    can, todo = candidates(a.best)
    if not a.print:
        run(a.run, todo, a.workers)
    report(a.run, can, todo, a.best)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
