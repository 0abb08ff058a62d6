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

from .objectives import WORST
from .space import OBJECTIVES, DesignSpec

MAP_STEPS = 7
"""Cells along each axis of a chosen design's map (0, then geometric steps)."""


def _geometric(lo: float, hi: float, n: int) -> list[float]:
    return [float(f"{lo * (hi / lo) ** (i / (n - 1)):.6g}") for i in range(n)]


def map_grid(f_vib: float, f_hop: float, t_hop: float, steps: int = MAP_STEPS
             ) -> dict[str, list[float]]:
    """A design's map: F_Md from 0 and then geometrically from half its vibration command's
    to twice its hop command's, T_Md from 0 and then geometrically from 1/50 of its hop
    command's to twice it: both commands lie inside (the vibration command at T_Md = 0, the
    motor at speed from the start), however far apart they are at the target gravity."""
    lo = min(0.5 * f_vib, 0.5 * f_hop)
    return {"force": [0.0, *_geometric(lo, 2.0 * max(f_hop, f_vib), steps - 1)],
            "torque": [0.0, *_geometric(t_hop / 50.0, 2.0 * t_hop, steps - 1)]}


def map_command(name: str, grid: dict[str, list[float]], out: str) -> str:
    axes = " ".join(f"--grid {k}={','.join(f'{v:.6g}' for v in vals)}"
                    for k, vals in grid.items())
    return f"bimodal sweep --config {name} {axes} --out {out}"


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


def drawable(rows: list[dict[str, Any]], spec: DesignSpec) -> list[dict[str, Any]]:
    """The designs as drawn: a cost of a design not simulated (or that did not land) is a
    placeholder (the worst value), drawn as NaN, i.e. not at all."""
    return [{**r, **{o: math.nan for o in spec.objectives
                     if OBJECTIVES[o][0] == "minimize" and r.get(o) == WORST[o]}}
            for r in rows]


def plot_design(rows: list[dict[str, Any]], front: list[dict[str, Any]], spec: DesignSpec,
                kind: str = "front") -> Any:
    """The report's figure ``kind``: ``front`` (every pair of objectives, the Pareto front
    marked) or ``variables`` (each objective against each variable)."""
    from bimodal.errors import ConfigError
    from bimodal.views.plotting_design import plot_front, plot_objectives_vs_variables

    if kind not in ("front", "variables"):
        raise ConfigError(f"kind = {kind!r} is not known: choose front or variables")
    units = {o: OBJECTIVES[o][1] for o in spec.objectives}
    units.update({v.name: v.unit for v in spec.variables})
    ids = {r["design"] for r in front}
    drawn = drawable(rows, spec)
    if kind == "front":
        return plot_front(drawn, ids, spec.objectives, units)
    return plot_objectives_vs_variables(drawn, ids, spec.objectives,
                                        [v.name for v in spec.variables], units)


def report_html(rows: list[dict[str, Any]], front: list[dict[str, Any]], spec: DesignSpec,
                seed: int, command: str, maps: dict[int, Any] | None = None) -> str:
    """The page's HTML for the completed designs ``rows`` and their front; ``maps``: design
    -> its map (a sweep dataset), drawn below the table."""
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
             "<p>Constraints (feasible when &lt;= 0): " + ", ".join(spec.constraints) + (
                 f" (both-modes band: F_Md and T_Md x (1 -+ {spec.margin:g}))" if spec.margin
                 else "") + ".</p>",
             "<h2>Variables</h2>",
             _table(["variable", "config key", "runs", "low", "high", "unit", "scale"],
                    [[v.name, v.key, ", ".join(v.runs), v.lo, v.hi, v.unit,
                      "log" if v.log else "linear"] for v in spec.variables])]
    if spec.perturb:
        parts.append("<p>Robustness draws: " + ", ".join(
            f"{html.escape(k)} sd {v:g}" for k, v in sorted(spec.perturb.items()))
            + f"; {spec.draws} draws, seed {spec.draw_seed}.</p>")
    if rows:
        drawn = drawable(rows, spec)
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
            grid = design_grid(spec, r)[1]
            table.append([k, *(r[n] for n in names), *(r[o] for o in spec.objectives),
                          r.get("vibration_mode", ""), r.get("hop_mode", ""),
                          f"bimodal simulate --config {vib} --phases {spec.phases}",
                          f"bimodal simulate --config {hop}",
                          map_command(hop, grid, f"designs/design_{k:03d}_map.nc")])
        parts += ["<h2>The designs on the front</h2>",
                  _table(["design", *names, *spec.objectives, "vibration mode", "hop mode",
                          "rerun the vibration run", "rerun the hop", "its map"], table),
                  "<p>The map command sweeps the hop run's configuration over F_Md and T_Md"
                  " (as Fig. 17): from 0, then geometrically from below its vibration command"
                  " to twice its hop command;"
                  " <code>--maps N</code> runs it for the first N designs of the front.</p>"]
        for k, ds in sorted((maps or {}).items()):
            from bimodal.views.plotting_map import plot_map

            fig = plot_map(ds, title=f"design {k} at {target}")
            parts += [f"<h3>Design {k}: its map at {html.escape(target)}</h3>",
                      f'<img alt="map of design {k}" src="data:image/png;base64,{_png(fig)}">']
    else:
        parts.append("<p>No feasible design yet: raise the budget or widen the bounds.</p>")
    style = ("body{font-family:sans-serif;max-width:1100px;margin:1em auto;padding:0 1em}"
             "table{border-collapse:collapse;font-size:13px}td,th{border:1px solid #ccc;"
             "padding:2px 6px;text-align:left}img{max-width:100%}code{background:#f4f4f4}")
    return ("<!DOCTYPE html><html><head><meta charset='utf-8'><title>bimodal design: "
            f"{html.escape(target)}</title><style>{style}</style></head><body>"
            + "\n".join(parts) + "</body></html>\n")


def design_grid(spec: DesignSpec, row: dict[str, Any]) -> tuple[Any, dict[str, list[float]]]:
    """A front design's hop run and the grid of its map (:func:`map_grid`)."""
    cfgs = spec.apply({v.name: row[v.name] for v in spec.variables})
    hop = cfgs["hop"]
    return hop, map_grid(cfgs["vibration"].F_Md, hop.F_Md, hop.command.T_Md)


def design_maps(out: Path, front: list[dict[str, Any]], spec: DesignSpec, n: int, *,
                executor: Any = "process", max_workers: int | None = None,
                scheduler: str | None = None) -> dict[int, Any]:
    """Sweep the hop run of the first ``n`` front designs over :func:`map_grid` at the target
    gravity (one phase a cell), saved as ``designs/design_NNN_map.nc``; design -> map."""
    from bimodal.sweep import load_map, save_map, sweep

    maps = {}
    for r in front[:n]:
        k = r["design"]
        path = out / "designs" / f"design_{k:03d}_map.nc"
        hop, grid = design_grid(spec, r)
        if path.exists():   # a resumed search: the design's map is a pure function of it
            maps[k] = load_map(path)
            continue
        ds = sweep(hop.replace(**{"sim.stop_after_landing": "none"}), grid, executor,
                   max_workers=max_workers, scheduler=scheduler, progress=False)
        save_map(ds, path)
        maps[k] = ds
    return maps


def write_report(out: Path, rows: list[dict[str, Any]], front: list[dict[str, Any]],
                 spec: DesignSpec, seed: int, command: str,
                 maps: dict[int, Any] | None = None) -> Path:
    """Write ``out/report.html`` atomically."""
    from bimodal.util.outputs import write_text

    path = out / "report.html"
    write_text(path, report_html(rows, front, spec, seed, command, maps))
    return path
