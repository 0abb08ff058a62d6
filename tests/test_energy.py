"""Energy accounting: the balance closes, losses dissipate, metrics and JSON carry it."""

import json
import math

import numpy as np
import pytest

from bimodal import hopping_preset, vibration_preset
from bimodal.analysis.energy import LOSS_VARS, energy_budget
from bimodal.core import layout as L
from bimodal.core.ground import corner_force
from bimodal.simulation import pack, simulate
from bimodal.sweep import VIBRATION_MODES

TOL = 0.01  # the 1 %


@pytest.fixture(scope="module")
def crawl():
    return simulate(vibration_preset().replace(**{"sim.duration": 20.0}))


@pytest.fixture(scope="module")
def hop():
    # a rotational hop that takes off at 1.9 s and lands (corner impacts) at 4.7 s
    cfg = hopping_preset().with_force(4.0).replace(**{"command.T_Md": 0.01,
                                                       "sim.duration": 10.0})
    return simulate(cfg)


def _check_closes(b):
    assert b.drive_work_J > 0 and b.total_loss_J > 0
    assert abs(b.residual_J) <= TOL * b.drive_work_J, b
    for name, v in b.losses.items():
        assert v >= 0.0, name  # every loss is a dissipation


def test_balance_closes_over_20_s_of_crawling(crawl):
    assert crawl.metrics().mode in VIBRATION_MODES  # vibration propulsion, no hop
    _check_closes(energy_budget(crawl))


def test_balance_closes_in_the_steady_crawl(crawl):
    # after the ramp the kinetic energy no longer changes much: input ~ losses, so the
    # test is not carried by the rotor's kinetic energy
    b = energy_budget(crawl, start=12.0)
    assert abs(b.delta_E_J) < 0.2 * b.drive_work_J
    _check_closes(b)
    assert abs(b.residual_J) <= TOL * b.total_loss_J


def test_balance_closes_over_a_hop_and_its_landing(hop):
    m = hop.metrics()
    assert m.mode == "rotational-hopping" and m.hop["landing_time"] is not None
    b = energy_budget(hop)
    _check_closes(b)
    # the landing dissipates in the corners: the dashpots and the slider both work
    assert b.losses["corner_damping"] > 0 and b.losses["corner_slide"] > 0
    assert abs(b.residual_J) <= TOL * b.total_loss_J


def test_cumulative_terms_never_decrease(hop):
    for var in [*LOSS_VARS.values(), "energy_drawn"]:
        assert np.all(np.diff(hop[var].values) >= 0.0), var


@pytest.mark.parametrize("corner", ["identified", "table-2"])
def test_every_step_of_a_strike_and_a_landing_only_loses(corner):
    # every step, not every output sample: with the identified corner (d_x = 190 N s/m) the
    # corner's touch-down at 5.24 s used to slide its anchor so that the spring held the
    # kinetic force at once, charging it with 0.2 mJ from nothing (booked as a negative
    # slide loss); now the spring-dashpot carries the force and the anchor slides as it must
    cfg = hopping_preset().with_force(4.0).replace(**{"command.T_Md": 0.01, "sim.duration": 5.6,
                                                       "sim.output_dt": 1e-4})
    if corner == "table-2":
        cfg = cfg.replace(**{"ground.k_x": 5e3, "ground.d_x": 0.5})
    r = simulate(cfg)
    assert r["corner_contacts"].values[r["time"].values > 5.0].max() > 0   # it landed
    for var in LOSS_VARS.values():
        assert np.all(np.diff(r[var].values) >= 0.0), var
    b = energy_budget(r)
    assert b.losses["corner_slide"] > 0 and b.losses["corner_damping"] > 0
    assert abs(b.residual_J) <= 0.003 * b.total_loss_J, b    # 0.57 % before issue 24's fix


def test_a_heavy_tangential_dashpot_slides_the_anchor_without_charging_the_spring():
    # the presets' corner: a touch-down at 27 mm/s along the ground gives a trial force
    # d_x v = 5.2 N above mu_es F_gy: it slips at once, with the kinetic force, and the
    # spring-dashpot carries it, the dashpot at the corner's speed relative to the anchor
    p = pack(hopping_preset()).p
    kx, dx, dt = p[L.P_KX], p[L.P_DX], 1e-4
    assert dx > 100.0
    cs = np.zeros(L.NCS)
    xe, v = 0.01, -0.0275
    fx, fy = corner_force(xe, -5e-7, v, -0.035, p, cs, dt)
    assert fy > 0 and fx == pytest.approx(p[L.P_MUED] * fy)      # Eq. 24b: sliding backward
    slip = cs[L.C_XC] - xe
    assert slip < 0.0 and -fx * slip > 0.0                      # it dissipates |F| |s|
    u = xe - cs[L.C_XC]
    assert -kx * u - dx * (v - slip / dt) == pytest.approx(fx)
    # the spring holds 1e-8 J after the step (a stretch of 2 um), not the 0.2 mJ of a spring
    # holding the kinetic force (0.25 mm)
    assert 0.5 * kx * u * u < 1e-4 * 0.5 * fx * fx / kx
    # sliding on: the anchor keeps moving the way the slip goes while the spring-dashpot
    # pushes harder than the kinetic force, and sticks once the corner stops
    for _ in range(50):
        xe += v * dt
        xc = cs[L.C_XC]
        fx, fy = corner_force(xe, -5e-7, v, -0.035, p, cs, dt)
        assert cs[L.C_SLIP] == -1.0 and cs[L.C_XC] - xc < 0.0
    xc = cs[L.C_XC]
    fx, fy = corner_force(xe, -5e-7, 0.0, -0.035, p, cs, dt)
    assert cs[L.C_SLIP] == 0.0 and cs[L.C_XC] == xc
    assert fx == pytest.approx(-kx * (xe - xc))                   # Eq. 24a again


def test_corner_slide_loss_never_decreases_with_table_2s_corner():
    cfg = hopping_preset().with_force(4.0).replace(**{"command.T_Md": 0.01, "sim.duration": 10.0,
                                                       "ground.k_x": 5e3, "ground.d_x": 0.5})
    assert np.all(np.diff(simulate(cfg)["corner_slide_loss"].values) >= 0.0)


def test_pid_electrical_energy_splits_into_copper_and_shaft():
    cfg = hopping_preset().with_force(4.0).replace(**{"command.T_Md": 0.01, "sim.duration": 3.0,
                                                       "motor.model": "pid"})
    b = energy_budget(simulate(cfg))
    _check_closes(b)
    assert b.electrical_J > b.copper_loss_J > 0
    # the copper loss of a 2 s ramp at ~0.5 A through 0.165 ohm is of the order of 0.1-1 J
    assert 0.01 < b.copper_loss_J < 10
    assert math.isfinite(b.pid_unmodelled_J)


@pytest.mark.parametrize("preset", ["crawl", "hop"])
def test_pid_rotor_carries_the_eccentric_load(preset):
    # Eq. 5 with the load T_r: the motor's torque K_T I is the torque the rotor needs, so
    # electrical energy = copper loss + drive work, and the drive work is the change of
    # the robot's energy (rotor kinetic energy included) plus the losses
    cfg = (vibration_preset().replace(**{"sim.duration": 20.0}) if preset == "crawl" else
           hopping_preset().with_force(4.0).replace(**{"command.T_Md": 0.01,
                                                        "sim.duration": 10.0}))
    b = energy_budget(simulate(cfg.replace(**{"motor.model": "pid"})))
    assert abs(b.electrical_J - b.copper_loss_J - b.drive_work_J) <= TOL * b.drive_work_J, b
    balance = b.electrical_J - b.copper_loss_J - b.delta_E_J - b.total_loss_J
    assert abs(balance) <= TOL * b.electrical_J, b
    if preset == "crawl":
        # the printed approximation T_r = 0 leaves the load's work out: 6 % over the crawl
        bn = energy_budget(simulate(cfg.replace(**{"motor.model": "pid",
                                                   "motor.rotor_load": "none"})))
        assert bn.pid_unmodelled_J > 3 * TOL * bn.drive_work_J, bn


@pytest.mark.parametrize("ground", [{"terrain.kind": "slope", "terrain.slope_deg": 5.0},
                                    {"terrain.kind": "rough", "terrain.rms": 5e-4}],
                         ids=["slope-5deg", "rough-0.5mm"])
def test_hop_on_a_profile_balances(ground):
    # the corner losses along the local normal and tangent (and the edges on the peaks):
    # a hop's strikes on a slope or on rough ground balance within 2 % of the losses
    r = simulate(hopping_preset().replace(**{"sim.duration": 4.0, **ground}))
    assert r.metrics().mode == "rotational-hopping"
    b = energy_budget(r)
    _check_closes(b)
    assert b.losses["corner_damping"] > 0 and b.losses["corner_slide"] > 0
    assert abs(b.residual_J) <= 0.02 * b.total_loss_J, b


def test_metrics_and_cost_of_transport(crawl):
    m = crawl.metrics()
    b = energy_budget(crawl)
    assert m.energy_J == b.energy_J > 0
    d = abs(crawl["x"].values[-1] - crawl["x"].values[0])
    assert m.cost_of_transport == pytest.approx(m.energy_J / d)
    cfg = crawl.config
    assert m.cost_of_transport_mgd == pytest.approx(m.energy_J / (cfg.body.M * cfg.environment.g
                                                                  * d))
    # the ideal motor has no electrical model: its energy is mechanical work
    assert math.isnan(b.electrical_J)


def test_simulate_json_has_energy(tmp_path):
    from typer.testing import CliRunner

    from bimodal.cli.app import app

    res = CliRunner().invoke(app, ["simulate", "--preset", "hopping", "--duration", "0.5",
                                   "--json"])
    assert res.exit_code == 0, res.output
    payload = json.loads(res.output)
    assert payload["energy_J"] > 0
    assert "cost_of_transport" in payload and "cost_of_transport_mgd" in payload
