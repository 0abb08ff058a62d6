"""Ensembles over initial phases and parameter draws (bimodal.simulate_ensemble, --phases)."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest

import bimodal
from bimodal.model.params import ConfigError, hopping_preset
from bimodal.simulation.ensemble import plan_members


def hop_config():
    return hopping_preset(0.132).replace(**{"sim.duration": 1.0, "sim.stop_after_hop": 0.1})


def test_statistics_equal_those_of_separate_runs():
    cfg = hop_config()
    ens = bimodal.simulate_ensemble(cfg, phases=4)
    runs = [bimodal.simulate(cfg.replace(**{"motor.theta_M0": 2 * math.pi * k / 4})).metrics()
            for k in range(4)]
    angles = np.array([m.hop["angle_deg"] for m in runs])
    hs = ens.hop_stats()
    assert hs["n_hopped"] == 4
    assert hs["angle_deg"]["mean"] == angles.mean()
    assert hs["angle_deg"]["sd"] == angles.std(ddof=1)
    assert hs["angle_deg"]["min"] == angles.min() and hs["angle_deg"]["max"] == angles.max()
    v = np.array([m.velocity_x for m in runs])
    assert ens.metric_stats()["velocity_x"]["mean"] == v.mean()
    assert ens.mode == "rotational-hopping" and ens.mode_fraction() == {"rotational-hopping": 1.0}
    assert [m.phase for m in ens.members] == [2 * math.pi * k / 4 for k in range(4)]


def test_ensembles_are_deterministic_with_draws():
    cfg = hop_config()
    kw = {"phases": 2, "perturb": {"body.com_x": 1e-3, "ground.mu_ed": 0.02}, "members": 3,
          "seed": 7}
    a = bimodal.simulate_ensemble(cfg, **kw).summary()
    b = bimodal.simulate_ensemble(cfg, **kw).summary()
    assert json.dumps(a) == json.dumps(b)
    e = a["ensemble"]
    assert e["n"] == 6 and len(e["draws"]) == 6
    # each draw is shared by its phases, and the draws differ
    assert e["draws"][0] == e["draws"][1] != e["draws"][2]
    c = bimodal.simulate_ensemble(cfg, **{**kw, "seed": 8}).summary()
    assert c["ensemble"]["draws"] != e["draws"]


@pytest.mark.parametrize("kw,culprit", [
    ({"phases": 0}, "phases = 0"),
    ({"phases": 2, "perturb": {"body.nope": 1e-3}, "seed": 1}, "body.nope"),
    ({"phases": 2, "perturb": {"body.com_x": 1e-3}}, "--seed"),
    ({"phases": 2, "perturb": {"body.com_x": -1.0}, "seed": 1}, "body.com_x=-1.0"),
    ({"phases": 2, "members": 3}, "members = 3"),
    ({"phases": 2, "perturb": {"motor.model": 1.0}, "seed": 1}, "motor.model"),
    ({"phases": 2, "perturb": {"body.M": 100.0}, "seed": 1, "members": 20}, "body.M"),
])
def test_bad_ensemble_input_is_refused_before_running(kw, culprit):
    with pytest.raises(ConfigError, match=None) as info:
        plan_members(hop_config(), **kw)
    assert culprit in str(info.value)


def test_simulate_phases_json():
    proc = subprocess.run([sys.executable, "-m", "bimodal", "simulate", "--preset", "hopping",
                           "--torque", "0.132", "--duration", "1", "--phases", "3", "--json"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    d = json.loads(proc.stdout)
    assert set(d) >= {"mode", "velocity_x", "max_tip_height", "contact_fraction", "stick_slip_hz",
                      "hop", "window", "config", "warnings", "ensemble"}
    e = d["ensemble"]
    assert e["n"] == 3 and len(e["phases"]) == 3
    assert set(e) >= {"mode_fraction", "metrics", "hop"}
    assert set(e["hop"]["angle_deg"]) >= {"mean", "sd", "min", "max"}
    assert d["hop"]["angle_deg"] == e["hop"]["angle_deg"]["mean"]
    assert e["hop"]["angle_deg"]["sd"] > 0          # the spread is reported, not hidden


def test_simulate_perturb_without_seed_exits_2():
    proc = subprocess.run([sys.executable, "-m", "bimodal", "simulate", "--preset", "hopping",
                           "--phases", "2", "--perturb", "body.com_x=1e-3"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2 and "--seed" in proc.stderr and "Traceback" not in proc.stderr


def test_plot_shows_each_members_metric_at_its_phase(tmp_path):
    ens = bimodal.simulate_ensemble(hop_config(), phases=4)
    fig = ens.plot(["velocity_x", "hop.angle_deg", "contact_fraction"], out=tmp_path / "e.png")
    assert (tmp_path / "e.png").stat().st_size > 0
    v, angle, contact = fig.axes
    assert np.array_equal(v.lines[0].get_xdata(), [0.0, 90.0, 180.0, 270.0])
    assert np.allclose(v.lines[0].get_ydata(), [m.velocity_x * 1e3 for m in ens.metrics])
    assert np.allclose(angle.lines[0].get_ydata(), [m.hop["angle_deg"] for m in ens.metrics])
    # one series per rod
    assert len([ln for ln in contact.lines if ln.get_marker() == "o"]) == 2
    with pytest.raises(ConfigError, match="'nosuch' is not known: choose from velocity_x"):
        ens.plot("velocity_x,nosuch")
    with pytest.raises(ConfigError, match="suffix"):
        ens.plot(out=tmp_path / "e.txt")
