"""Every command, fed bad input: exit status 2, one line naming the culprit, no traceback.

The table runs in-process (typer's CliRunner: fast); a few rows run again as a real
subprocess through the console entry point, where a traceback would be printed.
"""

import json
import os
import subprocess
import sys

import pytest
from typer.testing import CliRunner

from bimodal.cli.app import app
from bimodal.model.params import hopping_preset
from bimodal.sweep import DurationPolicy, Grid, build_dataset, save_map
from bimodal.sweep.checkpoint import make_header

runner = CliRunner()
BIG = str(10**400)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("bad")
    from bimodal.simulation import simulate

    run = d / "run.nc"
    simulate(hopping_preset().replace(**{"sim.duration": 0.05})).save(run)
    g = Grid.from_mapping({"force": "1,2"})
    save_map(build_dataset(g, {}, hopping_preset(), DurationPolicy()), d / "map.nc")
    (d / "notnc.nc").write_text("this is not netCDF\n")
    (d / "latin1.toml").write_bytes(b"[body]\nM = 4.0 # \xe9t\xe9\n")
    (d / "bigint.toml").write_text(f"[body]\nM = {BIG}\n")
    (d / "folder.nc").mkdir()
    (d / "afile").write_text("x")
    head = "time,x,y,theta"
    rows = "\n".join(f"{t / 10},0,0.1,0,0,0" for t in range(5))
    (d / "sup.csv").write_text(f"{head},tip_x_\u00b2,tip_y_\u00b2\n{rows}\n", encoding="utf-8")
    (d / "huge.csv").write_text(f"{head},tip_x_10000000,tip_y_10000000\n{rows}\n")
    (d / "good.csv").write_text(f"{head},tip_x_0,tip_y_0\n{rows}\n")
    return d


def fill(args, d):
    return [a.replace("{d}", str(d)) for a in args]


HAS_ZARR = True
try:
    import zarr  # noqa: F401
except ImportError:
    HAS_ZARR = False

TABLE = [
    # simulate: output paths, config values and files, memory
    (["simulate", "--out", "/nonexistent/x.nc"], ["--out", "/nonexistent", "does not exist"]),
    (["simulate", "--out", "{d}/folder.nc"], ["--out", "folder.nc", "is a folder"]),
    (["simulate", "--out", "{d}/x.txt"], ["--out", ".nc or .csv"]),
    (["simulate", "--animate", "/nonexistent/a.gif"], ["--animate", "does not exist"]),
    (["simulate", "--animate", "{d}/a.avi"], ["--animate", ".mp4 or .gif"]),
    (["simulate", "--set", f"body.M={BIG}"], ["body.M", "out of range", "401 characters"]),
    (["simulate", "--set", f"command.T_Md={BIG}"], ["command.T_Md", "out of range"]),
    (["simulate", "--force", "1e309"], ["command.F_Md"]),
    (["simulate", "--config", "{d}/bigint.toml"], ["body.M", "out of range"]),
    (["simulate", "--config", "{d}/latin1.toml"], ["latin1.toml", "UTF-8"]),
    (["simulate", "--config", "{d}"], ["config file", "is a folder"]),
    (["simulate", "--set", 'elastic.roots=["01"]'], ["elastic.roots", "[x, y] pairs"]),
    (["simulate", "--set", "elastic.roots=[[0.05, -0.07, 1]]"], ["elastic.roots"]),
    (["simulate", "--set", "sim.duration=1e5"], ["memory", "sim.output_dt", "sim.duration"]),
    (["simulate", "--preset", "hopping", "--duration", "90000", "--set", "sim.output_dt=0.5",
      "--animate", "{d}/a.gif"], ["--animate", "frames"]),
    # animate
    (["animate", "{d}/map.nc", "--out", "{d}/a.gif"], ["map.nc", "sweep map", "plot map"]),
    (["animate", "{d}/notnc.nc", "--out", "{d}/a.gif"], ["notnc.nc", "not a netCDF"]),
    (["animate", "{d}/missing.nc", "--out", "{d}/a.gif"], ["missing.nc", "does not exist"]),
    (["animate", "{d}/run.nc", "--out", "/nonexistent/a.gif"], ["--out", "does not exist"]),
    (["animate", "{d}/run.nc", "--out", "{d}/a.avi"], ["--out", ".mp4 or .gif"]),
    (["animate", "{d}/run.nc", "--out", "{d}/a.gif", "--speed", "1e-6"],
     ["--speed", "frames", "or more"]),
    (["animate", "{d}/run.nc", "--out", "{d}/a.gif", "--speed", "0"], ["--speed", "> 0"]),
    (["animate", "{d}/good.csv", "--out", "{d}/a.gif"], ["good.csv", "not a run"]),
    # plot map
    (["plot", "map", "{d}/run.nc", "--out", "{d}/p.png"], ["run.nc", "single run, not a map"]),
    (["plot", "map", "{d}/notnc.nc", "--out", "{d}/p.png"], ["notnc.nc", "not a netCDF"]),
    (["plot", "map", "{d}/missing.nc", "--out", "{d}/p.png"], ["missing.nc", "does not exist"]),
    (["plot", "map", "{d}/map.nc", "--out", "/nonexistent/p.png"], ["--out", "does not exist"]),
    (["plot", "map", "{d}/map.nc", "--out", "{d}/p.xyz"], ["--out", ".png"]),
    (["plot", "map", "{d}/map.nc", "--out", "{d}/folder.nc"], ["--out", "suffix"]),
    (["plot", "map", "{d}/map.nc", "--out", "{d}/p.png", "--var", "nope"], ["nope"]),
    # sweep
    (["sweep", "--grid", "torque=0:1e300:1e-300", "--out", "{d}/m.nc"],
     ["0:1e300:1e-300", "too many"]),
    (["sweep", "--grid", f"torque={BIG}", "--out", "{d}/m.nc"], ["command.T_Md"]),
    (["sweep", "--grid", "force=1", "--duration", "1e9", "--out", "{d}/m.nc"],
     ["--duration", "1e+09", "100000"]),
    (["sweep", "--grid", "force=1", "--cap", "1e7", "--out", "{d}/m.nc"], ["--cap"]),
    (["sweep", "--grid", "force=0.001:1000:0.001", "--grid", "torque=0:0.009:0.001", "--out",
      "{d}/m.nc"], ["10000000 cells", "memory"]),
    (["sweep", "--grid", "force=1", "--duration", "90000", "--out", "{d}/m.nc"],
     ["memory", "sim.output_dt"]),
    (["sweep", "--grid", "force=1", "--out", "{d}/folder.nc"], ["--out", "is a folder"]),
    (["sweep", "--grid", "force=1", "--out", "/nonexistent/m.nc"], ["--out", "does not exist"]),
    (["sweep", "--grid", "force=1", "--scheduler", "nonsense", "--out", "{d}/m.nc"],
     ["--scheduler", "tcp://HOST:PORT"]),
    (["sweep", "--grid", "force=1", "--workers", "0", "--out", "{d}/m.nc"], ["--workers"]),
    (["sweep", "--grid", "force=1", "--out", "{d}/map.nc"],
     ["map.nc", "different sweep", "--overwrite"]),
    (["sweep", "--grid", "force=1", "--out", "{d}/notnc.nc"],
     ["notnc.nc", "not a bimodal map", "--overwrite"]),
    *([] if HAS_ZARR else [(["sweep", "--grid", "force=1", "--out", "{d}/m.zarr"],
                            ["zarr", ".nc"])]),
    # compare, track
    (["compare", "{d}/sup.csv"], ["tip_x_\u00b2", "0-9"]),
    (["compare", "{d}/huge.csv"], ["tip_x_10000000", "between 0 and 15"]),
    (["compare", "{d}/good.csv", "--out", "/nonexistent/c.png"], ["--out", "does not exist"]),
    (["compare", "{d}/good.csv", "--out", "{d}/c.txt"], ["--out", ".png"]),
    (["track", "{d}/v.mp4", "--roi", "1,1,2,2", "--out", "{d}/o.csv", "--rod", "-1"],
     ["--rod", "-1", "between 0 and 15"]),
    (["track", "{d}/v.mp4", "--roi", "1,1,2,2", "--out", "/nonexistent/o.csv"],
     ["--out", "does not exist"]),
    (["track", "{d}/v.mp4", "--roi", "1,1,2,2", "--out", "{d}/o.txt"], ["--out", ".csv"]),
    # reproduce, testbed, identify
    (["reproduce", "--out", "{d}/afile"], ["--out", "afile", "not a folder"]),
    (["reproduce", "--out", "/nonexistent/sub"], ["--out", "does not exist"]),
    (["testbed", "--gravity", "moon-ish"], ["gravity", "moon-ish"]),
    (["testbed", "--angle", "1e400"], ["angle"]),
    (["testbed", "--angle", "100"], ["--angle = 100 deg", "0 and 90 deg"]),   # not in rad
    (["testbed", "--gravity", "0.01", "--plate", "inf"], ["plate_length = inf", "<= 100"]),
    (["identify", "damping", "--restitution", "2"], ["restitution", "2"]),
    (["identify", "friction", "--slide", "{d}"], ["is a folder"]),
    (["identify", "restitution", "{d}/missing.csv"], ["missing.csv", "does not exist"]),
    (["identify", "restitution", "{d}/good.csv", "--contact-height", "nan"],
     ["contact_height = nan", "finite"]),
    (["identify", "restitution", "{d}/good.csv", "--fit-above", "-1"], ["fit_above = -1.0"]),
    (["identify", "fit", "--key", "ground.zz", "--lo", "0", "--hi", "1", "--target", "1"],
     ["ground.zz"]),
    # a short option and a --set of its field: the option won silently
    (["simulate", "--gravity", "1e-3", "--set", "environment.gravity=2e-3"],
     ["--gravity 1e-3", "environment.gravity=2e-3", "give one"]),
    (["simulate", "--preset", "vibration", "--force", "0.2", "--set", "command.F_Md=0.5"],
     ["--force 0.2", "command.F_Md"]),
    (["simulate", "--preset", "vibration", "--force", "0.2", "--set", "motor.m_e=0.5"],
     ["--force 0.2", "motor.m_e"]),
    (["simulate", "--preset", "hopping", "--force", "2", "--set", "command.omega_Md=100"],
     ["--force 2", "command.omega_Md"]),
    (["simulate", "--torque", "0.01", "--set", "command.T_Md=0.02"], ["command.T_Md"]),
    (["sweep", "--duration", "1", "--set", "sim.duration=2", "--grid", "force=1",
      "--out", "{d}/m.nc"], ["sim.duration"]),
    (["plan", "--distance", "0.1", "--gravity", "ryugu", "--set", "environment.gravity=1e-3"],
     ["environment.gravity"]),
    # a --set of a key the command sets itself: it was silently overwritten
    (["sweep", "--grid", "force=1,2", "--set", "command.F_Md=5", "--out", "{d}/m.nc"],
     ["--set command.F_Md=5", "--grid"]),
    (["sweep", "--grid", "torque=0.01,0.02", "--torque", "0.01", "--out", "{d}/m.nc"],
     ["--torque 0.01", "command.T_Md"]),
    (["plan", "--distance", "0.1", "--set", "command.T_Md=0.01"], ["command.T_Md", "segment"]),
    (["plan", "--distance", "0.1", "--set", "sim.duration=3"], ["sim.duration"]),
    (["plan", "--distance", "0.1", "--hop-choice", "band", "--no-stall-hops"],
     ["--hop-choice band", "--no-stall-hops"]),
    (["sweep", "--grid", "force=1", "--phases", "4", "--set", "motor.theta_M0=1",
      "--out", "{d}/m.nc"], ["--phases 4", "motor.theta_M0"]),
    (["simulate", "--phases", "4", "--set", "motor.theta_M0=1"], ["--phases 4", "theta_M0"]),
]


@pytest.mark.parametrize("args, words", TABLE, ids=[" ".join(a[:4]) for a, _ in TABLE])
def test_bad_input_exits_2_with_one_line_naming_the_culprit(files, args, words):
    # a fixed memory budget, so the memory refusals do not depend on this machine
    res = runner.invoke(app, fill(args, files), env={"BIMODAL_MEMORY_LIMIT": "16G"})
    assert res.exception is None or isinstance(res.exception, SystemExit), repr(res.exception)
    assert res.exit_code == 2, res.output
    assert "Traceback" not in res.output
    errors = [line for line in res.output.splitlines() if line.startswith("error:")]
    assert len(errors) == 1, res.output
    for w in fill(words, files):
        assert w in errors[0], (w, errors[0])


CHILD = [sys.executable, "-m", "bimodal"]


@pytest.mark.parametrize("args, words", [
    (["simulate", "--set", f"body.M={BIG}"], ["body.M"]),
    (["plot", "map", "{d}/run.nc", "--out", "{d}/p.png"], ["single run"]),
    (["compare", "{d}/sup.csv"], ["tip_x_\u00b2"]),
    (["sweep", "--grid", "torque=0:1e300:1e-300", "--out", "{d}/m.nc"], ["too many"]),
])
def test_real_process_prints_one_line_and_no_traceback(files, args, words):
    p = subprocess.run(CHILD + fill(args, files), capture_output=True, text=True, timeout=120,
                       env={**os.environ, "PYTHONIOENCODING": "utf-8"})
    assert p.returncode == 2
    assert "Traceback" not in p.stderr + p.stdout
    assert len(p.stderr.strip().splitlines()) == 1, p.stderr
    for w in words:
        assert w in p.stderr


def test_a_bad_output_path_is_refused_before_the_run(tmp_path):
    # the run would take minutes: the refusal must come first
    p = subprocess.run([*CHILD, "simulate", "--duration", "2000", "--out",
                                str(tmp_path / "no" / "x.nc")],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and "does not exist" in p.stderr


# --- checkpoints: say what is wrong, suggest --resume only when it can work ------------

SWEEP = ["sweep", "--grid", "force=2,3", "--set", "sim.dt=2e-4", "--cap", "0.2", "--executor",
         "serial", "--no-progress"]


def test_binary_checkpoint_is_refused_before_any_cell_without_suggesting_resume(tmp_path):
    out = tmp_path / "m.nc"
    ck = tmp_path / "m.nc.checkpoint.jsonl"
    ck.write_bytes(bytes(range(256)) * 4)
    for extra in ([], ["--resume"]):
        res = runner.invoke(app, [*SWEEP, "--out", str(out), *extra])
        assert res.exit_code == 2, res.output
        assert "checkpoint" in res.output and "--overwrite" in res.output
        assert "--resume" not in res.output
    assert ck.read_bytes() == bytes(range(256)) * 4  # untouched
    res = runner.invoke(app, [*SWEEP, "--out", str(out), "--overwrite"])
    assert res.exit_code == 0, res.output


def test_out_of_range_cell_in_checkpoint_is_refused_before_any_cell(tmp_path):
    out = tmp_path / "m.nc"
    res = runner.invoke(app, [*SWEEP, "--out", str(out), "--keep-checkpoint"])
    assert res.exit_code == 0, res.output
    ck = tmp_path / "m.nc.checkpoint.jsonl"
    lines = ck.read_text().splitlines()
    rec = json.loads(lines[1])
    rec["flat"] = 99
    ck.write_text("\n".join([lines[0], json.dumps(rec)]) + "\n")
    out.unlink()
    res = runner.invoke(app, [*SWEEP, "--out", str(out), "--resume"])
    assert res.exit_code == 2, res.output
    assert "cell 99 is out of range" in res.output and "2 cells" in res.output
    assert "--resume" not in res.output and not out.exists()


def test_a_header_only_checkpoint_does_not_block_a_plain_rerun(tmp_path):
    out = tmp_path / "m.nc"
    ck = tmp_path / "m.nc.checkpoint.jsonl"
    from bimodal.sweep import sweep_fingerprint  # noqa: F401 - the header of this very sweep

    g = Grid.from_options(["force=2,3"])
    cfg = hopping_preset().replace(**{"sim.dt": 2e-4})
    from bimodal import __version__
    from bimodal.model.config_io import to_toml

    header = make_header(g.to_json(), to_toml(cfg), DurationPolicy(cap=0.2).to_json(),
                         __version__, g.shape)
    ck.write_text(json.dumps(header) + "\n")
    res = runner.invoke(app, [*SWEEP, "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert "2 ok" in res.output


def test_a_checkpoint_of_this_sweep_suggests_resume(tmp_path):
    out = tmp_path / "m.nc"
    assert runner.invoke(app, [*SWEEP, "--out", str(out), "--keep-checkpoint"]).exit_code == 0
    out.unlink()
    res = runner.invoke(app, [*SWEEP, "--out", str(out)])
    assert res.exit_code == 2
    assert "2 of 2 cells" in res.output and "--resume" in res.output


def test_a_grid_every_cell_of_which_the_schema_refuses_exits_2_before_work(tmp_path):
    out = tmp_path / "m.nc"
    # mu_d above mu_s is refused by every cell's config: said before any cell runs
    res = runner.invoke(app, ["sweep", "--grid", "elastic.mu_d=0.8,0.9", "--executor", "serial",
                              "--no-progress", "--out", str(out)])
    assert res.exit_code == 2, res.output
    assert "grid axis elastic.mu_d: the value 0.8 is refused" in res.output
    assert not out.exists() and not (tmp_path / "m.nc.checkpoint.jsonl").exists()


def test_a_sweep_where_every_cell_failed_exits_1_with_the_reason(tmp_path):
    out = tmp_path / "m.nc"
    # the rods cannot carry 3 or 4 G: every cell's rest balance fails when it runs
    res = runner.invoke(app, ["sweep", "--preset", "vibration", "--grid", "gravity=3,4",
                              "--executor", "serial", "--no-progress", "--duration", "0.1",
                              "--out", str(out)])
    assert res.exit_code == 1, res.output
    assert "0 ok" in res.output and "2 error" in res.output
    assert "every one of the 2 cells failed" in res.output and "rod root" in res.output
    assert out.exists()  # the map records why


def test_unreachable_scheduler_fails_fast_and_leaves_no_checkpoint(tmp_path):
    out = tmp_path / "m.nc"
    env = {**os.environ, "DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT": "0.5s"}
    args = [*CHILD, "sweep", "--grid", "force=2", "--scheduler", "tcp://127.0.0.1:9",
                    "--no-progress", "--out", str(out)]
    for _ in range(2):  # the second run is not blocked by a leftover checkpoint
        p = subprocess.run(args, capture_output=True, text=True, timeout=120, env=env)
        assert p.returncode == 1, p.stderr
        assert "Traceback" not in p.stderr and "--resume" not in p.stderr
        assert "no cell was finished" in p.stderr
        assert not (tmp_path / "m.nc.checkpoint.jsonl").exists()
