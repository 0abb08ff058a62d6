"""A map's cell run again is the cell's record (issue 23, item 4): `bimodal simulate
--from-map MAP --cell I,J[,K]` runs the cell with the map's configuration, duration, hop tail
and early stop. Checked on every member of a small ensemble map with stationary cells (early
stop), micro-hopping and rotational hops."""

import json
import math

import numpy as np
import pytest
from typer.testing import CliRunner

from bimodal.cli.app import app
from bimodal.model.params import hopping_preset
from bimodal.sweep import decode, load_map, save_map, sweep
from bimodal.sweep.rerun import cell_task, rerun_cell

QUANTITIES = ("velocity_x", "max_tip_height", "window_start", "window_end", "end_time")


@pytest.fixture(scope="module")
def small_map(tmp_path_factory):
    path = tmp_path_factory.mktemp("rerun") / "map.nc"
    save_map(sweep(hopping_preset(), {"force": [0.0, 1.0, 8.0], "torque": [0.003, 0.024]},
                   "serial", phases=2, progress=False), path)
    return path


def _record(ds, idx):
    modes = decode(ds["mode"]).values
    return {"mode": str(modes[idx]), **{q: float(ds[q].values[idx]) for q in QUANTITIES}}


def test_the_map_has_the_kinds_of_cells_it_should(small_map):
    ds = load_map(small_map)
    modes = set(decode(ds["mode"]).values.ravel())
    assert "rotational-hopping" in modes and len(modes) >= 2, modes
    # some cells stopped early (steady stop or hop tail): their end is before their duration
    assert (ds["end_time"].values < ds["duration"].values - 1e-9).any()


def test_every_member_reruns_to_its_record(small_map):
    ds = load_map(small_map)
    for idx in np.ndindex(ds["end_time"].shape):
        want = _record(ds, idx)
        res = rerun_cell(ds, idx)
        m = res.metrics()
        got = {"mode": m.mode, "velocity_x": m.velocity_x, "max_tip_height": m.max_tip_height,
               "window_start": m.window.start, "window_end": m.window.end,
               "end_time": float(res.time[-1])}
        assert got["mode"] == want["mode"], (idx, got, want)
        for q in QUANTITIES:
            if math.isnan(want[q]):
                assert math.isnan(got[q]), (idx, q)
            else:
                assert got[q] == pytest.approx(want[q], rel=1e-12, abs=1e-15), (idx, q, got, want)


def test_the_cli_reruns_a_cell_and_refuses_what_does_not_fit(small_map, tmp_path):
    ds = load_map(small_map)
    idx = (2, 1, 0)
    runner = CliRunner()
    res = runner.invoke(app, ["simulate", "--from-map", str(small_map), "--cell", "2,1,0",
                              "--json", "--out", str(tmp_path / "cell.nc")])
    assert res.exit_code == 0, res.output
    got = json.loads(res.stdout.strip().splitlines()[-1])
    assert got["mode"] == _record(ds, idx)["mode"]
    assert got["velocity_x"] == pytest.approx(_record(ds, idx)["velocity_x"], rel=1e-12)
    assert (tmp_path / "cell.nc").exists()
    for args, words in ((["--cell", "2,1"], "has 3 axes"), (["--cell", "5,0,0"], "out of range"),
                        (["--cell", "a,b"], "is not a cell"),
                        (["--cell", "0,0,0", "--force", "1"], "drop --force")):
        res = runner.invoke(app, ["simulate", "--from-map", str(small_map), *args])
        assert res.exit_code == 2 and words in res.output, (args, res.output)
    assert cell_task(ds, idx).flat == int(np.ravel_multi_index(idx, ds["end_time"].shape))
