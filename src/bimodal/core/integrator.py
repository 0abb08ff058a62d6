"""Fixed-step integration of the body (Eqs. 1-3 and 20-22).

Semi-implicit (symplectic) Euler: all forces are evaluated at the pose of step
n, velocities are advanced first and positions with the new velocities. It is
first order like the paper's marching scheme but does not pump energy into the
lightly damped rod and ground springs, and the contact logic (stick-slip cases
i-iv) is event-driven per step anyway. Why a fixed step: the stick-slip state
machine of Sec. 3.2.4 is defined "one calculation step prior", so the step is
part of the model; docs/model.md gives the default and its convergence.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .eccentric import accelerations, gravity_potential, kinetic_energy
from .energy import (
    NPC,
    NPR,
    contact_losses,
    dashpot_losses,
    drive_torque,
    record_energy,
    save_contacts,
)
from .ground import (
    corner_depth,
    corner_energy,
    corner_force,
    corner_force_on,
    no_contact,
    peak_contacts,
    peak_knots,
    vertex_depth,
    vertex_force,
)
from .jit import inline_kernel, kernel
from .layout import (
    C_FX,
    C_FY,
    C_ON,
    C_PRESSED,
    C_XC,
    INERTIAL_EQ4,
    LOAD_COUPLED,
    MOTOR_PID,
    NO_BASE,
    NOR,
    O_ENERGY,
    O_FMX,
    O_FMY,
    O_GFX,
    O_GFY,
    O_HN,
    O_NCORNER,
    O_NEDGE,
    O_S,
    O_T,
    O_TH,
    O_THM,
    O_TREACT,
    O_VX,
    O_VY,
    O_W,
    O_WM,
    O_X,
    O_Y,
    OR_AIRT,
    OR_DPHI1,
    OR_F,
    OR_MODE,
    OR_N,
    OR_PHI2,
    OR_ROOTX,
    OR_ROOTY,
    OR_SLIPS,
    OR_TIPX,
    OR_TIPY,
    OR_U,
    OR_WFRIC,
    P_CHUNK,
    P_DT,
    P_INERTIAL,
    P_JM,
    P_KT,
    P_KY,
    P_MOTOR,
    P_RLOAD,
    P_RM,
    P_STOPHOP,
    P_STOPLAND,
    P_TKIND,
    P_TTOP,
    P_TVX,
    P_TVY,
    P_VLIMIT,
    Q_ECOPPER,
    Q_EDRAWN,
    Q_EELEC,
    Q_EMOTOR,
    Q_LCDAMP,
    Q_LCSLIDE,
    Q_LROD,
    Q_STEP,
    Q_STRUCK,
    Q_T,
    Q_TAIR,
    Q_TH,
    Q_THM,
    Q_TLAND,
    Q_TLIFT,
    Q_TM,
    Q_VCMD,
    Q_VX,
    Q_VY,
    Q_W,
    Q_WM,
    Q_X,
    Q_Y,
    R_H0,
    R_PHI0,
    R_RX,
    R_RY,
    S_AIRT,
    S_B,
    S_F,
    S_GX,
    S_GY,
    S_MODE,
    S_N,
    S_PHI1,
    S_PX,
    S_SLIPS,
    S_TQ,
    S_U,
    S_WB,
    S_WFRIC,
    ST_BELOW_GROUND,
    ST_NONFINITE,
    ST_OK,
    ST_ROD,
    ST_RUNAWAY,
    TERRAIN_FLAT,
    TERRAIN_GRID,
    TERRAIN_GRID_VERTEX,
    TERRAIN_SLOPE,
)
from .motor import motor_step
from .rod import natural_tip, root_position
from .rotor_load import loaded_rotor_torque
from .terrain import ground_coordinates, height, surface
from .tip_contact import update_tip
from .tip_terrain import slope_tilt, update_tip_on
from .wrench import moment


@kernel
def _record(out, k, p, rp, corners, q, rs, cs, fmx, fmy, treact, prof):
    x = q[Q_X]
    y = q[Q_Y]
    th = q[Q_TH]
    out[k, O_T] = q[Q_T]
    out[k, O_X] = x
    out[k, O_Y] = y
    out[k, O_TH] = th
    out[k, O_VX] = q[Q_VX]
    out[k, O_VY] = q[Q_VY]
    out[k, O_W] = q[Q_W]
    out[k, O_THM] = q[Q_THM]
    out[k, O_WM] = q[Q_WM]
    out[k, O_FMX] = fmx
    out[k, O_FMY] = fmy
    out[k, O_TREACT] = treact
    e = kinetic_energy(p, q) + gravity_potential(p, q, x, y)
    c = math.cos(th)
    s = math.sin(th)
    gfx = 0.0
    gfy = 0.0
    non = 0.0
    for j in range(corners.shape[0]):
        if cs[j, C_ON] != 0.0 or cs[j, C_PRESSED] != 0.0:
            ox = corners[j, 0] * c - corners[j, 1] * s
            oy = corners[j, 0] * s + corners[j, 1] * c
            h, dh, d2h = surface(x + ox, p, prof)
            if cs[j, C_ON] != 0.0:
                e += corner_energy(x + ox, y + oy, cs[j, C_XC], p, h, dh, d2h)
                non += 1.0
            else:
                # below the ground with no force: the normal spring keeps its energy
                gn, _c, _nx, _ny, _gc = corner_depth(x + ox, y + oy, h, dh, d2h)
                e += 0.5 * p[P_KY] * gn * gn
        gfx += cs[j, C_FX]
        gfy += cs[j, C_FY]
    out[k, O_GFX] = gfx
    out[k, O_GFY] = gfy
    out[k, O_NCORNER] = non
    if p[P_TKIND] == TERRAIN_GRID_VERTEX:
        depth, _nx, _ny, _tx, _ty = vertex_depth(p[P_TVX], p[P_TVY], x, y, c, s, corners)
        if depth > 0.0:
            e += 0.5 * p[P_KY] * depth * depth
            out[k, O_NEDGE] = 1.0
    elif p[P_TKIND] == TERRAIN_GRID:
        k0, k1, ymin = peak_knots(x, y, c, s, corners, p, prof.shape[0])
        _fx, _fy, _tq, pe, npk = peak_contacts(x, y, c, s, q[Q_VX], q[Q_VY], q[Q_W], corners, p,
                                               prof, k0, k1, ymin)
        e += pe
        out[k, O_NEDGE] = npk
    for i in range(rp.shape[0]):
        col = NO_BASE + i * NOR
        rootx, rooty = root_position(x, y, th, rp[i, R_RX], rp[i, R_RY])
        out[k, col + OR_ROOTX] = rootx
        out[k, col + OR_ROOTY] = rooty
        if rs[i, S_MODE] == 0.0:
            nx, ny = natural_tip(x, y, th, rp[i, R_RX], rp[i, R_RY], rp[i, R_H0], rp[i, R_PHI0])
            out[k, col + OR_TIPX] = nx
            out[k, col + OR_TIPY] = ny
        else:
            out[k, col + OR_TIPX] = rs[i, S_PX]
            out[k, col + OR_TIPY] = height(rs[i, S_PX], p, prof)
        out[k, col + OR_DPHI1] = rp[i, R_PHI0] - rs[i, S_PHI1]
        out[k, col + OR_PHI2] = 2.0 * rs[i, S_B]
        out[k, col + OR_N] = rs[i, S_N]
        out[k, col + OR_F] = rs[i, S_F]
        out[k, col + OR_MODE] = rs[i, S_MODE]
        out[k, col + OR_SLIPS] = rs[i, S_SLIPS]
        out[k, col + OR_AIRT] = rs[i, S_AIRT]
        out[k, col + OR_WFRIC] = rs[i, S_WFRIC]
        out[k, col + OR_U] = rs[i, S_U]
        e += rs[i, S_U]
    out[k, O_ENERGY] = e
    gs, gd = ground_coordinates(x, y, p, prof)
    out[k, O_S] = gs
    out[k, O_HN] = gd


@inline_kernel
def body_forces(p, rp, corners, q, rs, cs, dt, prof):
    """Contact forces on the body at the current pose: (F_x, F_y, torque about the CoM, status).

    Updates the rods' and corners' contact states. Gravity, the eccentric weight
    and the motor's reaction torque are added by :func:`~.eccentric.accelerations`.
    The ground is the profile (p, prof) of :mod:`.terrain`.
    """
    x = q[Q_X]
    y = q[Q_Y]
    th = q[Q_TH]
    vx = q[Q_VX]
    vy = q[Q_VY]
    w = q[Q_W]
    fx = 0.0
    fy = 0.0
    tq = 0.0
    c = math.cos(th)
    s = math.sin(th)
    flat = p[P_TKIND] == TERRAIN_FLAT
    tilt = 0.0 if flat else slope_tilt(p)
    for i in range(rp.shape[0]):
        if flat:
            gx, gy, ok = update_tip(x, y, th, c, s, rp[i], rs[i], dt)   # the paper's y = 0
            py = 0.0
        else:
            gx, gy, py, ok = update_tip_on(x, y, th, c, s, rp[i], rs[i], dt, p, prof, tilt)
        if not ok:
            return fx, fy, tq, ST_ROD
        if rs[i, S_MODE] != 0.0:
            # Eqs. 1-3: N_i and F_fi act at the tip (p_ix, p_iy) on the ground
            mi = moment(gx, gy, rs[i, S_PX] - x, py - y)
            fx += gx
            fy += gy
            tq += mi
        else:
            gx, gy, mi = 0.0, 0.0, 0.0
        # kept for the rod's work-energy balance over the step (run, energy.contact_losses)
        rs[i, S_GX] = gx
        rs[i, S_GY] = gy
        rs[i, S_TQ] = mi
    for j in range(corners.shape[0]):
        ox = corners[j, 0] * c - corners[j, 1] * s
        oy = corners[j, 0] * s + corners[j, 1] * c
        if flat:
            gfx, gfy = corner_force(x + ox, y + oy, vx - w * oy, vy + w * ox, p, cs[j], dt)
        elif p[P_TKIND] != TERRAIN_SLOPE and y + oy > p[P_TTOP]:
            # above the highest point of a grid profile: no contact, no evaluation
            gfx, gfy = no_contact(cs[j])
        else:
            h, dh, d2h = surface(x + ox, p, prof)
            if y + oy - h >= 0.0:
                gfx, gfy = no_contact(cs[j])   # above the ground: corner_force_on's first test
            else:
                gfx, gfy = corner_force_on(x + ox, y + oy, vx - w * oy, vy + w * ox, p, cs[j], h,
                                           dh, d2h, dt)
        # Eqs. 20-22
        fx += gfx
        fy += gfy
        tq += moment(gfx, gfy, ox, oy)
    if p[P_TKIND] == TERRAIN_GRID_VERTEX:
        # a body edge against the terrain's corner (a step's edge), docs/terrain.md
        vx_ = p[P_TVX]
        vy_ = p[P_TVY]
        efx, efy, _depth = vertex_force(vx_, vy_, x, y, c, s, vx, vy, w, corners, p)
        fx += efx
        fy += efy
        tq += moment(efx, efy, vx_ - x, vy_ - y)
    elif p[P_TKIND] == TERRAIN_GRID:
        # the body's edges against the ground's peaks (rough, measured profiles); none to
        # visit (the body above the profile's highest point) needs no call
        k0, k1, ymin = peak_knots(x, y, c, s, corners, p, prof.shape[0])
        if k0 <= k1:
            efx, efy, etq, _e, _n = peak_contacts(x, y, c, s, vx, vy, w, corners, p, prof, k0,
                                                  k1, ymin)
            fx += efx
            fy += efy
            tq += etq
    return fx, fy, tq, ST_OK


@inline_kernel
def _touching(rs, cs, q):
    """Whether a corner or a rod tip touches the ground; a touching corner marks the strike
    (``Q_STRUCK``) that the hop and landing stops wait for."""
    touching = False
    for j in range(cs.shape[0]):
        if cs[j, C_ON] != 0.0:
            touching = True
            q[Q_STRUCK] = 1.0
    for i in range(rs.shape[0]):
        if rs[i, S_MODE] != 0.0:
            touching = True
    return touching


@inline_kernel
def _hop_finished(p, rs, cs, q, t):
    """Track strike and lift-off; True once the body has flown ``P_STOPHOP`` seconds."""
    touching = _touching(rs, cs, q)
    if q[Q_STRUCK] == 0.0:
        return False
    if touching:
        q[Q_TLIFT] = -1.0
        return False
    if q[Q_TLIFT] < 0.0:
        q[Q_TLIFT] = t
    return t - q[Q_TLIFT] >= p[P_STOPHOP]


MIN_LAND_FLIGHT = 0.2
"""A landing ends a flight of at least this long (s): a corner that bounces off the ground
for a few steps during the strike has not hopped."""


@inline_kernel
def _landing_finished(p, rs, cs, q, t):
    """Track a hop's landing; True once ``P_STOPLAND`` seconds have passed since it.

    The landing is the first contact (corner or rod tip) after a flight of at least
    :data:`MIN_LAND_FLIGHT` that followed a corner strike (the hop of analysis/hop.py).
    """
    if q[Q_TLAND] >= 0.0:
        return t - q[Q_TLAND] >= p[P_STOPLAND]
    touching = _touching(rs, cs, q)
    if q[Q_STRUCK] == 0.0:
        return False
    if touching:
        if q[Q_TAIR] >= 0.0 and t - q[Q_TAIR] >= MIN_LAND_FLIGHT:
            q[Q_TLAND] = t
        q[Q_TAIR] = -1.0
        return q[Q_TLAND] >= 0.0 and p[P_STOPLAND] <= 0.0
    if q[Q_TAIR] < 0.0:
        q[Q_TAIR] = t
    return False


@njit(cache=True, error_model="numpy")  # the one kernel that allocates (jit.py)
def run(p, rp, corners, prof, q, rs, cs, n_steps, stride, out):
    """Integrate ``n_steps`` steps from the state (q, rs, cs), recording every ``stride``-th.

    Row k of ``out`` holds the state at step k * stride and the forces acting
    then. ``prof`` is the ground profile's data (:mod:`.terrain`; unused on flat
    ground and on a uniform slope). Returns (rows written, status, step at which
    the run stopped).
    """
    pre = np.empty((rp.shape[0], NPR))
    cpre = np.empty((corners.shape[0], NPC))
    return _run(p, rp, corners, prof, q, rs, cs, n_steps, stride, out, pre, cpre)


@kernel
def _run(p, rp, corners, prof, q, rs, cs, n_steps, stride, out, pre, cpre):
    """:func:`run`'s step loop; ``pre``/``cpre`` hold the contacts' state before each update."""
    dt = p[P_DT]
    # the global step count makes t = step * dt the same however the run is cut
    s0 = int(q[Q_STEP])
    flat = p[P_TKIND] == TERRAIN_FLAT
    k = 0
    for n in range(n_steps + 1):
        if n == n_steps and p[P_CHUNK] != 0.0:
            # a chunk leaves its last step to the next chunk: evaluating the contacts
            # twice at one pose would advance their state twice
            return k, ST_OK, n
        save_contacts(rs, cs, pre, cpre)
        fx, fy, tq, status = body_forces(p, rp, corners, q, rs, cs, dt, prof)
        if status != ST_OK:
            return k, status, n
        lrod, lslide = contact_losses(p, rp, corners, q, rs, cs, pre, cpre, dt, prof)
        q[Q_LROD] += lrod
        q[Q_LCSLIDE] += lslide
        t = q[Q_T]
        wm = q[Q_WM]
        w1, tm = motor_step(t, wm, p, q, dt)
        if (p[P_MOTOR] == MOTOR_PID and p[P_RLOAD] == LOAD_COUPLED
                and p[P_INERTIAL] != INERTIAL_EQ4):
            # Eq. 5 with the load: K_T I drives the rotor and the eccentric weight's load
            tm = loaded_rotor_torque(p, q, fx, fy, tq, tm)
            w1 = wm + tm / p[P_JM] * dt
        q[Q_TM] = tm
        # Eqs. 1-3 / 20-22 with the eccentric weight (Eq. 4) and the reaction torque (Eq. 6)
        ax, ay, alpha, fmx, fmy = accelerations(p, q, fx, fy, tq, tm)
        qm = drive_torque(p, q, ax, ay, alpha, tm)
        if (s0 + n) % stride == 0:
            _record(out, k, p, rp, corners, q, rs, cs, fmx, fmy, -tm, prof)
            record_energy(out, k, q, rs)
            k += 1
        if n == n_steps:
            break
        if ((p[P_STOPHOP] >= 0.0 and _hop_finished(p, rs, cs, q, t))
                or (p[P_STOPLAND] >= 0.0 and _landing_finished(p, rs, cs, q, t))):
            if (s0 + n) % stride != 0:
                _record(out, k, p, rp, corners, q, rs, cs, fmx, fmy, -tm, prof)
                record_energy(out, k, q, rs)
                k += 1
            return k, ST_OK, n
        # drive work over the step, on the same theta_M increment as below
        win = qm * 0.5 * (wm + w1) * dt
        q[Q_EMOTOR] += win
        if p[P_MOTOR] == MOTOR_PID:
            # pid: the held voltage drives the current against the back-EMF
            cur = (q[Q_VCMD] - p[P_KT] * wm) / p[P_RM]
            win = q[Q_VCMD] * cur * dt
            q[Q_EELEC] += win
            q[Q_ECOPPER] += cur * cur * p[P_RM] * dt
        if win > 0.0:
            q[Q_EDRAWN] += win  # what a supply without regeneration delivers
        vx0 = q[Q_VX]
        vy0 = q[Q_VY]
        w0 = q[Q_W]
        q[Q_VX] += ax * dt
        q[Q_VY] += ay * dt
        q[Q_W] += alpha * dt
        # the work each rod takes from the body over this step, as the update applies it:
        # the rod's force and moment of step n on the mean of v_n and v_n+1 (what changes
        # a rigid body's kinetic energy in this update, F (v_n + v_n+1) / 2 dt); the next
        # contact update books what the rod does not store as dissipated on a slip step
        # (energy.contact_losses)
        for i in range(rp.shape[0]):
            rs[i, S_WB] = -0.5 * dt * (rs[i, S_GX] * (vx0 + q[Q_VX]) + rs[i, S_GY] * (vy0 + q[Q_VY])
                                       + rs[i, S_TQ] * (w0 + q[Q_W]))
        # the dashpots (and the edges' friction) work over this step in the same way: their
        # force of step n on the mean velocity (energy.dashpot_losses)
        ldamp, lfric = dashpot_losses(p, corners, q, vx0, vy0, w0, cs, cpre, dt, prof)
        q[Q_LCDAMP] += ldamp
        q[Q_LCSLIDE] += lfric
        q[Q_X] += q[Q_VX] * dt
        q[Q_Y] += q[Q_VY] * dt
        q[Q_TH] += q[Q_W] * dt
        q[Q_THM] += 0.5 * (wm + w1) * dt
        q[Q_WM] = w1
        q[Q_STEP] = s0 + n + 1
        q[Q_T] = q[Q_STEP] * dt
        if not (math.isfinite(q[Q_X]) and math.isfinite(q[Q_Y]) and math.isfinite(q[Q_TH])
                and math.isfinite(q[Q_VX]) and math.isfinite(q[Q_VY]) and math.isfinite(q[Q_W])
                and math.isfinite(q[Q_WM])):
            return k, ST_NONFINITE, n + 1
        if q[Q_Y] < (0.0 if flat else height(q[Q_X], p, prof)):
            return k, ST_BELOW_GROUND, n + 1
        vlim = p[P_VLIMIT]
        if q[Q_VX] ** 2 + q[Q_VY] ** 2 > vlim * vlim or abs(q[Q_W]) * 0.1 > vlim:
            return k, ST_RUNAWAY, n + 1
    return k, ST_OK, n_steps
