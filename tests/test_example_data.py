"""bimodal example-data: simulated sample inputs on which compare, track and identify run."""

import json
import shlex

import imageio.v2 as imageio
import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from bimodal.apps.example_data import LABEL
from bimodal.cli.app import app

runner = CliRunner()


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    out = tmp_path_factory.mktemp("examples") / "sample"
    res = runner.invoke(app, ["example-data", str(out)])
    assert res.exit_code == 0, res.output
    return out, res.output


def test_files_are_written_and_labelled_simulated(data):
    out, output = data
    for name in ("mocap_run.csv", "mocap_run.toml", "drop.csv", "README.txt"):
        assert LABEL in (out / name).read_text().splitlines()[0], name
    assert (out / "tip_video.mp4").stat().st_size > 10_000
    assert "simulated, not measured" in output
    with imageio.get_reader(out / "tip_video.mp4") as video:
        frame = video.get_data(0)  # "SIMULATED" is written on every frame
    assert (frame[4:20, 4:100] > 200).any() and not (frame[40:60, 200:300] > 200).any()


def test_compare_runs_on_the_sample(data):
    out, _ = data
    res = runner.invoke(app, ["compare", str(out / "mocap_run.csv"), "--config",
                              str(out / "mocap_run.toml"), "--json"])
    assert res.exit_code == 0, res.output
    d = json.loads(res.stdout)
    assert d["measured"]["mode"] == d["simulated"]["mode"]
    assert d["simulated"]["velocity_x"] == pytest.approx(d["measured"]["velocity_x"], rel=1e-6)


def test_track_runs_on_the_sample_video(data, tmp_path):
    out, _ = data
    args = next(line for line in (out / "README.txt").read_text().splitlines()
                if "bimodal track" in line).split("tip_video.mp4", 1)[1]
    argv = [a for a in shlex.split(args) if a]
    argv[argv.index("--out") + 1] = str(tmp_path / "tip.csv")
    res = runner.invoke(app, ["track", str(out / "tip_video.mp4"), *argv, "--no-progress"])
    assert res.exit_code == 0, res.output
    tr = pd.read_csv(tmp_path / "tip.csv", comment="#")
    mocap = pd.read_csv(out / "mocap_run.csv", comment="#")
    want = np.interp(tr["time"], mocap["time"], mocap["tip_x_0"])
    assert np.abs(tr["tip_x_0"] - want).max() < 2e-4  # within 2 px of 0.1 mm


def test_identify_restitution_runs_on_the_sample_drop(data):
    out, _ = data
    res = runner.invoke(app, ["identify", "restitution", str(out / "drop.csv"),
                              "--contact-height", "0"])
    assert res.exit_code == 0, res.output
    r = float(res.output.split("R = ")[1].split()[0])
    assert 0.27 < r < 0.31


def test_example_data_refuses_a_file(tmp_path):
    f = tmp_path / "x.txt"
    f.write_text("")
    res = runner.invoke(app, ["example-data", str(f)])
    assert res.exit_code == 2 and "is a file" in res.output
