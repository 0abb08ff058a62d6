"""Plot of an ensemble: each metric against the member's initial eccentric phase.

An ensemble keeps its members' metrics, not their time series, so what it can show is how a
metric spreads over the phases (or the tolerance draws): one panel per metric, a point per
member, the ensemble mean as a line and mean +- sd shaded. Matplotlib is imported here only.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .plotting import ROD_COLOURS

if TYPE_CHECKING:  # the plotting side needs the result type for annotations only
    from matplotlib.figure import Figure

    from bimodal.simulation.ensemble import EnsembleResult

DEFAULT_METRICS = ("velocity_x", "max_tip_height", "contact_fraction")

_SCALE = {"velocity_x": (1e3, "mm/s"), "velocity_ground": (1e3, "mm/s"),
          "max_tip_height": (1e3, "mm"), "contact_fraction": (1.0, "-"),
          "stick_slip_hz": (1.0, "Hz"), "stick_rate_hz": (1.0, "Hz"),
          "hop.velocity": (1e3, "mm/s"), "hop.vx": (1e3, "mm/s"), "hop.vy": (1e3, "mm/s"),
          "hop.apex_height": (1e3, "mm"), "hop.angle_deg": (1.0, "deg"),
          "hop.contact_angle_deg": (1.0, "deg"), "hop.time": (1.0, "s"),
          "hop.contact_time": (1.0, "s")}


def _values(ens: EnsembleResult, name: str) -> np.ndarray:
    """Members x series (one series, or one per rod) of a metric; NaN where a member has
    none (a hop metric of a member that did not hop)."""
    if name.startswith("hop."):
        key = name[4:]
        col = [m.hop.get(key, math.nan) if m.hop else math.nan for m in ens.metrics]
        return np.array(col, dtype=float)[:, None]
    rows = [np.atleast_1d(np.asarray(getattr(m, name), dtype=float)) for m in ens.metrics]
    width = max(len(r) for r in rows)
    return np.array([np.pad(r, (0, width - len(r)), constant_values=np.nan) for r in rows])


def plot_ensemble(ens: EnsembleResult, metrics: Sequence[str] | str = DEFAULT_METRICS,
                  out: str | Path | None = None, dpi: int = 130) -> Figure:
    """Each of ``metrics`` against the members' initial phase (deg; the member number when
    all phases are equal, as in a tolerance ensemble at one phase).

    ``metrics`` are names of ``ens.metric_names`` (a comma-separated string works too); rod
    metrics draw one series per rod in the rods' colours. Returns the Figure; saves it to
    ``out`` (PNG, SVG, PDF) if given. An unknown name raises
    :class:`~bimodal.model.params.ConfigError` listing the known ones.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from bimodal.model.params import ConfigError

    names = metrics.split(",") if isinstance(metrics, str) else list(metrics)
    known = ens.metric_names
    bad = [n for n in names if n not in known]
    if bad or not names:
        raise ConfigError(f"metrics {','.join(bad)!r} is not known: choose from"
                          f" {', '.join(known)}")
    if out is not None:
        from bimodal.util.outputs import FIGURE_SUFFIXES, check_output

        check_output(out, "out", FIGURE_SUFFIXES)
    phases = np.array([m.phase for m in ens.members])
    by_phase = len(set(phases.tolist())) == len(phases)
    x = np.degrees(phases) if by_phase else np.array([m.index for m in ens.members])
    fig = Figure(figsize=(7, 1.7 * len(names) + 0.9), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(len(names), 1, sharex=True, squeeze=False)[:, 0]
    for ax, name in zip(axes, names, strict=True):
        scale, unit = _SCALE.get(name, (1.0, "-"))
        vals = _values(ens, name) * scale
        for j in range(vals.shape[1]):
            col = ROD_COLOURS[j % len(ROD_COLOURS)] if vals.shape[1] > 1 else "C0"
            v = vals[:, j]
            ax.plot(x, v, "o", color=col, ms=4, label=f"rod {j}" if vals.shape[1] > 1 else None)
            ok = v[np.isfinite(v)]
            if ok.size:
                mean = float(ok.mean())
                sd = float(ok.std(ddof=1)) if ok.size > 1 else 0.0
                ax.axhline(mean, color=col, lw=0.9)
                ax.axhspan(mean - sd, mean + sd, color=col, alpha=0.12, lw=0)
        ax.set_ylabel(f"{name} ({unit})" if unit != "-" else name)
        if vals.shape[1] > 1:
            ax.legend(fontsize=7, loc="best")
    axes[-1].set_xlabel("initial eccentric phase theta_M0 (deg)" if by_phase else "member")
    modes = ", ".join(f"{k} {v:.2g}" for k, v in ens.mode_fraction().items())
    axes[0].set_title(f"{ens.n} members; modes: {modes}; line: mean, band: +- sd", fontsize=9)
    if out is not None:
        from bimodal.util.outputs import save_figure

        save_figure(fig, out, dpi=dpi)
    return fig
