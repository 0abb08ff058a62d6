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
- **Corners** (Eqs. 23-24): the dashpots, d_y on the normal speed and d_x on the
  tangential one (while sliding, on the corner's speed relative to the sliding anchor),
  are booked over the step as the update applies them: their force times the step's
  mean speed (:func:`dashpot_losses`, called after the velocity update). A sliding
  anchor dissipates the friction's work |F| |s| >= 0 and, when its move lets go more
  spring energy than the step's motion put in (the onset of a slip), that excess
  (:func:`slide_loss`). A corner that leaves the ground releases its tangential
  spring's energy (its anchor is cleared); its normal spring's energy is either spent
  on the body or, for a corner still pressed in with no force, recorded until it is out
  and booked as it relaxes. The body's edges against the terrain's corners are booked
  the same way (dashpot, the relaxation while they leave faster than their spring, and
  the friction's force times the mean sliding speed). No term is ever booked negative.
"""

from __future__ import annotations

import math

from .ground import VERTEX_VREG, corner_depth, peak_knots, vertex_depth
from .jit import inline_kernel, kernel
from .layout import (
    C_FX,
    C_ON,
    C_PRESSED,
    C_SLIP,
    C_U,
    C_XC,
    CONTACT_AIR,
    CSLIP_SUSTAINED,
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
    P_CSLIP,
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
PC_U = 2
NPC = 3


@inline_kernel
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


@inline_kernel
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
        cpre[j, PC_U] = cs[j, C_U]


@inline_kernel
def contact_losses(p, rp, corners, q, rs, cs, pre, cpre, dt, prof):
    """Energy let go in this step's contact update, at the current pose (J, J).

    Returns (rod joints + tip slips' friction (in ``rs``) + released rod energy, corner
    sliders + released corner energy). The dashpots work over the step that follows:
    :func:`dashpot_losses`. On a ground profile the corner terms are taken along the local
    normal and tangent, as :func:`.ground.corner_force_on` applies them.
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
    x = q[Q_X]
    y = q[Q_Y]
    th = q[Q_TH]
    c = math.cos(th)
    s = math.sin(th)
    flat = p[P_TKIND] == TERRAIN_FLAT
    lslide = 0.0
    for j in range(corners.shape[0]):
        if cs[j, C_ON] == 0.0 and cpre[j, PC_ON] == 0.0:
            continue
        ox = corners[j, 0] * c - corners[j, 1] * s
        oy = corners[j, 0] * s + corners[j, 1] * c
        xe = x + ox
        ye = y + oy
        h, dh, d2h = (0.0, 0.0, 0.0) if flat else surface(xe, p, prof)
        gn, cc, nx, _ny, _gc = corner_depth(xe, ye, h, dh, d2h)
        if cs[j, C_ON] != 0.0:
            if cs[j, C_SLIP] != 0.0:
                # the slider moved the anchor at this pose; a contact that starts slipping
                # had its anchor at the corner's foot point
                xc0 = cpre[j, PC_XC] if cpre[j, PC_ON] != 0.0 else xe - gn * nx
                u0 = (xe - xc0) / cc - (ye - h) * nx
                u1 = (xe - cs[j, C_XC]) / cc - (ye - h) * nx
                if p[P_CSLIP] == CSLIP_SUSTAINED:
                    # the stretch the step's motion added to the spring since the last update
                    du = u0 - cpre[j, PC_U] if cpre[j, PC_ON] != 0.0 else 0.0
                    lslide += slide_loss(u0, u1, du, cs[j, C_FX], p)
                else:
                    lslide += 0.5 * p[P_KX] * (u0 * u0 - u1 * u1)
        else:
            # the contact ended: the tangential spring's energy at this pose is released
            # (its anchor is cleared). The normal spring's is not: the corner is out (it
            # was spent on the body), or it is still pressed in with no force and its
            # energy is still recorded (dashpot_losses books it as it relaxes).
            ut = (xe - cpre[j, PC_XC]) / cc - (ye - h) * nx
            lslide += 0.5 * p[P_KX] * ut * ut
    return lrod, lslide


@kernel
def _pos(e):
    """A step's loss term, never a gain: a term that comes out negative (a discretization
    error, e.g. a velocity that reverses within the step) is not booked and so shows in
    the balance's residual, as a stick step's spring error does."""
    return e if e > 0.0 else 0.0


@kernel
def slide_loss(u0, u1, du, f, p):
    """Loss (J) of a corner whose anchor slid this step under the kinetic force f, the
    spring's stretch going from u0 to u1 at this pose, du of u0 put in by the body's motion
    since the last update (:func:`.ground.slider_force`, ``CSLIP_SUSTAINED``):

        -f s + max(0, 1/2 k_x (s^2 - du^2)),   s = u0 - u1

    The anchor moves the way the slip goes, so the friction's work -f s = |f| |s| is >= 0;
    in a steady slide (s = du) that is all. The second term is what the anchor's move lets
    go beyond it when the anchor moves more than the step stretched the spring (s > du): at
    the onset of a slip under a light dashpot, the energy of the force's drop from the
    static to the kinetic value. (The step's motion stretched the spring by du under the
    force of the step before: the recorded energy gained 1/2 k_x du^2 more than that
    force's work, and the move lets go 1/2 k_x s^2 more than the friction's work; when
    s < du the rest of that integration error stays in the balance's residual, as in a
    stick step.) The dashpot's share of the release, d_x r s with r = v - s / dt its rate,
    is booked with the dashpot (:func:`dashpot_losses`).
    """
    sl = u0 - u1
    return -f * sl + _pos(0.5 * p[P_KX] * (sl * sl - du * du))


@inline_kernel
def dashpot_losses(p, corners, q, vx0, vy0, w0, cs, cpre, dt, prof):
    """Work of the contacts' dashpots over the step just integrated (J, J).

    :func:`.integrator.run` calls it after the velocity update, with q still at the pose
    of the contact update and its velocities the new ones, (vx0, vy0, w0) the old. Each
    dashpot's force as the step applied it (at the old velocity), times its rate averaged
    over the step: the energy the update took from the body through it, so that the
    recorded energy after the step closes against it (the semi-implicit Euler update
    changes a rigid body's kinetic energy by F (v_n + v_n+1) / 2 dt).

    Corners (Eqs. 23, 24a): d_y v_n times the mean v_n; while sticking d_x v_t times the
    mean v_t; while sliding (``CSLIP_SUSTAINED``) the dashpot works at the rate of the
    corner relative to the anchor, r = v_t - s / dt (:func:`slide_loss`). A corner pressed
    in with no force (``C_PRESSED``) still has its normal spring's energy recorded, which
    falls at -k_y g dg/dt (> 0: F_gy <= 0 needs the corner to leave faster than
    k_y |g| / d_y). The body's edges against the terrain's corners (a step's edge, a rough
    profile's peaks): d_y u_n times the mean u_n, the same relaxation while they leave
    faster than their spring, and the friction's force times the mean sliding speed.
    Returns (dashpots, edge friction).
    """
    x = q[Q_X]
    y = q[Q_Y]
    th = q[Q_TH]
    c = math.cos(th)
    s = math.sin(th)
    vx1 = q[Q_VX]
    vy1 = q[Q_VY]
    w1 = q[Q_W]
    flat = p[P_TKIND] == TERRAIN_FLAT
    ldamp = 0.0
    lfric = 0.0
    for j in range(corners.shape[0]):
        if cs[j, C_ON] == 0.0 and cs[j, C_PRESSED] == 0.0:
            continue
        ox = corners[j, 0] * c - corners[j, 1] * s
        oy = corners[j, 0] * s + corners[j, 1] * c
        xe = x + ox
        ye = y + oy
        h, dh, d2h = (0.0, 0.0, 0.0) if flat else surface(xe, p, prof)
        gn, cc, nx, ny, gc = corner_depth(xe, ye, h, dh, d2h)
        vxe0 = vx0 - w0 * oy
        vye0 = vy0 + w0 * ox
        vxe1 = vx1 - w1 * oy
        vye1 = vy1 + w1 * ox
        if cs[j, C_ON] == 0.0:
            # pressed in, no force: the recorded 1/2 k_y g^2 relaxes as the corner moves,
            # dg/dt = (n + (dg_dx, 0)) . v at the velocity the positions move with
            ldamp += _pos(-p[P_KY] * gn * ((nx + gc) * vxe1 + ny * vye1) * dt)
            continue
        vn0 = vxe0 * nx + vye0 * ny
        vn1 = vxe1 * nx + vye1 * ny
        ldamp += _pos(p[P_DY] * vn0 * 0.5 * (vn0 + vn1) * dt)
        vt0 = vxe0 * ny - vye0 * nx
        vt1 = vxe1 * ny - vye1 * nx
        if cs[j, C_SLIP] == 0.0:
            ldamp += _pos(p[P_DX] * vt0 * 0.5 * (vt0 + vt1) * dt)
        elif p[P_CSLIP] == CSLIP_SUSTAINED:
            xc0 = cpre[j, PC_XC] if cpre[j, PC_ON] != 0.0 else xe - gn * nx
            rs_ = (cs[j, C_XC] - xc0) / cc / dt     # the anchor's speed along the ground
            ldamp += _pos(p[P_DX] * (vt0 - rs_) * (0.5 * (vt0 + vt1) - rs_) * dt)
    if p[P_TKIND] == TERRAIN_GRID_VERTEX:
        ed, ef = _edge_losses(p[P_TVX], p[P_TVY], x, y, c, s, vx0, vy0, w0, vx1, vy1, w1,
                              corners, p)
        ldamp += ed * dt
        lfric += ef * dt
    elif p[P_TKIND] == TERRAIN_GRID:
        # the knots :func:`.ground.peak_contacts` visits
        k0, k1, ymin = peak_knots(x, y, c, s, corners, p, prof.shape[0])
        x0 = p[P_TX0]
        dx = p[P_TDX]
        for k in range(k0, k1 + 1):
            if prof[k, 2] == 0.0:
                continue
            py_ = prof[k, 0]
            if py_ < ymin:
                continue
            ed, ef = _edge_losses(x0 + k * dx, py_, x, y, c, s, vx0, vy0, w0, vx1, vy1,
                                  w1, corners, p)
            ldamp += ed * dt
            lfric += ef * dt
    return ldamp, lfric


@kernel
def _edge_losses(vx_, vy_, x, y, c, s, vx0, vy0, w0, vx1, vy1, w1, corners, p):
    """Power (W) of an edge's dashpot and friction at the terrain corner (vx_, vy_) over the
    step, as :func:`.ground.vertex_force` applied them at the old velocity (vx0, vy0, w0):
    its force times the mean of the old and the new velocity."""
    depth, nx, ny, tx, ty = vertex_depth(vx_, vy_, x, y, c, s, corners)
    if depth <= 0.0:
        return 0.0, 0.0
    ux0 = vx0 - w0 * (vy_ - y)
    uy0 = vy0 + w0 * (vx_ - x)
    ux1 = vx1 - w1 * (vy_ - y)
    uy1 = vy1 + w1 * (vx_ - x)
    un0 = ux0 * nx + uy0 * ny
    un1 = ux1 * nx + uy1 * ny
    fn = p[P_KY] * depth + p[P_DY] * un0
    if fn <= 0.0:
        # the edge leaves faster than the spring relaxes (k_y depth < -d_y u_n): no force,
        # but the recorded energy keeps 1/2 k_y depth^2 while depth > 0, and that falls at
        # -k_y depth u_n (> 0 here) with nothing on the body: the spring's energy is let go
        return _pos(-p[P_KY] * depth * un1), 0.0
    vt0 = ux0 * tx + uy0 * ty
    vt1 = ux1 * tx + uy1 * ty
    r = vt0 / VERTEX_VREG
    if r > 1.0:
        r = 1.0
    elif r < -1.0:
        r = -1.0
    return _pos(p[P_DY] * un0 * 0.5 * (un0 + un1)), _pos(p[P_MUED] * fn * r * 0.5 * (vt0 + vt1))


@inline_kernel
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
