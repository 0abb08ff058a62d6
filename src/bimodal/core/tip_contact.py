"""Contact, stick-slip detection and slip of a rod tip (Sec. 3.2.4, Eqs. 13-19).

One call per rod per time step, at the body's current pose:

- air (Eq. 15): the tip is at its natural position until that is below the
  ground; it touches down at the interpolated crossing, then the stick test runs
  at once (case i);
- stick (case ii): the stick test with the apparent static coefficient
  (Eq. 16): |G_x| <= mu'_s N sticks, otherwise the tip slips;
- slip forward / backward (cases iii, iv): the tip moves in the slip direction
  to where the elastic force balances kinetic friction (Eq. 17; the same
  coefficient in the balance and in the force on the body, Eq. 13); when no
  movement results it sticks again.

Eq. 17 is solved as a root (regula falsi, Illinois) instead of the paper's
marching in micro-steps Delta p: the same fixed point, independent of Delta p.
"""

from __future__ import annotations

from .jit import kernel
from .layout import (
    CONTACT_AIR,
    CONTACT_SLIP_BWD,
    CONTACT_SLIP_FWD,
    CONTACT_STICK,
    R_C0,
    R_D1,
    R_D2,
    R_H0,
    R_MUD,
    R_MUS,
    R_PHI0,
    R_RX,
    R_RY,
    R_S0,
    S_AIRT,
    S_B,
    S_BP,
    S_DP,
    S_F,
    S_MODE,
    S_N,
    S_NX,
    S_NY,
    S_PHI1,
    S_PHI1P,
    S_PX,
    S_SLIPS,
    S_SLOPE,
    S_U,
    S_WFRIC,
)
from .rod import apparent_mu, tip_force

SLIP_TOL = 1e-9    # tip position tolerance of the slip balance (m): 2e-8 N on a stuck rod
FORCE_TOL = 1e-10  # force tolerance of the slip balance (N)


@kernel
def _slip_balance(p, s, mu, rootx, rooty, th, rp, b, phi1p, bp, dt):
    """s G_x + mu' max(N, 0) at tip x = p, and the rod's shape there (Eq. 17 as a root)."""
    gx, gy, b, phi1, u, psi2, ok = tip_force(p, rootx, rooty, th, rp, b, phi1p, bp, dt)
    m = apparent_mu(mu, psi2, s, rp) if mu > 0.0 else 0.0
    n = gy if gy > 0.0 else 0.0
    f = s * gx + m * n
    return f, gx, gy, b, phi1, u, ok


@kernel
def incremental_potential(u, phi1, b, phi1p, bp, rp, dt):
    """The rod's incremental potential (J): U plus the implicit dampers' 1/2 (d_j / dt)
    (Delta phi_j)^2, phi_2 = 2 b. Its gradient in the tip position is the ground-on-tip
    force, so a quasi-static slip, which moves the tip only while the rod's push beats
    friction, can only lower it."""
    return (u + 0.5 * rp[R_D1] / dt * (phi1 - phi1p) ** 2
            + 2.0 * rp[R_D2] / dt * (b - bp) ** 2)


@kernel
def slip_tip(p0, s, mu, rootx, rooty, th, rp, phi1p, bp, dt, guess, slope,
             gx, gy, b0, phi1, u, psi2):
    """Move the tip from p0 in direction s until the elastic force balances friction.

    Returns (p, moved, G_x, G_y, b, phi_1, U, ok, slope). ``moved`` is False when the
    balance already holds at p0 (the slip has ended). ``guess`` is a first step
    length (m), e.g. the last step's slip, and ``slope`` the last solve's df/dd
    (N/m, <= 0 if unknown); (gx ... psi2) is the rod's state at p0,
    which the caller has already computed.

    The slip ends at the first balance in direction s. A first step taken from the last
    solve (a secant prediction, which after a touch-down comes from another contact) can
    bracket a farther root beyond a stretch where the rod sticks; the tip would then pass
    through it, and the rod end with more energy than it had (docs/energy.md, "Limits").
    So a result whose incremental potential is above the start's is searched again from
    p0 with no prediction: the bracket then widens from 1e-10 m and closes at the first
    sign change.
    """
    m0 = apparent_mu(mu, psi2, s, rp) if mu > 0.0 else 0.0
    f0 = s * gx + m0 * (gy if gy > 0.0 else 0.0)
    if f0 >= 0.0:
        return p0, False, gx, gy, b0, phi1, u, True, slope
    r = _slip_search(p0, f0, s, mu, rootx, rooty, th, rp, phi1p, bp, dt, guess, slope,
                     gx, gy, b0, phi1, u)
    if r[1] and r[7] and (incremental_potential(r[6], r[5], r[4], phi1p, bp, rp, dt)
                          > incremental_potential(u, phi1, b0, phi1p, bp, rp, dt)):
        r = _slip_search(p0, f0, s, mu, rootx, rooty, th, rp, phi1p, bp, dt, 0.0, 0.0,
                         gx, gy, b0, phi1, u)
    return r


@kernel
def _slip_search(p0, f0, s, mu, rootx, rooty, th, rp, phi1p, bp, dt, guess, slope,
                 gx, gy, b0, phi1, u):
    """The bracket and regula falsi of :func:`slip_tip`, from p0 where the balance is f0 < 0."""
    ok = True
    h0 = rp[R_H0]
    lo = p0
    flo = f0
    blo = b0
    # first trial: the secant prediction from the previous solve's slope df/dd, if any
    step = -f0 / slope if slope > 0.0 else guess
    if step < 1e-10:
        step = 1e-10
    hi = p0
    fhi = f0
    bhi = b0
    found = False
    for it in range(60):
        hi = lo + s * step
        fhi, gx, gy, bhi, phi1, u, ok = _slip_balance(hi, s, mu, rootx, rooty, th, rp, blo,
                                                      phi1p, bp, dt)
        if not ok:
            return p0, False, gx, gy, b0, phi1, u, False, slope
        sec = (fhi - f0) / abs(hi - p0)
        # done when the force is balanced, or when the secant says the root is closer than
        # the position tolerance (the usual case: the prediction from the last step is good)
        if abs(fhi) < FORCE_TOL or (sec > 0.0 and abs(fhi) < sec * SLIP_TOL):
            return hi, True, gx, gy, bhi, phi1, u, True, sec
        if fhi >= 0.0:
            found = True
            break
        lo = hi
        flo = fhi
        blo = bhi
        # a prediction that fell short is close: look just beyond it, then widen
        step = step * 1e-3 if it == 0 and slope > 0.0 else step * 2.0
        if step > 4.0 * h0:
            break
    if not found:
        return p0, False, gx, gy, b0, phi1, u, False, slope
    # Illinois regula falsi between lo (f < 0) and hi (f >= 0)
    side = 0
    p = hi
    bm = bhi
    for _ in range(100):
        p = (lo * fhi - hi * flo) / (fhi - flo)
        f, gx, gy, bm, phi1, u, ok = _slip_balance(p, s, mu, rootx, rooty, th, rp, blo, phi1p,
                                                   bp, dt)
        if abs(f) < FORCE_TOL or abs(f) < (fhi - flo) / abs(hi - lo) * SLIP_TOL:
            break
        if f < 0.0:
            lo = p
            flo = f
            blo = bm
            if side == -1:
                fhi *= 0.5
            side = -1
        else:
            hi = p
            fhi = f
            if side == 1:
                flo *= 0.5
            side = 1
        if abs(hi - lo) < SLIP_TOL:
            break
    new_slope = (fhi - flo) / abs(hi - lo) if hi != lo else slope
    return p, True, gx, gy, bm, phi1, u, ok, new_slope


@kernel
def _leave_ground(st, phi0):
    """Put a rod in the air: undeformed, no force."""
    st[S_MODE] = CONTACT_AIR
    st[S_N] = 0.0
    st[S_F] = 0.0
    st[S_U] = 0.0
    st[S_B] = 0.0
    st[S_BP] = 0.0
    st[S_PHI1] = phi0
    st[S_PHI1P] = phi0
    return 0.0, 0.0, True


@kernel
def update_tip(x, y, th, c, s, rp, st, dt):
    """Advance one rod's contact state at the body pose (x, y, th); return (G_x, G_y, ok).

    (c, s) are cos and sin of th, computed once per step by the caller. ``st`` is
    the rod's state row (layout S_*), updated in place.
    """
    rx = rp[R_RX]
    ry = rp[R_RY]
    h0 = rp[R_H0]
    phi0 = rp[R_PHI0]
    rootx = x + rx * c - ry * s
    rooty = y + rx * s + ry * c
    # Eq. 15, with cos/sin(phi0 + th) from the precomputed cos/sin(phi0)
    nx = rootx - h0 * (rp[R_C0] * c - rp[R_S0] * s)
    ny = rooty - h0 * (rp[R_S0] * c + rp[R_C0] * s)
    mode = int(st[S_MODE])
    px_old = st[S_PX]
    touched = False

    if mode == CONTACT_AIR:
        if ny > 0.0:
            st[S_NX] = nx
            st[S_NY] = ny
            st[S_AIRT] += dt
            return _leave_ground(st, phi0)
        # touch-down (case i) at the crossing of p_iy = 0 between the two steps
        pny = st[S_NY]
        frac = pny / (pny - ny) if pny > 0.0 else 1.0
        st[S_PX] = st[S_NX] + frac * (nx - st[S_NX])
        px_old = st[S_PX]
        st[S_B] = 0.0
        st[S_BP] = 0.0
        st[S_PHI1P] = phi0
        mode = CONTACT_STICK
        touched = True
    st[S_NX] = nx
    st[S_NY] = ny

    b = st[S_B]
    phi1p = st[S_PHI1P]
    bp = st[S_BP]
    px = st[S_PX]
    dp0 = st[S_DP]
    slope = st[S_SLOPE]
    new_mode = mode
    gx, gy, b1, phi1, u, psi2, ok = tip_force(px, rootx, rooty, th, rp, b, phi1p, bp, dt)
    if not ok:
        return 0.0, 0.0, False

    if gy <= 0.0:
        # no friction capacity: the tip slides freely toward lower energy, or leaves
        s = -1.0 if gx > 0.0 else 1.0
        p, moved, gx, gy, b1, phi1, u, ok, slope = slip_tip(
            px, s, 0.0, rootx, rooty, th, rp, phi1p, bp, dt, dp0, slope, gx, gy, b1, phi1, u, psi2)
        if gy <= 0.0 and ny > 0.0:
            return _leave_ground(st, phi0)
        px = p
        new_mode = CONTACT_STICK
    elif mode == CONTACT_STICK:
        # cases i and ii: stick test with the apparent static coefficient (Eq. 16)
        if gx < 0.0 and -gx > apparent_mu(rp[R_MUS], psi2, 1.0, rp) * gy:
            s = 1.0
        elif gx > 0.0 and gx > apparent_mu(rp[R_MUS], psi2, -1.0, rp) * gy:
            s = -1.0
        else:
            s = 0.0
        if s != 0.0:
            p, moved, gx, gy, b1, phi1, u, ok, slope = slip_tip(
                px, s, rp[R_MUD], rootx, rooty, th, rp, phi1p, bp, dt, dp0, slope, gx, gy, b1,
                phi1, u, psi2)
            px = p
            new_mode = CONTACT_SLIP_FWD if s > 0 else CONTACT_SLIP_BWD
            st[S_SLIPS] += 1.0
    else:
        # cases iii, iv: keep slipping while the elastic force overcomes kinetic friction
        s = 1.0 if mode == CONTACT_SLIP_FWD else -1.0
        p, moved, gx, gy, b1, phi1, u, ok, slope = slip_tip(
            px, s, rp[R_MUD], rootx, rooty, th, rp, phi1p, bp, dt, dp0, slope, gx, gy, b1, phi1,
            u, psi2)
        px = p
        if not moved:
            new_mode = CONTACT_STICK
    if not ok:
        return 0.0, 0.0, False
    if gy < 0.0 and ny > 0.0:
        # the ground cannot pull: a tip in tension whose natural position is above
        # the ground leaves it (its stored energy is released, never created)
        return _leave_ground(st, phi0)

    if touched:
        # touch-down and slip in one step: the rod took no work from the body before (it
        # was in the air), so the friction force on the slid distance is booked. Every other
        # slip is booked by energy.contact_losses, from the rod's work-energy balance.
        st[S_WFRIC] += abs(gx * (px - px_old))
    if px != px_old:
        st[S_DP] = abs(px - px_old)
        st[S_SLOPE] = slope
    st[S_PX] = px
    st[S_MODE] = new_mode
    st[S_B] = b1
    st[S_BP] = b1
    st[S_PHI1] = phi1
    st[S_PHI1P] = phi1
    st[S_N] = gy
    st[S_F] = gx
    st[S_U] = u
    return gx, gy, True
