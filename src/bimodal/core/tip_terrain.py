"""Rod tip contact on a ground profile (Eqs. 13-19 on the local surface line; docs/terrain.md).

The same state machine as :mod:`.tip_contact` (touch-down at the interpolated
crossing, stick test, slip to the friction balance by a bracketed root), with the
tip held on the profile y = h(x) instead of y = 0: the normal force N and the
friction F are the components of the ground-on-tip force along the local normal
and tangent, and the tip slips along the ground (its position is its x).

Flat ground runs :mod:`.tip_contact` itself, the paper's arithmetic at full speed;
this module with h = h' = 0 reduces to it bit for bit, which a test checks (a rough
profile of RMS 0 gives the flat run exactly), so the two cannot drift apart.
"""

from __future__ import annotations

import math

from .jit import inline_kernel, kernel
from .layout import (
    CONTACT_AIR,
    CONTACT_SLIP_BWD,
    CONTACT_SLIP_FWD,
    CONTACT_STICK,
    FRIC_COULOMB,
    P_TKIND,
    P_TTAN,
    R_C0,
    R_FRIC,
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
    TERRAIN_SLOPE,
)
from .rod import apparent_mu, tip_force
from .terrain import height, surface
from .tip_contact import FORCE_TOL, SLIP_TOL, _leave_ground, incremental_potential


@kernel
def tip_on_ground(px, rootx, rooty, th, rp, b, phi1p, bp, dt, pg, prof):
    """The rod with its tip held on the ground at x = px (docs/terrain.md).

    Returns (F, N, G_x, G_y, b, phi_1, U, psi_2, ok, py): the ground-on-tip force G
    (world) and its components along the local tangent (F, friction) and normal
    (N); psi_2 is measured from the local ground line, py is the tip's height.
    :func:`tip_at` with the ground evaluated here.
    """
    h, dh, _d2h = surface(px, pg, prof)
    return tip_at(px, h, dh, slope_tilt(pg), rootx, rooty, th, rp, b, phi1p, bp, dt)


@kernel
def slope_tilt(pg):
    """atan(h') of a uniform slope, the angle its frame turns the rod by; NaN on any other
    ground (:func:`tip_at` then evaluates the rod in the world frame)."""
    if pg[P_TKIND] == TERRAIN_SLOPE:
        return math.atan(pg[P_TTAN])
    return math.nan


@inline_kernel
def tip_at(px, h, dh, tilt, rootx, rooty, th, rp, b, phi1p, bp, dt):
    """:func:`tip_on_ground` on ground of height h and slope h' at px, ``tilt`` from
    :func:`slope_tilt` (the callers evaluate the ground once and pass it on: no array of the
    profile crosses this call).

    On a uniform slope the rod is evaluated in the slope's frame (the body's attitude
    less the slope angle): its own tests then see the ground under it as on flat ground.
    That matters where a test uses the root's height, a root pressed to the floor
    (``ROOT_FLOOR`` in :mod:`.rod`): measured vertically from a tip 17 mm away on a 5 deg
    slope it is 1.5 mm off, and the slope would no longer be exactly the flat model with
    tilted gravity. On a curved profile the rod is evaluated in the world frame: a frame
    turning with the tip's place would make the pressed root's energy depend on where the
    tip is without a force for it (a motor-off drop onto rough ground then gains energy),
    so there the floor is measured vertically from the tip. On flat ground (h = h' = 0)
    both are the flat rod, and F = G_x, N = G_y exactly.
    """
    c = 1.0 / math.sqrt(1.0 + dh * dh)
    sn = dh * c
    dx = rootx - px
    dy = rooty - h
    if tilt == tilt:   # a uniform slope (not NaN)
        f, n, b, phi1, u, psi2, ok = tip_force(0.0, dx * c + dy * sn, dy * c - dx * sn,
                                               th - tilt, rp, b, phi1p, bp, dt)
        gx = f * c - n * sn
        gy = f * sn + n * c
        return f, n, gx, gy, b, phi1, u, psi2, ok, h
    gx, gy, b, phi1, u, psi2, ok = tip_force(px, rootx, dy, th, rp, b, phi1p, bp, dt)
    n = gy * c - gx * sn
    f = gx * c + gy * sn
    if dh != 0.0 and rp[R_FRIC] != FRIC_COULOMB:
        psi2 = psi2 - math.atan(dh)   # Eqs. 14, 16: the link angle from the local ground
    return f, n, gx, gy, b, phi1, u, psi2, ok, h


@kernel
def _slip_balance_on(p, s, mu, rootx, rooty, th, rp, b, phi1p, bp, dt, pg, prof, tilt):
    """s F + mu' max(N, 0) at tip x = p, the rod's shape there and the tip's height
    (Eq. 17 as a root)."""
    h, dh, _d2h = surface(p, pg, prof)
    ft, n, gx, gy, b, phi1, u, psi2, ok, _h = tip_at(p, h, dh, tilt, rootx, rooty, th, rp, b,
                                                    phi1p, bp, dt)
    m = apparent_mu(mu, psi2, s, rp) if mu > 0.0 else 0.0
    f = s * ft + m * (n if n > 0.0 else 0.0)
    return f, ft, n, gx, gy, b, phi1, u, ok, h


@kernel
def slip_tip_on(p0, s, mu, rootx, rooty, th, rp, phi1p, bp, dt, guess, slope,
                ft, n, gx, gy, b0, phi1, u, psi2, py0, dh0, pg, prof, tilt):
    """Move the tip from x = p0 along the ground in direction s until the elastic force
    balances friction.

    Returns (p, moved, F, N, G_x, G_y, b, phi_1, U, ok, slope, p_y). ``moved`` is False when
    the balance already holds at p0 (the slip has ended). ``guess`` is a first step
    length (m, in x), e.g. the last step's slip, and ``slope`` the last solve's df/dd
    (N/m, <= 0 if unknown); (ft ... psi2) is the rod's state at p0 (:func:`tip_on_ground`),
    (py0, dh0) the ground's height and slope there, which the caller has already computed;
    p_y is the ground's height at the returned p.

    The slip ends at the first balance in direction s, as on flat ground
    (:func:`.tip_contact.slip_tip`): a result whose incremental potential is above the
    start's passed a stretch of ground where the rod sticks (on a bump's flank the balance
    is not monotone, and the last solve's prediction can step far beyond the first root),
    so it is searched again from p0 with no prediction.
    """
    m0 = apparent_mu(mu, psi2, s, rp) if mu > 0.0 else 0.0
    f0 = s * ft + m0 * (n if n > 0.0 else 0.0)
    if f0 >= 0.0:
        return p0, False, ft, n, gx, gy, b0, phi1, u, True, slope, py0
    r = _slip_search_on(p0, f0, s, mu, rootx, rooty, th, rp, phi1p, bp, dt, guess, slope,
                        ft, n, gx, gy, b0, phi1, u, py0, dh0, pg, prof, tilt)
    if r[1] and r[9] and (incremental_potential(r[8], r[7], r[6], phi1p, bp, rp, dt)
                          > incremental_potential(u, phi1, b0, phi1p, bp, rp, dt)):
        r = _slip_search_on(p0, f0, s, mu, rootx, rooty, th, rp, phi1p, bp, dt, 0.0, 0.0,
                            ft, n, gx, gy, b0, phi1, u, py0, dh0, pg, prof, tilt)
    return r


@kernel
def _slip_search_on(p0, f0, s, mu, rootx, rooty, th, rp, phi1p, bp, dt, guess, slope,
                    ft, n, gx, gy, b0, phi1, u, py0, dh0, pg, prof, tilt):
    """The bracket and regula falsi of :func:`slip_tip_on`, from p0 where the balance is
    f0 < 0."""
    ok = True
    # the position tolerance is along the ground, as on flat ground, not along x: so a
    # uniform slope stops its iterations where tilted gravity does (1 on level ground)
    tol = SLIP_TOL / math.sqrt(1.0 + dh0 * dh0)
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
        fhi, ft, n, gx, gy, bhi, phi1, u, ok, py = _slip_balance_on(
            hi, s, mu, rootx, rooty, th, rp, blo, phi1p, bp, dt, pg, prof, tilt)
        if not ok:
            return p0, False, ft, n, gx, gy, b0, phi1, u, False, slope, py0
        sec = (fhi - f0) / abs(hi - p0)
        # done when the force is balanced, or when the secant says the root is closer than
        # the position tolerance (the usual case: the prediction from the last step is good)
        if abs(fhi) < FORCE_TOL or (sec > 0.0 and abs(fhi) < sec * tol):
            return hi, True, ft, n, gx, gy, bhi, phi1, u, True, sec, py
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
        return p0, False, ft, n, gx, gy, b0, phi1, u, False, slope, py0
    # Illinois regula falsi between lo (f < 0) and hi (f >= 0)
    side = 0
    p = hi
    bm = bhi
    py = py0
    for _ in range(100):
        p = (lo * fhi - hi * flo) / (fhi - flo)
        f, ft, n, gx, gy, bm, phi1, u, ok, py = _slip_balance_on(
            p, s, mu, rootx, rooty, th, rp, blo, phi1p, bp, dt, pg, prof, tilt)
        if abs(f) < FORCE_TOL or abs(f) < (fhi - flo) / abs(hi - lo) * tol:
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
        if abs(hi - lo) < tol:
            break
    new_slope = (fhi - flo) / abs(hi - lo) if hi != lo else slope
    return p, True, ft, n, gx, gy, bm, phi1, u, ok, new_slope, py


@kernel
def _shapeless(st, phi0, rootx, rooty, pg, prof):
    """No rod shape fits the tip's place. With the root under the ground there (the body
    sank between two bumps its edges do not see, docs/terrain.md) the rod lets go, which
    only releases its energy; otherwise the run stops as on flat ground (ST_ROD)."""
    if rooty < height(rootx, pg, prof):
        g0x, g0y, _ok = _leave_ground(st, phi0)
        return g0x, g0y, 0.0, True
    return 0.0, 0.0, 0.0, False


@inline_kernel
def update_tip_on(x, y, th, c, s, rp, st, dt, pg, prof, tilt):
    """Advance one rod's contact state at the body pose (x, y, th); return (G_x, G_y, p_y, ok).

    (c, s) are cos and sin of th and ``tilt`` is :func:`slope_tilt`, computed once per step
    by the caller. ``st`` is
    the rod's state row (layout S_*), updated in place. The ground is the profile of
    ``pg`` (the global parameters) and ``prof`` (:mod:`.terrain`): the tip stays on it,
    the stick-slip tests use the components along its local normal and tangent and
    the tip slips along it (docs/terrain.md). p_y is the tip's height (0 in the air).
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
        gap = ny - height(nx, pg, prof)  # natural tip above the ground, vertically
        if gap > 0.0:
            st[S_NX] = nx
            st[S_NY] = ny
            st[S_AIRT] += dt
            g0x, g0y, ok0 = _leave_ground(st, phi0)
            return g0x, g0y, 0.0, ok0
        # touch-down (case i) at the crossing of the ground between the two steps
        pgap = st[S_NY] - height(st[S_NX], pg, prof)
        frac = pgap / (pgap - gap) if pgap > 0.0 else 1.0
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
    py0, dh0, _d2h = surface(px, pg, prof)
    ft, n, gx, gy, b1, phi1, u, psi2, ok, _h = tip_at(px, py0, dh0, tilt, rootx, rooty, th, rp, b,
                                                     phi1p, bp, dt)
    py = py0
    if not ok:
        return _shapeless(st, phi0, rootx, rooty, pg, prof)

    if n <= 0.0:
        # no friction capacity: the tip slides freely toward lower energy, or leaves
        s = -1.0 if ft > 0.0 else 1.0
        p, moved, ft, n, gx, gy, b1, phi1, u, ok, slope, py = slip_tip_on(
            px, s, 0.0, rootx, rooty, th, rp, phi1p, bp, dt, dp0, slope, ft, n, gx, gy, b1, phi1,
            u, psi2, py0, dh0, pg, prof, tilt)
        if n <= 0.0 and ny - height(nx, pg, prof) > 0.0:
            g0x, g0y, ok0 = _leave_ground(st, phi0)
            return g0x, g0y, 0.0, ok0
        px = p
        new_mode = CONTACT_STICK
    elif mode == CONTACT_STICK:
        # cases i and ii: stick test with the apparent static coefficient (Eq. 16)
        if ft < 0.0 and -ft > apparent_mu(rp[R_MUS], psi2, 1.0, rp) * n:
            s = 1.0
        elif ft > 0.0 and ft > apparent_mu(rp[R_MUS], psi2, -1.0, rp) * n:
            s = -1.0
        else:
            s = 0.0
        if s != 0.0:
            p, moved, ft, n, gx, gy, b1, phi1, u, ok, slope, py = slip_tip_on(
                px, s, rp[R_MUD], rootx, rooty, th, rp, phi1p, bp, dt, dp0, slope, ft, n, gx, gy,
                b1, phi1, u, psi2, py0, dh0, pg, prof, tilt)
            px = p
            new_mode = CONTACT_SLIP_FWD if s > 0 else CONTACT_SLIP_BWD
            st[S_SLIPS] += 1.0
    else:
        # cases iii, iv: keep slipping while the elastic force overcomes kinetic friction
        s = 1.0 if mode == CONTACT_SLIP_FWD else -1.0
        p, moved, ft, n, gx, gy, b1, phi1, u, ok, slope, py = slip_tip_on(
            px, s, rp[R_MUD], rootx, rooty, th, rp, phi1p, bp, dt, dp0, slope, ft, n, gx, gy, b1,
            phi1, u, psi2, py0, dh0, pg, prof, tilt)
        px = p
        if not moved:
            new_mode = CONTACT_STICK
    if not ok:
        return _shapeless(st, phi0, rootx, rooty, pg, prof)
    if n < 0.0 and ny - height(nx, pg, prof) > 0.0:
        # the ground cannot pull: a tip in tension whose natural position is above
        # the ground leaves it (its stored energy is released, never created)
        g0x, g0y, ok0 = _leave_ground(st, phi0)
        return g0x, g0y, 0.0, ok0

    if px == px_old:
        py = py0                          # stuck: the tip's height is known
    elif touched:
        # touch-down and slip in one step: |F| times the distance slid along the ground
        # (the rod took no work from the body before). Every other slip is booked by
        # energy.contact_losses, from the rod's work-energy balance. (py is the ground's
        # height at px, from the slip's last evaluation; py0 at px_old.)
        st[S_WFRIC] += abs(ft * math.hypot(px - px_old, py - py0))
    if px != px_old:
        st[S_DP] = abs(px - px_old)
        st[S_SLOPE] = slope
    st[S_PX] = px
    st[S_MODE] = new_mode
    st[S_B] = b1
    st[S_BP] = b1
    st[S_PHI1] = phi1
    st[S_PHI1P] = phi1
    st[S_N] = n
    st[S_F] = ft
    st[S_U] = u
    return gx, gy, py, True
