"""The physics corrections of docs/model.md: a corner that keeps sliding (Eq. 24), an eccentric
weight that conserves momentum (Eq. 4 generalised), and the accuracy guard on sim.dt."""

import math

import numpy as np
import pytest

from bimodal.core import layout as L
from bimodal.core.integrator import run
from bimodal.model.params import Config, hopping_preset
from bimodal.simulation import accuracy_warnings, pack, simulate

# --- corner slider (Eq. 24) -------------------------------------------------------


def _sliding_body(v0, tilt=0.0):
    """A level body on its two bottom corners (the rod roots on the top face, so no rod
    touches), sliding at v0; motor off. Returns (time, vx, corners in contact)."""
    cfg = Config().replace(**{"elastic.roots": [[0.0, 0.075]], "command.omega_Md": 0.0,
                              "environment.gravity": 1.25e-3})
    inp = pack(cfg)
    lowest = min(cx * math.sin(tilt) + cy * math.cos(tilt) for cx, cy in cfg.body.corners)
    g = cfg.environment.g
    q = np.zeros(L.NQ)
    touching = 2 if tilt == 0.0 else 1
    q[L.Q_Y] = -lowest - cfg.body.M * g / (touching * cfg.ground.k_y)  # resting on the springs
    q[L.Q_TH] = tilt
    q[L.Q_VX] = v0
    q[L.Q_TLIFT] = -1.0
    q[L.Q_NEXTCTRL] = -1.0
    rs = np.zeros((1, L.NRS))
    cs = np.zeros((4, L.NCS))
    n = 20000
    out = np.zeros((n + 1, L.NO_BASE + L.NOR))
    rows, status, _ = run(inp.p, inp.rods, inp.corners, inp.prof, q, rs, cs, n, 1, out)
    assert status == L.ST_OK
    return cfg, out[:rows]


def test_a_sliding_body_decelerates_at_the_coulomb_rate():
    cfg, out = _sliding_body(0.02)
    t, vx, nc = out[:, L.O_T], out[:, L.O_VX], out[:, L.O_NCORNER]
    sliding = (vx > 1e-3) & (nc == 2) & (t > 0.05)          # after the landing transient
    assert sliding.sum() > 1000
    slope = np.polyfit(t[sliding], vx[sliding], 1)[0]
    expected = -cfg.ground.mu_ed * cfg.environment.g         # mu_ed M g / M
    assert slope == pytest.approx(expected, rel=1e-3)
    # and the ground force is kinetic friction at every sliding sample
    ratio = -out[sliding, L.O_GFX] / out[sliding, L.O_GFY]
    assert np.allclose(ratio, cfg.ground.mu_ed, rtol=1e-9)


def test_a_body_on_one_corner_slides_at_the_kinetic_force():
    cfg, out = _sliding_body(-0.02, tilt=0.02)    # tilted: the rear-bottom corner touches
    cx, cy = cfg.body.corners[3]
    th, w = out[:, L.O_TH], out[:, L.O_W]
    vxe = out[:, L.O_VX] - w * (cx * np.sin(th) + cy * np.cos(th))
    one = np.flatnonzero(out[:, L.O_NCORNER] == 1)
    assert one.size > 100
    ratio = np.abs(out[one, L.O_GFX]) / out[one, L.O_GFY]
    kinetic = np.isclose(ratio, cfg.ground.mu_ed, rtol=1e-9)
    onset = one[np.argmax(kinetic)]
    # from the slip onset until its velocity reverses the corner carries mu_ed F_gy
    # the first contact, from the onset until the corner lets go or its velocity reverses
    after = np.arange(onset, out.shape[0])
    stop = np.flatnonzero((out[after, L.O_NCORNER] != 1) | (vxe[after] >= 0))
    run_ = after[: stop[0]] if stop.size else after
    assert run_.size > 50
    assert np.isclose(np.abs(out[run_, L.O_GFX]) / out[run_, L.O_GFY], cfg.ground.mu_ed,
                      rtol=1e-9).all()


def test_the_striking_corner_keeps_kinetic_friction_while_it_slides():
    cfg = hopping_preset(0.132).replace(**{"sim.duration": 1.0, "sim.stop_after_hop": 0.1,
                                           "sim.output_dt": 1e-4})
    r = simulate(cfg)
    d = r.data
    fx, fy, nc = d["F_gx"].values, d["F_gy"].values, d["corner_contacts"].values
    # velocity of the front-bottom corner (index 0), which strikes
    cx, cy = cfg.body.corners[0]
    th, w = d["theta"].values, d["omega"].values
    oy = cx * np.sin(th) + cy * np.cos(th)
    vxe = d["vx"].values - w * oy
    on = (nc == 1) & (fy > 0)
    idx = np.flatnonzero(on)
    assert idx.size > 200   # a contact phase to check: 25.6 ms (256 samples) for this robot
    ratio = np.abs(fx[idx]) / fy[idx]
    kinetic = np.isclose(ratio, cfg.ground.mu_ed, rtol=1e-9)
    first = idx[np.argmax(kinetic)]                          # the slip onset
    # from the onset on, the corner slides backward without reversing until it lets go ...
    later = idx[idx >= first]
    assert (vxe[later] < 0).all()
    # ... and every such sample carries exactly mu_ed F_gy (the transition sample excepted)
    assert np.isclose(np.abs(fx[later]) / fy[later], cfg.ground.mu_ed, rtol=1e-9).sum() \
        >= later.size - 1


def test_literal_eq24_gives_the_same_hop():
    base = hopping_preset(0.132).replace(**{"sim.duration": 1.0, "sim.stop_after_hop": 0.1})
    a = simulate(base).metrics().hop
    b = simulate(base.replace(**{"ground.corner_slip": "literal"})).metrics().hop
    for k in ("angle_deg", "velocity", "contact_angle_deg"):
        assert b[k] == pytest.approx(a[k], rel=1e-3), k


# --- eccentric weight (Eq. 4) -------------------------------------------------------

PHASES = 2 * np.pi * np.arange(16) / 16


def _free_float(phase, **kw):
    cfg = hopping_preset(0.132).replace(**{"environment.gravity": 0.0, "sim.drop_height": 0.5,
                                           "sim.duration": 1.5, "sim.output_dt": 1e-4,
                                           "motor.theta_M0": float(phase), **kw})
    r = simulate(cfg)
    assert (r["contact"].values == 0).all() and (r["corner_contacts"].values == 0).all()
    return cfg, r


def _mean_velocity_over_revolutions(cfg, r):
    """Mean CoM velocity over the whole revolutions of the eccentric weight's absolute angle
    (the body turns too) after the ramp (m/s)."""
    t = r.time
    phi = r["theta"].values + r["theta_M"].values
    i0 = int(np.searchsorted(t, cfg.ramp_time))
    turns = (phi - phi[i0]) / (2 * np.pi)
    i1 = int(np.searchsorted(turns, math.floor(turns[-1])))
    dx = r["x"].values[i1] - r["x"].values[i0]
    dy = r["y"].values[i1] - r["y"].values[i0]
    return math.hypot(dx, dy) / (t[i1] - t[i0])


def _angular_momentum(cfg, r):
    """Total angular momentum about the origin of body, rotor and eccentric weight, from the
    Lagrangian of docs/model.md. Symplectic Euler's v_n+1 is the velocity over [t_n, t_n+1],
    so the velocity at t_n is the mean of the two samples around it (output_dt = dt)."""
    d = r.data

    def mid(a):
        return 0.5 * (a[:-1] + a[1:])

    vx, vy, w = mid(d["vx"].values), mid(d["vy"].values), mid(d["omega"].values)
    x, y, th = d["x"].values[:-1], d["y"].values[:-1], d["theta"].values[:-1]
    thm, wm = d["theta_M"].values[:-1], d["omega_M"].values[:-1]
    M, I, J = cfg.body.M, cfg.body.I, cfg.motor.J_M
    s = cfg.motor.m_e * cfg.motor.r_e
    ax, ay = cfg.motor_axis
    phi = th + thm
    ux, uy = np.cos(phi), np.sin(phi)
    cw = (ax * np.cos(th) - ay * np.sin(th)) * ux + (ax * np.sin(th) + ay * np.cos(th)) * uy
    om = w + wm
    px, py = M * vx - s * om * uy, M * vy + s * om * ux
    p_theta = I * w + J * wm + s * (-vx * uy + vy * ux) + s * cw * (w + om)
    return x * py - y * px + p_theta


@pytest.mark.parametrize("phase", PHASES)
def test_free_floating_robot_conserves_momentum(phase):
    cfg, r = _free_float(phase)
    assert _mean_velocity_over_revolutions(cfg, r) < 0.05e-3
    L_total = _angular_momentum(cfg, r)
    assert np.abs(L_total).max() < 5e-3 * cfg.motor.J_M * cfg.command.omega_Md


def test_eq4_as_printed_drifts():
    cfg, r = _free_float(0.0, **{"motor.inertial_force": "eq4"})
    assert _mean_velocity_over_revolutions(cfg, r) > 2e-3          # about 4.4 mm/s


# --- accuracy guard ----------------------------------------------------------------

def test_a_step_above_the_tested_range_warns():
    assert accuracy_warnings(Config()) == []
    msgs = accuracy_warnings(Config().replace(**{"sim.dt": 1e-3}))
    assert len(msgs) == 1 and "sim.dt = 0.001 s" in msgs[0] and "2.5e-05 to 0.0001 s" in msgs[0]
