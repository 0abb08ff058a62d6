"""Issue 22, class 8: a checkpoint's records are checked before any cell runs.

A damaged record (a number that is text, a cell number that is not an integer, an ok cell
without data, an unknown mode, per-rod lists of another rod count) is refused with one
line naming the checkpoint's line, and the checkpoint is left as it was.
"""

import json

import pytest
from typer.testing import CliRunner

from bimodal.cli.app import app

runner = CliRunner()
SWEEP = ["sweep", "--grid", "force=2,3", "--set", "sim.dt=2e-4", "--cap", "0.2", "--executor",
         "serial", "--no-progress"]


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    d = tmp_path_factory.mktemp("ck")
    res = runner.invoke(app, [*SWEEP, "--out", str(d / "m.nc"), "--keep-checkpoint"])
    assert res.exit_code == 0, res.output
    return (d / "m.nc.checkpoint.jsonl").read_text().splitlines()


def _nodata(r):
    r.clear()
    r.update(flat=0, status="ok")


CASES = {
    "text velocity": (lambda r: r.update(velocity="fast"), "velocity = \"fast\" is not a number"),
    "null velocity": (lambda r: r.update(velocity=None), "velocity = null is not a number"),
    "bool hop": (lambda r: r.update(hop_vx=True), "hop_vx = true is not a number"),
    "flat true": (lambda r: r.update(flat=True), "flat = true is not an integer"),
    "flat 1.0": (lambda r: r.update(flat=1.0), "flat = 1.0 is not an integer"),
    "flat text": (lambda r: r.update(flat="1"), "flat = \"1\" is not an integer"),
    "flat inf": (lambda r: r.update(flat=float("inf")), "flat = Infinity is not an integer"),
    "flat -inf": (lambda r: r.update(flat=float("-inf")), "flat = -Infinity is not an integer"),
    "flat nan": (lambda r: r.update(flat=float("nan")), "flat = NaN is not an integer"),
    "flat huge": (lambda r: r.update(flat=10**30), "out of range"),
    "no flat": (lambda r: r.pop("flat"), "no cell number"),
    "ok, no data": (_nodata, "is ok but has no mode"),
    "ok, no velocity": (lambda r: r.pop("velocity"), "is ok but has no velocity"),
    "ok, no mode": (lambda r: r.update(mode=None), "is ok but has no mode"),
    "unknown mode": (lambda r: r.update(mode="flying"), "mode 'flying' is not a locomotion"),
    "mode number": (lambda r: r.update(mode=3), "mode 3 is not a locomotion"),
    "40 rods": (lambda r: r.update(contact_fraction=[0.5] * 40), "has 40 rods"),
    "1 rod": (lambda r: r.update(stick_slip_hz=[1.0]), "has 1 rods"),
    "rods text": (lambda r: r.update(contact_fraction="all"), "not a list of numbers"),
    "rods nested": (lambda r: r.update(contact_fraction=[[1], [2]]), "not a list of numbers"),
    "wrong index": (lambda r: r.update(index=[1]), "is not its grid index [0]"),
    "status": (lambda r: r.update(status="fine"), "status 'fine' is not"),
    "capped text": (lambda r: r.update(capped="yes"), "capped = 'yes'"),
    "message number": (lambda r: r.update(message=3), "message is not text"),
    # rel4: the same kinds, other values
    "ok, velocity NaN": (lambda r: r.update(velocity=float("nan")),
                         "is ok but its velocity = NaN is not a finite number"),
    "ok, energy inf": (lambda r: r.update(energy_J=float("inf")),
                       "is ok but its energy_J = Infinity"),
    "fraction 5": (lambda r: r.update(contact_fraction=[5.0, 0.5]),
                   "contact_fraction holds 5.0: must be finite, >= 0 and <= 1"),
    "fraction -0.1": (lambda r: r.update(contact_fraction=[0.5, -0.1]), "holds -0.1"),
    "rate NaN": (lambda r: r.update(stick_rate_hz=[float("nan"), 1.0]),
                 "stick_rate_hz holds NaN"),
    "message 20 000": (lambda r: r.update(message="x" * 20_000), "20000 characters"),
}


@pytest.mark.parametrize("name", list(CASES))
def test_a_damaged_record_is_refused_before_any_cell(finished, tmp_path, name):
    change, words = CASES[name]
    rec = json.loads(finished[1])
    change(rec)
    ck = tmp_path / "m.nc.checkpoint.jsonl"
    text = "\n".join([finished[0], finished[2], json.dumps(rec)]) + "\n"
    ck.write_text(text)
    res = runner.invoke(app, [*SWEEP, "--out", str(tmp_path / "m.nc"), "--resume"])
    assert res.exit_code == 2, res.output
    err = [line for line in res.output.splitlines() if line.startswith("error:")]
    assert len(err) == 1 and "line 3" in err[0] and words in err[0], res.output
    assert "internal error" not in res.output and "Traceback" not in res.output
    assert not (tmp_path / "m.nc").exists() and ck.read_text() == text


def test_a_list_as_record_is_refused(finished, tmp_path):
    ck = tmp_path / "m.nc.checkpoint.jsonl"
    ck.write_text(finished[0] + "\n[1, 2]\n")
    res = runner.invoke(app, [*SWEEP, "--out", str(tmp_path / "m.nc"), "--resume"])
    assert res.exit_code == 2 and "line 2" in res.output and "not an object" in res.output


def test_the_records_sweeps_write_pass_and_resume(finished, tmp_path):
    # a failed cell's record (NaN numbers, no rods, no mode) is a valid record too
    err = json.loads(finished[2])
    err.update(status="error", mode=None, contact_fraction=[], stick_slip_hz=[],
               stick_rate_hz=[], velocity=float("nan"), message="ValueError: x")
    ck = tmp_path / "m.nc.checkpoint.jsonl"
    ck.write_text("\n".join([finished[0], finished[1], json.dumps(err)]) + "\n")
    res = runner.invoke(app, [*SWEEP, "--out", str(tmp_path / "m.nc"), "--resume"])
    assert res.exit_code == 0, res.output
    assert "1 ok, 0 diverged, 1 error" in res.output


def test_a_cell_recorded_twice_with_other_data_is_refused(finished, tmp_path):
    rec = json.loads(finished[1])
    ck = tmp_path / "m.nc.checkpoint.jsonl"
    again = dict(rec, wall_time=rec["wall_time"] + 5.0)   # computed twice: only the clock
    ck.write_text("\n".join([finished[0], finished[1], json.dumps(again)]) + "\n")
    res = runner.invoke(app, [*SWEEP, "--out", str(tmp_path / "m.nc"), "--resume"])
    assert res.exit_code == 0, res.output                  # the same cell, the same data
    other = dict(rec, velocity=rec["velocity"] + 1.0)
    text = "\n".join([finished[0], finished[1], json.dumps(other)]) + "\n"
    ck.write_text(text)
    (tmp_path / "m.nc").unlink()
    res = runner.invoke(app, [*SWEEP, "--out", str(tmp_path / "m.nc"), "--resume"])
    assert res.exit_code == 2, res.output
    assert "line 3: cell 0 is recorded a second time with other data" in res.output
    assert not (tmp_path / "m.nc").exists() and ck.read_text() == text


def test_durable_lines_read_back_without_a_torn_last_line(tmp_path):
    # the benchmarks' resumable JSON-lines files (identification scans): header, records, and
    # what a kill mid-write leaves
    from bimodal.sweep.checkpoint import read_durable_lines, write_durable_line

    p = tmp_path / "run.jsonl"
    assert read_durable_lines(p) == []
    with open(p, "ab") as fh:
        for obj in ({"header": 1}, {"flat": 0, "x": float("nan")}, {"flat": 1}):
            write_durable_line(fh, obj)
        fh.write(b'{"flat": 2, "x"')
    got = read_durable_lines(p)
    assert [r["flat"] for r in got] == [0, 1] and got[0]["x"] != got[0]["x"]   # NaN kept
