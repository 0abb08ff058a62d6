"""Rigid-edge contact of the body's corners with the ground (Sec. 4.3.2, Eqs. 23-24).

Each corner that reaches the ground (y_e < 0) gets a spring-dashpot normal force
(Eq. 23) and a spring-dashpot-slider tangential force (Eq. 24) about a stored
anchor x_c: set at first contact, carried along while the slider slips so that
the spring holds the kinetic friction force, cleared when the corner leaves or
the normal force would pull (F_gy < 0 gives no force at all).
"""

from __future__ import annotations

from numba import njit

from .layout import C_FX, C_FY, C_ON, C_SLIP, C_XC, P_DX, P_DY, P_KX, P_KY, P_MUED, P_MUES


@njit(cache=True, error_model="numpy")
def corner_force(xe, ye, vxe, vye, p, cs):
    """Ground force (F_gx, F_gy) on a corner at (xe, ye) moving at (vxe, vye); updates cs."""
    if ye >= 0.0:
        cs[C_ON] = 0.0
        cs[C_FX] = 0.0
        cs[C_FY] = 0.0
        cs[C_SLIP] = 0.0
        return 0.0, 0.0
    fy = -p[P_KY] * ye - p[P_DY] * vye          # Eq. 23
    if fy <= 0.0:
        cs[C_ON] = 0.0
        cs[C_FX] = 0.0
        cs[C_FY] = 0.0
        cs[C_SLIP] = 0.0
        return 0.0, 0.0
    if cs[C_ON] == 0.0:
        cs[C_ON] = 1.0
        cs[C_XC] = xe
    kx = p[P_KX]
    trial = -kx * (xe - cs[C_XC]) - p[P_DX] * vxe  # Eq. 24a
    if abs(trial) < p[P_MUES] * fy:
        fx = trial
        cs[C_SLIP] = 0.0
    else:
        fx = p[P_MUED] * fy if vxe <= 0.0 else -p[P_MUED] * fy  # Eqs. 24b, 24c
        cs[C_XC] = xe + fx / kx                 # the slider follows: k_x (x_e - x_c) = -F_gx
        cs[C_SLIP] = 1.0
    cs[C_FX] = fx
    cs[C_FY] = fy
    return fx, fy
