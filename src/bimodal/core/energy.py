"""Energy bookkeeping inside the kernel: the drive's work and every dissipation, per step.

The integrator calls these once per step with the same discretization it uses
for the motion, so the cumulative sums (state slots ``Q_EMOTOR`` ... ``Q_LCSLIDE``)
can be checked against the recorded energy ``O_ENERGY`` (docs/energy.md):

    E(t) - E(0) = W_drive - (rod damping + tip friction + corner dashpots + corner sliders)

- **Drive torque** Q_M: the generalized force on theta_M that the Lagrangian of
  :mod:`.eccentric` (momentum model) needs to follow the rotor's motion,

      Q_M = J_M (theta'' + omega_M') + s (C''.u_p + theta'' (w.u) + theta'^2 (w x u)
            + g cos(phi) + g_x sin(phi))

  with s = m_e r_e. Its power Q_M omega_M is the net work of the motor's torque
  pair (the rotor gets +Q_M, the body -Q_M). The kernel's T_M = J_M omega_M' (Eq. 6)
  is only the first part; the rest is the eccentric weight's gravity and inertial
  load on the rotor.
- **Rod joints** (Eq. 11): the implicit dampers dissipate (d_j / dt) (Delta phi_j)^2
  per step (the incremental potential of :mod:`.rod`); a rod that leaves the ground
  releases its elastic energy, which is counted as lost (it is not given back).
- **Tip slips** (Eq. 17): the massless rod's work-energy balance over the step. What the
  body did on the rod (W, the work of the rod's force and moment of step n-1 on the
  body's mean velocity over the step, as the integrator applies them) and the rod did
  not store is dissipated: W - (U_n - U_n-1), the dampers' part above, the rest the tip's
  friction. The friction force after the slip times the distance misses most of what a
  break from stick releases (the quasi-static tip jumps up to a millimetre in one step).
- **Corners** (Eqs. 23-24): dashpots d_y v_y^2 dt and d_x v_x^2 dt while sticking;
  when the slider moves its anchor, the spring energy that move lets go at the
  current pose is dissipated (about -f Delta x_c; the onset of a slip drops the
  force from the static to the kinetic value at once); a corner that leaves the
  ground releases its spring energy.
"""

from __future__ import annotations

import math

from numba import njit

from .ground import VERTEX_VREG, body_extent, corner_depth, corner_energy, vertex_depth
from .layout import (
    C_ON,
    C_SLIP,
    C_XC,
    CONTACT_AIR,
    INERTIAL_EQ4,
    O_ECOPPER,
    O_EDRAWN,
    O_EELEC,
    O_EMOTOR,
    O_LCDAMP,
    O_LCSLIDE,
    O_LFNEG,
    O_LFRIC,
    O_LROD,
    P_AXX,
    P_AXY,
    P_DX,
    P_DY,
    P_G,
    P_GX,
    P_INERTIAL,
    P_JM,
    P_KX,
    P_KY,
    P_MERE,
    P_MUED,
    P_TDX,
    P_TKIND,
    P_TTOP,
    P_TVX,
    P_TVY,
    P_TX0,
    Q_ECOPPER,
    Q_EDRAWN,
    Q_EELEC,
    Q_EMOTOR,
    Q_LCDAMP,
    Q_LCSLIDE,
    Q_LROD,
    Q_TH,
    Q_THM,
    Q_VX,
    Q_VY,
    Q_W,
    Q_X,
    Q_Y,
    R_D1,
    R_D2,
    S_B,
    S_BP,
    S_MODE,
    S_PHI1,
    S_PHI1P,
    S_PX,
    S_U,
    S_WB,
    S_WFRIC,
    S_WNEG,
    TERRAIN_FLAT,
    TERRAIN_GRID,
    TERRAIN_GRID_VERTEX,
)
from .terrain import surface

# scratch columns: rods
PR_MODE = 0
PR_PHI1P = 1
PR_BP = 2
PR_U = 3
PR_PX = 4
NPR = 5
# scratch columns: corners
PC_ON = 0
PC_XC = 1
NPC = 2


@njit(cache=True, error_model="numpy")
def drive_torque(p, q, ax, ay, alpha, tm):
    """Q_M (N m): the torque the motor must exert on the rotor (see module docstring).

    Under the Eq. 4 reading (``INERTIAL_EQ4``) the model has no consistent
    Lagrangian; the kernel torque T_M is returned and the balance does not close.
    """
    if p[P_INERTIAL] == INERTIAL_EQ4:
        return tm
    s = p[P_MERE]
    th = q[Q_TH]
    c = math.cos(th)
    sn = math.sin(th)
    wx = p[P_AXX] * c - p[P_AXY] * sn
    wy = p[P_AXX] * sn + p[P_AXY] * c
    phi = q[Q_THM] + th
    ux = math.cos(phi)
    uy = math.sin(phi)
    cw = wx * ux + wy * uy
    sw = wx * uy - wy * ux
    w = q[Q_W]
    wm_dot = tm / p[P_JM]
    return (p[P_JM] * (alpha + wm_dot)
            + s * (-ax * uy + ay * ux + alpha * cw + w * w * sw
                   + p[P_G] * ux + p[P_GX] * uy))


@njit(cache=True, error_model="numpy")
def save_contacts(rs, cs, pre, cpre):
    """Keep what :func:`contact_losses` compares against, before the contacts are updated."""
    for i in range(rs.shape[0]):
        pre[i, PR_MODE] = rs[i, S_MODE]
        pre[i, PR_PHI1P] = rs[i, S_PHI1P]
        pre[i, PR_BP] = rs[i, S_BP]
        pre[i, PR_U] = rs[i, S_U]
        pre[i, PR_PX] = rs[i, S_PX]
    for j in range(cs.shape[0]):
        cpre[j, PC_ON] = cs[j, C_ON]
        cpre[j, PC_XC] = cs[j, C_XC]


@njit(cache=True, error_model="numpy")
def contact_losses(p, rp, corners, q, rs, cs, pre, cpre, dt, prof):
    """Energy dissipated by the rods and corners in this step's contact update (J).

    Returns (rod joints + released rod energy, corner dashpots, corner sliders +
    released corner energy). On a ground profile the corner terms are taken along the
    local normal and tangent, as :func:`.ground.corner_force_on` applies them, and the
    body's edges against the terrain's corners (a step's edge, a rough profile's peaks)
    add their dashpot and friction to the corner dashpot and slider terms.
    """
    lrod = 0.0
    for i in range(rp.shape[0]):
        if rs[i, S_MODE] != CONTACT_AIR:
            # Eq. 11 dampers, implicit: (d / dt) (phi - phi_prev)^2 with phi_2 = 2 b; a rod
            # in the air keeps its natural shape (phi0, b = 0), so touch-down needs no case
            d1 = rs[i, S_PHI1] - pre[i, PR_PHI1P]
            d2 = 2.0 * (rs[i, S_B] - pre[i, PR_BP])
            ldamp_i = (rp[i, R_D1] * d1 * d1 + rp[i, R_D2] * d2 * d2) / dt
            lrod += ldamp_i
            slid = rs[i, S_PX] - pre[i, PR_PX]
            if slid != 0.0 and pre[i, PR_MODE] != CONTACT_AIR:
                # A slip step. The tip's move is quasi-static (Eq. 17): it can jump far in
                # one step (the break from stick), and the friction force after it is not
                # what the rod's energy fell by. The massless rod has no kinetic energy, so
                # what the body did on it over the step (S_WB, integrator.run: step n-1's
                # rod force and moment on the body's mean velocity, the work that changed
                # the body's kinetic energy) and it did not store is dissipated:
                # W - (U_n - U_n-1). The joint dampers' part is booked above, the rest is
                # the tip's friction work. A negative rest (the step's discretization error
                # exceeding the slip's loss) is not booked as a gain: it is kept in S_WNEG
                # (recorded as tip_friction_negative), where it shows.
                fric = rs[i, S_WB] - (rs[i, S_U] - pre[i, PR_U]) - ldamp_i
                if fric >= 0.0:
                    rs[i, S_WFRIC] += fric
                else:
                    rs[i, S_WNEG] += fric
        elif pre[i, PR_MODE] != CONTACT_AIR:
            lrod += pre[i, PR_U]  # lift-off: the stored energy is released
    if p[P_TKIND] != TERRAIN_FLAT:
        ldamp, lslide = _profile_corner_losses(p, corners, q, cs, cpre, dt, prof)
        return lrod, ldamp, lslide
    x = q[Q_X]
    y = q[Q_Y]
    th = q[Q_TH]
    c = math.cos(th)
    s = math.sin(th)
    vx = q[Q_VX]
    vy = q[Q_VY]
    w = q[Q_W]
    ldamp = 0.0
    lslide = 0.0
    kx = p[P_KX]
    ky = p[P_KY]
    for j in range(corners.shape[0]):
        ox = corners[j, 0] * c - corners[j, 1] * s
        oy = corners[j, 0] * s + corners[j, 1] * c
        xe = x + ox
        ye = y + oy
        if cs[j, C_ON] != 0.0:
            vye = vy + w * ox
            vxe = vx - w * oy
            ldamp += p[P_DY] * vye * vye * dt
            if cs[j, C_SLIP] == 0.0:
                ldamp += p[P_DX] * vxe * vxe * dt
            else:
                # the slider moved the anchor at this pose: the spring energy it let go
                # (-f dx_c for a small move; exact for the jump at the onset of a slip).
                # A contact that starts slipping had its anchor at x_e.
                xc0 = cpre[j, PC_XC] if cpre[j, PC_ON] != 0.0 else xe
                lslide += 0.5 * kx * ((xe - xc0) ** 2 - (xe - cs[j, C_XC]) ** 2)
        elif cpre[j, PC_ON] != 0.0:
            # the contact ended: the spring energy it held at this pose is released
            lslide += 0.5 * ky * ye * ye + 0.5 * kx * (xe - cpre[j, PC_XC]) ** 2
    return lrod, ldamp, lslide


@njit(cache=True, error_model="numpy")
def _profile_corner_losses(p, corners, q, cs, cpre, dt, prof):
    """The corner terms of :func:`contact_losses` on a ground profile (J, J).

    The same three terms as on flat ground, in the local frame of
    :func:`.ground.corner_force_on`: the dashpots on the normal and tangential speeds
    v_n, v_t; the slider's anchor move as the change of 1/2 k_x u_t^2 at this pose; a
    corner that leaves releases 1/2 k_y g^2 + 1/2 k_x u_t^2 (:func:`.ground.corner_energy`).
    Then the edges against the terrain's corners: their dashpot d_y v_n^2 and the
    power of their friction, -F_t v_t (both >= 0), over the step.
    """
    x = q[Q_X]
    y = q[Q_Y]
    th = q[Q_TH]
    c = math.cos(th)
    s = math.sin(th)
    vx = q[Q_VX]
    vy = q[Q_VY]
    w = q[Q_W]
    ldamp = 0.0
    lslide = 0.0
    for j in range(corners.shape[0]):
        if cs[j, C_ON] == 0.0 and cpre[j, PC_ON] == 0.0:
            continue
        ox = corners[j, 0] * c - corners[j, 1] * s
        oy = corners[j, 0] * s + corners[j, 1] * c
        xe = x + ox
        ye = y + oy
        h, dh, d2h = surface(xe, p, prof)
        if cs[j, C_ON] != 0.0:
            gn, cc, nx, ny, _gc = corner_depth(xe, ye, h, dh, d2h)
            vxe = vx - w * oy
            vye = vy + w * ox
            vn = vxe * nx + vye * ny
            vt = vxe * ny - vye * nx
            ldamp += p[P_DY] * vn * vn * dt
            if cs[j, C_SLIP] == 0.0:
                ldamp += p[P_DX] * vt * vt * dt
            else:
                # a contact that starts slipping had its anchor at the corner's foot point
                xc0 = cpre[j, PC_XC] if cpre[j, PC_ON] != 0.0 else xe - gn * nx
                u0 = (xe - xc0) / cc - (ye - h) * nx
                u1 = (xe - cs[j, C_XC]) / cc - (ye - h) * nx
                lslide += 0.5 * p[P_KX] * (u0 * u0 - u1 * u1)
        else:
            lslide += corner_energy(xe, ye, cpre[j, PC_XC], p, h, dh, d2h)
    if p[P_TKIND] == TERRAIN_GRID_VERTEX:
        ed, ef = _edge_losses(p[P_TVX], p[P_TVY], x, y, c, s, vx, vy, w, corners, p)
        ldamp += ed * dt
        lslide += ef * dt
    elif p[P_TKIND] == TERRAIN_GRID:
        ed, ef = _peak_losses(x, y, c, s, vx, vy, w, corners, p, prof)
        ldamp += ed * dt
        lslide += ef * dt
    return ldamp, lslide


@njit(cache=True, error_model="numpy")
def _edge_losses(vx_, vy_, x, y, c, s, vx, vy, w, corners, p):
    """Power (W) of an edge's dashpot and friction at the terrain corner (vx_, vy_), as
    :func:`.ground.vertex_force` applies them."""
    depth, nx, ny, tx, ty = vertex_depth(vx_, vy_, x, y, c, s, corners)
    if depth <= 0.0:
        return 0.0, 0.0
    ux = vx - w * (vy_ - y)
    uy = vy + w * (vx_ - x)
    un = ux * nx + uy * ny
    fn = p[P_KY] * depth + p[P_DY] * un
    if fn <= 0.0:
        return 0.0, 0.0
    vt = ux * tx + uy * ty
    r = vt / VERTEX_VREG
    if r > 1.0:
        r = 1.0
    elif r < -1.0:
        r = -1.0
    return p[P_DY] * un * un, p[P_MUED] * fn * r * vt


@njit(cache=True, error_model="numpy")
def _peak_losses(x, y, c, s, vx, vy, w, corners, p, prof):
    """Power (W) of the edges' dashpots and friction at the profile's peaks (the knots
    :func:`.ground.peak_contacts` visits)."""
    xmin, xmax, ymin = body_extent(x, y, c, s, corners)
    ed = 0.0
    ef = 0.0
    if ymin > p[P_TTOP]:
        return ed, ef
    x0 = p[P_TX0]
    dx = p[P_TDX]
    n = prof.shape[0]
    k0 = max(0, int(math.floor((xmin - x0) / dx)))
    k1 = min(n - 1, int(math.ceil((xmax - x0) / dx)))
    for k in range(k0, k1 + 1):
        if prof[k, 2] == 0.0:
            continue
        py_ = prof[k, 0]
        if py_ < ymin:
            continue
        a, b = _edge_losses(x0 + k * dx, py_, x, y, c, s, vx, vy, w, corners, p)
        ed += a
        ef += b
    return ed, ef


@njit(cache=True, error_model="numpy")
def record_energy(out, k, q, rs):
    """Write the cumulative energy terms into output row k."""
    out[k, O_EMOTOR] = q[Q_EMOTOR]
    out[k, O_EELEC] = q[Q_EELEC]
    out[k, O_ECOPPER] = q[Q_ECOPPER]
    out[k, O_LROD] = q[Q_LROD]
    out[k, O_LCDAMP] = q[Q_LCDAMP]
    out[k, O_LCSLIDE] = q[Q_LCSLIDE]
    fric = 0.0
    neg = 0.0
    for i in range(rs.shape[0]):
        fric += rs[i, S_WFRIC]
        neg += rs[i, S_WNEG]
    out[k, O_LFRIC] = fric
    out[k, O_LFNEG] = neg
    out[k, O_EDRAWN] = q[Q_EDRAWN]
