"""The reproduce figures show the paper's stated values, and the report's configuration is a
table with units (the TOML stays downloadable); the figures are laid out (tests/layout.py)."""

import re
from urllib.parse import unquote

import pytest

from bimodal.apps.reproduce import reproduce
from bimodal.apps.reproduce.steps import STEPS, Context
from bimodal.model.config_io import from_toml
from bimodal.model.params import hopping_preset, vibration_preset
from layout import legend_problems, text_problems, tick_problems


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


def test_no_text_leaves_the_canvas_and_no_two_labels_overlap(figs):
    # issue 23, item 7: Fig. 16's title was clipped, legends sat on each other
    bad = [p for name, (fig, _) in figs.items() for p in text_problems(name, fig)]
    assert not bad, "\n".join(bad)


def test_no_legend_covers_a_curve(figs):
    # issue 23, item 7: Fig. 16's legend sat over the red curve's end, Fig. 9's on the tip trace
    bad = [p for name, (fig, _) in figs.items() for p in legend_problems(name, fig)]
    assert not bad, "\n".join(bad)


def test_no_tick_reads_a_rounding_error(figs):
    bad = [p for name, (fig, _) in figs.items() for p in tick_problems(name, fig)]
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
