"""Figures of a design search (``bimodal design``'s report): the objectives of every design
with the Pareto front marked, and each objective against each variable.

The functions take plain rows (one dict per design, as ``trials.csv`` holds them) and the
names to draw, so this module knows nothing of the search itself.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any


def _values(rows: Sequence[dict[str, Any]], key: str) -> list[float]:
    out = []
    for r in rows:
        try:
            v = float(r.get(key, math.nan))
        except (TypeError, ValueError):
            v = math.nan
        out.append(v)
    return out


def _groups(rows, front_ids):
    feas = [r for r in rows if r.get("feasible") and r["design"] not in front_ids]
    infeas = [r for r in rows if not r.get("feasible")]
    front = [r for r in rows if r["design"] in front_ids]
    return (("infeasible", infeas, {"marker": "x", "color": "0.6", "s": 18}),
            ("feasible", feas, {"marker": "o", "facecolors": "none", "edgecolors": "C0",
                                "s": 22}),
            ("Pareto front", front, {"marker": "*", "color": "C3", "s": 90, "zorder": 3}))


def plot_front(rows: Sequence[dict[str, Any]], front_ids: set[int],
               objectives: Sequence[str], units: dict[str, str]) -> Any:
    """Every pair of objectives (one objective: against the design's index)."""
    import matplotlib.pyplot as plt

    pairs = ([(objectives[i], objectives[j]) for i in range(len(objectives))
              for j in range(i + 1, len(objectives))] if len(objectives) > 1
             else [("design", objectives[0])])
    n = len(pairs)
    fig, axes = plt.subplots(1, n, figsize=(4.2 * n, 3.6), layout="constrained", squeeze=False)
    for ax, (a, b) in zip(axes[0], pairs, strict=True):
        for label, sel, style in _groups(rows, front_ids):
            ax.scatter(_values(sel, a), _values(sel, b), label=label, **style)
        for r in rows:
            if r["design"] in front_ids:
                ax.annotate(str(r["design"]), (float(r.get(a, math.nan)),
                                               float(r.get(b, math.nan))),
                            textcoords="offset points", xytext=(4, 4), fontsize=7)
        ax.set_xlabel(a if a == "design" else f"{a} ({units.get(a, '')})")
        ax.set_ylabel(f"{b} ({units.get(b, '')})")
    axes[0][0].legend(fontsize=7, loc="best")
    return fig


def plot_objectives_vs_variables(rows: Sequence[dict[str, Any]], front_ids: set[int],
                                 objectives: Sequence[str], variables: Sequence[str],
                                 units: dict[str, str]) -> Any:
    """A grid: one row per objective, one column per variable, every design a point."""
    import matplotlib.pyplot as plt

    nr, nc = len(objectives), len(variables)
    fig, axes = plt.subplots(nr, nc, figsize=(2.3 * nc + 0.6, 2.0 * nr + 0.6),
                             layout="constrained", squeeze=False)
    for i, o in enumerate(objectives):
        for j, v in enumerate(variables):
            ax = axes[i][j]
            for label, sel, style in _groups(rows, front_ids):
                ax.scatter(_values(sel, v), _values(sel, o), label=label,
                           **{**style, "s": style["s"] * 0.6})
            ax.tick_params(labelsize=6)
            ax.locator_params(nbins=4)
            if i == nr - 1:
                ax.set_xlabel(f"{v} ({units.get(v, '')})", fontsize=7)
            if j == 0:
                ax.set_ylabel(f"{o} ({units.get(o, '')})", fontsize=7)
    axes[0][0].legend(fontsize=6, loc="best")
    return fig
