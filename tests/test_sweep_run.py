"""Running sweeps: cell statuses, executors' bit-identity, checkpoint and resume, files."""

import json
import math
import socket

import numpy as np
import pytest

import bimodal.sweep
from bimodal.analysis import Metrics, Window
from bimodal.model.config_io import from_toml
from bimodal.model.params import ConfigError, hopping_preset
from bimodal.sweep import (
    CellTask,
    CheckpointError,
    DurationPolicy,
    SweepInterrupted,
    decode,
    load_map,
    read_checkpoint,
    run_cell,
    save_map,
    sweep,
)

TINY = {"force": [2.0, 10.0], "torque": [0.0, 0.015]}
"""2 x 2 cells (with the current model one of them hops); with CAP they take tens of ms."""
CAP = 4.0


@pytest.fixture(scope="module")
def base():
    return hopping_preset().replace(**{"sim.dt": 2e-4})


@pytest.fixture(scope="module")
def reference(base):
    return sweep(base, TINY, "serial", cap=CAP)


def port_open(port: int) -> bool:
    with socket.socket() as s:
        return s.connect_ex(("127.0.0.1", port)) == 0


def assert_same_map(a, b):
    """Every variable equal bit for bit (NaN where NaN), except the wall time."""
    assert set(a.data_vars) == set(b.data_vars)
    assert a.sizes == b.sizes
    for name in a.data_vars:
        if name != "wall_time":
            np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)
    for name in a.coords:
        np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)


def test_result_has_one_dimension_per_axis_and_the_documented_fields(reference, base):
    ds = reference
    assert ds["velocity"].dims == ("force", "torque")
    assert ds["contact_fraction"].dims == ("force", "torque", "rod")
    for name in ("mode", "status", "message", "velocity", "velocity_x", "max_tip_height",
                 "hop_velocity", "hop_angle_deg", "hop_vx", "wall_time", "duration", "capped"):
        assert name in ds, name
    assert ds.force.attrs["units"] == "N" and ds.torque.attrs["key"] == "command.T_Md"
    assert from_toml(ds.attrs["config"]) == base
    assert ds.attrs["dt"] == 2e-4 and ds.attrs["bimodal_version"]
    assert (decode(ds["status"]).values == "ok").all()
    # (2 N, 15 mN m) pitches onto its front rod, the rear one up: tilted (docs/model.md,
    # "Locomotion modes"; micro-hopping before the attitude band)
    assert set(decode(ds["mode"]).values.ravel()) <= {"stationary", "crawling", "tilted",
                                                       "micro-hopping", "rotational-hopping"}
    assert (ds["duration"].values <= CAP).all() and (ds["wall_time"].values > 0).all()
    # Fig. 17 velocity: vx of the hop in rotational hopping, the steady one otherwise
    hop = decode(ds["mode"]).values == "rotational-hopping"
    np.testing.assert_array_equal(ds["velocity"].values[~hop], ds["velocity_x"].values[~hop])
    np.testing.assert_array_equal(ds["velocity"].values[hop], ds["hop_vx"].values[hop])


def test_module_is_callable_as_the_sweep_function(base, reference):
    ds = bimodal.sweep(base, TINY, executor="serial", cap=CAP)
    assert_same_map(ds, reference)


@pytest.mark.parametrize("executor", ["process", "dask"])
def test_executors_give_bit_identical_maps(base, reference, executor):
    # and Dask's LocalCluster serves no dashboard while the cells run: port 8787 is closed at
    # every record (a test of its own in test_faults.py before, which paid for a second
    # cluster, issue 21)
    busy = executor == "dask" and port_open(8787)
    seen = []
    ds = sweep(base, TINY, executor, max_workers=2, cap=CAP,
               on_record=lambda r: seen.append(port_open(8787)))
    assert_same_map(ds, reference)
    if executor == "dask":
        if busy:
            pytest.skip("the map is the same; something else listens on 8787, so the"
                        " dashboard is not checked")
        assert seen == [False] * 4


def test_existing_dask_scheduler_on_loopback(base, reference):
    # a cluster someone else started (here: this test, on 127.0.0.1, no dashboard)
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster:
        address = cluster.scheduler_address
        assert address.startswith("tcp://127.0.0.1:")
        ds = sweep(base, TINY, scheduler=address, cap=CAP)
    assert_same_map(ds, reference)


def test_diverged_and_failing_cells_are_recorded_and_the_sweep_goes_on(base):
    # Too stiff a ground for a huge step diverges; a negative force is refused by with_force
    stiff = base.replace(**{"sim.dt": 5e-3, "ground.k_y": 1e8, "command.T_Md": 1.0})
    rec = run_cell(CellTask(0, stiff, (), DurationPolicy(fixed=3.0)))
    assert rec["status"] == "diverged" and "diverged at t =" in rec["message"]
    assert math.isnan(rec["velocity"]) and rec["mode"] is None
    # a cell whose rest balance fails at run time (the rods cannot carry 3 G) is an error cell
    ds = sweep(base, {"gravity": [3.0, 1.25e-3]}, "serial", cap=0.5)
    status = list(decode(ds["status"]).values)
    assert status == ["error", "ok"]
    assert "rod root below the ground" in str(ds["message"].values[0])
    assert np.isnan(ds["velocity"].values[0]) and decode(ds["mode"]).values[0] == "none"


@pytest.mark.parametrize("grid, words", [
    ({"force": [-1.0, 2.0]}, ["grid axis force", "-1.0", "must be >= 0"]),
    ({"body.M": [-1.0, 1.0]}, ["grid axis body.M", "-1.0", ">= 0.001"]),
    ({"motor.model": ["ideal", "PID"]}, ["grid axis motor.model", "'PID'", "ideal, pid"]),
])
def test_a_grid_value_the_schema_refuses_stops_the_sweep_before_any_cell(base, grid, words,
                                                                        tmp_path):
    ck = tmp_path / "ck.jsonl"
    with pytest.raises(ConfigError) as err:
        sweep(base, grid, "serial", cap=0.5, checkpoint=ck)
    for w in words:
        assert w in str(err.value)
    assert not ck.exists()  # refused before any work, nothing written


def test_a_combination_the_cross_field_checks_refuse_is_named(base):
    # each value is fine alone; together the brake would come before the motor starts
    with pytest.raises(ConfigError, match=r"grid cell \(command.t_start = 5.0, command.t_brake"):
        sweep(base, {"command.t_start": [0.0, 5.0], "command.t_brake": [1.0, 2.0]}, "serial",
              cap=0.5)


def test_hop_metrics_fill_the_hop_fields(base, monkeypatch):
    import bimodal.analysis.metrics

    hop = {"contact_time": 0.1, "time": 0.2, "velocity": 0.05, "vx": 0.03, "vy": 0.04,
           "angle_deg": 53.13, "contact_angle_deg": 11.0, "apex_height": 0.3,
           "apex_reached": True, "landing_time": None, "landing_x": None}

    def fake(result, **kw):
        return Metrics(mode="rotational-hopping", velocity_x=0.01, max_tip_height=0.2,
                       contact_fraction=[0.5, 0.0], stick_slip_hz=[0.0, 0.0],
                       window=Window(0.0, 0.1), hop=hop)

    monkeypatch.setattr(bimodal.analysis.metrics, "analyse", fake)
    ds = sweep(base, {"torque": [0.03]}, "serial", cap=0.05)
    assert decode(ds["mode"]).values[0] == "rotational-hopping"
    assert ds["velocity"].values[0] == 0.03  # the hop's horizontal velocity
    assert ds["velocity_x"].values[0] == 0.01
    assert ds["hop_angle_deg"].values[0] == 53.13 and ds["hop_apex_height"].values[0] == 0.3
    assert ds["hop_apex_reached"].values[0] == 1.0 and np.isnan(ds["hop_landing_time"][0])


def test_netcdf_round_trip(tmp_path, base):
    ds = sweep(base, {"force": [2.0], "motor.model": ["ideal", "pid"]}, "serial", cap=0.1)
    p = save_map(ds, tmp_path / "map.nc")
    back = load_map(p)
    assert_same_map(back, ds)
    assert list(back["motor.model"].values) == ["ideal", "pid"]
    assert back.attrs["config"] == ds.attrs["config"]
    assert json.loads(back.attrs["grid"])[1]["key"] == "motor.model"


def test_interrupt_keeps_finished_cells_and_resume_runs_only_the_rest(tmp_path, base,
                                                                       reference):
    ck = tmp_path / "map.nc.checkpoint.jsonl"
    seen = []

    def stop_after_two(rec):
        seen.append(rec["flat"])
        if len(seen) == 2:
            raise KeyboardInterrupt  # what Ctrl-C does between two cells

    with pytest.raises(SweepInterrupted) as exc:
        sweep(base, TINY, "serial", cap=CAP, checkpoint=ck, on_record=stop_after_two)
    assert exc.value.done == 2 and "--resume" in str(exc.value)
    _, recs = read_checkpoint(ck)
    assert sorted(r["flat"] for r in recs) == sorted(seen)
    with pytest.raises(CheckpointError, match="--resume"):
        sweep(base, TINY, "serial", cap=CAP, checkpoint=ck)  # no silent restart
    rerun = []
    ds = sweep(base, TINY, "serial", cap=CAP, checkpoint=ck, resume=True,
               on_record=lambda r: rerun.append(r["flat"]))
    assert sorted(rerun + seen) == [0, 1, 2, 3]
    _, recs = read_checkpoint(ck)
    assert sorted(r["flat"] for r in recs) == [0, 1, 2, 3]  # one record per cell
    assert_same_map(ds, reference)
    # resuming a complete checkpoint runs nothing and gives the same map
    again = sweep(base, TINY, "process", cap=CAP, checkpoint=ck, resume=True,
                  on_record=lambda r: rerun.append(r["flat"]))
    assert len(rerun) == 4 - len(seen)
    assert_same_map(again, reference)


def test_torn_last_line_is_dropped_and_that_cell_rerun(tmp_path, base, reference):
    ck = tmp_path / "ck.jsonl"
    sweep(base, TINY, "serial", cap=CAP, checkpoint=ck)
    lines = ck.read_bytes().split(b"\n")[:-1]
    last = lines[-1]
    # as if SIGKILL hit while the last record was being written
    ck.write_bytes(b"\n".join(lines[:-1]) + b"\n" + last[: len(last) // 2])
    rerun = []
    ds = sweep(base, TINY, "serial", cap=CAP, checkpoint=ck, resume=True,
               on_record=lambda r: rerun.append(r["flat"]))
    assert rerun == [json.loads(last)["flat"]]
    assert_same_map(ds, reference)
    _, recs = read_checkpoint(ck)
    assert len(recs) == 4


def test_checkpoint_of_another_sweep_is_refused(tmp_path, base):
    ck = tmp_path / "ck.jsonl"
    sweep(base, {"force": [2.0]}, "serial", cap=CAP, checkpoint=ck)
    with pytest.raises(CheckpointError, match=r"different sweep.*grid values of force"):
        sweep(base, {"force": [3.0]}, "serial", cap=CAP, checkpoint=ck, resume=True)
    other = base.replace(**{"body.M": 4.0})
    with pytest.raises(CheckpointError, match=r"base config at body\.M"):
        sweep(other, {"force": [2.0]}, "serial", cap=CAP, checkpoint=ck, resume=True)
    with pytest.raises(CheckpointError, match="duration policy"):
        sweep(base, {"force": [2.0]}, "serial", cap=2 * CAP, checkpoint=ck, resume=True)
    # overwrite starts again
    ds = sweep(base, {"force": [3.0]}, "serial", cap=CAP, checkpoint=ck, overwrite=True)
    assert ds.force.values.tolist() == [3.0]


def test_checkpoint_written_by_other_kernels_is_refused(tmp_path, base, monkeypatch):
    # a resume must not mix cells computed by two versions of the compiled core
    ck = tmp_path / "ck.jsonl"
    sweep(base, {"force": [2.0]}, "serial", cap=CAP, checkpoint=ck)
    monkeypatch.setattr("bimodal.core.source_digest", lambda: "other kernels")
    with pytest.raises(CheckpointError, match="compiled core's sources"):
        sweep(base, {"force": [2.0]}, "serial", cap=CAP, checkpoint=ck, resume=True)


def test_zarr_round_trip_when_zarr_is_installed(tmp_path, reference):
    pytest.importorskip("zarr")  # optional: not a dependency of bimodal
    p = save_map(reference, tmp_path / "map.zarr")
    back = load_map(p)
    assert_same_map(back, reference)
    save_map(reference, p)  # overwriting an existing store works too
    assert back.attrs["fingerprint"] == reference.attrs["fingerprint"]
