"""Every figure a user gets is laid out (issue 23, item 7): ``bimodal plot run``, ``bimodal
plot map`` (one axis, two, faceted, a map at standstill), the tutorial's map and the plan
figure. No text leaves the canvas, no two labels overlap, no legend covers a curve, no tick
reads a rounding error, and a map's axis of positive values does not run below 0.

The reproduce figures get the same checks in tests/test_reproduce_figures.py."""

import numpy as np
import pytest
import xarray as xr

from bimodal.cli.plot import DEFAULT_VARS
from bimodal.model.params import hopping_preset
from bimodal.simulation import simulate
from bimodal.sweep import sweep
from bimodal.views.plotting_map import plot_map
from bimodal.views.plotting_plan import plot_plan
from layout import layout_problems

ALL_VARS = ["x", "y", "theta", "vx", "vy", "omega", "omega_M", "tip_y", "N", "F_f", "contact",
            "energy", "U"]


@pytest.fixture(scope="module")
def run(vib):
    return simulate(vib.replace(**{"sim.duration": 3.0}))


@pytest.fixture(scope="module")
def tutorial_map():
    # examples/tutorial.ipynb's grid, on a short run
    return sweep(hopping_preset(), {"force": "2:10:4", "torque": "0.0015,0.015"}, "serial",
                 duration=0.5, progress=False)


@pytest.fixture(scope="module")
def faceted_map():
    return sweep(hopping_preset(), {"gravity": "7.5e-4,1.25e-3,ryugu", "torque": [0.015, 0.0],
                                     "force": [10.0, 2.0]}, "serial", duration=0.3,
                 progress=False)


def _assert_laid_out(figs):
    bad = [p for name, fig in figs.items() for p in layout_problems(name, fig)]
    assert not bad, "\n".join(bad)


def test_plot_run_figures(run):
    # the default of 'bimodal plot run', one rod, and many panels of per-rod curves (the
    # rods' legend sat over the tip traces)
    _assert_laid_out({"default": run.plot(DEFAULT_VARS.split(",")),
                      "rod 1": run.plot(["x", "tip_y", "N"], rod=1),
                      "many": run.plot(ALL_VARS),
                      "one": run.plot(["tip_y"], shade_window=False)})


def _standstill(ds):
    # every cell at rest: velocities of rounding errors (the colour bar read -1.71e-14)
    out = ds.copy()
    noise = np.resize([1e-17, -3e-17, 2e-18], ds["velocity"].size).reshape(ds["velocity"].shape)
    out["velocity"] = xr.zeros_like(ds["velocity"]) + noise
    return out


def test_plot_map_figures(tutorial_map, faceted_map):
    _assert_laid_out({
        "tutorial": plot_map(tutorial_map),
        "tip height": plot_map(tutorial_map, var="max_tip_height"),
        "one axis": plot_map(tutorial_map.isel(torque=1)),
        "faceted": plot_map(faceted_map),
        "facets across": plot_map(faceted_map, x="gravity", y="force"),
        "standstill": plot_map(_standstill(tutorial_map)),
    })


def test_a_map_axis_of_positive_values_stays_positive(tutorial_map):
    # the tutorial's T_Md = 1.5, 15 mN m was drawn from -5 mN m
    ax = plot_map(tutorial_map).axes[0]
    assert ax.get_ylim()[0] == 0.0 and ax.get_xlim()[0] == 0.0
    assert ax.get_ylim()[1] > 15.0


def _plan(starts, end, kinds=None):
    from bimodal.planning.executor import PlanResult, SegmentRecord

    t = np.linspace(0.0, end, 2000)
    data = xr.Dataset({"x": ("time", 0.1 + 0.05 * t / end),
                       "theta": ("time", 0.01 * np.sin(t)),
                       "omega_M": ("time", 300 * np.abs(np.sin(t / 7)))}, coords={"time": t})
    result = type("Run", (), {"data": data})()
    segs = []
    for k, t0 in enumerate(starts):
        t1 = starts[k + 1] if k + 1 < len(starts) else end
        kind = kinds[k] if kinds else "crawl"
        segs.append(SegmentRecord(k, kind, (8.0, 0.25, 2.0)[k % 3], (1.5e-3, 3e-3, 2e-2)[k % 3],
                                  1.0, t0, t1 - t0, 0.01, 1e-3, 0.01, 0.0, 0.1))
    return PlanResult("planned", "energy", 0.05, 2e-3, 0.0504, end, 0.03, "reached", segs,
                      result)


def test_plan_figure():
    # an energy-minimal trip of docs/planning.md: long drives, then short pulses close
    # together at the end (their labels piled up)
    starts = [0, 96, 150, 200, 230, 245, 252, 256, 259, 261, 263, 264.5, 265, 265.5]
    kinds = ["crawl", "crawl", "hop"] + ["crawl"] * (len(starts) - 3)
    many = plot_plan(_plan(starts, 266.0, kinds))
    _assert_laid_out({"many segments": many, "one segment": plot_plan(_plan([0.0], 20.0))})
    numbers = [t.get_text() for t in many.axes[0].texts]
    assert numbers[:3] == ["0", "1", "2"] and len(numbers) < len(starts)  # crowded: left out
    # the commands are drawn, held over their segments
    force = many.axes[3].lines[-1]
    assert list(force.get_ydata()[:3]) == [8.0, 0.25, 2.0]


def test_plot_ensemble_figures(vib):
    # EnsembleResult.plot: each metric against the initial phase, laid out like the others
    import bimodal

    ens = bimodal.simulate_ensemble(vib.replace(**{"sim.duration": 3.0}), phases=4)
    hop = bimodal.simulate_ensemble(
        hopping_preset(0.132).replace(**{"sim.duration": 1.0, "sim.stop_after_hop": 0.1}),
        phases=3)
    _assert_laid_out({"default": ens.plot(), "hop": hop.plot("hop.angle_deg,hop.velocity")})


def test_a_string_of_variables_is_one_name_or_a_list(run):
    # run.plot("theta") drew t, h, e, t, a and failed on 't'
    assert len(run.plot("theta").axes) == 1
    assert len(run.plot("x,theta").axes) == 2
