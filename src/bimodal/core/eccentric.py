"""The eccentric weight's action on the body, and the body's accelerations (Eqs. 1-4, 20-22).

Two readings of Eq. 4 (``P_INERTIAL``, docs/model.md "Eccentric weight"):

- ``INERTIAL_MOMENTUM`` (default): the eccentric weight is a point mass m_e on
  the body, at the motor axis plus r_e along the absolute angle phi = theta +
  theta_M. (x, y) is the robot's CoM with that mass lumped at the axis, so the
  true CoM is (x, y) + (m_e r_e / M) u(phi). Lagrange's equations of the body
  (x, y, theta) with theta_M driven by the motor give, with s = m_e r_e,
  Omega = theta' + omega_M, u = (cos phi, sin phi), u_p = (-sin phi, cos phi):

      M C'' = F + s (Omega^2 u - Omega' u_p)
      I theta'' = tau + w x F_e - J_M omega_M' - s (theta'' (w.u) + theta'^2 (w x u))
                  - s C''.u_p

  where F, tau are the contact forces and their torque about (x, y) plus gravity
  (acting at the true CoM), F_e = s (Omega^2 u - Omega' u_p) is the force of the
  eccentric weight, w the axis offset v_M in the world frame. The system is linear
  in (x'', y'', theta''); it conserves linear and angular momentum exactly.
- ``INERTIAL_EQ4``: Eq. 4 as printed, F_M = m_e r_e omega_M^2 u with omega_M
  relative to the body and no tangential term, plus v_M x F_M - T_M in Eq. 3.

Both drop to the same equations as m_e r_e / M and theta' / omega_M go to zero
and the motor runs at constant speed.
"""

from __future__ import annotations

import math

from .jit import inline_kernel, kernel
from .layout import (
    INERTIAL_EQ4,
    P_AXX,
    P_AXY,
    P_G,
    P_GX,
    P_I,
    P_INERTIAL,
    P_JM,
    P_M,
    P_MERE,
    Q_TH,
    Q_THM,
    Q_VX,
    Q_VY,
    Q_W,
    Q_WM,
)
from .motor import centrifugal_force


@kernel
def weight_gravity_torque(s, g, g_x, ux, uy):
    """Moment about (x, y) of gravity on the eccentric weight's offset s u (N m, sign: minus)."""
    return s * (g * ux + g_x * uy)


@inline_kernel
def accelerations(p, q, fx, fy, tq, tm):
    """Body accelerations and the eccentric weight's force on the body.

    (fx, fy, tq): contact forces and their torque about (x, y), gravity excluded;
    tm: the motor torque T_M = J_M omega_M' over the step (Eq. 6), omega_M relative
    to the body. Returns (x'', y'', theta'', F_ex, F_ey).
    """
    m = p[P_M]
    inertia = p[P_I]
    s = p[P_MERE]
    g = p[P_G]
    gx = p[P_GX]
    th = q[Q_TH]
    c = math.cos(th)
    sn = math.sin(th)
    wx = p[P_AXX] * c - p[P_AXY] * sn       # v_M in the world frame
    wy = p[P_AXX] * sn + p[P_AXY] * c
    wm = q[Q_WM]
    phi = q[Q_THM] + th
    ux = math.cos(phi)
    uy = math.sin(phi)
    if p[P_INERTIAL] == INERTIAL_EQ4:
        fex, fey = centrifugal_force(wm, q[Q_THM], th, s)   # Eq. 4
        tq += wx * fey - wy * fex            # v_M x F_M in Eq. 3
        tq -= tm                             # reaction torque -T_M (Eq. 6)
        return (fx + fex) / m + gx, (fy + fey) / m - g, tq / inertia, fex, fey
    wm_dot = tm / p[P_JM]
    tq -= tm                                 # reaction torque -T_M (Eq. 6)
    w = q[Q_W]
    om = w + wm                              # absolute rate of the eccentric weight
    cw = wx * ux + wy * uy                   # w . u
    sw = wx * uy - wy * ux                   # w x u
    # gravity acts at the true CoM, (s / M) u from (x, y)
    tq -= weight_gravity_torque(s, g, gx, ux, uy)
    rx = fx + m * gx + s * (om * om * ux + wm_dot * uy)
    ry = fy - m * g + s * (om * om * uy - wm_dot * ux)
    rt = tq - s * cw * wm_dot + s * sw * wm * (2.0 * w + wm)
    # Schur complement of the 3 x 3 mass matrix [[M, 0, -s uy], [0, M, s ux], [., ., I + 2 s cw]]
    th_dd = (rt - (s / m) * (-uy * rx + ux * ry)) / (inertia + 2.0 * s * cw - s * s / m)
    x_dd = (rx + s * uy * th_dd) / m
    y_dd = (ry - s * ux * th_dd) / m
    om_dot = th_dd + wm_dot
    fex = s * (om * om * ux + om_dot * uy)
    fey = s * (om * om * uy - om_dot * ux)
    return x_dd, y_dd, th_dd, fex, fey


@kernel
def kinetic_energy(p, q):
    """Kinetic energy of body, rotor and eccentric weight (J); the body's alone under Eq. 4."""
    m = p[P_M]
    vx = q[Q_VX]
    vy = q[Q_VY]
    w = q[Q_W]
    base = 0.5 * m * (vx * vx + vy * vy) + 0.5 * p[P_I] * w * w
    if p[P_INERTIAL] == INERTIAL_EQ4:
        return base
    s = p[P_MERE]
    th = q[Q_TH]
    wm = q[Q_WM]
    om = w + wm
    phi = q[Q_THM] + th
    ux = math.cos(phi)
    uy = math.sin(phi)
    c = math.cos(th)
    sn = math.sin(th)
    wx = p[P_AXX] * c - p[P_AXY] * sn
    wy = p[P_AXX] * sn + p[P_AXY] * c
    cw = wx * ux + wy * uy
    jm = p[P_JM]
    # T = 1/2 M |C'|^2 + 1/2 (I - J_M) w^2 + 1/2 J_M Omega^2 + s Omega (C'.u_p + w (w.u))
    return (0.5 * m * (vx * vx + vy * vy) + 0.5 * (p[P_I] - jm) * w * w + 0.5 * jm * om * om
            + s * om * (-vx * uy + vy * ux + w * cw))


@kernel
def gravity_potential(p, q, x, y):
    """Gravitational energy M g y - M g_x x at the true CoM (J)."""
    m = p[P_M]
    e = m * p[P_G] * y - m * p[P_GX] * x
    if p[P_INERTIAL] == INERTIAL_EQ4:
        return e
    s = p[P_MERE]
    phi = q[Q_THM] + q[Q_TH]
    return e + s * (p[P_G] * math.sin(phi) - p[P_GX] * math.cos(phi))
