"""Messages that say what is wrong, and memory refused before it is asked for (issue 22,
classes 7 and 14)."""

import os

import pytest
from typer.testing import CliRunner

import bimodal
from bimodal.cli.app import app
from bimodal.errors import ConfigError

runner = CliRunner()


def _error(args):
    res = runner.invoke(app, args)
    assert res.exit_code == 2, res.output
    (line,) = [x for x in res.output.splitlines() if x.startswith("error:")]
    return line


@pytest.mark.parametrize("force", ["1e308", "1e5"])
def test_a_huge_finite_force_is_out_of_range_not_infinite(force):
    line = _error(["simulate", "--force", force, "--duration", "0.01"])
    assert "out of range: must be <= 10000 (N)" in line and "finite" not in line


@pytest.mark.parametrize("g", ["-1", "-0.5", "2"])
def test_testbed_names_the_gravity_it_was_given(g):
    line = _error(["testbed", "--gravity", g])
    assert f"gravity = {float(g)!r}" in line


def test_track_on_a_folder_says_it_is_a_folder(tmp_path):
    line = _error(["track", str(tmp_path), "--roi", "1,1,2,2", "--out", str(tmp_path / "t.csv")])
    assert "is a folder" in line


def test_an_ensemble_too_large_for_memory_is_refused_at_once():
    # 409.6 M members used to be planned for minutes, then MemoryError
    with pytest.raises(ConfigError, match=r"ensemble has 409600000 members"):
        bimodal.simulate_ensemble(bimodal.vibration_preset(), 4096, {"body.com_x": 1e-3},
                                  members=100000, seed=1)


def test_a_step_whose_history_would_not_fit_is_refused_and_the_simulator_goes_on(monkeypatch):
    monkeypatch.setitem(os.environ, "BIMODAL_MEMORY_LIMIT", "64M")
    sim = bimodal.Simulator(bimodal.vibration_preset())
    with pytest.raises(ConfigError, match=r"step\(100000\.0\) would keep about"):
        sim.step(1e5)
    sim.step(0.01)
    assert sim.t == pytest.approx(0.01)


@pytest.mark.parametrize("args, words", [
    (["identify", "geometry", "--seed", "1", "--budget", str(10**12), "--out", "g.toml"],
     "budget = 1000000000000 is out of range: must be an integer from 21"),
    (["design", "--body", "ryugu", "--budget", str(10**12), "--out", "des"],
     "--budget = 1000000000000 is out of range: must be an integer from 1 to 100000"),
])
def test_a_search_budget_beyond_any_use_is_refused_before_work(tmp_path, monkeypatch, args,
                                                               words):
    # identify geometry --budget 10**12 used to start a search of 10**12 candidates
    monkeypatch.chdir(tmp_path)
    assert words in _error(args)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("grid", ["force=0:10:1e-6", "torque=0:1:0", "force=1,,2"])
def test_a_grid_range_that_is_wrong_names_its_axis(tmp_path, grid):
    line = _error(["sweep", "--grid", grid, "--out", str(tmp_path / "m.nc")])
    assert line.startswith(f"error: grid axis '{grid.split('=')[0]}': "), line


@pytest.fixture(scope="module")
def video(tmp_path_factory):
    d = tmp_path_factory.mktemp("v")
    assert runner.invoke(app, ["example-data", str(d)]).exit_code == 0
    return d / "tip_video.mp4"


@pytest.mark.parametrize("fps", ["0", "-1", "nan", "inf", "1e-300", "1e9"])
def test_track_names_the_fps_it_was_given_not_the_videos(video, tmp_path, fps):
    # --fps 0 used to say the video "has no frame rate"; 1e-300 was accepted
    line = _error(["track", str(video), "--roi", "60,60,20,20", "--fps", fps, "--quiet",
                   "--out", str(tmp_path / "t.csv")])
    assert f"--fps = {float(fps)!r} is out of range" in line and "no frame rate" not in line
    assert list(tmp_path.iterdir()) == []
