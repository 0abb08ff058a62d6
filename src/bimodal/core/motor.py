"""The eccentric motor: speed command, reaction torque and centrifugal force (Sec. 3.2.2).

Two models share one interface. ``ideal`` follows Fig. 1(b) exactly: the rotor
accelerates at T_Md / J_M until omega_Md, then turns at constant speed (optional
braking at -T_Md / J_M). ``pid`` is a brushed DC motor (K_T, R_M, supply limit;
inductance neglected) whose voltage a discrete PID controller updates at a fixed
control rate (Sec. 4.2.1: 100 Hz) to track the ideal profile. Either way the
body feels the reaction torque -T_M with T_M = J_M d(omega_M)/dt (Eq. 6).
"""

from __future__ import annotations

import math

from .jit import inline_kernel, kernel
from .layout import (
    MOTOR_IDEAL,
    P_CTRL_DT,
    P_JM,
    P_KD,
    P_KI,
    P_KP,
    P_KT,
    P_MOTOR,
    P_RM,
    P_TBRAKE,
    P_TMD,
    P_TSTART,
    P_VMAX,
    P_WD,
    Q_EPREV,
    Q_IERR,
    Q_NEXTCTRL,
    Q_VCMD,
)


@inline_kernel
def ideal_speed(t, p):
    """Motor speed of the Fig. 1(b) profile at time t (rad/s)."""
    t0 = p[P_TSTART]
    wd = p[P_WD]
    tmd = p[P_TMD]
    if t < t0:
        return 0.0
    if tmd <= 0.0:
        return wd  # T_Md = 0: at omega_Md from the start
    alpha = tmd / p[P_JM]
    w = alpha * (t - t0)
    if w > wd:
        w = wd
    tb = p[P_TBRAKE]
    if tb >= 0.0 and t > tb:
        wb = alpha * (tb - t0) if tb > t0 else 0.0
        if wb > wd:
            wb = wd
        w = wb - alpha * (t - tb)
        if w < 0.0:
            w = 0.0
    return w


@inline_kernel
def motor_step(t, wm, p, q, dt):
    """Advance the rotor speed over [t, t + dt]; return (new speed, rotor torque T_M).

    ``q`` holds the PID controller's state (layout Q_VCMD ...), updated in place.
    """
    if p[P_MOTOR] == MOTOR_IDEAL:
        w1 = ideal_speed(t + dt, p)
        if p[P_TMD] <= 0.0:
            return w1, 0.0  # T_Md = 0: at omega_Md from the start, no torque
        # the torque that produces exactly this change over the step
        return w1, p[P_JM] * (w1 - wm) / dt
    # pid: discrete controller at its own rate, zero-order hold on the voltage
    if t >= q[Q_NEXTCTRL] - 1e-12:
        ctrl_dt = p[P_CTRL_DT]
        err = ideal_speed(t, p) - wm
        q[Q_IERR] += err * ctrl_dt
        derr = (err - q[Q_EPREV]) / ctrl_dt
        q[Q_EPREV] = err
        v = p[P_KP] * err + p[P_KI] * q[Q_IERR] + p[P_KD] * derr
        vmax = p[P_VMAX]
        if v > vmax:
            v = vmax
            q[Q_IERR] -= err * ctrl_dt  # anti-windup: do not integrate while saturated
        elif v < -vmax:
            v = -vmax
            q[Q_IERR] -= err * ctrl_dt
        q[Q_VCMD] = v
        q[Q_NEXTCTRL] += ctrl_dt
    kt = p[P_KT]
    # current from the held voltage and the back-EMF (inductance neglected)
    torque = kt * (q[Q_VCMD] - kt * wm) / p[P_RM]
    w1 = wm + torque / p[P_JM] * dt
    return w1, torque


@kernel
def centrifugal_force(wm, thm, th, p_mere):
    """Eq. 4: F_M = m_e r_e omega_M^2 along theta_M + theta."""
    f = p_mere * wm * wm
    return f * math.cos(thm + th), f * math.sin(thm + th)
