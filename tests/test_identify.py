"""Identification, each on synthetic data made by the simulator with a known truth."""

import math

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from bimodal.apps.example_data import drop_config
from bimodal.cli.app import app
from bimodal.lab.identify import (
    IdentificationError,
    contact_restitution,
    damping_for_contact_restitution,
    damping_from_restitution,
    fit_parameter,
    kinetic_friction,
    metric_value,
    restitution_from_bounce,
    slope_config,
    static_friction,
)
from bimodal.model.params import G0, hopping_preset, vibration_preset
from bimodal.simulation import simulate

runner = CliRunner()
G = 1.25e-3


def test_damping_from_restitution_cli_prints_the_paper_value():
    assert damping_from_restitution(0.296, 4.32, 1e4) == pytest.approx(150.2, abs=0.05)
    r = runner.invoke(app, ["identify", "damping", "--restitution", "0.296", "--mass", "4.32",
                            "--stiffness", "1e4"])
    assert r.exit_code == 0, r.output
    assert "d_y = 150.2 N s/m" in r.output
    r = runner.invoke(app, ["identify", "damping", "--restitution", "1.5"])
    assert r.exit_code == 2


def test_contact_restitution_inverts():
    assert contact_restitution(4.32, 1e4, 0.0) == pytest.approx(1.0, abs=1e-6)
    d = damping_for_contact_restitution(0.296, 4.32, 1e4)
    assert contact_restitution(4.32, 1e4, d) == pytest.approx(0.296, abs=1e-6)
    # Eq. 25 assumes release at zero penetration; the contact lets go at zero force instead
    assert d > damping_from_restitution(0.296, 4.32, 1e4)


@pytest.fixture(scope="module")
def bounce():
    cfg = drop_config()   # the drop example-data writes (bimodal.apps.example_data)
    r = simulate(cfg)
    th = r["theta"].values
    low = np.min([r["y"].values + cx * np.sin(th) + cy * np.cos(th)
                  for cx, cy in cfg.body.corners], axis=0)   # lowest corner, as a camera sees
    return cfg, r.time, low


def test_restitution_from_a_simulated_bounce(bounce):
    cfg, t, low = bounce
    b = restitution_from_bounce(t, low, contact_height=0.0)
    g = cfg.environment.g
    # truth: the model's contact law on two corners, with gravity, at the fitted impact speed
    truth = contact_restitution(cfg.body.M, cfg.ground.k_y, cfg.d_y, contacts=2, gravity=g,
                                speed=b.speeds_in[0])
    assert b.restitution == pytest.approx(truth, rel=0.01)
    assert b.gravity[0] == pytest.approx(g, rel=1e-3)          # the fall is a clean parabola
    assert b.speeds_in[0] == pytest.approx(math.sqrt(2 * g * 0.3), rel=0.01)


def test_restitution_cli_and_bad_file(bounce, tmp_path):
    _cfg, t, low = bounce
    p = tmp_path / "bounce.csv"
    pd.DataFrame({"t": t, "z_mm": low * 1e3}).to_csv(p, index=False)
    r = runner.invoke(app, ["identify", "restitution", str(p), "--column", "time=t",
                            "--column", "y=z_mm", "--unit", "y=mm"])
    assert r.exit_code == 0, r.output
    assert "R = 0.2" in r.output
    r = runner.invoke(app, ["identify", "restitution", str(p)])
    assert r.exit_code == 2 and "bounce.csv" in r.output and "time" in r.output
    with pytest.raises(IdentificationError):
        restitution_from_bounce(t[:500], low[:500])        # a fall without a bounce


def _block():
    """A wide, low, stiff-legged robot with plain Coulomb tips: it slides as a block."""
    return vibration_preset().replace(**{
        "command.omega_Md": 0.0, "elastic.friction": "coulomb", "body.com_x": 0.0,
        "body.com_y": 0.0, "motor.axis_x": 0.0, "motor.axis_y": 0.0, "body.height": 0.01,
        "body.width": 1.82,
        "elastic.roots": ((0.9, -0.005), (-0.9, -0.005)), "elastic.phi0": 1.55,
        "elastic.k1": 1.0, "elastic.k2": 1 / 6, "elastic.d1": 1e-4, "elastic.d2": 1e-4 / 6,
        "sim.duration": 1.0})


def test_static_friction_by_slip_slope_on_the_simulator(tmp_path):
    cfg = _block()
    angles = np.radians(np.arange(24.0, 32.01, 0.5))
    disp = []
    for a in angles:                                       # one trial per inclination
        x = simulate(slope_config(cfg, a, G))["x"].values
        disp.append(x[-1] - x[0])
    s = static_friction(angles, np.array(disp), threshold=1e-4)
    mu_s = cfg.elastic.mu_s
    assert s.mu_lo <= s.mu_hi
    # the two tips share the load a little unevenly, so the onset comes early: 0.526, -2.6 %
    assert s.mu == pytest.approx(mu_s, rel=0.04)
    assert s.mu_lo < mu_s
    p = tmp_path / "onset.csv"
    pd.DataFrame({"angle": np.degrees(angles), "x": disp}).to_csv(p, index=False)
    r = runner.invoke(app, ["identify", "friction", "--onset", str(p)])
    assert r.exit_code == 0, r.output
    assert f"mu_s = {s.mu:.4g}" in r.output
    with pytest.raises(IdentificationError, match="never slid"):
        static_friction(angles[:4], np.zeros(4))


def test_kinetic_friction_by_slide_deceleration_on_the_simulator(tmp_path):
    cfg = _block().replace(**{"sim.duration": 2.0})
    beta = math.radians(35.0)
    r = simulate(slope_config(cfg, beta, G))
    k = kinetic_friction(r.time, r["x"].values, beta, G, skip=0.2)
    assert k.mu == pytest.approx(cfg.elastic.mu_d, rel=0.01)
    assert k.acceleration == pytest.approx(G * G0 * (math.sin(beta) - 0.19 * math.cos(beta)),
                                           rel=0.02)
    # the same slide run uphill decelerates: friction still opposes the motion
    t = np.linspace(0, 1, 101)
    a = -G * G0 * (math.sin(0.1) + 0.3 * math.cos(0.1))
    x = -(0.02 * t + 0.5 * a * t * t)                        # x downhill, moving uphill
    assert kinetic_friction(t, x, 0.1, G).mu == pytest.approx(0.3, rel=1e-6)
    p = tmp_path / "slide.csv"
    pd.DataFrame({"time": r.time, "x": r["x"].values}).to_csv(p, index=False)
    out = runner.invoke(app, ["identify", "friction", "--slide", str(p), "--angle", "35",
                              "--gravity", str(G), "--skip", "0.2"])
    assert out.exit_code == 0, out.output
    assert "mu_k = 0.19" in out.output
    bad = tmp_path / "slide_bad.csv"
    pd.DataFrame({"time": [0.0, 0.2, 0.1], "x": [0, 0, 0]}).to_csv(bad, index=False)
    out = runner.invoke(app, ["identify", "friction", "--slide", str(bad)])
    assert out.exit_code == 2 and "slide_bad.csv" in out.output and "not increasing" in out.output


def test_fit_recovers_tangential_damping_from_hop_velocity():
    # N s/m, off the scan grid; hop speed falls monotonically with d_x on 0-10 N s/m with the
    # default geometry (it flattens and turns near 12 N s/m, where d_x is not identifiable)
    truth = 5.3
    base = hopping_preset()
    target = metric_value(simulate(base.replace(**{"ground.d_x": truth})), "hop.velocity")
    f = fit_parameter(base, "ground.d_x", target, "hop.velocity", bounds=(0.0, 10.0))
    assert f.value == pytest.approx(truth, abs=0.5)
    assert abs(f.residual) < 2e-6                               # m/s
    assert f.sensitivity < 0                                    # more damping, slower hop
    # the sensitivity is the local slope: it predicts a neighbour run
    near = metric_value(simulate(base.replace(**{"ground.d_x": f.value + 2.0})), "hop.velocity")
    assert near - f.simulated == pytest.approx(2.0 * f.sensitivity, rel=0.5)


def test_fit_cli_and_errors():
    r = runner.invoke(app, ["identify", "fit", "--preset", "hopping", "--key", "ground.d_x",
                            "--metric", "hop.velocity", "--target", "0.0804", "--lo", "0",
                            "--hi", "20", "--scan", "5"])
    assert r.exit_code == 0, r.output
    assert "ground.d_x = " in r.output and "sensitivity" in r.output
    r = runner.invoke(app, ["identify", "fit", "--key", "ground.nope", "--target", "1",
                            "--lo", "0", "--hi", "1"])
    assert r.exit_code == 2 and "ground.nope" in r.output
    with pytest.raises(IdentificationError, match="not known"):
        metric_value(simulate(vibration_preset().replace(**{"sim.duration": 0.1})), "speed")


def test_damping_uses_the_striking_corners_effective_mass():
    from bimodal.lab.identify import effective_normal_mass
    assert effective_normal_mass(4.32, 0.0154, 0.0) == pytest.approx(4.32)
    m_eff = effective_normal_mass(4.32, 0.0154, 0.0528)
    assert m_eff == pytest.approx(1 / (1 / 4.32 + 0.0528**2 / 0.0154))
    # the paper's d_y on that mass rebounds close to the measured 0.296
    assert contact_restitution(m_eff, 1e4, 150.2) == pytest.approx(0.309, abs=0.002)
    r = runner.invoke(app, ["identify", "damping", "--restitution", "0.296"])
    assert r.exit_code == 0, r.output
    assert "effective normal mass is 2.4 kg" in r.output and "R = 0.307" in r.output


def test_the_default_lever_arm_is_the_presets_strike():
    # STRIKE_LEVER_ARM is measured on the hopping preset: it must follow the robot's geometry
    from bimodal.lab.identify import STRIKE_LEVER_ARM
    from bimodal.model.params import hopping_preset
    from bimodal.simulation import simulate

    cfg = hopping_preset(0.132).replace(**{"sim.duration": 0.4, "sim.output_dt": 1e-4})
    r = simulate(cfg)
    k = int(np.argmax(r["corner_contacts"].values > 0))
    th = r["theta"].values[k]
    cx, cy = cfg.body.corners[0]                      # the front-bottom corner strikes
    arm = cx * math.cos(th) - cy * math.sin(th)
    assert arm == pytest.approx(STRIKE_LEVER_ARM, abs=2e-4)
