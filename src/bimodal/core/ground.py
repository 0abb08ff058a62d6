"""Rigid-edge contact of the body's corners with the ground (Sec. 4.3.2, Eqs. 23-24).

Each corner that reaches the ground (y_e < 0) gets a spring-dashpot normal force
(Eq. 23) and a spring-dashpot-slider tangential force (Eq. 24) about an anchor
x_c set at first contact. The contact ends, with no force at all, when the
corner leaves or the normal force would pull (F_gy <= 0).

Slider rule (``P_CSLIP``, docs/model.md "Corner contact"):

- ``CSLIP_SUSTAINED`` (default): once the stick test of Eq. 24a fails, the corner
  slides with kinetic friction opposing its tangential velocity (Eqs. 24b, 24c)
  until that velocity reverses (or the contact ends); only then does the stick
  test run again. The anchor follows so that the spring holds the kinetic force,
  which makes the force continuous when the corner sticks again.
- ``CSLIP_LITERAL``: Eq. 24 as printed, the stick test every step against the
  anchor fixed at first contact.
"""

from __future__ import annotations

from numba import njit

from .layout import (
    C_FX,
    C_FY,
    C_ON,
    C_SLIP,
    C_XC,
    CSLIP_SUSTAINED,
    P_CSLIP,
    P_DX,
    P_DY,
    P_KX,
    P_KY,
    P_MUED,
    P_MUES,
)


@njit(cache=True, error_model="numpy")
def _no_contact(cs):
    cs[C_ON] = 0.0
    cs[C_FX] = 0.0
    cs[C_FY] = 0.0
    cs[C_SLIP] = 0.0
    return 0.0, 0.0


@njit(cache=True, error_model="numpy")
def corner_normal_force(ye, vye, p):
    """Spring-dashpot normal force of the ground on a corner at depth ye < 0 (Eq. 23)."""
    return -p[P_KY] * ye - p[P_DY] * vye


@njit(cache=True, error_model="numpy")
def corner_force(xe, ye, vxe, vye, p, cs):
    """Ground force (F_gx, F_gy) on a corner at (xe, ye) moving at (vxe, vye); updates cs."""
    if ye >= 0.0:
        return _no_contact(cs)
    fy = corner_normal_force(ye, vye, p)        # Eq. 23
    if fy <= 0.0:
        return _no_contact(cs)                  # Eq. 24: F_gy < 0 gives no force at all
    if cs[C_ON] == 0.0:
        cs[C_ON] = 1.0
        cs[C_XC] = xe
        cs[C_SLIP] = 0.0
    kx = p[P_KX]
    kinetic = p[P_MUED] * fy
    sustained = p[P_CSLIP] == CSLIP_SUSTAINED
    direction = cs[C_SLIP]
    if sustained and direction != 0.0 and vxe * direction > 0.0:
        # still sliding the same way: kinetic friction against the motion (Eqs. 24b, 24c)
        fx = -direction * kinetic
        cs[C_XC] = xe + fx / kx                 # the spring holds the kinetic force
    else:
        trial = -kx * (xe - cs[C_XC]) - p[P_DX] * vxe  # Eq. 24a
        if abs(trial) < p[P_MUES] * fy:
            fx = trial
            cs[C_SLIP] = 0.0
        else:
            direction = 1.0 if vxe > 0.0 else -1.0
            fx = -direction * kinetic           # Eq. 24b (vxe <= 0), 24c (vxe > 0)
            cs[C_SLIP] = direction
            if sustained:
                cs[C_XC] = xe + fx / kx
    cs[C_FX] = fx
    cs[C_FY] = fy
    return fx, fy
