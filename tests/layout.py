"""Layout checks of a matplotlib figure, shared by the figure tests (issue 23, item 7): no
text leaves the canvas, no two labels overlap, no legend covers a curve, no tick reads a
rounding error (``-1.71e-14`` for 0)."""

from __future__ import annotations

import re

import numpy as np

TINY = re.compile(r"e[-\u2212](1\d|[2-9]\d)")
"""A number printed with an exponent of -10 or less: on a figure, a rounding error."""


def _draw(fig):
    """The figure drawn with Agg (a closed figure keeps a plain canvas) and its renderer."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    return canvas.get_renderer()


def _drawn_tick_labels(fig) -> set[int]:
    """ids of the tick labels drawn (tick labels exist for ticks outside the view too)."""
    drawn = set()
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            if not (ax.axison and axis.get_visible()):
                continue  # an axis switched off draws no tick labels
            for tick in axis._update_ticks():
                drawn |= {id(tick.label1), id(tick.label2)}
    return drawn


def text_boxes(fig):
    """Window extents (px) of every visible, non-empty text of ``fig``, and of each legend as
    one box (its own entries are laid out by the legend)."""
    from matplotlib.legend import Legend
    from matplotlib.text import Text

    renderer = _draw(fig)
    legends = [a for a in fig.findobj(Legend) if a.get_visible()]
    inside = {id(t) for lg in legends for t in lg.findobj(Text)}
    drawn = _drawn_tick_labels(fig)
    inside |= {id(t) for ax in fig.axes for axis in (ax.xaxis, ax.yaxis)
               for t in axis.get_ticklabels(which="both") if id(t) not in drawn}
    boxes = [(repr(t.get_text())[:40], t.get_window_extent(renderer))
             for t in fig.findobj(Text)
             if t.get_visible() and t.get_text().strip() and id(t) not in inside
             and t.get_window_extent(renderer).width > 0]
    boxes += [(f"legend {i}", lg.get_window_extent(renderer)) for i, lg in enumerate(legends)]
    return boxes


def text_problems(name: str, fig) -> list[str]:
    """Texts that leave the canvas or overlap another (1 px of slack: neighbouring tick
    labels may touch)."""
    bad = []
    boxes = text_boxes(fig)
    w, h = fig.canvas.get_width_height()
    for label, b in boxes:
        if b.x0 < -1 or b.y0 < -1 or b.x1 > w + 1 or b.y1 > h + 1:
            bad.append(f"{name}: {label} leaves the canvas ({b.x0:.0f}, {b.y0:.0f},"
                       f" {b.x1:.0f}, {b.y1:.0f}) of {w} x {h}")
    for i, (la, a) in enumerate(boxes):
        for lb, b in boxes[i + 1:]:
            if (min(a.x1, b.x1) - max(a.x0, b.x0) > 1
                    and min(a.y1, b.y1) - max(a.y0, b.y0) > 1):
                bad.append(f"{name}: {la} overlaps {lb}")
    return bad


def legend_problems(name: str, fig) -> list[str]:
    """Legends drawn over a point of a curve of their axes (or of its twins)."""
    bad = []
    renderer = _draw(fig)
    for ax in fig.axes:
        legend = ax.get_legend()
        if legend is None or not legend.get_visible():
            continue
        box = legend.get_window_extent(renderer)
        # the curves of this axes and of its twins (they share the legend's place)
        twins = [a for a in fig.axes if a.bbox.bounds == ax.bbox.bounds]
        for line in (ln for a in twins for ln in a.lines):
            xy = np.asarray(line.get_xydata(), float)
            if not line.get_visible() or len(xy) < 2 or not np.isfinite(xy).any():
                continue
            pts = line.get_transform().transform(xy[np.isfinite(xy).all(axis=1)])
            inside = ((pts[:, 0] > box.x0) & (pts[:, 0] < box.x1)
                      & (pts[:, 1] > box.y0) & (pts[:, 1] < box.y1))
            if inside.any():
                bad.append(f"{name}: the legend covers {int(inside.sum())} points of"
                           f" {line.get_label()!r}")
    return bad


def tick_problems(name: str, fig) -> list[str]:
    """Drawn tick labels that print a rounding error instead of 0 (a tick within 1e-9 of
    its axis's span from 0 that does not read 0)."""
    bad = []
    _draw(fig)
    drawn = _drawn_tick_labels(fig)
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            lo, hi = sorted(axis.get_view_interval())
            span = hi - lo
            for tick in axis.get_major_ticks():
                for label in (tick.label1, tick.label2):
                    text = label.get_text()
                    if id(label) not in drawn or not label.get_visible() or not text:
                        continue
                    if TINY.search(text) or (abs(tick.get_loc()) < 1e-9 * span
                                             and re.search(r"[1-9]", text)):
                        bad.append(f"{name}: a tick reads {text!r} (at {tick.get_loc():.3g})")
            offset = axis.get_offset_text().get_text()
            if TINY.search(offset):
                bad.append(f"{name}: an axis is scaled by {offset!r}")
    return bad


def layout_problems(name: str, fig) -> list[str]:
    """Every problem of the checks above."""
    return text_problems(name, fig) + legend_problems(name, fig) + tick_problems(name, fig)
