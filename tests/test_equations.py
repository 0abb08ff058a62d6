"""Each equation against hand-computed values, and the rod's invariants."""

import math

import numpy as np
import pytest

from bimodal.core import layout as L
from bimodal.core.ground import corner_force
from bimodal.core.motor import centrifugal_force, ideal_speed, motor_step
from bimodal.core.rod import apparent_mu, natural_tip, root_position, tip_force
from bimodal.model.params import Config, Elastic
from bimodal.simulation import pack

H0, PHI0, K1, K2 = 0.02, 7 * math.pi / 18, 7.2e-3, 1.2e-3


def rod_row(**elastic):
    return pack(Config(elastic=Elastic(**elastic))).rods[0].copy()


def test_eq15_natural_tip_and_root():
    th = 0.1
    rx, ry = 0.065, -0.075
    _rootx, rooty = root_position(0.01, 0.1, th, rx, ry)
    assert rooty == pytest.approx(0.1 + rx * math.sin(th) + ry * math.cos(th))
    _, ny = natural_tip(0.01, 0.1, th, rx, ry, H0, PHI0)
    assert ny == pytest.approx(0.1 + rx * math.sin(th) + ry * math.cos(th)
                               - H0 * math.sin(PHI0 + th))  # Eq. 15


def test_undeformed_rod_gives_zero_force():
    rp = rod_row()
    th = -0.05
    px = 0.0
    rootx, rooty = px + H0 * math.cos(PHI0 + th), H0 * math.sin(PHI0 + th)
    gx, gy, _b, phi1, u, _, ok = tip_force(px, rootx, rooty, th, rp, 0.0, 0.0, 0.0, math.inf)
    assert ok
    assert abs(gx) < 1e-12 and abs(gy) < 1e-12 and u < 1e-20
    assert phi1 == pytest.approx(PHI0)


def test_compressed_stuck_rod_leaning_forward_pushes_body_forward():
    rp = rod_row()
    rootx, rooty = H0 * math.cos(PHI0), H0 * math.sin(PHI0) - 2e-4  # root pressed down
    gx, gy, *_ = tip_force(0.0, rootx, rooty, 0.0, rp, 0.0, 0.0, 0.0, math.inf)
    assert gy > 0.0   # the ground pushes up
    assert gx > 0.0   # and the rod drives the body forward (+X)


@pytest.mark.parametrize("dx,dy", [(1e-4, -3e-4), (-5e-4, -1e-3), (3e-4, -2e-3), (0.0, 2e-5)])
def test_tip_force_is_gradient_of_potential(dx, dy):
    rp = rod_row()
    th = 0.02
    root = np.array([H0 * math.cos(PHI0 + th) + dx, H0 * math.sin(PHI0 + th) + dy])

    def energy(px, shift_y):
        # moving the tip up by shift_y is moving the root down by it
        _, _, _, _, u, _, _ = tip_force(px, root[0], root[1] - shift_y, th, rp, 0.1, 0, 0,
                                        math.inf)
        return u

    gx, gy, *_ = tip_force(0.0, root[0], root[1], th, rp, 0.1, 0.0, 0.0, math.inf)
    eps = 1e-8
    dudx = (energy(eps, 0.0) - energy(-eps, 0.0)) / (2 * eps)
    dudy = (energy(0.0, eps) - energy(0.0, -eps)) / (2 * eps)
    assert gx == pytest.approx(dudx, rel=1e-5, abs=1e-9)
    assert gy == pytest.approx(dudy, rel=1e-5, abs=1e-9)


@pytest.mark.parametrize("h,phi", [(0.018, 1.2), (0.015, 1.0), (0.019, 1.3)])
def test_rigid_limit_is_eqs_7_and_12(h, phi):
    rp = rod_row(rod="inextensible", k_rigid=1e10)
    th = 0.03
    chord = phi + th
    gx, gy, b, phi1, *_ = tip_force(0.0, h * math.cos(chord), h * math.sin(chord), th, rp, 0.3,
                                    0.0, 0.0, math.inf)
    c = math.acos(h / H0)
    assert b == pytest.approx(c, rel=1e-6)                       # Eq. 7: phi_2 = 2 acos(h/h0)
    assert phi1 == pytest.approx(phi + c, rel=1e-6)              # Eq. 7
    tau1, tau2 = K1 * (PHI0 - (phi + c)), K2 * 2 * c             # Eq. 11 (no rates)
    psi1 = phi + c + th
    psi2 = psi1 - 2 * c
    den = H0 / 2 * math.sin(2 * c)
    fx = (tau1 * math.cos(psi2) - tau2 * (math.cos(psi1) + math.cos(psi2))) / den   # Eq. 12a
    fy = (-tau1 * math.sin(psi2) + tau2 * (math.sin(psi1) + math.sin(psi2))) / den  # Eq. 12b
    assert gy == pytest.approx(fy, rel=1e-6)
    assert gx == pytest.approx(-fx, rel=1e-6)   # the sign of Eq. 12a (docs/model.md)


def test_eqs_14_16_apparent_friction():
    psi2 = math.radians(50.0)
    t = math.tan(psi2)
    rp = rod_row(friction="apparent")
    assert apparent_mu(0.54, psi2, 1.0, rp) == pytest.approx(0.54 / (1 + 0.54 * t))
    assert apparent_mu(0.54, psi2, -1.0, rp) == pytest.approx(0.54 / (1 - 0.54 * t))
    wedge = math.radians(65.0)  # 1 - 0.54 tan(65 deg) < 0
    assert apparent_mu(0.54, wedge, -1.0, rp) > 1e100
    capped = rod_row(friction="apparent-capped")
    assert apparent_mu(0.54, wedge, -1.0, capped) == pytest.approx(0.54)
    assert apparent_mu(0.54, psi2, -1.0, capped) == pytest.approx(0.54)
    assert apparent_mu(0.54, psi2, 1.0, capped) == pytest.approx(0.54 / (1 + 0.54 * t))
    plain = rod_row(friction="coulomb")
    assert apparent_mu(0.19, wedge, -1.0, plain) == 0.19


def test_eq4_centrifugal_force():
    fx, fy = centrifugal_force(4 * math.pi, 0.3, 0.1, 0.634 * 2.16e-3)
    f = 0.634 * 2.16e-3 * (4 * math.pi) ** 2
    assert fx == pytest.approx(f * math.cos(0.4)) and fy == pytest.approx(f * math.sin(0.4))


def test_eq6_ideal_motor_ramp():
    p = pack(Config()).p
    p[L.P_WD], p[L.P_TMD], p[L.P_JM] = 10.0, 0.002, 2.75e-4
    alpha = 0.002 / 2.75e-4
    assert ideal_speed(0.5, p) == pytest.approx(alpha * 0.5)
    assert ideal_speed(10.0, p) == 10.0
    q = np.zeros(L.NQ)
    q[L.Q_NEXTCTRL] = -1.0
    w1, tm = motor_step(0.5, alpha * 0.5, p, q, 1e-4)
    assert tm == pytest.approx(0.002)                      # T_M = J_M dw/dt = T_Md
    w1, tm = motor_step(5.0, 10.0, p, q, 1e-4)
    assert tm == 0.0 and w1 == 10.0                        # constant speed: no torque
    p[L.P_TMD] = 0.0
    assert ideal_speed(0.0, p) == 10.0                     # T_Md = 0: at speed from the start


def test_eqs_23_24_corner_contact():
    # Table 2's corner (the presets' k_x and d_x are identified: docs/identification.md)
    p = pack(Config().replace(**{"ground.k_x": 5e3, "ground.d_x": 0.5})).p
    cs = np.zeros(L.NCS)
    assert corner_force(0.0, 1e-3, 0.0, -1.0, p, cs, 1e-4) == (0.0, 0.0)
    fx, fy = corner_force(0.01, -1e-4, 0.0, -0.01, p, cs, 1e-4)
    assert fy == pytest.approx(1e4 * 1e-4 + p[L.P_DY] * 0.01)     # Eq. 23
    assert fx == 0.0 and cs[L.C_XC] == 0.01                       # anchor at first contact
    fx, fy = corner_force(0.0101, -1e-4, 0.001, 0.0, p, cs, 1e-4)
    assert fx == pytest.approx(-5e3 * 1e-4 - 0.5 * 0.001)          # Eq. 24a
    xc = cs[L.C_XC]
    fx, fy = corner_force(0.02, -1e-4, 0.1, 0.0, p, cs, 1e-4)
    assert fx == pytest.approx(-0.3 * fy)                          # Eq. 24c: slips forward
    # the slider followed: forward, so far that the spring-dashpot, the dashpot at the
    # corner's speed relative to the anchor, carries the kinetic force
    slip = cs[L.C_XC] - xc
    assert slip > 0.0
    assert -5e3 * (0.02 - cs[L.C_XC]) - 0.5 * (0.1 - slip / 1e-4) == pytest.approx(fx)
    fx, fy = corner_force(0.02, -1e-4, 0.0, 10.0, p, cs, 1e-4)     # pulling: no force
    assert (fx, fy) == (0.0, 0.0) and cs[L.C_ON] == 0.0
    assert cs[L.C_PRESSED] == 1.0                                  # ... though pressed in


def test_ideal_motor_braking_phase():
    p = pack(Config()).p
    p[L.P_WD], p[L.P_TMD], p[L.P_JM], p[L.P_TBRAKE] = 10.0, 0.002, 2.75e-4, 3.0
    alpha = 0.002 / 2.75e-4
    assert ideal_speed(2.9, p) == 10.0
    assert ideal_speed(3.5, p) == pytest.approx(10.0 - alpha * 0.5)
    assert ideal_speed(10.0, p) == 0.0


def test_eqs_17_19_slip_moves_tip_to_the_friction_balance():
    from bimodal.core.tip_contact import slip_tip

    rp = rod_row(friction="coulomb")
    mu_d = 0.19
    # a root pressed straight down: the compressed rod pushes its stuck tip backward
    rootx, rooty = H0 * math.cos(PHI0), H0 * math.sin(PHI0) - 3e-3
    gx, gy, b, phi1, u0, psi2, _ = tip_force(0.0, rootx, rooty, 0.0, rp, 0.1, 0.0, 0.0, math.inf)
    assert gx > 0.54 * gy > 0            # slip backward (Sec. 3.2.4, case i)
    p, moved, gx1, gy1, b1, _phi11, u1, ok, _ = slip_tip(
        0.0, -1.0, mu_d, rootx, rooty, 0.0, rp, 0.0, 0.0, math.inf, 1e-6, -1.0,
        gx, gy, b, phi1, u0, psi2)
    assert ok and moved and p < 0.0
    # Eq. 17: the balance -G_x + mu_d N = 0 lies within the solver's 1 nm of the tip found

    def balance(q):
        g = tip_force(q, rootx, rooty, 0.0, rp, b1, 0.0, 0.0, math.inf)
        return -g[0] + mu_d * g[1]

    assert abs(-gx1 + mu_d * gy1) < 1e-7
    assert balance(p - 2e-9) * balance(p + 2e-9) < 0.0
    # Eq. 19: the energy released pays for the friction work along the way
    ps = np.linspace(p, 0.0, 201)
    n = [tip_force(q, rootx, rooty, 0.0, rp, b, 0.0, 0.0, math.inf)[1] for q in ps]
    work = mu_d * np.trapezoid(n, ps)
    assert u0 > u1 + 0.999 * work


def test_any_number_of_rods(vib):
    cfg = vib.replace(**{"elastic.roots": [[0.06, -0.0642], [0.0, -0.0642], [-0.06, -0.0642]],
                         "sim.duration": 3.0})
    r = simulate_cfg(cfg)
    assert r.n_rods == 3
    assert r["N"].values[0].sum() == pytest.approx(cfg.body.M * cfg.environment.g, rel=1e-8)
    assert r.metrics().velocity_x > 0


def simulate_cfg(cfg):
    from bimodal.simulation import simulate

    return simulate(cfg)
