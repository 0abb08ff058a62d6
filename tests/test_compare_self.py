"""bimodal compare of a run against itself gives identical metrics (issue 13, item 8)."""

import json
import math
import re

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from bimodal.cli.app import app
from bimodal.lab.mocap import analyse_measurement, load_mocap, observe_as
from bimodal.model.config_io import save_config
from bimodal.simulation import simulate

runner = CliRunner()


@pytest.fixture(scope="module")
def run(vib):
    return simulate(vib.replace(**{"sim.duration": 6.0}))


def _same(a, b):
    assert a.keys() == b.keys()
    for k in a:
        if isinstance(a[k], float) and math.isnan(a[k]):
            assert math.isnan(b[k]), k
        else:
            assert a[k] == b[k], (k, a[k], b[k])


def test_compare_of_a_run_with_itself_gives_identical_metrics(run, tmp_path):
    csv = tmp_path / "self.csv"
    run.save(csv)
    cfg = tmp_path / "run.toml"
    save_config(run.config, cfg)
    res = runner.invoke(app, ["compare", str(csv), "--config", str(cfg), "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    _same(out["simulated"], out["measured"])
    assert out["measured"]["mode"] == run.metrics().mode
    # the simulation's own (exact) states are reported too, as `bimodal simulate` gives them
    own = run.metrics()
    assert out["simulation_exact"]["stick_slip_hz"] == own.stick_slip_hz
    assert out["simulation_exact"]["velocity_x"] == pytest.approx(own.velocity_x, rel=1e-12)
    text = runner.invoke(app, ["compare", str(csv), "--config", str(cfg)]).stdout
    for name in ("mode", "velocity_x", "contact fraction", "stick-slip"):
        line = next(x for x in text.splitlines() if x.startswith(name))
        _, simulated, measured = re.split(r"\s{2,}", line.strip())
        assert simulated == measured, line
    assert "simulation's own states" in text


def test_observed_simulation_uses_the_recordings_times_and_columns(run, tmp_path):
    # a sparse, irregular recording of the CoM only (no tips, no motor angle)
    rng = np.random.default_rng(1)
    t = np.sort(rng.uniform(0.0, 6.0, 900))
    frame = pd.DataFrame({"time": t, **{k: np.interp(t, run.time, run[k].values)
                                        for k in ("x", "y", "theta")}})
    p = tmp_path / "com.csv"
    frame.to_csv(p, index=False)
    meas = load_mocap(p, run.config)
    seen = observe_as(run, meas)
    assert np.array_equal(seen.time, meas.time)
    assert (seen["contact"].values == -1).all()          # tips unmeasured on both sides
    assert np.isnan(seen["theta_M"].values).all()
    a, b = analyse_measurement(seen), analyse_measurement(meas)
    assert a.mode == b.mode == "undetermined"
    assert a.velocity_x == pytest.approx(b.velocity_x, rel=1e-9)
