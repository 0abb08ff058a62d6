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
    put("yhuge", "y", 3, 1e300)      # finite, but beyond float32: the viewer overflowed
    put("thetahuge", "theta", 2, -1e12)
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
    "yhuge.nc": "y = 1e+300 at t", "thetahuge.nc": "theta = -1e+12 at t",
    "cut.csv": "truncated", "cut_nl.csv": "truncated", "cut_field.csv": "truncated",
    "short_row.csv": "data row",
}


# every file through the viewer; a few through the plot and the animation (one loader)
FEW = ["zero.nc", "one.nc", "tinf.nc", "reversed.nc", "xnan.nc", "cut.csv", "yhuge.nc"]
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


# --- every reader of a user's file: no FIFO, no device, a bounded size (rel4) ---------------
READERS = {
    "terrain.file": ["simulate", "--duration", "0.02", "--set", "terrain.kind=profile",
                     "--set", "terrain.file={f}"],
    "--config": ["simulate", "--duration", "0.02", "--config", "{f}"],
    "plot run": ["plot", "run", "{f}", "--out", "{d}/p.png"],
    "plot map": ["plot", "map", "{f}", "--out", "{d}/p.png"],
    "view": ["view", "{f}", "--out", "{d}/v.html"],
    "animate": ["animate", "{f}", "--out", "{d}/a.gif"],
    "compare": ["compare", "{f}", "--duration", "0.1"],
    "identify restitution": ["identify", "restitution", "{f}"],
    "identify friction": ["identify", "friction", "--onset", "{f}"],
    "track": ["track", "{f}", "--roi", "1,1,2,2", "--out", "{d}/t.csv"],
    "plan --terrain": ["plan", "--distance", "0.01", "--terrain", "{f}"],
    "design --design": ["design", "--body", "ryugu", "--design", "{f}", "--out", "{d}/des"],
}
SUFFIX = {"terrain.file": ".csv", "--config": ".toml", "plot run": ".nc", "plot map": ".nc",
          "view": ".nc", "animate": ".nc", "compare": ".csv", "identify restitution": ".csv",
          "identify friction": ".csv", "track": ".mp4", "plan --terrain": ".toml",
          "design --design": ".toml"}


@pytest.mark.parametrize("kind", ["fifo", "/dev/zero"])
@pytest.mark.parametrize("reader", sorted(READERS))
def test_no_reader_blocks_on_a_fifo_or_reads_a_device_forever(tmp_path, reader, kind):
    import os
    import signal

    if kind == "fifo":
        f = tmp_path / f"in{SUFFIX[reader]}"
        os.mkfifo(f)
    else:
        f = tmp_path / f"zero{SUFFIX[reader]}"
        os.symlink("/dev/zero", f)          # a device behind a name with the right suffix
    out = tmp_path / "out"
    out.mkdir()
    args = [a.replace("{f}", str(f)).replace("{d}", str(out)) for a in READERS[reader]]

    def hang(signum, frame):
        raise TimeoutError(f"{reader} blocked on a {kind}")

    old = signal.signal(signal.SIGALRM, hang)
    signal.alarm(60)                       # generous: a loaded machine; a block is forever
    try:
        res = runner.invoke(app, args)
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    assert res.exit_code == 2, res.output
    err = [line for line in res.output.splitlines() if line.startswith("error:")]
    assert len(err) == 1 and "internal error" not in err[0], res.output
    assert "not a regular file" in err[0] or "does not exist" not in err[0], err[0]
    assert list(out.iterdir()) == []


@pytest.mark.parametrize("reader, size", [("terrain.file", 64 * 2**20 + 1),
                                          ("plan --terrain", 2**20 + 1),
                                          ("design --design", 2**20 + 1)])
def test_a_file_beyond_its_readers_size_cap_is_refused_unread(tmp_path, reader, size):
    f = tmp_path / f"big{SUFFIX[reader]}"
    with open(f, "wb") as fh:
        fh.truncate(size)                  # sparse: no disk used
    out = tmp_path / "out"
    out.mkdir()
    args = [a.replace("{f}", str(f)).replace("{d}", str(out)) for a in READERS[reader]]
    res = runner.invoke(app, args)
    assert res.exit_code == 2, res.output
    assert f"is {size} bytes: at most" in res.output, res.output


def test_deeply_nested_json_is_one_line(tmp_path):
    # plan --map-grid with 50 000 brackets was an internal RecursionError (rel4); a
    # checkpoint line nested as deeply is a damaged checkpoint, not an internal error
    deep = "[" * 50_000 + "]" * 50_000
    res = runner.invoke(app, ["plan", "--distance", "0.01", "--map-grid", deep])
    assert res.exit_code == 2 and "nests too deeply" in res.output, res.output
    ok = runner.invoke(app, ["sweep", "--grid", "force=2,3", "--cap", "0.2", "--executor",
                             "serial", "--no-progress", "--out", str(tmp_path / "m.nc"),
                             "--keep-checkpoint"])
    assert ok.exit_code == 0, ok.output
    ck = tmp_path / "m.nc.checkpoint.jsonl"
    ck.write_text(ck.read_text().splitlines()[0] + "\n" + deep + "\n")
    (tmp_path / "m.nc").unlink()
    res = runner.invoke(app, ["sweep", "--grid", "force=2,3", "--cap", "0.2", "--executor",
                              "serial", "--no-progress", "--out", str(tmp_path / "m.nc"),
                              "--resume"])
    assert res.exit_code == 2 and "line 2 is corrupt" in res.output, res.output


@pytest.mark.parametrize("reader", sorted(READERS))
def test_an_input_name_too_long_is_one_line(tmp_path, reader):
    # animate with a 300-byte RUN name was an internal OSError (ENAMETOOLONG from exists()),
    # found by the option fuzz (rel4)
    f = tmp_path / ("x" * 300 + SUFFIX[reader])
    out = tmp_path / "out"
    out.mkdir()
    args = [a.replace("{f}", str(f)).replace("{d}", str(out)) for a in READERS[reader]]
    res = runner.invoke(app, args)
    assert res.exit_code == 2, res.output
    err = [line for line in res.output.splitlines() if line.startswith("error:")]
    assert len(err) == 1 and "File name too long" in err[0], res.output


def test_plot_dpi_below_what_fonts_need_is_refused():
    # --dpi 1 to 5 gave an internal FreeType error (invalid ppem), found by the option fuzz
    for cmd in (["plot", "run"], ["plot", "map"]):
        res = runner.invoke(app, [*cmd, "x.nc", "--out", "p.png", "--dpi", "5"])
        assert res.exit_code == 2 and "--dpi = 5 is out of range: must be between 20" in \
            res.output, res.output
