"""The PID motor's rotor under the eccentric weight's load (Eq. 5 with T_r).

Eq. 5 is J_M omega_M' = T_M - v_M omega_M - T_r; the paper sets the load T_r to zero
because g << 1. For the momentum reading of Eq. 4 the torque the rotor needs to follow
its motion is Q_M (:func:`.energy.drive_torque`): the rotor's own inertia plus the
eccentric weight's gravity and inertial load, which is not small during a corner strike
or a ramp. With the load, the motor's torque K_T I *is* Q_M, so the rotor's acceleration
solves

    Q_M(x'', y'', theta'', omega_M') = K_T I

together with the body's equations. Both sides are affine in omega_M' (the body's
accelerations are affine in the reaction torque, :func:`.eccentric.accelerations`), so
two evaluations give the exact solution of the step's coupled equations: no lag, no
iteration, and the electrical power less the copper loss is the drive power.
"""

from __future__ import annotations

from .eccentric import accelerations
from .energy import drive_torque
from .jit import kernel
from .layout import P_JM


@kernel
def loaded_rotor_torque(p, q, fx, fy, tq, motor_torque):
    """T_M = J_M omega_M' of the loaded rotor driven by ``motor_torque`` = K_T I (N m).

    (fx, fy, tq): the step's contact forces and torque, as for
    :func:`.eccentric.accelerations`.
    """
    jm = p[P_JM]
    ax0, ay0, al0, _fx0, _fy0 = accelerations(p, q, fx, fy, tq, 0.0)
    q0 = drive_torque(p, q, ax0, ay0, al0, 0.0)
    ax1, ay1, al1, _fx1, _fy1 = accelerations(p, q, fx, fy, tq, jm)
    q1 = drive_torque(p, q, ax1, ay1, al1, jm)
    # Q_M(T_M) = q0 + (q1 - q0) T_M / J_M; (q1 - q0) is the rotor's effective inertia
    # (J_M less what the body's recoil gives back), positive for any physical mass
    return (motor_torque - q0) * jm / (q1 - q0)
