"""The surface elastic body: a massless two-link rod with viscoelastic joints (Sec. 3.2.3-3.2.4).

Geometry (Fig. 7). The chord from the tip P to the root R has length h (Eq. 8)
and angle phi to the body's X axis (Eq. 9). The knee bends by phi_2 = 2 b, and
link 1 (at the root) sits at phi_1 = phi + b (Eq. 7 with b = acos(h / h0)).

The paper's rod is inextensible, which leaves the force undefined when the rod is
straight (Eq. 12 divides by sin phi_2) and when a stuck tip is pulled past h0
(acos undefined). We add a stiff axial spring k_a (docs/model.md, "rod"): the
links' straight length is h / cos b, and the massless rod sits at a minimum in
b of

    U(b) = 1/2 k1 (phi0 - phi - b)^2 + 1/2 k2 (2 b)^2 + 1/2 k_a (h / cos b - h0)^2  (Eq. 18)

As k_a -> infinity this is exactly Eq. 7 and Eq. 12. The joint dampers of Eq. 11
enter as the implicit-Euler incremental potential 1/2 (d_j / dt) (phi_j - phi_j,prev)^2,
which dissipates by construction. The ground-on-tip force follows by virtual work
(envelope theorem): G = dU/dP = -T e + (tau_1 / h) e_perp, where e is the unit
chord, T the axial tension and tau_1 the joint-1 torque of Eq. 11. Its vertical
part is Eq. 12b; its horizontal part is minus the printed Eq. 12a (docs/model.md).
"""

from __future__ import annotations

import math

from .jit import kernel
from .layout import (
    FRIC_APPARENT,
    FRIC_COULOMB,
    R_CAP,
    R_D1,
    R_D2,
    R_FRIC,
    R_H0,
    R_K1,
    R_K2,
    R_KA,
    R_PHI0,
)

B_MAX = 1.45      # |b| limit (rad): the knee folded to about 166 deg
ROOT_FLOOR = 0.01  # lowest root height the rod sees, in h0 (0.2 mm: a rod pressed flat)
BIG = 1.0e300     # "infinite" friction coefficient of a wedged tip
TWO_PI = 2.0 * math.pi


@kernel
def wrap_deformation(phi0, phi):
    """Eq. 9's chord angle phi, shifted by a multiple of 2 pi so that phi0 - phi is in [-pi, pi).

    phi = atan2(...) - theta grows without bound once the body has turned; the rod's
    deformation is an angle, so a pose turned by 2 pi k must see the same rod. The shift is
    applied only when needed, so every pose that never wrapped keeps its bits.
    """
    a = phi0 - phi
    if -math.pi <= a < math.pi:
        return phi
    return phi + TWO_PI * math.floor((a + math.pi) / TWO_PI)


@kernel
def root_position(x, y, th, rx, ry):
    """Root of a rod in the world frame (m): CoM plus the rotated attachment vector r_i."""
    c = math.cos(th)
    s = math.sin(th)
    return x + rx * c - ry * s, y + rx * s + ry * c


@kernel
def natural_tip(x, y, th, rx, ry, h0, phi0):
    """Tip of the undeformed rod (m); its y is Eq. 15."""
    rootx, rooty = root_position(x, y, th, rx, ry)
    return rootx - h0 * math.cos(phi0 + th), rooty - h0 * math.sin(phi0 + th)


@kernel
def knee_potential(b, h, a, phi, h0, k1, k2, ka, c1, c2, phi1p, bp):
    """Incremental potential of the rod in the knee half-angle b (J)."""
    cb = math.cos(b)
    s = h / cb - h0
    u = 0.5 * k1 * (a - b) ** 2 + 2.0 * k2 * b * b + 0.5 * ka * s * s
    return u + 0.5 * c1 * (phi + b - phi1p) ** 2 + 2.0 * c2 * (b - bp) ** 2


@kernel
def knee_gradient(b, h, a, phi, h0, k1, k2, ka, c1, c2, phi1p, bp):
    """First and second derivative of :func:`knee_potential` in b."""
    cb = math.cos(b)
    sec = 1.0 / cb
    tb = math.tan(b)
    s = h * sec - h0
    hs = h * sec
    g = -k1 * (a - b) + 4.0 * k2 * b + ka * s * hs * tb
    g += c1 * (phi + b - phi1p) + 4.0 * c2 * (b - bp)
    gp = k1 + 4.0 * k2 + c1 + 4.0 * c2 + ka * ((hs * tb) ** 2 + s * hs * (tb * tb + sec * sec))
    return g, gp


@kernel
def solve_knee(b0, h, a, phi, h0, k1, k2, ka, c1, c2, phi1p, bp):
    """Local minimum of the rod potential in b, by damped Newton from b0.

    The line search only ever lowers the potential, so when the minimum the rod
    sat in vanishes (the knee snaps through) it falls into the other branch.
    Returns (b, converged).
    """
    b = b0
    if b > B_MAX:
        b = B_MAX
    elif b < -B_MAX:
        b = -B_MAX
    kbend = k1 + 4.0 * k2 + c1 + 4.0 * c2
    for _ in range(80):
        g, gp = knee_gradient(b, h, a, phi, h0, k1, k2, ka, c1, c2, phi1p, bp)
        if gp > 0.0:
            step = -g / gp
            # quadratic convergence: after a step this small the error is ~step^2; a knee
            # made stiff by the axial spring (the rigid limit) needs a finer step
            if abs(step) < (1e-6 if gp < 1e3 * kbend else 1e-6 * math.sqrt(1e3 * kbend / gp)):
                return b + step, True
        elif g > 0.0:
            step = -0.02
        elif g < 0.0:
            step = 0.02
        else:
            step = 0.01  # at a maximum (straight rod, symmetric load): leave it
        if step > 0.2:
            step = 0.2
        elif step < -0.2:
            step = -0.2
        if gp > 0.0 and abs(step) < 1e-2:
            b = b + step  # locally convex and a small step: plain Newton
            continue
        e0 = knee_potential(b, h, a, phi, h0, k1, k2, ka, c1, c2, phi1p, bp)
        t = 1.0
        bn = b
        for _ls in range(40):
            bn = b + t * step
            if bn > B_MAX:
                bn = B_MAX
            elif bn < -B_MAX:
                bn = -B_MAX
            if knee_potential(bn, h, a, phi, h0, k1, k2, ka, c1, c2, phi1p, bp) <= e0:
                break
            t *= 0.5
        if bn == b:
            g, gp = knee_gradient(b, h, a, phi, h0, k1, k2, ka, c1, c2, phi1p, bp)
            return b, gp > 0.0
        b = bn
    return b, False


@kernel
def tip_force(px, rootx, rooty, th, rp, b0, phi1p, bp, dt):
    """Rod with its tip held at (px, 0): ground-on-tip force and shape.

    Returns (G_x, G_y, b, phi_1, U, psi_2, ok). G is the force the ground applies
    to the tip, which the massless rod passes to the body (applied at the tip,
    Eq. 3); G_y is the normal force N_i (Eq. 12b), G_x the friction F_fi. U is the
    elastic energy (Eq. 18 plus the axial spring), psi_2 the absolute angle of
    link 2 used by Eqs. 14 and 16.
    """
    h0 = rp[R_H0]
    k1 = rp[R_K1]
    k2 = rp[R_K2]
    ka = rp[R_KA]
    c1 = rp[R_D1] / dt
    c2 = rp[R_D2] / dt
    dx = rootx - px
    dy = rooty
    # A body lying on its corners can press a root to the ground (or, in the compliant
    # ground of Eq. 23, a little below it). The rod then lies flat: it is evaluated with
    # its root at the floor, and the potential continues linearly below it, U + G_y (floor -
    # root_y), so the force stays the gradient of the energy (docs/model.md, "landing").
    floor = ROOT_FLOOR * h0
    pressed = 0.0
    if dy < floor:
        pressed = floor - dy
        dy = floor
    h = math.hypot(dx, dy)
    if h <= 1e-9 * h0:
        return 0.0, 0.0, b0, 0.0, 0.0, 0.0, False
    chord = math.atan2(dy, dx)
    phi = wrap_deformation(rp[R_PHI0], chord - th)   # Eq. 9, deformation taken modulo 2 pi
    a = rp[R_PHI0] - phi
    b, ok = solve_knee(b0, h, a, phi, h0, k1, k2, ka, c1, c2, phi1p, bp)
    phi1 = phi + b                         # Eq. 7
    dphi1 = rp[R_PHI0] - phi1              # Eq. 10
    cb = math.cos(b)
    s = h / cb - h0
    tension = ka * s / cb
    tau1 = k1 * dphi1 - c1 * (phi1 - phi1p)  # Eq. 11, joint 1 (damping implicit)
    ex = dx / h
    ey = dy / h
    gx = -tension * ex - tau1 / h * ey     # Eq. 12a with the sign for the body (docs/model.md)
    gy = -tension * ey + tau1 / h * ex     # Eq. 12b
    u = 0.5 * k1 * dphi1 * dphi1 + 2.0 * k2 * b * b + 0.5 * ka * s * s   # Eq. 18
    u += gy * pressed
    psi2 = chord - b                       # psi_2 = psi_1 - phi_2
    return gx, gy, b, phi1, u, psi2, ok


@kernel
def apparent_mu(mu, psi2, direction, rp):
    """Friction coefficient for a tip slipping (or about to slip) in ``direction`` (+1 = +X).

    Eqs. 14 and 16: mu / (1 - mu tan psi_2) backwards, mu / (1 + mu tan psi_2)
    forwards. The printed law goes negative (wedges) once mu tan psi_2 > 1; the
    rule in rp[R_FRIC] says what to do (docs/model.md, "friction").
    """
    rule = int(rp[R_FRIC])
    if rule == FRIC_COULOMB:
        return mu
    t = math.tan(psi2)
    den = 1.0 - mu * t if direction < 0 else 1.0 + mu * t
    if rule == FRIC_APPARENT:
        if den <= 0.0:
            return BIG
        return mu / den
    cap = rp[R_CAP] * mu
    if den <= 0.0:
        return cap
    m = mu / den
    return m if m < cap else cap
