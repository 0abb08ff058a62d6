"""The stepping API: pieces equal one run bit for bit; seeds, snapshots and commands."""

import math

import numpy as np
import pytest

from bimodal import ConfigError, hopping_preset, vibration_preset
from bimodal.simulation import simulate
from bimodal.simulation.simulator import MotorCommand, Simulator


def _assert_identical(a, b):
    assert list(a.data.data_vars) == list(b.data.data_vars)
    np.testing.assert_array_equal(a.time, b.time)
    for name in a.data.data_vars:
        np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)


@pytest.mark.parametrize("model", ["ideal", "pid"])
def test_hundred_steps_equal_one_run(model):
    cfg = vibration_preset().replace(**{"motor.model": model, "sim.duration": 20.0})
    whole = simulate(cfg)
    sim = Simulator(cfg)
    for _ in range(100):
        sim.step(0.2)
    pieces = sim.result()
    assert len(pieces.time) == len(whole.time) == 20001
    _assert_identical(whole, pieces)


def test_uneven_pieces_equal_one_run():
    # pieces that are not whole output samples (stride 10 steps, pieces of 7 and 13 steps)
    cfg = hopping_preset().replace(**{"sim.duration": 1.0})
    whole = simulate(cfg)
    sim = Simulator(cfg)
    while sim.state.step < 10000:
        sim.step(min(7e-4, (10000 - sim.state.step) * 1e-4))
        if sim.state.step < 10000:
            sim.step(min(13e-4, (10000 - sim.state.step) * 1e-4))
    _assert_identical(whole, sim.result())


def test_seed_is_deterministic():
    cfg = vibration_preset()
    a, b, c = Simulator(cfg), Simulator(cfg), Simulator(cfg)
    a.reset(seed=7)
    b.reset(seed=7)
    c.reset(seed=8)
    for s in (a, b, c):
        s.step(2.0)
    _assert_identical(a.result(), b.result())
    assert a.state.x != c.state.x


def test_restored_state_reproduces_the_run():
    cfg = hopping_preset().with_force(4.0).replace(**{"command.T_Md": 0.003})
    sim = Simulator(cfg)
    sim.step(3.0)
    snap = sim.state.copy()
    sim.step(2.0, MotorCommand(F_Md=6.0, T_Md=0.004))
    first = sim.result()
    other = Simulator(cfg)
    other.reset(state=snap)
    assert other.t == 3.0
    other.step(2.0, MotorCommand(F_Md=6.0, T_Md=0.004))
    again = other.result()
    tail = first.data.sel(time=slice(3.0, None))
    for name in first.data.data_vars:
        np.testing.assert_array_equal(tail[name].values, again[name].values, err_msg=name)


def test_a_reset_to_a_state_reuses_the_packed_ground(monkeypatch, tmp_path):
    # a profile's terrain tables are packed once per Simulator and config (the stall probes
    # reset one Simulator to a state again and again); its runs are a fresh Simulator's
    import bimodal.simulation.simulator as simulator_module
    from bimodal.model.terrain import write_profile_csv

    x = np.linspace(-1.0, 2.0, 3001)
    write_profile_csv(tmp_path / "g.csv", x, 0.002 * np.sin(40.0 * x))
    cfg = hopping_preset().with_force(6.0).replace(**{
        "terrain.kind": "profile", "terrain.file": str(tmp_path / "g.csv"),
        "command.T_Md": 0.132})
    packs = []
    real = simulator_module.pack
    monkeypatch.setattr(simulator_module, "pack", lambda c: packs.append(1) or real(c))
    sim = Simulator(cfg)
    sim.step(1.0)
    snap = sim.state.copy()
    runs = []
    for _ in range(2):
        sim.reset(state=snap)
        sim.step(2.0)
        runs.append(sim.result())
    assert len(packs) == 1
    fresh = Simulator(cfg)
    fresh.reset(state=snap)
    fresh.step(2.0)
    assert len(packs) == 2
    for r in runs:
        _assert_identical(fresh.result(), r)
    sim.reset(seed=3)   # another phase: another config, packed again
    assert len(packs) == 3


def test_snapshot_is_a_copy():
    sim = Simulator(vibration_preset())
    snap = sim.state
    sim.step(0.5)
    assert snap.t == 0.0 and sim.state.t == 0.5
    with pytest.raises(ValueError):
        snap.q[0] = 1.0  # read-only


def test_a_state_of_another_robot_or_not_finite_is_refused_by_reset():
    # a 2-rod snapshot in a 3-rod simulator read the core's rows out of range: it "diverged"
    import dataclasses

    cfg = vibration_preset()
    snap = Simulator(cfg).state
    r = cfg.elastic.roots
    three = Simulator(cfg.replace(**{"elastic.roots": [list(r[0]), list(r[1]), [0.0, -0.075]]}))
    with pytest.raises(ConfigError, match=r"rods has shape \(2, 21\).*2 rods; this config has 3"):
        three.reset(state=snap)
    with pytest.raises(ConfigError, match=r"state = str .*SimState"):
        three.reset(state="x")
    sim = Simulator(cfg)
    for name in ("q", "rods", "corners", "motor"):
        bad = np.array(getattr(snap, name))
        bad.flat[0] = np.nan
        with pytest.raises(ConfigError, match=rf"state\.{name} holds a NaN"):
            sim.reset(state=dataclasses.replace(snap, **{name: bad}))
    assert np.array_equal(sim.reset(state=snap).q, snap.q)


@pytest.mark.parametrize("model", ["ideal", "pid"])
def test_commands_change_the_speed(model):
    cfg = hopping_preset().with_force(4.0).replace(**{"command.T_Md": 0.005,
                                                       "motor.model": model})
    sim = Simulator(cfg)
    w4 = cfg.command.omega_Md
    sim.step(5.0)  # the ramp takes J_M omega / T_Md = 4.2 s
    assert sim.state.omega_M == pytest.approx(w4, rel=0.02)
    lower = MotorCommand(omega_Md=0.5 * w4, T_Md=0.005)
    sim.step(3.0, lower)  # brake at T_Md for J_M omega / (2 T_Md) = 2.1 s, then hold
    assert sim.state.omega_M == pytest.approx(0.5 * w4, rel=0.02)
    sim.step(3.0, MotorCommand(brake=True, T_Md=0.005))  # 2.1 s to rest
    assert abs(sim.state.omega_M) < 0.02 * w4
    ramp = sim.result()
    # the ideal motor's reaction torque never exceeds T_Md (no jumps in speed)
    if model == "ideal":
        assert np.abs(ramp["T_react"].values).max() <= 0.005 * (1 + 1e-9)


def test_bad_commands_name_the_field():
    with pytest.raises(ConfigError, match=r"MotorCommand\.T_Md = -1"):
        MotorCommand(omega_Md=10.0, T_Md=-1)
    with pytest.raises(ConfigError, match="omega_Md or F_Md"):
        MotorCommand(T_Md=0.01)
    with pytest.raises(ConfigError, match="duration"):
        Simulator(vibration_preset()).step(math.nan)
    # brake="no" is a truthy string: it braked
    with pytest.raises(ConfigError, match=r"MotorCommand\.brake = 'no'.*True or False"):
        MotorCommand(F_Md=2.0, brake="no")
    with pytest.raises(TypeError, match="command must be a MotorCommand"):
        Simulator(vibration_preset()).step(0.01, "F_Md=2")


def test_a_command_may_be_a_dict_of_its_fields():
    cfg = hopping_preset()
    a, b = Simulator(cfg), Simulator(cfg)
    a.step(0.3, MotorCommand(F_Md=2.0, T_Md=0.003))
    b.step(0.3, {"F_Md": 2.0, "T_Md": 0.003})
    assert np.array_equal(a.state.q, b.state.q)
    with pytest.raises(ConfigError, match=r"MotorCommand\.F_Md = -1"):
        b.step(0.1, {"F_Md": -1})
