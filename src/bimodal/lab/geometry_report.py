"""The results of ``bimodal identify geometry``: the TOML of the identified keys, the
trade-off between claims, whether the answer is unique, and the report.

Everything here reads an :class:`~bimodal.lab.identify_geometry.Identification` (its records
are JSON-ready dicts); nothing simulates.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from bimodal.lab.geometry_claims import NOT_SCORED, SCORED, measured_on, n_failed
from bimodal.lab.geometry_space import KEYS, NAMES, UNITS, describe, population_size, roots_at

if TYPE_CHECKING:
    from bimodal.lab.identify_geometry import Identification


def geometry_toml(ident: Identification, config: Any) -> str:
    """The identified keys only, so the file goes over either preset with ``--config``
    (``config``: either preset, for the body's size and k_y)."""
    import tomli_w

    from bimodal.lab.geometry_space import apply_geometry

    cfg = apply_geometry(config, ident.best["x"])
    data = {"body": {"com_x": cfg.body.com_x, "com_y": cfg.body.com_y},
            "motor": {"axis_x": cfg.motor.axis_x, "axis_y": cfg.motor.axis_y},
            "elastic": {"roots": [list(r) for r in roots_at(config, ident.best["x"][0])]},
            "ground": {"k_x": cfg.ground.k_x, "d_x": cfg.ground.d_x}}
    head = (f"# bimodal identify geometry: seed {ident.seed}, popsize {ident.popsize},"
            f" budget {ident.budget}, {len(ident.records)} candidates, phases"
            f" {ident.settings.phases}\n# score {ident.best['score']:.6g}:"
            f" {len(SCORED) - n_failed(ident.best)} of {len(SCORED)} scored claims hold"
            " on ensemble means (see the report)\n")
    return head + tomli_w.dumps(data)


def _vector(rec: dict[str, Any]) -> list[float]:
    out = []
    for k in SCORED:
        d = rec["claims"].get(k, {}).get("distance", math.nan)
        out.append(math.inf if d is None or math.isnan(d) else d)
    return out


def non_dominated(records: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Candidates no other candidate beats on every per-claim band distance (NaN = inf);
    one per distinct distance vector (the earliest), by score."""
    seen, uniq = set(), []
    for r in sorted(records, key=lambda r: (r["score"], r["flat"])):
        v = tuple(_vector(r))
        if v not in seen:
            seen.add(v)
            uniq.append((r, v))
    front = []
    for r, v in uniq:
        dominated = any(all(a <= b for a, b in zip(w, v, strict=True)) and w != v
                        for _, w in uniq)
        if not dominated:
            front.append(r)
    return front


def best_per_claim(records: Sequence[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """For each scored claim, the candidate nearest its band (ties: lower score, earlier)."""
    out = {}
    for i, k in enumerate(SCORED):
        out[k] = min(records, key=lambda r: (_vector(r)[i], r["score"], r["flat"]))
    return out


def _ours(c: dict[str, Any]) -> str:
    v = c["value"]
    if v is None or math.isnan(v):
        return "n/a"
    return f"{v:.4g}" + ("" if c["sd"] is None or math.isnan(c["sd"]) else f" +- {c['sd']:.2g}")


def claims_rows(record: dict[str, Any]) -> list[tuple[str, ...]]:
    """(claim, source, paper, ours mean +- sd, band, pass, detail) per scored claim."""
    from bimodal.analysis.paper import CLAIMS

    rows = []
    for k in SCORED:
        c, pc = record["claims"].get(k), CLAIMS[k]
        if c is None:
            rows.append((k, pc.source, pc.paper, "n/a", pc.band, "FAIL", ""))
            continue
        rows.append((k, pc.source, pc.paper, _ours(c), pc.band,
                     "pass" if c["holds"] else "FAIL", c["detail"]))
    return rows


def _geom_text(x: Sequence[float]) -> str:
    return describe(x)


def _shown(name: str, v: float) -> float:
    return v * 1e3 if UNITS[name] == "mm" else v


def uniqueness(records: Sequence[dict[str, Any]], best: dict[str, Any]) -> dict[str, Any]:
    """Is the answer unique? The candidates that pass as many scored claims as ``best`` (ok
    records only), how many there are, and the range of each searched number over them."""
    ok = [r for r in records if r.get("status") == "ok"]
    top = len(SCORED) - n_failed(best)
    tied = [r for r in ok if len(SCORED) - n_failed(r) == top]
    ranges = {n: [min(r["x"][i] for r in tied), max(r["x"][i] for r in tied)]
              for i, n in enumerate(NAMES)} if tied else {}
    return {"passed": top, "candidates": len(tied), "of": len(ok),
            "flats": [r["flat"] for r in sorted(tied, key=lambda r: (r["score"], r["flat"]))],
            "ranges": ranges}


def report_data(ident: Identification) -> dict[str, Any]:
    """Everything the report shows, JSON-ready (no wall times: the report of a resumed run
    is byte for byte that of an uninterrupted one)."""
    front = non_dominated(ident.records)
    per = best_per_claim(ident.records)
    return {
        "seed": ident.seed, "budget": ident.budget, "popsize": ident.popsize,
        "population": population_size(ident.popsize), "generations": ident.generations,
        "candidates": len(ident.records), "settings": ident.settings.to_json(),
        "bounds": {n: list(b) for n, b in zip(NAMES, ident.bounds, strict=True)},
        "x0": None if ident.x0 is None else list(ident.x0),
        "best": {"flat": ident.best["flat"], "score": ident.best["score"],
                 "geometry": ident.geometry(), "passed": len(SCORED) - n_failed(ident.best),
                 "scored": len(SCORED), "claims": ident.best["claims"],
                 "errors": ident.best.get("errors", [])},
        "not_scored": NOT_SCORED,
        "proxy": measured_on(ident.settings),
        "uniqueness": uniqueness(ident.records, ident.best),
        "best_per_claim": {k: {"flat": r["flat"], "score": r["score"],
                               "distance": r["claims"].get(k, {}).get("distance"),
                               "passed": len(SCORED) - n_failed(r), "x": r["x"]}
                           for k, r in per.items()},
        "non_dominated": [{"flat": r["flat"], "score": r["score"],
                           "passed": len(SCORED) - n_failed(r), "x": r["x"],
                           "failed": [k for k in SCORED
                                      if not r["claims"].get(k, {}).get("holds", False)]}
                          for r in front],
    }


def report_markdown(ident: Identification) -> str:
    """The report as Markdown."""
    d = report_data(ident)
    b = d["best"]
    lines = ["# Geometry identification (bimodal identify geometry)", "",
             f"seed {d['seed']}, popsize {d['popsize']} (population {d['population']}),"
             f" budget {d['budget']}: {d['candidates']} candidates in {d['generations']}"
             f" generations; {ident.settings.phases} initial phases per condition.", "",
             f"Best candidate #{b['flat']}, score {b['score']:.6g}: **{b['passed']} of"
             f" {b['scored']} scored claims hold** on ensemble means.", "",
             "| key | value | search box | unit |", "|---|---|---|---|"]
    for n in NAMES:
        lo, hi = d["bounds"][n]
        lines.append(f"| {KEYS[n]} ({n}) | {_shown(n, b['geometry'][n]):.4g} |"
                     f" {_shown(n, lo):.4g} to {_shown(n, hi):.4g} | {UNITS[n]} |")
    lines += ["", "## Claims on ensemble means (best candidate)", "",
              "| claim | source | paper | ours mean +- sd | band | pass | detail |",
              "|---|---|---|---|---|---|---|"]
    for row in claims_rows(ident.best):
        lines.append("| " + " | ".join(c.replace("|", "/") for c in row) + " |")
    if b["errors"]:
        lines += ["", "Errors: " + "; ".join(b["errors"])]
    u = d["uniqueness"]
    on = measured_on(ident.settings)
    lines += ["", ("Measured on a proxy: " + "; ".join(f"`{k}` ({v})" for k, v in on.items()))
              if on else "Map claims measured on the full map and the 25 conditions at"
              f" {ident.settings.phases} phases, as `bimodal reproduce` measures them.",
              "", "## Is the answer unique?", "",
              f"{u['candidates']} of {u['of']} candidates pass {u['passed']} scored claims,"
              f" as many as the best (#{', #'.join(map(str, u['flats'][:12]))}"
              f"{', ...' if len(u['flats']) > 12 else ''}). Over them:", "",
              "| number | least | most | unit |", "|---|---|---|---|"]
    for n, (lo, hi) in u["ranges"].items():
        lines.append(f"| {n} | {_shown(n, lo):.4g} | {_shown(n, hi):.4g} | {UNITS[n]} |")
    lines += ["", "Not scored: " + "; ".join(f"`{k}` ({v})" for k, v in NOT_SCORED.items()),
              "", "## Trade-off: the best candidate per claim", "",
              "| claim | candidate | band distance | its score | claims it passes | geometry |",
              "|---|---|---|---|---|---|"]
    for k, r in d["best_per_claim"].items():
        dist = r["distance"]
        ds = "n/a" if dist is None or math.isnan(dist) else f"{dist:.4g}"
        lines.append(f"| {k} | #{r['flat']} | {ds} | {r['score']:.4g} | {r['passed']} |"
                     f" {_geom_text(r['x'])} |")
    nd = d["non_dominated"]
    lines += ["", f"## Non-dominated candidates over the per-claim band distances"
              f" ({len(nd)} of {d['candidates']}; the 15 lowest scores)", "",
              "| candidate | score | passes | fails | geometry |", "|---|---|---|---|---|"]
    for r in nd[:15]:
        lines.append(f"| #{r['flat']} | {r['score']:.4g} | {r['passed']} |"
                     f" {', '.join(r['failed']) or '-'} | {_geom_text(r['x'])} |")
    lines += ["", "Objective: failed claims + mean over the scored claims of d / (d + s), d"
              " the distance outside the band, s its scale (docs/identification.md).", ""]
    return "\n".join(lines)


def write_outputs(ident: Identification, out: str | Path, report: str | Path,
                  config: Any) -> None:
    """The geometry TOML and the report (``.md`` or ``.json``), each written atomically
    (``config``: either preset, for the body's size and k_y)."""
    from bimodal.util.outputs import all_or_none, plain_json, write_text

    with all_or_none(out, report):  # the geometry and its report, or neither
        write_text(out, geometry_toml(ident, config))
        if Path(report).suffix == ".json":
            write_text(report, json.dumps(plain_json(report_data(ident)), indent=1) + "\n")
        else:
            write_text(report, report_markdown(ident))
