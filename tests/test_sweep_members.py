"""Ensemble sweeps (--phases): a member dimension and per-cell statistics."""

import subprocess
import sys

import numpy as np
import pytest

from bimodal.model.params import ConfigError, hopping_preset
from bimodal.simulation.ensemble import phases_over_a_turn
from bimodal.sweep import load_map, sweep
from inprocess import run_main

GRID = {"force": "4,8", "torque": "0.0015,0.03"}


@pytest.fixture(scope="module")
def ens():
    return sweep(hopping_preset(), GRID, executor="serial", phases=3, duration=2.0)


def test_member_dimension_and_statistics(ens):
    assert ens.sizes["member"] == 3
    assert np.allclose(ens["phase"].values, phases_over_a_turn(3))
    v = ens["velocity"].values
    assert np.array_equal(ens["velocity_mean"].values, np.nanmean(v, axis=-1))
    assert np.allclose(ens["velocity_sd"].values, np.nanstd(v, axis=-1, ddof=1), rtol=1e-12)
    frac = ens["mode_fraction"]
    assert np.allclose(frac.sum("mode_class").values, 1.0)
    codes = ens["mode"].values
    for i in range(2):
        for j in range(2):
            counts = {c: int((codes[i, j] == c).sum()) for c in set(codes[i, j])}
            top = max(counts.values())
            assert counts.get(int(ens["mode_majority"].values[i, j])) == top
            assert ens["mode_probability"].values[i, j] == top / 3


def test_members_equal_single_phase_sweeps(ens):
    one = sweep(hopping_preset().replace(**{"motor.theta_M0": phases_over_a_turn(3)[1]}), GRID,
                executor="serial", duration=2.0)
    assert np.array_equal(one["velocity"].values, ens["velocity"].isel(member=1).values)


def test_ensemble_sweep_is_the_same_on_the_process_pool(ens):
    pool = sweep(hopping_preset(), GRID, executor="process", max_workers=2, phases=3,
                 duration=2.0)
    for name in ("velocity", "velocity_mean", "velocity_sd", "mode_majority", "mode_fraction"):
        assert np.array_equal(pool[name].values, ens[name].values, equal_nan=True), name


def test_a_grid_over_the_phase_is_refused_with_phases():
    with pytest.raises(ConfigError, match=r"motor\.theta_M0"):
        sweep(hopping_preset(), {**GRID, "motor.theta_M0": "0,1"}, executor="serial", phases=2)
    with pytest.raises(ConfigError, match="--phases = 0"):
        sweep(hopping_preset(), GRID, executor="serial", phases=0)


def test_cli_sweep_phases_and_probability_map(tmp_path):
    out = tmp_path / "ens.nc"
    run = [sys.executable, "-m", "bimodal"]
    p = subprocess.run([*run, "sweep", "--grid", "force=4,8", "--grid", "torque=0.03",
                        "--phases", "2", "--duration", "1.5", "--executor", "serial",
                        "--no-progress", "--out", str(out)], capture_output=True, text=True,
                       timeout=300)
    assert p.returncode == 0, p.stderr
    ds = load_map(out)
    assert ds.sizes["member"] == 2 and "mode_probability" in ds
    png = tmp_path / "p.png"
    p = subprocess.run([*run, "plot", "map", str(out), "--out", str(png), "--probability",
                        "rotational-hopping"], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert png.stat().st_size > 5000
    # a bad value: the message, from the console script's main() in this process (issue 21)
    code, _, err = run_main(["plot", "map", str(out), "--out", str(png), "--probability",
                             "nope"])
    assert code == 2 and "nope" in err and "Traceback" not in err
