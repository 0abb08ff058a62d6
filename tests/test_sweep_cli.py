"""``bimodal sweep`` and ``bimodal plot map``: end to end, crash and Ctrl-C, and the plots."""

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from typer.testing import CliRunner

from bimodal.cli.app import app
from bimodal.model.params import hopping_preset
from bimodal.sweep import (
    DurationPolicy,
    Grid,
    build_dataset,
    checkpoint_path,
    load_map,
    read_checkpoint,
    sweep,
)
from bimodal.views.plotting_map import plot_map

runner = CliRunner()
CLI = [sys.executable, "-c", "from bimodal.cli.app import main; main()"]

# 16 cells of about 0.15 s each: long enough to be caught mid-sweep
KILL_GRID = ["--grid", "force=1:8:1", "--grid", "torque=0,0.03"]
# one worker: a sweep hands a worker a whole force column (its cells share the motor ramp),
# so two workers would finish both columns at once, leaving no moment to interrupt in between
KILL_OPTS = ["--preset", "hopping", "--gravity", "1.25e-3", "--dt", "1e-4", "--duration", "12",
             "--workers", "1", "--no-progress"]


def kill_reference():
    base = hopping_preset().replace(**{"environment.gravity": 1.25e-3, "sim.dt": 1e-4})
    return sweep(base, {"force": "1:8:1", "torque": "0,0.03"}, "process", max_workers=2,
                 duration=12.0)


def assert_same_map(a, b):
    for name in a.data_vars:
        if name != "wall_time":
            np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)


def start_cli(args, tmp_path):
    err = open(tmp_path / "stderr.txt", "wb")  # noqa: SIM115 - closed by the caller's wait
    # Ctrl-C as in a terminal, even if this test run inherited an ignored SIGINT
    return subprocess.Popen(CLI + args, stdout=subprocess.DEVNULL, stderr=err,
                            start_new_session=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL)), err


def wait_for_records(ck, n, proc, timeout=90.0):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if ck.exists() and ck.read_bytes().count(b"\n") - 1 >= n:
            return
        assert proc.poll() is None, "the sweep ended before it could be interrupted"
        time.sleep(0.01)
    raise AssertionError("the sweep wrote no records in time")


def group_gone(pgid, timeout=10.0):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        try:
            os.killpg(pgid, 0)
        except ProcessLookupError:
            return True
        time.sleep(0.05)
    return False


def test_sigkill_then_resume_equals_an_uninterrupted_run(tmp_path):
    out = tmp_path / "map.nc"
    ck = checkpoint_path(out)
    args = ["sweep", *KILL_OPTS, *KILL_GRID, "--out", str(out)]
    proc, err = start_cli(args, tmp_path)
    try:
        wait_for_records(ck, 4, proc)
        os.killpg(proc.pid, signal.SIGKILL)  # the sweep and its workers, no clean-up
        proc.wait(timeout=10)
    finally:
        err.close()
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    _, before = read_checkpoint(ck)
    assert 4 <= len(before) < 16 and not out.exists()
    res = runner.invoke(app, [*args, "--resume", "--keep-checkpoint"])
    assert res.exit_code == 0, res.output
    _, recs = read_checkpoint(ck)
    flats = [r["flat"] for r in recs]
    assert sorted(flats) == list(range(16))  # no cell lost, none recorded twice
    assert flats[:len(before)] == [r["flat"] for r in before]  # old records kept as they were
    assert_same_map(load_map(out), kill_reference())


def test_ctrl_c_stops_cleanly_and_says_how_to_resume(tmp_path):
    out = tmp_path / "map.nc"
    ck = checkpoint_path(out)
    proc, err = start_cli(["sweep", *KILL_OPTS, *KILL_GRID, "--out", str(out)], tmp_path)
    try:
        wait_for_records(ck, 2, proc)
        os.kill(proc.pid, signal.SIGINT)
        code = proc.wait(timeout=30)
    finally:
        err.close()
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    text = (tmp_path / "stderr.txt").read_text()
    assert code == 130, text
    assert "sweep interrupted" in text and "--resume" in text and str(ck) in text
    assert "Traceback" not in text
    assert group_gone(proc.pid), "worker processes were left running"
    _, recs = read_checkpoint(ck)
    assert len(recs) >= 2 and not out.exists()


def test_cli_sweep_then_plot(tmp_path):
    out = tmp_path / "m.nc"
    args = ["sweep", "--grid", "force=2,10", "--grid", "torque=0:0.015:0.015", "--set",
            "sim.dt=2e-4", "--cap", "4", "--executor", "serial", "--no-progress", "--out",
            str(out)]
    res = runner.invoke(app, args)
    assert res.exit_code == 0, res.output
    assert "4 ok" in res.output and out.exists() and not checkpoint_path(out).exists()
    res = runner.invoke(app, [*args, "--resume"])
    assert res.exit_code == 0 and "already complete" in res.output
    ds = load_map(out)
    assert ds["velocity"].shape == (2, 2) and ds.attrs["dt"] == 2e-4
    png = tmp_path / "fig17.png"
    res = runner.invoke(app, ["plot", "map", str(out), "--out", str(png)])
    assert res.exit_code == 0, res.output
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("args, words", [
    (["--grid", "force=0:10"], "start:stop:step"),
    (["--grid", "speed=1"], "not known"),
    (["--grid", "force=1", "--out", "x.csv"], "suffix"),
    (["--grid", "force=1", "--resume", "--overwrite"], "exclude"),
])
def test_cli_input_errors_exit_2(tmp_path, args, words):
    if "--out" not in args:
        args = [*args, "--out", str(tmp_path / "m.nc")]
    res = runner.invoke(app, ["sweep", *args])
    assert res.exit_code == 2 and words in res.output


def test_cli_refuses_a_checkpoint_of_another_grid(tmp_path):
    out = tmp_path / "m.nc"
    common = ["--set", "sim.dt=2e-4", "--cap", "0.2", "--executor", "serial", "--no-progress",
              "--out", str(out), "--keep-checkpoint"]
    assert runner.invoke(app, ["sweep", "--grid", "force=2", *common]).exit_code == 0
    res = runner.invoke(app, ["sweep", "--grid", "force=3", *common, "--resume"])
    assert res.exit_code == 2 and "different sweep" in res.output


def fake_map(grid):
    """A map built from made-up records (no simulation): modes by F_Md and T_Md."""
    g = Grid.from_mapping(grid)
    recs = {}
    for idx in g.indices():
        v = dict(g.assignments(idx))
        f, t = v.get("command.F_Md", 1.0), v.get("command.T_Md", 0.0)
        mode = "rotational-hopping" if t > 0.005 else "micro-hopping" if f > 5 else "crawling"
        flat = g.flat(idx)
        recs[flat] = {"flat": flat, "status": "ok" if flat != 1 else "diverged",
                      "message": "" if flat != 1 else "simulation diverged at t = 1 s",
                      "mode": mode if flat != 1 else None,
                      "velocity": 1e-3 * f + t if flat != 1 else float("nan"),
                      "contact_fraction": [1.0, 0.5]}
    return build_dataset(g, recs, hopping_preset(), DurationPolicy())


@pytest.mark.parametrize("grid, n_maps", [
    ({"force": "0:10:2.5", "torque": "0:0.03:0.0075"}, 1),
    ({"torque": "0:0.03:0.0075", "force": "0:10:2.5", "gravity": "1e-3,1.25e-3,1.5e-3"}, 3),
    ({"force": "0:10:1"}, 0),
])
def test_plot_map_draws_maps_facets_and_lines(tmp_path, grid, n_maps):
    ds = fake_map(grid)
    fig = plot_map(ds, tmp_path / "m.png")
    assert (tmp_path / "m.png").stat().st_size > 1000
    meshes = [a for a in fig.axes if a.collections and a.get_xlabel() == "F_Md (N)"]
    if n_maps:
        assert len(meshes) == n_maps
        ax = meshes[0]
        assert ax.get_ylabel() == "T_Md (mN m)"
        assert ax.get_ylim()[1] == pytest.approx(33.75)  # 30 mN m plus half a cell
        cbar = [a for a in fig.axes if a.get_ylabel() == "velocity along X (mm/s)"]
        assert len(cbar) == 1
        from matplotlib.contour import ContourSet

        assert any(isinstance(c, ContourSet) for c in ax.collections)  # the heavy outline
    else:
        assert fig.axes[0].get_xlabel() == "F_Md (N)"
        assert fig.axes[0].get_ylabel() == "velocity along X (mm/s)"


def test_plot_axes_can_be_chosen_and_bad_choices_are_refused(tmp_path):
    ds = fake_map({"force": "0:10:5", "torque": "0:0.03:0.015", "gravity": "1e-3,1.25e-3"})
    fig = plot_map(ds, None, x="gravity", y="command.F_Md")
    assert len([a for a in fig.axes if a.get_xlabel() == "g (G)"]) == 3  # torque facets
    from bimodal.model.params import ConfigError

    with pytest.raises(ConfigError, match="not an axis"):
        plot_map(ds, None, x="speed")
    with pytest.raises(ConfigError, match="one value per rod"):
        plot_map(ds, None, var="contact_fraction")


def test_importing_the_cli_and_plotting_loads_no_matplotlib_or_xarray():
    code = ("import sys, bimodal.cli.app, bimodal.views.plotting_map; "
            "print(sorted(m for m in ('matplotlib', 'xarray', 'distributed') "
            "if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "[]"
