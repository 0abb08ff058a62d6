"""``report.html`` of a design search: one self-contained page (docs/design.md, "Outputs").

What it shows: the target and the search's settings, the command that reruns the search,
every objective's direction and unit, the Pareto front among all designs (each pair of
objectives), each objective against each variable, and a table of the front's designs with
the commands that rerun each design's two runs and build its Fig. 17-style map. The page
is a pure function of the completed designs: two identical searches write the same bytes.
"""

from __future__ import annotations

import base64
import html
import io
import math
from pathlib import Path
from typing import Any

from .objectives import CONSTRAINTS, WORST
from .space import OBJECTIVES, DesignSpec

MAP_GRID = "--grid force=0:10:1 --grid torque=0:0.03:0.003"
"""The map command's grid in the report (the Fig. 17 axes, coarser than reproduce's)."""


def _png(fig) -> str:
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    # no software/date stamp: the page must not differ between identical searches
    fig.savefig(buf, format="png", dpi=110, metadata={"Software": None})
    plt.close(fig)
    return base64.b64encode(buf.getvalue()).decode("ascii")


def _fmt(v: Any) -> str:
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return "" if math.isnan(v) else f"{v:.4g}"
    return html.escape(str(v))


def _table(head: list[str], rows: list[list[Any]]) -> str:
    th = "".join(f"<th>{html.escape(h)}</th>" for h in head)
    body = "".join("<tr>" + "".join(f"<td>{_fmt(c)}</td>" for c in r) + "</tr>" for r in rows)
    return f"<table><tr>{th}</tr>{body}</table>"


def report_html(rows: list[dict[str, Any]], front: list[dict[str, Any]], spec: DesignSpec,
                seed: int, command: str) -> str:
    """The page's HTML for the completed designs ``rows`` and their front."""
    from bimodal.views.plotting_design import plot_front, plot_objectives_vs_variables

    target = spec.body or f"{spec.gravity:g} G"
    units = {o: OBJECTIVES[o][1] for o in spec.objectives}
    units.update({v.name: v.unit for v in spec.variables})
    ids = {r["design"] for r in front}
    names = [v.name for v in spec.variables]
    feasible = sum(bool(r.get("feasible")) for r in rows)
    parts = [f"<h1>bimodal design: {html.escape(target)}</h1>",
             f"<p>{len(rows)} designs, {feasible} feasible, {len(front)} on the Pareto front;"
             f" gravity {spec.gravity:g} G, seed {seed}, {spec.phases} initial phases per"
             f" vibration ensemble, population {spec.population}.</p>",
             f"<p>Rerun the search: <code>{html.escape(command)}</code></p>",
             "<h2>Objectives and constraints</h2>",
             _table(["objective", "direction", "unit", "meaning"],
                    [[o, *OBJECTIVES[o]] for o in spec.objectives]),
             "<p>Constraints (feasible when &lt;= 0): " + ", ".join(CONSTRAINTS) + ".</p>",
             "<h2>Variables</h2>",
             _table(["variable", "config key", "runs", "low", "high", "unit", "scale"],
                    [[v.name, v.key, ", ".join(v.runs), v.lo, v.hi, v.unit,
                      "log" if v.log else "linear"] for v in spec.variables])]
    if spec.perturb:
        parts.append("<p>Robustness draws: " + ", ".join(
            f"{html.escape(k)} sd {v:g}" for k, v in sorted(spec.perturb.items()))
            + f"; {spec.draws} draws, seed {spec.draw_seed}.</p>")
    if rows:
        # a cost of a design not simulated (or that did not land) is a placeholder: not drawn
        drawn = [{**r, **{o: math.nan for o in spec.objectives
                          if OBJECTIVES[o][0] == "minimize" and r.get(o) == WORST[o]}}
                 for r in rows]
        front_png = _png(plot_front(drawn, ids, spec.objectives, units))
        grid_png = _png(plot_objectives_vs_variables(drawn, ids, spec.objectives, names, units))
        parts += ["<h2>The Pareto front</h2>",
                  f'<img alt="front" src="data:image/png;base64,{front_png}">',
                  "<h2>Each objective against each variable</h2>",
                  f'<img alt="objectives against variables" src="data:image/png;base64,'
                  f'{grid_png}">']
    if front:
        table = []
        for r in front:
            k = r["design"]
            vib, hop = f"designs/design_{k:03d}_vibration.toml", f"designs/design_{k:03d}_hop.toml"
            table.append([k, *(r[n] for n in names), *(r[o] for o in spec.objectives),
                          r.get("vibration_mode", ""), r.get("hop_mode", ""),
                          f"bimodal simulate --config {vib} --phases {spec.phases}",
                          f"bimodal simulate --config {hop}",
                          f"bimodal sweep --config {hop} {MAP_GRID} --out design_{k:03d}_map.nc"])
        parts += ["<h2>The designs on the front</h2>",
                  _table(["design", *names, *spec.objectives, "vibration mode", "hop mode",
                          "rerun the vibration run", "rerun the hop", "its map"], table),
                  "<p>The map command sweeps the hop run's configuration over F_Md and T_Md"
                  " (as Fig. 17); it is not run by the search.</p>"]
    else:
        parts.append("<p>No feasible design yet: raise the budget or widen the bounds.</p>")
    style = ("body{font-family:sans-serif;max-width:1100px;margin:1em auto;padding:0 1em}"
             "table{border-collapse:collapse;font-size:13px}td,th{border:1px solid #ccc;"
             "padding:2px 6px;text-align:left}img{max-width:100%}code{background:#f4f4f4}")
    return ("<!DOCTYPE html><html><head><meta charset='utf-8'><title>bimodal design: "
            f"{html.escape(target)}</title><style>{style}</style></head><body>"
            + "\n".join(parts) + "</body></html>\n")


def write_report(out: Path, rows: list[dict[str, Any]], front: list[dict[str, Any]],
                 spec: DesignSpec, seed: int, command: str) -> Path:
    """Write ``out/report.html`` atomically."""
    from bimodal.util.outputs import write_text

    path = out / "report.html"
    write_text(path, report_html(rows, front, spec, seed, command))
    return path
