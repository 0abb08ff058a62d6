"""Plots of single runs. Matplotlib is imported here only, with the Agg backend, so
``import bimodal`` never pulls it in and plots work without a display."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .result import SimulationResult


def pyplot():
    """matplotlib.pyplot on the Agg backend (no display needed), imported on first use."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def plot_result(result: SimulationResult, variables: Sequence[str] = ("x", "y", "theta"),
                rod: int | None = None, out: str | Path | None = None, ax: Any = None):
    """Time series of ``variables`` (one panel each; rod variables for ``rod``, default all).

    Lengths are shown in mm, angles in degrees. Returns the matplotlib Figure; saves
    it to ``out`` if given.
    """
    plt = pyplot()
    variables = list(variables)
    if ax is None:
        fig, axes = plt.subplots(len(variables), 1, sharex=True,
                                 figsize=(7, 1.9 * len(variables) + 0.6), squeeze=False)
        axes = axes[:, 0]
    else:
        axes = np.atleast_1d(ax)
        fig = axes[0].figure
    t = result.time
    for a, name in zip(axes, variables, strict=False):
        da = result[name]
        unit = da.attrs.get("units", "")
        scale, shown = 1.0, unit
        if unit == "m":
            scale, shown = 1e3, "mm"
        elif unit == "rad":
            scale, shown = 180.0 / math.pi, "deg"
        if "rod" in da.dims:
            rods = range(da.sizes["rod"]) if rod is None else [rod]
            for i in rods:
                a.plot(t, da.values[:, i] * scale, lw=0.8, label=f"rod {i}")
            a.legend(loc="upper right", fontsize=7)
        else:
            a.plot(t, da.values * scale, lw=0.8)
        a.set_ylabel(f"{name} ({shown})")
        a.grid(alpha=0.3)
    axes[-1].set_xlabel("time (s)")
    fig.tight_layout()
    if out is not None:
        from .outputs import save_figure

        save_figure(fig, out, dpi=130)
    return fig


def plot_motor_frequency(results: Sequence[SimulationResult], labels: Sequence[str],
                         out: str | Path | None = None, t_max: float | None = None,
                         mark_hop: bool = True):
    """Motor rotational frequency omega_M / 2 pi against time (Fig. 11 and 16 style)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 3.8))
    for r, label in zip(results, labels, strict=True):
        t = r.time
        line, = ax.plot(t, r["omega_M"].values / (2 * math.pi), lw=1.0, label=label)
        if mark_hop:
            h = r.metrics().hop
            if h is not None:
                th = h["time"] + r.config.command.t_start
                ax.plot([th], [np.interp(th, t, r["omega_M"].values) / (2 * math.pi)], "o",
                        color=line.get_color(), ms=4)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("motor frequency (Hz)")
    if t_max is not None:
        ax.set_xlim(0, t_max)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    if out is not None:
        from .outputs import save_figure

        save_figure(fig, out, dpi=130)
    return fig
