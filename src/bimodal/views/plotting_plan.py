"""The figure of a planned trip (:class:`bimodal.planning.executor.PlanResult`): distance,
attitude, motor speed and the commands of each segment over time.

The commands are drawn as step curves, not written beside each segment: a plan's last
segments are short and their labels piled up (issue 23, item 7). Segment numbers (those of
``bimodal plan``'s table) are written above the plot where they fit; one that would touch
its neighbour is left out. matplotlib is imported inside the function, drawn with the Agg
canvas (no pyplot, no display, the backend untouched).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from matplotlib.figure import Figure

HOP_SHADE = "0.9"
"""Background of the hop segments."""


def _number_segments(fig: Any, ax: Any, starts: list[float], numbers: list[int]) -> None:
    """Segment numbers above ``ax`` at their start times, each left out that would overlap
    the one before it (or leave the axes)."""
    renderer = fig.canvas.get_renderer()
    fig.draw_without_rendering()  # the layout fixes the axes' size before measuring
    lo, hi = ax.get_xlim()
    last = None
    for t, k in zip(starts, numbers, strict=True):
        if not lo <= t <= hi:
            continue
        text = ax.annotate(str(k), (t, 1.0), xycoords=("data", "axes fraction"),
                           xytext=(0, 2), textcoords="offset points", ha="center",
                           va="bottom", fontsize=7, color="0.35")
        box = text.get_window_extent(renderer)
        if (last is not None and box.x0 < last.x1 + 2) or box.x1 > ax.bbox.x1 + 4:
            text.remove()
        else:
            last = box


def plot_plan(plan: Any) -> Figure:
    """Trajectory (distance, attitude), motor speed and commands of a closed-loop trip.

    Parameters
    ----------
    plan : bimodal.planning.executor.PlanResult

    Returns
    -------
    matplotlib.figure.Figure
        Four panels sharing the time axis; hop segments shaded, segment starts marked by
        thin lines and numbered above the top panel; one legend below the plot.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch

    d = plan.result.data
    t = d["time"].values
    x = d["x"].values - d["x"].values[0]
    fig = Figure(figsize=(8, 7.5), layout="constrained")
    FigureCanvasAgg(fig)
    ax1, ax2, ax3, ax4 = fig.subplots(4, 1, sharex=True,
                                      gridspec_kw={"height_ratios": (3, 2, 2, 2)})
    segs = list(plan.segments)
    end = float(t[-1]) if len(t) else 0.0
    for s in segs:
        for ax in (ax1, ax2, ax3, ax4):
            if s.kind == "hop":
                ax.axvspan(s.t_start, s.t_start + s.duration, color=HOP_SHADE, lw=0, zorder=0)
            ax.axvline(s.t_start, color="0.75", lw=0.6, zorder=0)
    handles = []
    handles += ax1.plot(t, x, color="C0", label="distance travelled")
    handles.append(ax1.axhline(plan.distance_m, color="k", ls="--", lw=0.8, label="target"))
    ax1.set_ylabel("x - x0 (m)")
    ax2.plot(t, d["theta"].values, color="C1")
    ax2.set_ylabel("theta (rad)")
    ax3.plot(t, d["omega_M"].values, color="C2")
    ax3.set_ylabel("omega_M (rad/s)")
    # the commands, held over each segment (0 after the last)
    edges = [s.t_start for s in segs] + [end]
    force = [s.F_Md for s in segs] + [0.0]
    torque = [s.T_Md * 1e3 for s in segs] + [0.0]
    handles += ax4.step(edges, force, where="post", color="C3", label="F_Md (N)")
    ax4.set_ylabel("F_Md (N)", color="C3")
    ax4.set_ylim(bottom=0.0, top=max(force) * 1.15 or 1.0)
    tw = ax4.twinx()
    handles += tw.step(edges, torque, where="post", color="C4", ls="--", label="T_Md (mN m)")
    tw.set_ylabel("T_Md (mN m)", color="C4")
    tw.set_ylim(bottom=0.0, top=max(torque) * 1.15 or 1.0)
    ax4.set_xlabel("time (s)")
    ax4.set_xlim(0.0, end if end > 0 else 1.0)
    if any(s.kind == "hop" for s in segs):
        handles.append(Patch(color=HOP_SHADE, label="hop segment"))
    fig.legend(handles=handles, loc="outside lower center", ncols=len(handles), fontsize=8,
               frameon=False)
    fig.suptitle(f"{plan.policy} ({plan.minimize}): {plan.reached_m:.4g} m of"
                 f" {plan.distance_m:g} m in {plan.time_s:.1f} s, {plan.energy_J:.3g} J,"
                 f" {len(segs)} segments, {plan.status}", fontsize=9)
    _number_segments(fig, ax1, [s.t_start for s in segs], [s.index for s in segs])
    return fig


__all__ = ["plot_plan"]
