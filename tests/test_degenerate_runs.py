"""Issue 22, class 9: degenerate runs and files give one line and exit 2 in every view.

0 and 1 samples, a time that is NaN, infinite or goes backwards, NaN or infinite
positions, a CSV truncated mid-row; and a TOML nested too deeply for the parser.
"""

import numpy as np
import pytest
from typer.testing import CliRunner

from bimodal.cli.app import app
from bimodal.model.params import hopping_preset
from bimodal.simulation import simulate
from bimodal.simulation.result import SimulationResult, load_result

runner = CliRunner()


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    d = tmp_path_factory.mktemp("degenerate")
    r = simulate(hopping_preset().replace(**{"sim.duration": 0.02}))
    ds = r.data
    r.save(d / "base.csv")

    def mk(name, data):
        SimulationResult(r.config, data).save(d / f"{name}.nc")

    def put(name, var, k, value):
        v = ds[var].values.copy()
        v[k] = value
        mk(name, ds.assign({var: (ds[var].dims, v)}))

    mk("zero", ds.isel(time=slice(0, 0)))
    mk("one", ds.isel(time=slice(0, 1)))
    for name, k, value in (("tnan", 5, np.nan), ("tinf", -1, np.inf), ("tneg", 0, -np.inf),
                           ("tsame", 3, ds.time.values[2])):
        t = ds.time.values.copy()
        t[k] = value
        mk(name, ds.assign_coords(time=t))
    mk("reversed", ds.assign_coords(time=ds.time.values[::-1].copy()))
    put("xnan", "x", slice(3, None), np.nan)
    put("yinf", "y", 3, np.inf)
    put("thetanan", "theta", 7, np.nan)
    put("tipnan", "tip_y", (3, 0), np.nan)
    put("rootinf", "root_x", (4, 1), -np.inf)
    text = (d / "base.csv").read_text()
    lines = text.splitlines(keepends=True)
    (d / "cut.csv").write_text(text[:-200])  # mid-row, no line end
    (d / "cut_nl.csv").write_text("".join(lines[:-1]) + lines[-1][:25] + "\n")
    (d / "cut_field.csv").write_text(text[:-3])  # inside the last field
    (d / "short_row.csv").write_text("".join(lines[:-3]) + lines[-3][:40] + "\n"
                                     + "".join(lines[-2:]))
    return d


BAD = {
    "zero.nc": "has 0 time samples", "one.nc": "has 1 time sample",
    "tnan.nc": "time nan at sample 5", "tinf.nc": "time inf", "tneg.nc": "time -inf",
    "tsame.nc": "time does not increase at sample 3", "reversed.nc": "does not increase",
    "xnan.nc": "x = nan", "yinf.nc": "y = inf", "thetanan.nc": "theta = nan",
    "tipnan.nc": "tip_y = nan", "rootinf.nc": "root_x = -inf",
    "cut.csv": "truncated", "cut_nl.csv": "truncated", "cut_field.csv": "truncated",
    "short_row.csv": "data row",
}


# every file through the viewer; a few through the plot and the animation (one loader)
FEW = ["zero.nc", "one.nc", "tinf.nc", "reversed.nc", "xnan.nc", "cut.csv"]
CASES = ([("view", n) for n in BAD] + [("plot", n) for n in FEW]
         + [("animate", n) for n in FEW])


@pytest.mark.parametrize(("command", "name"), CASES)
def test_a_degenerate_run_is_one_line_and_exit_2(runs, tmp_path, name, command):
    f = str(runs / name)
    args = {"plot": ["plot", "run", f, "--out", str(tmp_path / "p.png")],
            "view": ["view", f, "--out", str(tmp_path / "v.html")],
            "animate": ["animate", f, "--out", str(tmp_path / "a.gif")]}[command]
    res = runner.invoke(app, args)
    assert res.exit_code == 2, res.output
    err = [line for line in res.output.splitlines() if line.startswith("error:")]
    assert len(err) == 1 and BAD[name] in err[0], res.output
    assert "internal error" not in res.output and "Traceback" not in res.output
    assert not any(tmp_path.iterdir())  # nothing written


def test_the_api_refuses_them_too(runs):
    from bimodal.errors import InputFileError

    with pytest.raises(InputFileError, match="has 1 time sample"):
        load_result(runs / "one.nc")
    assert len(load_result(runs / "base.csv").time) > 2  # a whole file still loads


def test_a_measurement_may_leave_nan_but_is_not_animated(runs, tmp_path):
    from bimodal.errors import InputFileError

    r = load_result(runs / "base.csv")
    ds = r.data.copy()
    ds.attrs["source"] = "measurement"
    x = ds.x.values.copy()
    x[4] = np.nan
    ds["x"] = ("time", x, ds.x.attrs)
    SimulationResult(r.config, ds).save(tmp_path / "m.nc")
    assert np.isnan(load_result(tmp_path / "m.nc").data.x.values[4])  # loads: not seen
    res = runner.invoke(app, ["animate", str(tmp_path / "m.nc"), "--out", str(tmp_path / "a.gif")])
    assert res.exit_code == 2 and "cannot animate" in res.output and "x is not known" in res.output
    with pytest.raises(InputFileError, match="cannot animate"):
        SimulationResult(r.config, ds).animate(tmp_path / "b.gif")


@pytest.mark.parametrize("text", ["a = " + "[" * 100_000 + "]" * 100_000,
                                  "a = " + "{b=" * 3000 + "1" + "}" * 3000,
                                  "[body]\nM = " + "[" * 40 + "]" * 40])
def test_deeply_nested_toml_is_one_line(tmp_path, text):
    p = tmp_path / "deep.toml"
    p.write_text(text + "\n")
    res = runner.invoke(app, ["simulate", "--config", str(p), "--duration", "0.01"])
    assert res.exit_code == 2, res.output
    assert "nests arrays or tables" in res.output and "Recursion" not in res.output


def test_deeply_nested_set_value_is_one_line():
    res = runner.invoke(app, ["simulate", "--set", "body.M=" + "[" * 5000 + "]" * 5000,
                              "--duration", "0.01"])
    assert res.exit_code == 2 and "nests arrays or tables" in res.output, res.output
