"""The reproduce figures show the paper's stated values, and the report's configuration is a
table with units (the TOML stays downloadable)."""

import re
from urllib.parse import unquote

import pytest

from bimodal.apps.reproduce import reproduce
from bimodal.apps.reproduce.steps import STEPS, Context
from bimodal.model.config_io import from_toml
from bimodal.model.params import hopping_preset, vibration_preset


class Capture(Context):
    """A Context that keeps each figure (closed, still inspectable) by name."""

    def __init__(self, *a, **kw):
        super().__init__(*a, **kw)
        self.kept = {}

    def save(self, fig, name, title, conditions):
        self.kept[name] = (fig, conditions)
        super().save(fig, name, title, conditions)


@pytest.fixture(scope="module")
def figs(tmp_path_factory):
    ctx = Capture(out=tmp_path_factory.mktemp("figs"), quick=True, executor="serial")
    for name in ("fig9", "fig10", "fig12", "fig15", "fig16"):
        STEPS[name](ctx)
    return ctx.kept


def _labels(ax):
    return [h.get_label() for h in ax.get_legend().legend_handles] if ax.get_legend() else []


def test_stated_values_are_drawn_with_their_section(figs):
    ax = figs["fig10_tip_height_microhop"][0].axes[0]
    band = next(p for p in ax.patches if "Sec. 3.3" in p.get_label())
    y0, y1 = band.get_y(), band.get_y() + band.get_height()
    assert (y0, y1) == pytest.approx((1.0, 3.0))
    ax = figs["fig15_hop_velocity_angle"][0].axes[1]
    band = next(p for p in ax.patches if "77.3" in p.get_label())
    assert band.get_y() == pytest.approx(77.3 * 0.969) and "Sec. 4.2.2" in band.get_label()


def test_fig9_gives_the_root_its_own_axis(figs):
    fig, _ = figs["fig09_front_rod_crawling"]
    labels = [a.get_ylabel() for a in fig.axes]
    assert "tip X position (mm)" in labels and "root X position (mm)" in labels
    assert "root Y position (mm)" in labels
    tip_y = next(a for a in fig.axes if a.get_ylabel() == "tip Y position (mm)")
    root_y = next(a for a in fig.axes if a.get_ylabel() == "root Y position (mm)")
    assert tip_y is not root_y and tip_y.get_ylim() != root_y.get_ylim()


def test_fig12_has_a_contact_legend_and_fig16_says_why_curves_end_apart(figs):
    fig, _ = figs["fig12_hop_snapshots"]
    names = [t.get_text() for t in fig.legends[0].get_texts()]
    assert {"tip sticks", "tip slips", "corner on the ground (edge contact)"} <= set(names)
    fig, cond = figs["fig16_motor_frequency_forces"]
    ax = fig.axes[0]
    ends = sorted({round(line.get_xdata()[-1], 3) for line in ax.get_lines()
                   if len(line.get_xdata()) > 2})
    assert len(ends) > 1  # they do end at different times ...
    assert "ramp" in ax.get_title() and "ramp time" in cond  # ... and the figure says why


def test_report_configuration_is_a_table_with_units_and_downloadable_toml(tmp_path):
    summary = reproduce(tmp_path, quick=True, only=["eq25"])
    page = summary["report"].read_text()
    table = re.search(r'<table id="config">(.*?)</table>', page, re.S).group(1)
    assert table.count("<tr class=") == len(re.findall(r"<code>[a-z_]+\.\w+</code>", table))
    row = re.search(r'<tr class="(\w+)"><td><code>motor.r_e</code></td><td>m</td>'
                    r"<td>([^<]*)</td><td>([^<]*)</td>", table)
    assert row.groups() == ("diff", "0.00216", "0.001")
    assert '<tr class="same"><td><code>body.M</code></td><td>kg</td>' in table
    assert "<pre>" not in page  # no raw TOML in the page itself
    links = dict(re.findall(r'download="(\w+)\.toml" href="data:text/plain;charset=utf-8,'
                            r'([^"]*)"', page))
    assert from_toml(unquote(links["vibration"])) == vibration_preset()
    assert from_toml(unquote(links["hopping"])) == hopping_preset()


def _text_boxes(fig):
    """Window extents (px) of every visible, non-empty text of ``fig``, and of each legend as
    one box (its own entries are laid out by the legend)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.legend import Legend
    from matplotlib.text import Text

    canvas = FigureCanvasAgg(fig)   # a closed figure keeps a plain canvas: draw it with Agg
    canvas.draw()
    renderer = canvas.get_renderer()
    legends = [a for a in fig.findobj(Legend) if a.get_visible()]
    inside = {id(t) for lg in legends for t in lg.findobj(Text)}
    # tick labels exist for ticks outside the view too; only the drawn ones count
    drawn = set()
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            if not (ax.axison and axis.get_visible()):
                continue  # an axis switched off draws no tick labels
            for tick in axis._update_ticks():
                drawn |= {id(tick.label1), id(tick.label2)}
    inside |= {id(t) for ax in fig.axes for axis in (ax.xaxis, ax.yaxis)
               for t in axis.get_ticklabels(which="both") if id(t) not in drawn}
    boxes = [(repr(t.get_text())[:40], t.get_window_extent(renderer))
             for t in fig.findobj(Text)
             if t.get_visible() and t.get_text().strip() and id(t) not in inside
             and t.get_window_extent(renderer).width > 0]
    boxes += [(f"legend {i}", lg.get_window_extent(renderer)) for i, lg in enumerate(legends)]
    return boxes


def test_no_text_leaves_the_canvas_and_no_two_labels_overlap(figs):
    # issue 23, item 7: Fig. 16's title was clipped, legends sat on each other
    bad = []
    for name, (fig, _) in figs.items():
        boxes = _text_boxes(fig)
        w, h = fig.canvas.get_width_height()
        for label, b in boxes:
            if b.x0 < -1 or b.y0 < -1 or b.x1 > w + 1 or b.y1 > h + 1:
                bad.append(f"{name}: {label} leaves the canvas ({b.x0:.0f}, {b.y0:.0f},"
                           f" {b.x1:.0f}, {b.y1:.0f}) of {w} x {h}")
        for i, (la, a) in enumerate(boxes):
            for lb, b in boxes[i + 1:]:
                # 1 px of slack: neighbouring tick labels may touch
                if (min(a.x1, b.x1) - max(a.x0, b.x0) > 1
                        and min(a.y1, b.y1) - max(a.y0, b.y0) > 1):
                    bad.append(f"{name}: {la} overlaps {lb}")
    assert not bad, "\n".join(bad)


def test_no_legend_covers_a_curve(figs):
    # issue 23, item 7: Fig. 16's legend sat over the red curve's end, Fig. 9's on the tip trace
    import numpy as np
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    bad = []
    for name, (fig, _) in figs.items():
        FigureCanvasAgg(fig).draw()
        renderer = fig.canvas.get_renderer()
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
    assert not bad, "\n".join(bad)


def test_a_cell_an_earlier_ensemble_ran_is_reused_not_rerun(tmp_path, monkeypatch):
    # issue 21: Fig. 9's and Fig. 10's ensembles are Fig. 8's cells: equal configs
    import numpy as np

    import bimodal.sweep
    from bimodal.apps.reproduce.steps import _ensemble

    ctx = Context(out=tmp_path, quick=True, executor="serial", phases=2)
    grid = {"force": [0.164, 0.219], "gravity": [7.5e-4, 1.25e-3]}
    first = _ensemble(ctx, vibration_preset(), grid, duration=0.3)
    fresh = bimodal.sweep.sweep(vibration_preset(0.219), {"gravity": [7.5e-4]}, "serial",
                                phases=2, duration=0.3, progress=False)

    def no_sweep(*a, **kw):
        raise AssertionError("the cell was run again")

    monkeypatch.setattr(bimodal.sweep, "sweep", no_sweep)
    again = _ensemble(ctx, vibration_preset(0.219), {"gravity": [7.5e-4]}, duration=0.3)
    for var in ("velocity_x", "max_tip_height", "contact_fraction", "end_time"):
        np.testing.assert_array_equal(again[var].values, fresh[var].values)
    assert again.isel(gravity=0)["velocity_x"].shape == (2,)
    assert first.sizes["force"] == 2
    # another duration is another run
    with pytest.raises(AssertionError, match="run again"):
        _ensemble(ctx, vibration_preset(0.219), {"gravity": [7.5e-4]}, duration=0.4)
