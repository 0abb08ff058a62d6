"""Rigid-edge contact of the body's corners with the ground (Sec. 4.3.2, Eqs. 23-24).

Each corner that reaches the ground (y_e < 0) gets a spring-dashpot normal force
(Eq. 23) and a spring-dashpot-slider tangential force (Eq. 24) about an anchor
x_c set at first contact. The contact ends, with no force at all, when the
corner leaves or the normal force would pull (F_gy <= 0).

Slider rule (``P_CSLIP``, docs/model.md "Corner contact"):

- ``CSLIP_SUSTAINED`` (default): the spring k_x and the dashpot d_x act in parallel
  between the corner and its anchor, and the anchor is a Coulomb slider
  (:func:`slider_force`). Once the stick test of Eq. 24a fails, the anchor slips the way
  the spring-dashpot pushes it, with kinetic friction (Eqs. 24b, 24c), and keeps sliding
  while the spring-dashpot pushes it harder than that; only then does the stick test
  run again. While it slides the anchor moves so that the spring-dashpot carries the
  kinetic force, which makes the force continuous when the corner sticks again, and it
  never charges the spring beyond what the corner's motion puts in.
- ``CSLIP_LITERAL``: Eq. 24 as printed, the stick test every step against the
  anchor fixed at first contact.

A corner below the ground whose dashpot pulls harder than its spring pushes (F_gy <= 0)
gets no force, and ``C_PRESSED`` says so: the recorded energy keeps its normal spring's
1/2 k_y g^2 until it is out (:mod:`.energy` books it as it relaxes), so a corner that
presses again before it is out takes up no energy from nothing.
"""

from __future__ import annotations

import math

from .jit import inline_kernel, kernel
from .layout import (
    C_FX,
    C_FY,
    C_ON,
    C_PRESSED,
    C_SLIP,
    C_U,
    C_XC,
    CSLIP_SUSTAINED,
    P_CSLIP,
    P_DX,
    P_DY,
    P_KX,
    P_KY,
    P_MUED,
    P_MUES,
    P_TDX,
    P_TTOP,
    P_TX0,
)


@inline_kernel
def no_contact(cs, pressed=0.0):
    """No force on the corner: it is above the ground, or (``pressed`` = 1) below it with
    the dashpot pulling harder than the spring pushes (F_gy <= 0)."""
    cs[C_ON] = 0.0
    cs[C_FX] = 0.0
    cs[C_FY] = 0.0
    cs[C_SLIP] = 0.0
    cs[C_PRESSED] = pressed
    cs[C_U] = 0.0
    return 0.0, 0.0


@kernel
def corner_normal_force(ye, vye, p):
    """Spring-dashpot normal force of the ground on a corner at depth ye < 0 (Eq. 23)."""
    return -p[P_KY] * ye - p[P_DY] * vye


@inline_kernel
def corner_force(xe, ye, vxe, vye, p, cs, dt):
    """Ground force (F_gx, F_gy) on a corner at (xe, ye) moving at (vxe, vye); updates cs."""
    if ye >= 0.0:
        return no_contact(cs)
    fy = corner_normal_force(ye, vye, p)        # Eq. 23
    if fy <= 0.0:
        return no_contact(cs, 1.0)              # Eq. 24: F_gy < 0 gives no force at all
    if cs[C_ON] == 0.0:
        cs[C_ON] = 1.0
        cs[C_XC] = xe
        cs[C_SLIP] = 0.0
        cs[C_PRESSED] = 0.0
    u = xe - cs[C_XC]
    fx, slip = slider_force(u, vxe, fy, p, cs, dt)
    cs[C_XC] += slip
    cs[C_U] = u - slip
    cs[C_FX] = fx
    cs[C_FY] = fy
    return fx, fy


@inline_kernel
def slider_force(u, v, fn, p, cs, dt):
    """Eq. 24's tangential force on a corner whose spring is stretched by u = x_e - x_c and
    which moves at v along the ground, under the normal force fn > 0: (F, s), the force and
    the anchor's move s along the ground in this step (u -> u - s; 0 unless it slides).
    Updates the slider state ``cs[C_SLIP]`` (docs/model.md, "Corner contact").

    ``CSLIP_SUSTAINED``: the spring and the dashpot act in parallel between the corner and
    the anchor, and the anchor is a Coulomb slider. Their force, the trial of Eq. 24a, holds
    while it is below mu_es F_gy; above it the anchor slips, the way that force pushes it
    (Eqs. 24b, 24c: against the corner's velocity, wherever the dashpot carries the force),
    and the force is the kinetic mu_ed F_gy. It slides on while the spring-dashpot pushes it
    harder than that, and sticks again once it does not. While it slides, the anchor moves
    by s in the step such that the spring-dashpot carries exactly the kinetic force, the
    dashpot at the rate the corner moves relative to the anchor (backward Euler):

        -k_x (u - s) - d_x (v - s / dt) = F,   s = (F - trial) / (k_x + d_x / dt)

    so s has the sign of the slip and the slip dissipates |F| |s| >= 0
    (:func:`.energy.contact_losses`). With d_x -> 0 the spring alone holds the kinetic
    force, as before; with a heavy dashpot (the identified corner) the spring stretches only
    as the corner moves, and never gains energy it was not given.

    ``CSLIP_LITERAL``: Eq. 24 as printed, the stick test every step against the anchor fixed
    at first contact, the kinetic force against the corner's velocity.
    """
    kx = p[P_KX]
    kinetic = p[P_MUED] * fn
    trial = -kx * u - p[P_DX] * v               # Eq. 24a
    if p[P_CSLIP] != CSLIP_SUSTAINED:
        if abs(trial) < p[P_MUES] * fn:
            cs[C_SLIP] = 0.0
            return trial, 0.0
        direction = 1.0 if v > 0.0 else -1.0
        cs[C_SLIP] = direction
        return -direction * kinetic, 0.0        # Eq. 24b (v <= 0), 24c (v > 0)
    direction = cs[C_SLIP]
    if direction == 0.0 or -direction * trial <= kinetic:
        # sticking, or the slide has stopped: the stick test of Eq. 24a
        if abs(trial) < p[P_MUES] * fn:
            cs[C_SLIP] = 0.0
            return trial, 0.0
        direction = 1.0 if trial < 0.0 else -1.0
        cs[C_SLIP] = direction
    f = -direction * kinetic                    # Eqs. 24b, 24c
    return f, (f - trial) / (kx + p[P_DX] / dt)


@kernel
def corner_depth(xe, ye, h, dh, d2h):
    """Signed normal gap of a corner to the local ground and its frame (docs/terrain.md).

    Returns (g, c, n_x, n_y, dg_dx): g = (y_e - h(x_e)) c, the gap along the local normal
    (< 0: pressed in); on a line it is the exact distance to the line. ``dg_dx`` is the
    curvature part of dg/dx_e, (y_e - h) dc/dx, so that the normal force can be the exact
    gradient of the spring energy 1/2 k_y g^2 (C1 profile: no energy jumps).
    """
    c = 1.0 / math.sqrt(1.0 + dh * dh)
    gap = ye - h
    # dc/dx = -h' h'' c^3
    return gap * c, c, -dh * c, c, gap * (-dh * d2h * c * c * c)


@kernel
def corner_force_on(xe, ye, vxe, vye, p, cs, h, dh, d2h, dt):
    """Eqs. 23-24 on the local ground line: (F_x, F_y) in the world frame; updates cs.

    The normal spring-dashpot acts along the local normal n, the slider along the
    tangent t = (n_y, -n_x); the anchor is stored as the x of a point on the ground.
    ``cs[C_FX]``, ``cs[C_FY]`` hold the tangential and normal components. With
    h = h' = h'' = 0 every operation reduces exactly to :func:`corner_force`.
    """
    if ye - h >= 0.0:
        return no_contact(cs)                   # above the ground (the sign of g), no sqrt
    gn, c, nx, ny, gcurv = corner_depth(xe, ye, h, dh, d2h)
    if gn >= 0.0:
        return no_contact(cs)
    vn = vxe * nx + vye * ny
    vt = vxe * ny - vye * nx
    fn = corner_normal_force(gn, vn, p)         # Eq. 23 along n
    if fn <= 0.0:
        return no_contact(cs, 1.0)              # Eq. 24: F_gy < 0 gives no force at all
    if cs[C_ON] == 0.0:
        cs[C_ON] = 1.0
        cs[C_XC] = xe - gn * nx                 # the corner's foot point on the ground
        cs[C_SLIP] = 0.0
        cs[C_PRESSED] = 0.0
    # tangential spring stretch, the anchor's height taken on the local line (exact on a line)
    ut = (xe - cs[C_XC]) / c - (ye - h) * nx
    # Eq. 24 along t; the slider moves the anchor by s along the ground, u_t -> u_t - s
    ft, slip = slider_force(ut, vt, fn, p, cs, dt)
    cs[C_XC] += c * slip
    cs[C_U] = ut - slip
    cs[C_FX] = ft
    cs[C_FY] = fn
    # the spring's force is -k_y g grad(g), grad(g) = n + (dg_dx, 0): the curvature part
    # makes it the exact gradient of 1/2 k_y g^2 on a curved profile
    fs = -p[P_KY] * gn
    return ft * ny + fn * nx + fs * gcurv, fn * ny - ft * nx


@kernel
def corner_energy(xe, ye, xc, p, h, dh, d2h):
    """Energy of a touching corner's springs, 1/2 k_y g^2 + 1/2 k_x u_t^2 (J)."""
    gn, c, nx, _ny, _gc = corner_depth(xe, ye, h, dh, d2h)
    ut = (xe - xc) / c - (ye - h) * nx
    return 0.5 * p[P_KY] * gn * gn + 0.5 * p[P_KX] * ut ** 2


VERTEX_VREG = 1e-5  # sliding speed (m/s) below which the edge's Coulomb friction is linear


@kernel
def vertex_depth(vx_, vy_, x, y, c, s, corners):
    """How deep the terrain's corner point (vx_, vy_) is inside the body (docs/terrain.md).

    The body is the convex polygon ``corners`` (body frame, counter-clockwise) at
    (x, y, theta) with (c, s) = (cos, sin) theta. Returns (depth, n_x, n_y, t_x, t_y):
    depth > 0 inside, measured to the nearest edge, whose outward normal and direction
    (world frame) follow; depth <= 0 outside.
    """
    # the point in the body frame
    dxw = vx_ - x
    dyw = vy_ - y
    bx = dxw * c + dyw * s
    by = -dxw * s + dyw * c
    best = -1e300
    enx = 0.0
    eny = 0.0
    nc = corners.shape[0]
    for j in range(nc):
        ax = corners[j, 0]
        ay = corners[j, 1]
        ex = corners[(j + 1) % nc, 0] - ax
        ey = corners[(j + 1) % nc, 1] - ay
        ln = math.hypot(ex, ey)
        nbx = ey / ln
        nby = -ex / ln
        d = (bx - ax) * nbx + (by - ay) * nby
        if d > best:
            best = d
            enx = nbx
            eny = nby
    # outward normal and edge direction in the world frame
    nwx = enx * c - eny * s
    nwy = enx * s + eny * c
    return -best, nwx, nwy, -nwy, nwx


@kernel
def vertex_force(vx_, vy_, x, y, c, s, vx, vy, w, corners, p):
    """Force (F_x, F_y) on the body where a body edge presses on the terrain's corner.

    Eq. 23's spring-dashpot along the edge's normal (so the spring is the exact
    gradient of 1/2 k_y depth^2) and Coulomb friction mu_ed along the edge, made
    linear below :data:`VERTEX_VREG` (no stick state: it only dissipates). Returns
    (F_x, F_y, depth); applied at the corner point.
    """
    depth, nx, ny, tx, ty = vertex_depth(vx_, vy_, x, y, c, s, corners)
    if depth <= 0.0:
        return 0.0, 0.0, depth
    # velocity of the body's material point at the terrain corner
    ux = vx - w * (vy_ - y)
    uy = vy + w * (vx_ - x)
    fn = p[P_KY] * depth + p[P_DY] * (ux * nx + uy * ny)
    if fn <= 0.0:
        return 0.0, 0.0, depth
    vt = ux * tx + uy * ty
    r = vt / VERTEX_VREG
    if r > 1.0:
        r = 1.0
    elif r < -1.0:
        r = -1.0
    ft = -p[P_MUED] * fn * r
    return -fn * nx + ft * tx, -fn * ny + ft * ty, depth


@kernel
def body_extent(x, y, c, s, corners):
    """(x_min, x_max, y_min) of the body's corners at the pose (x, y, cos, sin)."""
    xmin = 1e300
    xmax = -1e300
    ymin = 1e300
    for j in range(corners.shape[0]):
        ox = corners[j, 0] * c - corners[j, 1] * s
        oy = corners[j, 0] * s + corners[j, 1] * c
        xmin = min(xmin, x + ox)
        xmax = max(xmax, x + ox)
        ymin = min(ymin, y + oy)
    return xmin, xmax, ymin


@kernel
def peak_knots(x, y, c, s, corners, p, n):
    """The knots k0 ... k1 of a grid profile (n knots) under the body's x-range at the pose
    (x, y, cos, sin), and the lowest corner's height y_min: the knots whose peaks
    (``prof[:, 2]``) :func:`peak_contacts` tests; none (k0 > k1) when the body is above the
    profile's highest point."""
    xmin, xmax, ymin = body_extent(x, y, c, s, corners)
    if ymin > p[P_TTOP]:
        return 0, -1, ymin
    x0 = p[P_TX0]
    dx = p[P_TDX]
    k0 = max(0, int(math.floor((xmin - x0) / dx)))
    k1 = min(n - 1, int(math.ceil((xmax - x0) / dx)))
    return k0, k1, ymin


@kernel
def peak_contacts(x, y, c, s, vx, vy, w, corners, p, prof, k0, k1, ymin):
    """The body's edges against the peaks of a grid profile (docs/terrain.md).

    Each knot flagged in ``prof[:, 2]`` (a local maximum of the ground) inside the body's
    square pushes on it as :func:`vertex_force` does. Only the knots k0 ... k1 under the
    body's x-range are visited (:func:`peak_knots`, with y_min its lowest corner), none when
    the body is above the profile's highest point. Returns (F_x, F_y, torque about the CoM,
    spring energy, number of peaks touching).
    """
    fx = 0.0
    fy = 0.0
    tq = 0.0
    e = 0.0
    count = 0.0
    x0 = p[P_TX0]
    dx = p[P_TDX]
    for k in range(k0, k1 + 1):
        if prof[k, 2] == 0.0:
            continue
        px_ = x0 + k * dx
        py_ = prof[k, 0]
        if py_ < ymin:
            continue
        efx, efy, depth = vertex_force(px_, py_, x, y, c, s, vx, vy, w, corners, p)
        if depth > 0.0:
            fx += efx
            fy += efy
            tq += (px_ - x) * efy - (py_ - y) * efx
            e += 0.5 * p[P_KY] * depth * depth
            count += 1.0
    return fx, fy, tq, e, count
