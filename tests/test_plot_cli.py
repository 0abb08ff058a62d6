"""bimodal plot run, and bimodal plot map on an axis given out of order with body names."""

import matplotlib
import numpy as np
import pytest
from typer.testing import CliRunner

from bimodal.cli.app import app
from bimodal.model.gravity import SMALL_BODIES
from bimodal.model.params import ConfigError, hopping_preset
from bimodal.simulation import simulate
from bimodal.sweep import load_map, save_map, sweep
from bimodal.views.plotting_map import plot_map

runner = CliRunner()


@pytest.fixture(scope="module")
def run_file(tmp_path_factory, vib):
    p = tmp_path_factory.mktemp("plot") / "run.nc"
    simulate(vib.replace(**{"sim.duration": 3.0})).save(p)
    return p


@pytest.fixture(scope="module")
def unsorted_map(tmp_path_factory):
    p = tmp_path_factory.mktemp("plot") / "map.nc"
    base = hopping_preset().replace(**{"sim.dt": 2e-4})
    ds = sweep(base, {"gravity": "7.5e-4,1.25e-3,ryugu", "torque": [0.015, 0.0],
                      "force": [10.0, 2.0]}, "serial", duration=0.3)
    save_map(ds, p)
    return p


def test_plot_run_writes_one_panel_per_variable_with_the_window_shaded(run_file, tmp_path):
    out = tmp_path / "ts.png"
    res = runner.invoke(app, ["plot", "run", str(run_file), "--vars", "x,tip_y,omega_M",
                              "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert out.stat().st_size > 10_000 and f"saved {out}" in res.output


def test_plot_run_figure_content(run_file):
    from bimodal.analysis import steady_window
    from bimodal.simulation.result import load_result

    r = load_result(run_file)
    fig = r.plot(["x", "tip_y", "omega_M"])
    ax_x, ax_tip, ax_w = fig.axes
    assert ax_x.get_ylabel() == "x (mm)" and ax_w.get_ylabel() == "omega_M (Hz)"
    # rods in distinct colours
    colours = {matplotlib.colors.to_hex(line.get_color()) for line in ax_tip.get_lines()}
    assert len(ax_tip.get_lines()) == r.n_rods == len(colours)
    # the steady window is shaded where the analysis puts it
    w = steady_window(r)
    span = ax_x.patches[0]
    assert span.get_x() == pytest.approx(w.start)
    assert span.get_x() + span.get_width() == pytest.approx(w.end)
    # motor speed in Hz: the vibration preset's 2 Hz
    assert ax_w.get_lines()[0].get_ydata()[-1] == pytest.approx(2.0, rel=1e-6)


def test_plot_run_refuses_unknown_variables_and_rods(run_file, tmp_path):
    res = runner.invoke(app, ["plot", "run", str(run_file), "--vars", "x,tipy"])
    assert res.exit_code == 2 and "'tipy'" in res.output and "tip_y" in res.output
    res = runner.invoke(app, ["plot", "run", str(run_file), "--rod", "5"])
    assert res.exit_code == 2 and "--rod = 5" in res.output
    res = runner.invoke(app, ["plot", "run", str(tmp_path / "nope.nc")])
    assert res.exit_code == 2 and "nope.nc" in res.output


def test_gravity_body_names_are_kept_as_labels(unsorted_map):
    ds = load_map(unsorted_map)
    assert list(ds["gravity_label"].values) == ["0.00075", "0.00125", "ryugu"]
    assert ds["gravity"].values[2] == SMALL_BODIES["ryugu"]


def test_plot_map_sorts_axes_and_keeps_body_names_in_facet_titles(unsorted_map, tmp_path):
    ds = load_map(unsorted_map)
    fig = plot_map(ds, tmp_path / "m.png")
    maps = [a for a in fig.axes if a.get_title()]
    titles = [a.get_title() for a in maps]
    assert titles[0].endswith("(ryugu)") and "0.00075" in titles[1] and "0.00125" in titles[2]
    for ax in maps:
        mesh = ax.collections[0]
        xs = mesh.get_coordinates()[0, :, 0]
        ys = mesh.get_coordinates()[:, 0, 1]
        assert np.all(np.diff(xs) > 0) and np.all(np.diff(ys) > 0)
        lo, hi = ax.get_xlim()
        assert lo < hi


def test_plot_map_with_gravity_across_is_sorted_and_named(unsorted_map):
    ds = load_map(unsorted_map)
    fig = plot_map(ds.isel(force=0), x="gravity", y="torque")
    ax = fig.axes[0]
    xs = ax.collections[0].get_coordinates()[0, :, 0]
    assert np.all(np.diff(xs) > 0)  # one column per gravity, not all cells in one column
    ticks = [t.get_text() for t in ax.get_xticklabels()]
    assert ticks[0].startswith("ryugu") and ticks[1:] == ["0.00075", "0.00125"]


def test_plot_map_unknown_axis_is_refused(unsorted_map):
    with pytest.raises(ConfigError, match="'speed' is not an axis"):
        plot_map(load_map(unsorted_map), x="speed")
