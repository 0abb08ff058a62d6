"""Rotational hopping at the conditions of Sec. 4.2 (Fig. 13 and 15), hopping preset: single
runs from phase 0 and their convergence. The paper's claims are checked on ensemble means in
tests/test_paper_claims.py."""

import math

import numpy as np
import pytest

from bimodal.analysis import analyse
from bimodal.model.params import hopping_preset
from bimodal.simulation import simulate

TORQUES = (0.0526, 0.0789, 0.105, 0.132)


def hop_of(T, **kw):
    cfg = hopping_preset(T).replace(**{"sim.duration": 1.5, "sim.stop_after_hop": 0.1, **kw})
    m = analyse(simulate(cfg))
    assert m.mode == "rotational-hopping", (T, m.mode)
    return m.hop


@pytest.fixture(scope="module")
def hops():
    return {T: hop_of(T) for T in TORQUES}


def test_hop_velocity_rises_with_torque(hops):
    v = np.array([hops[T]["velocity"] for T in TORQUES])
    assert (np.diff(v) > 0).all()


def test_hop_angle_is_nearly_constant(hops):
    a = [hops[T]["angle_deg"] for T in TORQUES]
    assert max(a) - min(a) < 8.0


def test_hop_velocity_components_and_angle_agree(hops):
    for h in hops.values():
        assert h["velocity"] == pytest.approx(math.hypot(h["vx"], h["vy"]))
        assert h["angle_deg"] == pytest.approx(math.degrees(math.atan2(h["vy"], h["vx"])))
        assert h["time"] > h["contact_time"] > 0


@pytest.mark.parametrize("T", [0.0526, 0.132])
def test_hop_metrics_converge_in_dt(hops, T):
    fine = hop_of(T, **{"sim.dt": 5e-5})
    for k in ("velocity", "angle_deg", "contact_angle_deg", "contact_time", "time"):
        assert fine[k] == pytest.approx(hops[T][k], rel=0.01), k


@pytest.mark.parametrize("T", [0.0526, 0.132])
def test_pid_motor_follows_ideal_ramp(hops, T):
    cfg = hopping_preset(T).replace(**{"sim.duration": 1.5, "sim.stop_after_hop": 0.1,
                                       "motor.model": "pid"})
    r = simulate(cfg)
    m = analyse(r)
    assert m.mode == "rotational-hopping"
    for k in ("velocity", "angle_deg", "contact_angle_deg", "contact_time"):
        assert m.hop[k] == pytest.approx(hops[T][k], rel=0.05), k
    # the speed tracks the ideal ramp within 5% of omega_Md until the strike
    t = r.time
    ideal = np.minimum(T / cfg.motor.J_M * t, cfg.command.omega_Md)
    before = t < m.hop["contact_time"]
    err = np.abs(r["omega_M"].values[before] - ideal[before]).max()
    assert err < 0.05 * cfg.command.omega_Md


def test_run_goes_on_after_the_hop():
    cfg = hopping_preset(0.132).replace(**{"sim.duration": 16.0})
    m = analyse(simulate(cfg))
    h = m.hop
    assert h["apex_reached"] and h["landing_time"] is not None
    assert h["landing_time"] > h["time"]
