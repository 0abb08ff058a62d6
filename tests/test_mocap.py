"""Motion-capture import: measured data in the result object, analysed like a simulation."""

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from bimodal.cli.app import app
from bimodal.lab.mocap import MeasurementError, analyse_measurement, load_mocap
from bimodal.model.params import vibration_preset
from bimodal.simulation import simulate
from bimodal.simulation.result import load_result

runner = CliRunner()


@pytest.fixture(scope="module")
def run():
    # 7.5e-4 G: the vibration preset micro-hops there (Sec. 3.3), so the tips leave the ground
    cfg = vibration_preset().replace(**{"sim.duration": 10.0, "environment.gravity": 7.5e-4})
    return simulate(cfg)


def _mocap_frame(r, rate=100.0, tips=False, seed=0, offset=3.0):
    """Sample a run like a motion-capture system: own clock, jitter, mm, ms, wrapped deg."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, r.time[-1], 1.0 / rate) + rng.uniform(0, 2e-3, 1)
    t = t[t < r.time[-1]]
    t = t + rng.uniform(-1e-4, 1e-4, t.size)          # irregular sampling
    f = {"T [ms]": t * 1e3,
         "X [mm]": np.interp(t, r.time, r["x"].values) * 1e3,
         "Y [mm]": np.interp(t, r.time, r["y"].values) * 1e3,
         "att": np.degrees(np.angle(np.exp(1j * (np.interp(t, r.time, r["theta"].values)
                                                 + offset))))}   # wrapped, offset
    if tips:
        for i in range(r.n_rods):
            f[f"tip_x_{i}"] = np.interp(t, r.time, r["tip_x"].values[:, i])
            f[f"tip_y_{i}"] = np.interp(t, r.time, r["tip_y"].values[:, i])
    return pd.DataFrame(f)


COLS = ["--column", "time=T [ms]", "--column", "x=X [mm]", "--column", "y=Y [mm]",
        "--column", "theta=att", "--unit", "time=ms", "--unit", "x=mm", "--unit", "y=mm",
        "--unit", "theta=deg"]
COLUMNS = {"time": "T [ms]", "x": "X [mm]", "y": "Y [mm]", "theta": "att"}
UNITS = {"time": "ms", "x": "mm", "y": "mm", "theta": "deg"}


def test_measurement_loads_into_the_result_object(run, tmp_path):
    p = tmp_path / "m.csv"
    _mocap_frame(run).to_csv(p, index=False)
    m = load_mocap(p, run.config, COLUMNS, UNITS)
    assert m.data.attrs["source"] == "measurement"
    assert set(run.data.data_vars) == set(m.data.data_vars)      # same variables as a run
    t = m.time
    assert np.allclose(m["x"].values, np.interp(t, run.time, run["x"].values), atol=1e-12)
    # unwrapped: continuous, and 3 rad (mod 2 pi) above the simulated attitude
    th = m["theta"].values
    assert np.abs(np.diff(th)).max() < 0.1
    assert np.allclose(th - np.interp(t, run.time, run["theta"].values), th[0]
                       - run["theta"].values[0], atol=1e-9)
    assert np.isnan(m["N"].values).all() and m["N"].attrs["source"] == "not measured"
    assert (m["contact"].values == -1).all()
    assert m["vx"].attrs["source"] == "derived"
    # roots follow from the pose and the configured geometry
    _mocap_frame(run, offset=0.0).to_csv(p, index=False)
    m = load_mocap(p, run.config, COLUMNS, UNITS)
    for name in ("root_x", "root_y"):
        for i in range(run.n_rods):
            want = np.interp(m.time, run.time, run[name].values[:, i])
            assert np.allclose(m[name].values[:, i], want, atol=1e-6)


def test_analysis_runs_on_measured_data(run, tmp_path):
    p = tmp_path / "m.csv"
    _mocap_frame(run).to_csv(p, index=False)
    sim = analyse_measurement(run)
    meas = analyse_measurement(load_mocap(p, run.config, COLUMNS, UNITS))
    assert meas.velocity_x == pytest.approx(sim.velocity_x, rel=0.01)
    assert meas.mode == "undetermined"               # the CoM alone cannot tell the sub-mode
    assert np.isnan(meas.contact_fraction).all() and np.isnan(meas.max_tip_height)


def test_mode_is_decided_when_tips_are_measured(run, tmp_path):
    p = tmp_path / "m.csv"
    _mocap_frame(run, rate=1000.0, tips=True).to_csv(p, index=False)
    meas = analyse_measurement(load_mocap(p, run.config, COLUMNS, UNITS))
    sim = analyse_measurement(run)
    assert sim.mode == "micro-hopping"
    assert meas.mode == sim.mode
    assert meas.max_tip_height == pytest.approx(sim.max_tip_height, rel=0.05)


def test_resting_robot_is_stationary(tmp_path):
    t = np.linspace(0, 8, 801)
    p = tmp_path / "rest.csv"
    pd.DataFrame({"time": t, "x": 0.01 + 0 * t, "y": 0.09 + 0 * t, "theta": 0 * t}).to_csv(
        p, index=False)
    assert analyse_measurement(load_mocap(p)).mode == "stationary"


def test_missing_column_names_the_column_and_file(run, tmp_path):
    p = tmp_path / "bad.csv"
    _mocap_frame(run).drop(columns=["att"]).to_csv(p, index=False)
    with pytest.raises(MeasurementError, match=r"theta \(column 'att'\).*") as e:
        load_mocap(p, run.config, COLUMNS, UNITS)
    assert "bad.csv" in str(e.value)


def test_non_monotonic_time_is_rejected(tmp_path):
    p = tmp_path / "back.csv"
    pd.DataFrame({"time": [0.0, 0.1, 0.2, 0.15, 0.3], "x": [0.0] * 5, "y": [0.09] * 5,
                  "theta": [0.0] * 5}).to_csv(p, index=False)
    with pytest.raises(MeasurementError, match=r"not increasing at row 4") as e:
        load_mocap(p)
    assert "back.csv" in str(e.value)


def test_bad_unit_and_missing_file(tmp_path):
    p = tmp_path / "m.csv"
    pd.DataFrame({"time": [0.0, 1.0], "x": [0, 0], "y": [0, 0], "theta": [0, 0]}).to_csv(p)
    with pytest.raises(MeasurementError, match="unit 'furlong'"):
        load_mocap(p, units={"x": "furlong"})
    with pytest.raises(MeasurementError, match="does not exist"):
        load_mocap(tmp_path / "nope.csv")


def test_gaps_are_dropped_and_counted(tmp_path):
    p = tmp_path / "gaps.csv"
    t = np.linspace(0, 1, 11)
    x = t * 1e-3
    x[4] = np.nan
    pd.DataFrame({"time": t, "x": x, "y": 0.09 + 0 * t, "theta": 0 * t}).to_csv(p, index=False)
    m = load_mocap(p)
    assert m.time.size == 10 and "dropped 1 row" in m.data.attrs["message"]


def test_measurement_survives_netcdf(run, tmp_path):
    p = tmp_path / "m.csv"
    _mocap_frame(run).to_csv(p, index=False)
    m = load_mocap(p, run.config, COLUMNS, UNITS)
    back = load_result(m.save(tmp_path / "m.nc"))
    assert back.data.attrs["source"] == "measurement"
    assert analyse_measurement(back).velocity_x == pytest.approx(
        analyse_measurement(m).velocity_x, rel=1e-12)


def test_compare_cli_prints_side_by_side_and_plots(run, tmp_path):
    p = tmp_path / "m.csv"
    _mocap_frame(run).to_csv(p, index=False)
    cfg = tmp_path / "run.toml"
    cfg.write_text('[sim]\nduration = 10.0\n[environment]\ngravity = 7.5e-4\n')
    fig = tmp_path / "cmp.png"
    r = runner.invoke(app, ["compare", str(p), "--config", str(cfg), "--out", str(fig), *COLS])
    assert r.exit_code == 0, r.output
    assert "simulated" in r.output and "measured" in r.output
    line = next(s for s in r.output.splitlines() if s.startswith("velocity_x"))
    v_sim, v_meas = (float(v) for v in line.split()[2:4])
    assert v_sim == pytest.approx(v_meas, rel=0.02)
    assert fig.stat().st_size > 10_000


def test_compare_cli_bad_csv_exits_2(tmp_path):
    p = tmp_path / "m.csv"
    pd.DataFrame({"time": [0.0, 1.0], "x": [0, 0]}).to_csv(p, index=False)
    r = runner.invoke(app, ["compare", str(p)])
    assert r.exit_code == 2
    assert "m.csv" in r.output and "theta" in r.output
