"""The force balance of the body at rest, for the static equilibrium (docs/model.md).

The same contact routines as the dynamics, evaluated with no velocities and no
damping: planted rod tips (Eq. 12 through :func:`~.rod.tip_force`), the corners'
normal springs (Eq. 23 through :func:`~.ground.corner_normal_force`), gravity at
the true CoM (:func:`~.eccentric.weight_gravity_torque`) and the moment of each
force about the CoM (:func:`~.wrench.moment`). The typed layer solves the balance
by Newton's method; a contact law changed in the core is changed here too.
"""

from __future__ import annotations

import math

from .eccentric import weight_gravity_torque
from .ground import corner_depth, corner_normal_force
from .jit import kernel
from .layout import INERTIAL_EQ4, P_INERTIAL, P_M, P_MERE, R_RX, R_RY
from .rod import root_position, tip_force
from .terrain import height, surface
from .wrench import moment


@kernel
def rest_wrench(p, rp, corners, x, y, th, thm, g, g_x, tip_rod, tip_px, b_guess, b_out, prof):
    """Net force and moment about the CoM on the body at rest at (x, y, th).

    Gravity (g along -Y, g_x along +X, m/s^2) acts with the eccentric weight at
    motor angle ``thm``; rod ``tip_rod[k]`` has its tip planted on the ground profile
    (p, prof) at x = tip_px[k] (at (tip_px[k], 0) on flat ground), bent from the knee
    guess ``b_guess``; the knee angles found go to ``b_out``. On a slope the tips'
    friction holds the body (the solve does not test the friction cone).
    Returns (F_x, F_y, torque, ok); ok is False when a rod's shape is impossible.
    """
    fx = p[P_M] * g_x
    fy = -p[P_M] * g
    tq = 0.0
    for k in range(tip_rod.shape[0]):
        i = tip_rod[k]
        px = tip_px[k]
        rootx, rooty = root_position(x, y, th, rp[i, R_RX], rp[i, R_RY])
        py = height(px, p, prof)
        gx, gy, b, _phi1, _u, _psi2, ok = tip_force(px, rootx, rooty - py, th, rp[i],
                                                    b_guess[i], 0.0, 0.0, math.inf)
        if not ok:
            return fx, fy, tq, False
        b_out[i] = b
        fx += gx                                   # Eqs. 1-3 at rest
        fy += gy
        tq += moment(gx, gy, px - x, py - y)
    c = math.cos(th)
    s = math.sin(th)
    for j in range(corners.shape[0]):
        # a heavy robot rests on its corners too (Eq. 23, static part)
        ox = corners[j, 0] * c - corners[j, 1] * s
        oy = corners[j, 0] * s + corners[j, 1] * c
        h, dh, d2h = surface(x + ox, p, prof)
        gn, _c, nx, ny, gcurv = corner_depth(x + ox, y + oy, h, dh, d2h)
        if gn < 0.0:
            # Eq. 23 along the local normal, with the curvature part of the spring's gradient
            fc = corner_normal_force(gn, 0.0, p)
            fcx = fc * nx + fc * gcurv
            fcy = fc * ny
            fx += fcx
            fy += fcy
            tq += moment(fcx, fcy, ox, oy)
    if p[P_INERTIAL] != INERTIAL_EQ4:
        # gravity acts at the true CoM, m_e r_e / M along the eccentric weight
        phi = thm + th
        tq -= weight_gravity_torque(p[P_MERE], g, g_x, math.cos(phi), math.sin(phi))
    return fx, fy, tq, True
