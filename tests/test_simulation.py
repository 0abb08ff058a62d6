"""Whole-run invariants: rest, energy, momentum, determinism, divergence, files."""

import numpy as np
import pytest

from bimodal.model.params import G0, hopping_preset
from bimodal.simulation import SimulationDiverged, simulate, static_equilibrium
from bimodal.simulation.result import load_result


def motor_off(cfg, **kw):
    return cfg.replace(**{"command.omega_Md": 0.0, **kw})


@pytest.mark.parametrize("g", [7.5e-4, 1.25e-3, 1.5e-3])
def test_robot_at_rest_stays_at_rest(vib, g):
    cfg = motor_off(vib, **{"environment.gravity": g, "sim.duration": 5.0})
    r = simulate(cfg)
    vx = r["vx"].values
    vy = r["vy"].values
    assert np.abs(vx).max() < 1e-8 and np.abs(vy).max() < 1e-8     # drift far below 0.01 mm/s
    assert (r["contact"].values == 1).all()                          # tips stay stuck
    assert r.metrics().mode == "stationary"


def test_static_equilibrium_balances_weight(vib):
    eq = static_equilibrium(vib)
    r = simulate(motor_off(vib, **{"sim.duration": 0.01}))
    n = r["N"].values[0]
    assert n.sum() == pytest.approx(vib.body.M * 1.25e-3 * G0, rel=1e-8)
    assert r["F_f"].values[0].sum() == pytest.approx(0.0, abs=1e-10)
    assert eq["y"] < 0.075 + 0.02 * np.sin(np.radians(70))  # rods compressed, not just touching


@pytest.mark.parametrize("height", [1e-3, 1e-2, 0.1])
@pytest.mark.parametrize("dt", [1e-4, 2.5e-5])
def test_motor_off_drop_never_gains_energy_and_lands_on_its_rods(vib, dt, height):
    cfg = motor_off(vib, **{"sim.drop_height": height, "sim.duration": 60.0, "sim.dt": dt,
                            "sim.output_dt": 1e-2})
    r = simulate(cfg)
    e = r["energy"].values
    drop = vib.body.M * vib.environment.g * height
    losses = r["friction_work"].values.sum(axis=1)
    # energy never rises above what it was at any earlier time, beyond 0.2% of the drop energy
    assert (e - np.minimum.accumulate(e)).max() < 2e-3 * drop
    # mechanical energy plus counted friction losses never exceeds the start
    assert (e + losses - e[0]).max() < 2e-3 * drop
    assert e[-1] < e[0]                                      # it lost energy
    # it ends on its rods, at the static equilibrium height (docs/model.md, "landing")
    assert r["corner_contacts"].values[-1] == 0
    assert abs(r["y"].values[-1] - static_equilibrium(cfg)["y"]) < 1e-3


def test_momentum_in_flight_changes_only_by_motor_force(vib):
    cfg = vib.replace(**{"environment.gravity": 0.0, "sim.drop_height": 0.05,
                         "sim.duration": 0.5, "sim.output_dt": 1e-4, "command.T_Md": 0.05})
    r = simulate(cfg)
    assert (r["contact"].values == 0).all()
    m = cfg.body.M
    dt = cfg.sim.dt
    fx = r["F_Mx"].values
    fy = r["F_My"].values
    px = m * r["vx"].values
    py = m * r["vy"].values
    assert np.allclose(np.diff(px), fx[:-1] * dt, rtol=1e-9, atol=1e-15)
    assert np.allclose(np.diff(py), fy[:-1] * dt, rtol=1e-9, atol=1e-15)


def test_repeat_is_bit_identical(vib):
    cfg = vib.replace(**{"sim.duration": 4.0})
    a = simulate(cfg).data
    b = simulate(cfg).data
    for name in a.data_vars:
        assert np.array_equal(a[name].values, b[name].values), name


def test_divergence_reports_time_and_keeps_partial_result():
    # a far too stiff ground for a huge step: the first corner strike creates energy
    cfg = hopping_preset().replace(**{"sim.dt": 5e-3, "ground.k_y": 1e8, "command.T_Md": 1.0,
                                      "sim.duration": 3.0})
    with pytest.raises(SimulationDiverged) as exc:
        simulate(cfg)
    msg = str(exc.value)
    assert "t = " in msg and "smaller time step" in msg
    part = exc.value.result
    assert len(part.time) > 0 and part.time[-1] <= exc.value.time


@pytest.mark.parametrize("suffix", [".nc", ".csv"])
def test_save_and_load_round_trip(vib, tmp_path, suffix):
    r = simulate(vib.replace(**{"sim.duration": 1.0}))
    p = r.save(tmp_path / f"run{suffix}")
    back = load_result(p)
    assert back.config == r.config
    for name in ("x", "y", "theta", "tip_x", "N", "contact", "omega_M"):
        np.testing.assert_array_equal(back[name].values, r[name].values)
    df = back.to_dataframe()
    assert {"x", "tip_x_0", "tip_x_1", "contact_1"} <= set(df.columns)
