"""Plots of single runs. Matplotlib is imported here only, with the Agg backend, so
``import bimodal`` never pulls it in and plots work without a display."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # the plotting side needs the result type for annotations only
    from matplotlib.figure import Figure

    from bimodal.simulation.result import SimulationResult


def pyplot() -> Any:
    """matplotlib.pyplot, imported on first use (the backend is never changed here)."""
    import matplotlib.pyplot as plt  # the backend is the user's (the CLI picks Agg)

    return plt


ROD_COLOURS = ("tab:blue", "tab:red", "tab:green", "tab:purple", "tab:brown", "tab:pink")
"""Colour of rod 0, 1, ... in time-series plots (the viewer uses the same order)."""


def plot_result(result: SimulationResult, variables: Sequence[str] = ("x", "y", "theta"),
                rod: int | None = None, out: str | Path | None = None, ax: Any = None,
                shade_window: bool = True, dpi: int = 130) -> Figure:
    """Time series of ``variables`` (one panel each; rod variables for ``rod``, default all,
    each rod in its own colour).

    Lengths are shown in mm, angles in degrees, motor speed in Hz. The steady analysis
    window (:func:`bimodal.analysis.metrics.steady_window`) is shaded unless ``shade_window`` is
    False. Returns the matplotlib Figure; saves it to ``out`` if given. An unknown
    variable raises :class:`~bimodal.model.params.ConfigError` listing the known ones.
    """
    from bimodal.model.params import ConfigError

    # a string is one name or a comma-separated list ("theta" is not t, h, e, t, a)
    variables = variables.split(",") if isinstance(variables, str) else list(variables)
    known = [str(v) for v in result.data.data_vars]
    bad = [v for v in variables if v not in known]
    if bad or not variables:
        raise ConfigError(f"--vars {','.join(bad)!r} is not known: choose from"
                          f" {', '.join(known)}")
    if rod is not None and not 0 <= rod < result.n_rods:
        raise ConfigError(f"--rod = {rod} is out of range: must be between 0 and"
                          f" {result.n_rods - 1}")
    window = None
    if shade_window:
        from bimodal.analysis.metrics import steady_window

        window = steady_window(result)
    plt = pyplot()
    if ax is None:
        fig, axes = plt.subplots(len(variables), 1, sharex=True, layout="constrained",
                                 figsize=(7, 1.6 * len(variables) + 0.9), squeeze=False)
        axes = axes[:, 0]
    else:
        axes = np.atleast_1d(ax)
        fig = axes[0].figure
    t = result.time
    rod_lines: dict[str, Any] = {}
    for a, name in zip(axes, variables, strict=False):
        da = result[name]
        unit = da.attrs.get("units", "")
        scale, shown = 1.0, unit
        if unit == "m":
            scale, shown = 1e3, "mm"
        elif unit == "rad":
            scale, shown = 180.0 / math.pi, "deg"
        elif unit == "rad/s" and name == "omega_M":
            scale, shown = 1.0 / (2.0 * math.pi), "Hz"
        if window is not None:
            a.axvspan(window.start, window.end, color="0.92", zorder=0, lw=0)
        if "rod" in da.dims:
            rods = range(da.sizes["rod"]) if rod is None else [rod]
            for i in rods:
                rod_lines[f"rod {i}"], = a.plot(t, da.values[:, i] * scale, lw=0.8,
                                                label=f"rod {i}",
                                                color=ROD_COLOURS[i % len(ROD_COLOURS)])
            if ax is not None:
                a.legend(loc="best", fontsize=7)
        else:
            a.plot(t, da.values * scale, lw=0.8, color="0.15")
        a.set_ylabel(f"{name} ({shown})" if shown and shown != "-" else name)
        a.grid(alpha=0.3)
    axes[-1].set_xlabel("time (s)")
    if ax is None:
        # one legend of the rods above the panels: inside one, it covered the curves
        if rod_lines:
            fig.legend(list(rod_lines.values()), list(rod_lines), loc="outside upper right",
                       ncols=len(rod_lines), fontsize=7, frameon=False)
        if window is not None:
            fig.suptitle(f"steady window {window.start:.3g}-{window.end:.3g} s shaded",
                         fontsize="small", color="0.3")
    if out is not None:
        from bimodal.util.outputs import save_figure

        save_figure(fig, out, dpi=dpi)
    return fig


def plot_motor_frequency(results: Sequence[SimulationResult], labels: Sequence[str],
                         out: str | Path | None = None, t_max: float | None = None,
                         mark_hop: bool = True) -> Figure:
    """Motor rotational frequency omega_M / 2 pi against time (Fig. 11 and 16 style)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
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
    # below the axes: inside, it covered the end of a curve (the curves fill the plot)
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=2,
              frameon=False)
    fig.tight_layout()
    if out is not None:
        from bimodal.util.outputs import save_figure

        save_figure(fig, out, dpi=130)
    return fig


def plot_comparison(simulated: SimulationResult, measured: SimulationResult,
                    path: str | Path) -> Path:
    """Overlay a simulation and a measurement (x, y, theta; tip heights if measured).

    Parameters
    ----------
    simulated, measured : SimulationResult
    path : str or Path
        Figure file; the suffix picks the format (.png, .pdf, .svg).

    Returns
    -------
    Path
    """
    from bimodal.analysis.metrics import observed_rods

    plt = pyplot()
    rods = observed_rods(measured)
    panels = [("x", 1e3, "CoM x (mm)"), ("y", 1e3, "CoM y (mm)"),
              ("theta", 180 / math.pi, "theta (deg)")]
    n = len(panels) + (1 if rods else 0)
    fig, axes = plt.subplots(n, 1, sharex=True, figsize=(7, 2.0 * n + 0.6))
    for ax, (name, f, label) in zip(axes, panels, strict=False):
        ax.plot(simulated.time, simulated[name].values * f, lw=1.0, label="simulation")
        ax.plot(measured.time, measured[name].values * f, lw=1.0, ls="--", label="measurement")
        ax.set_ylabel(label)
    if rods:
        ax = axes[-1]
        for i in rods:
            ax.plot(simulated.time, simulated["tip_y"].values[:, i] * 1e3, lw=1.0,
                    label=f"simulation, tip {i}")
            ax.plot(measured.time, measured["tip_y"].values[:, i] * 1e3, lw=1.0, ls="--",
                    label=f"measurement, tip {i}")
        ax.set_ylabel("tip height (mm)")
    axes[0].legend(loc="best", fontsize="small")
    axes[-1].set_xlabel("time (s)")
    fig.tight_layout()
    from bimodal.util.outputs import save_figure

    p = Path(path)
    try:
        save_figure(fig, p)
    finally:
        plt.close(fig)
    return p
