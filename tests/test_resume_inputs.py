"""Issue 22, class 4: a resume cannot mix inputs.

A sweep's fingerprint covers the contents of every input file its config names
(``terrain.file``), not only the name: interrupt a sweep on a
profile terrain, edit the CSV, and the resume is refused, naming the file.
"""

import pytest
from typer.testing import CliRunner

from bimodal.cli.app import app
from bimodal.errors import CheckpointError
from bimodal.model.params import hopping_preset
from bimodal.sweep import SweepInterrupted, checkpoint_path, sweep, sweep_fingerprint

runner = CliRunner()
GRID = {"force": "2,3,4"}


def _ground(path, slope=0.0):
    path.write_text("x,y\n" + "".join(f"{x / 10:.3f},{slope * x / 10:.6f}\n"
                                      for x in range(-20, 21)))


@pytest.fixture
def base(tmp_path):
    f = tmp_path / "g.csv"
    _ground(f)
    return hopping_preset().replace(**{"terrain.kind": "profile", "terrain.file": str(f),
                                       "sim.dt": 2e-4}), f


def _interrupted(cfg, ck):
    def stop(rec):
        raise KeyboardInterrupt  # Ctrl-C after the first cell

    with pytest.raises(SweepInterrupted):
        sweep(cfg, GRID, "serial", cap=0.2, checkpoint=ck, on_record=stop, progress=False)


@pytest.mark.parametrize("edit", ["slope", "one byte", "same size"])
def test_a_resume_after_the_terrain_file_changed_is_refused(tmp_path, base, edit):
    cfg, f = base
    ck = tmp_path / "m.nc.checkpoint.jsonl"
    _interrupted(cfg, ck)
    before = ck.read_bytes()
    text = f.read_text()
    if edit == "slope":
        _ground(f, 0.01)
    elif edit == "one byte":
        f.write_text(text + "\n")
    else:
        f.write_text(text.replace("0.000000", "0.000001", 1))
    with pytest.raises(CheckpointError, match=r"contents of terrain\.file = .*g\.csv"):
        sweep(cfg, GRID, "serial", cap=0.2, checkpoint=ck, resume=True, progress=False)
    assert ck.read_bytes() == before
    f.write_text(text)  # the same ground again: the resume runs the rest
    ds = sweep(cfg, GRID, "serial", cap=0.2, checkpoint=ck, resume=True, progress=False)
    assert int(ds.attrs["n_ok"]) == 3


def test_the_fingerprint_follows_the_contents_not_the_name(tmp_path, base):
    cfg, f = base
    a = sweep_fingerprint(cfg, GRID)
    assert sweep_fingerprint(cfg, GRID) == a
    _ground(f, 0.02)
    assert sweep_fingerprint(cfg, GRID) != a


def test_the_cli_refuses_the_resume_in_one_line(tmp_path, base):
    _, f = base
    out = tmp_path / "m.nc"
    ck = checkpoint_path(out)
    args = ["sweep", "--preset", "hopping", "--set", "terrain.kind='profile'", "--set",
            f"terrain.file='{f}'", "--set", "sim.dt=2e-4", "--grid", "force=2,3,4", "--cap",
            "0.2", "--executor", "serial", "--no-progress", "--out", str(out)]
    res = runner.invoke(app, [*args, "--keep-checkpoint"])
    assert res.exit_code == 0, res.output
    lines = ck.read_text().splitlines()
    ck.write_text("\n".join(lines[:2]) + "\n")  # as if interrupted after one cell
    out.unlink()
    _ground(f, 0.01)
    res = runner.invoke(app, [*args, "--resume"])
    assert res.exit_code == 2, res.output
    err = [line for line in res.output.splitlines() if line.startswith("error:")]
    assert len(err) == 1 and "contents of terrain.file" in err[0], res.output
    assert not out.exists()


def test_a_file_edited_while_an_uninterrupted_sweep_runs_stops_it(tmp_path, base):
    # the cells read terrain.file as they run: an edit after the first cell used to give
    # cells on two grounds in one map, with status 0 (rel4)
    from bimodal.sweep import read_checkpoint

    cfg, f = base
    ck = tmp_path / "m.nc.checkpoint.jsonl"
    text = f.read_text()
    grid = {"torque": "0.10,0.11,0.12"}      # cells that run one by one (no shared ramp)

    def edit(rec):
        if f.read_text() == text:
            _ground(f, 0.01)

    with pytest.raises(CheckpointError, match=r"the contents of terrain\.file = .*g\.csv"
                                              r" changed while the sweep ran: .*1 cells"
                                              r" finished before are kept"):
        sweep(cfg, grid, "serial", cap=0.2, checkpoint=ck, on_record=edit, progress=False)
    _, recs = read_checkpoint(ck)
    assert len(recs) == 1                    # only the cell that ran on the first ground
    f.write_text(text)
    ds = sweep(cfg, grid, "serial", cap=0.2, checkpoint=ck, resume=True, progress=False)
    assert int(ds.attrs["n_ok"]) == 3


def test_a_file_touched_but_not_changed_goes_on(tmp_path, base):
    import os

    cfg, f = base

    def touch(rec):
        os.utime(f)                          # a new time, the same contents

    ds = sweep(cfg, {"torque": "0.10,0.11"}, "serial", cap=0.2, on_record=touch,
               progress=False)
    assert int(ds.attrs["n_ok"]) == 2
