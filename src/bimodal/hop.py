"""Rotational hopping measurements (Sec. 4.1, 4.2.2): edge strike, lift-off, hop velocity,
hop angle, contact angle, and the flight that follows.

Definitions (docs/model.md, "hop measurement"):

- first edge contact: the first sample with a corner of the body on the ground;
- hop (lift-off) time: the first sample after that with no corner and no rod tip
  on the ground ("the first time the body leaves every contact");
- hop velocity: the CoM's *mean* velocity over one motor period after lift-off
  (or up to landing if that comes sooner), with the gravity drop over that span
  added back to v_y. The 25 Hz centrifugal force swings the instantaneous
  velocity by several cm/s (amplitude F_M / (M omega_M)), so an instantaneous
  sample is not a measurement; the period mean is the velocity at which the
  robot actually travels;
- hop angle: atan(v_hy / v_hx) in degrees (Sec. 4.1);
- contact angle: at the first edge contact, the angle between the ground and the
  line from the CoM to the colliding (lowest) corner, in degrees (Sec. 4.2.2);
- apex: the highest CoM height between lift-off and landing (or the run's end,
  then ``apex_reached`` is False); landing: the first contact after lift-off.

Times are counted from the motor start (``command.t_start``).
"""

from __future__ import annotations

import math

import numpy as np

from .result import SimulationResult


def detect_hop(result: SimulationResult) -> dict[str, float] | None:
    """Hop metrics of a run (SI units, angles in degrees), or None if it did not hop."""
    cfg = result.config
    t = result.time
    n_corner = result["corner_contacts"].values
    rods_air = (result["contact"].values == 0).all(axis=1)
    struck = np.flatnonzero(n_corner > 0)
    if struck.size == 0:
        return None
    i_c = int(struck[0])
    airborne = (n_corner == 0) & rods_air
    after = np.flatnonzero(airborne[i_c:])
    if after.size == 0:
        return None
    i_h = i_c + int(after[0])
    landed = np.flatnonzero(~airborne[i_h:])
    i_land = i_h + int(landed[0]) if landed.size else None
    t0 = cfg.command.t_start
    x = result["x"].values
    y = result["y"].values

    w = abs(float(result["omega_M"].values[i_h]))
    period = 2.0 * math.pi / w if w > 0 else cfg.motor_period
    if not math.isfinite(period):
        period = 0.04
    t_end = t[i_h] + period
    if i_land is not None:
        t_end = min(t_end, t[i_land])
    t_end = min(t_end, t[-1])
    span = t_end - t[i_h]
    if span <= 0.0:
        return None
    vx = (np.interp(t_end, t, x) - x[i_h]) / span
    vy = (np.interp(t_end, t, y) - y[i_h]) / span + 0.5 * cfg.environment.g * span

    th = float(result["theta"].values[i_c])
    c, s = math.cos(th), math.sin(th)
    corners = [(cx * c - cy * s, cx * s + cy * c) for cx, cy in cfg.body.corners]
    ox, oy = min(corners, key=lambda o: o[1])
    contact_angle = math.degrees(math.atan2(-oy, abs(ox)))

    stop = i_land if i_land is not None else len(t)
    i_apex = i_h + int(np.argmax(y[i_h:stop]))
    apex_reached = i_apex < stop - 1
    return {
        "contact_time": float(t[i_c] - t0),
        "time": float(t[i_h] - t0),
        "velocity": float(math.hypot(vx, vy)),
        "vx": float(vx),
        "vy": float(vy),
        "angle_deg": float(math.degrees(math.atan2(vy, vx))),
        "contact_angle_deg": float(contact_angle),
        "apex_height": float(y[i_apex]),
        "apex_reached": bool(apex_reached),
        "landing_time": float(t[i_land] - t0) if i_land is not None else None,
        "landing_x": float(x[i_land]) if i_land is not None else None,
    }
