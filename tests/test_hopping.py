"""Rotational hopping at the conditions of Sec. 4.2 (Fig. 13 and 15), default geometry."""

import math

import numpy as np
import pytest

from bimodal.analysis import analyse
from bimodal.analysis.paper import CLAIMS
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


def test_hop_velocity_linear_in_torque(hops):
    v = np.array([hops[T]["velocity"] for T in TORQUES])
    assert (np.diff(v) > 0).all()
    fit = np.polyfit(TORQUES, v, 1)
    resid = v - np.polyval(fit, TORQUES)
    r2 = 1 - (resid**2).sum() / ((v - v.mean()) ** 2).sum()
    assert CLAIMS["hop_velocity_linear"].holds(r2)


def test_contact_angle_55_to_56_deg(hops):
    for T in TORQUES:
        assert CLAIMS["contact_angle"].holds(hops[T]["contact_angle_deg"]), T


def test_first_edge_contact_about_028_s(hops):
    assert CLAIMS["contact_time"].holds(hops[0.132]["contact_time"])


@pytest.mark.xfail(strict=True, reason="documented gap (docs/model.md, 'Before and after'):"
                   " the model's hop angle is 71-74 deg, the paper's 77.3 deg +- 3.1%")
def test_hop_angle_773_deg(hops):
    for T in TORQUES:
        assert CLAIMS["hop_angle"].holds(hops[T]["angle_deg"]), (T, hops[T]["angle_deg"])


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
