"""Rotational hopping measurements (Sec. 4.1, 4.2.2): edge strike, lift-off, hop velocity,
hop angle, contact angle, and the flight that follows.

Definitions (docs/model.md, "hop measurement"):

- a rotational hop is a lift-off launched by the reaction torque's rotation, from one of
  two contacts (``from_corner``): **from a corner**, the first lift-off with an upward
  velocity after the first edge strike (Sec. 4.1, Fig. 12), or **from a rod**, a lift-off
  with an upward velocity and no edge strike before it, with the body already turned by
  more than :data:`HOP_TILT_DEG` from its rest attitude (the torque has rotated it onto a
  rod, which then lets go). Whichever lifts off first is the hop; ``launch_tilt_deg`` is
  the attitude at lift-off from the rest attitude;
- first edge contact: the first sample with a corner of the body on the ground (NaN for a
  hop from a rod that struck no corner before lift-off);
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
from typing import TYPE_CHECKING, Any

import numpy as np

from bimodal.model.terrain import ground_angle
from bimodal.model.vocabulary import Contact

from .metrics import series

AIR = int(Contact.AIR)

if TYPE_CHECKING:
    from bimodal.simulation.result import SimulationResult

BALLISTIC_FLIGHT = 5.0
"""A flight (no corner and no rod tip touching) longer than this (s), and longer than
:data:`BALLISTIC_PERIODS` motor periods, is no micro-hop: the robot is ``ballistic``.
The paper's micro-hops at 5e-4 to 1.25e-3 G last under 3 s; at Ryugu or 67P the
vibration preset flies off for tens of seconds."""

BALLISTIC_PERIODS = 10.0
"""See :data:`BALLISTIC_FLIGHT`."""

HOP_TILT_DEG = 15.0
"""A lift-off from the rods with the body's pose further than this from its rest attitude
(deg, modulo a turn) is a rotational hop from a rod. Micro-hops leave at less: 0.05-1.9 deg
in the vibration preset, at most 9 deg on the Fig. 17 map (8 cells, phases 0 and 3); the rod
launches of the quick 5 x 5 map leave at 17-56 deg (docs/model.md, "Locomotion modes")."""


def tilt_deg(result: SimulationResult) -> np.ndarray:
    """How far the body has turned from its rest attitude (the first sample), on the local
    ground, degrees, **unwrapped**: a turn counts as turning, so a body that turned over
    once reads about -180 or +180, twice -360 or +360. For the pose (an attitude modulo
    a turn) use :func:`attitude_deg`."""
    th = series(result, "theta") - _ground_angles(result)
    return np.degrees(th - th[0])


def attitude_deg(result: SimulationResult) -> np.ndarray:
    """The pose's attitude from the rest attitude on the local ground, degrees, in
    [-180, 180): :func:`tilt_deg` modulo a turn (a body turned by 360 deg is upright)."""
    return pose_of(tilt_deg(result))


def pose_of(tilt: np.ndarray) -> np.ndarray:
    """:func:`attitude_deg` from an already computed :func:`tilt_deg` (degrees)."""
    return np.degrees(wrap_angle(np.radians(tilt)))


def _pose_at(tilt: np.ndarray, i: int) -> float:
    # one sample of pose_of(tilt), by the same array arithmetic (the analysis reads the
    # pose at a few lift-offs; the whole run's np.remainder costs more than the rest)
    return float(pose_of(tilt[i:i + 1])[0])


def _ground_angles(result: SimulationResult) -> np.ndarray:
    """Local ground angle under the CoM per sample (rad; zeros on flat ground)."""
    x = series(result, "x")
    if result.config.terrain.kind == "flat":
        return np.zeros_like(x)
    return np.array([ground_angle(result.config.terrain, float(v)) for v in x])


TIP_ANGLE = 0.6
"""|theta| above this (rad) from upright on the local ground: tipped over (on a side or worse)."""


def wrap_angle(theta: Any) -> Any:
    """An attitude (rad) taken modulo a turn, in [-pi, pi): a pose turned by 2 pi is the same."""
    return np.remainder(np.asarray(theta, dtype=float) + np.pi, 2.0 * np.pi) - np.pi


def tipped_over(theta: Any) -> Any:
    """Whether an attitude (rad, scalar or array) is tipped over: beyond TIP_ANGLE from
    upright, modulo 2 pi (a robot that turned over once and landed upright has not tipped)."""
    out = np.abs(wrap_angle(theta)) > TIP_ANGLE
    return bool(out) if out.ndim == 0 else out


def airborne(result: SimulationResult) -> np.ndarray:
    """Per sample: True when no corner, no body edge and no rod tip touches the ground."""
    air = series(result, "corner_contacts") == 0
    contact = series(result, "contact")
    for i in range(contact.shape[1]):   # column by column: 5x faster than .all(axis=1)
        air &= contact[:, i] == AIR
    if "edge_contacts" in result.data:
        air &= series(result, "edge_contacts") == 0
    return air


def flights(result: SimulationResult) -> list[tuple[int, int | None]]:
    """Airborne spans as (first sample, landing sample or None if the run ended in flight)."""
    air = airborne(result)
    d = np.diff(air.astype(np.int8))
    starts = list(np.flatnonzero(d == 1) + 1)
    ends = list(np.flatnonzero(d == -1) + 1)
    if air.size and air[0]:
        starts.insert(0, 0)
    out: list[tuple[int, int | None]] = []
    for k, s in enumerate(starts):
        out.append((int(s), int(ends[k]) if k < len(ends) else None))
    return out


def ballistic_limit(result: SimulationResult) -> float:
    """Longest flight (s) that still counts as a micro-hop (see :data:`BALLISTIC_FLIGHT`)."""
    period = result.config.motor_period
    return max(BALLISTIC_FLIGHT, BALLISTIC_PERIODS * period if math.isfinite(period) else 0.0)


Spans = list[tuple[int, int | None]]
"""Airborne spans of a run, as :func:`flights` gives them."""


def long_flight(result: SimulationResult, before: int | None = None, *,
                spans: Spans | None = None) -> tuple[float, float, bool] | None:
    """The first flight longer than :func:`ballistic_limit` starting before sample
    ``before``: (lift-off time, duration so far, landed), or None. ``spans``: the run's
    :func:`flights`, if already computed."""
    t = result.time
    limit = ballistic_limit(result)
    for s, e in flights(result) if spans is None else spans:
        if before is not None and s >= before:
            break
        span = float(t[e] - t[s]) if e is not None else float(t[-1] - t[s])
        if span > limit:
            return float(t[s]), span, e is not None
    return None


def detect_hop(result: SimulationResult) -> dict[str, float] | None:
    """Hop metrics of a run (SI units, angles in degrees), or None if it did not hop.

    A hop takes off from an edge, or from a rod with the body turned (module docstring),
    with an upward velocity; a lift-off moving down (a graze) is skipped, and a robot that
    was already flying ballistically before the lift-off has not hopped (see
    :data:`BALLISTIC_FLIGHT`). Of a corner hop and a rod hop the earlier lift-off counts.
    """
    return hop_of(result, flights(result), tilt_deg(result))


def hop_of(result: SimulationResult, spans: Spans, tilt: np.ndarray
           ) -> dict[str, float] | None:
    """:func:`detect_hop` from the run's :func:`flights` and :func:`tilt_deg`, already
    computed (the analysis of a run reads each once)."""
    hops = [h for h in (_corner_hop(result, spans, tilt), _rod_hop(result, spans, tilt))
            if h is not None]
    return min(hops, key=lambda h: h["time"]) if hops else None


def _corner_hop(result: SimulationResult, spans: Spans, tilt: np.ndarray
                ) -> dict[str, float] | None:
    """The first lift-off with an upward velocity after the first edge strike."""
    struck = np.flatnonzero(series(result, "corner_contacts") > 0)
    if struck.size == 0:
        return None
    i_c = int(struck[0])
    if long_flight(result, before=i_c, spans=spans) is not None:
        return None
    for i_h, i_land in spans:
        if i_h <= i_c:
            continue
        hop = _hop_from(result, i_c, i_h, i_land, tilt)
        if hop is not None and hop["vy"] > 0.0:
            return hop
    return None


def _rod_hop(result: SimulationResult, spans: Spans, tilt: np.ndarray
             ) -> dict[str, float] | None:
    """The first lift-off with an upward velocity, before any edge strike, with the body
    turned beyond :data:`HOP_TILT_DEG`."""
    struck = np.flatnonzero(series(result, "corner_contacts") > 0)
    first_strike = int(struck[0]) if struck.size else None
    # the pose at each lift-off: modulo a turn
    lift_pose = pose_of(tilt[np.array([i for i, _ in spans], dtype=np.int64)])
    for k, (i_h, i_land) in enumerate(spans):
        if first_strike is not None and i_h > first_strike:
            return None   # a corner took over: that is a corner hop's business
        if i_h == 0 or abs(lift_pose[k]) <= HOP_TILT_DEG:
            continue
        if long_flight(result, before=i_h, spans=spans) is not None:
            return None
        hop = _hop_from(result, None, i_h, i_land, tilt)
        if hop is not None and hop["vy"] > 0.0:
            return hop
    return None


def _ground_series(result: SimulationResult) -> tuple[np.ndarray, np.ndarray]:
    """(progress along the ground, height above it) of the CoM: x and y on flat ground."""
    data = result.data
    if result.config.terrain.kind == "flat" or "s" not in data:
        return series(result, "x"), series(result, "y")
    return data["s"].values, data["height"].values


def _hop_from(result: SimulationResult, i_c: int | None, i_h: int,
              i_land: int | None, tilt: np.ndarray) -> dict[str, float] | None:
    """Hop metrics for the edge strike at sample i_c (None: a hop from a rod) and the
    lift-off at i_h (``tilt``: the run's :func:`tilt_deg`)."""
    cfg = result.config
    t = result.time
    t0 = cfg.command.t_start
    # in the ground's frame: progress along it and height above it (on flat ground x and y)
    x, y = _ground_series(result)
    alpha = ground_angle(cfg.terrain, float(series(result, "x")[i_h]))

    w = abs(float(series(result, "omega_M")[i_h]))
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
    # gravity's part along the ground normal (cos 0 = 1 on flat ground)
    vy = (np.interp(t_end, t, y) - y[i_h]) / span + 0.5 * cfg.environment.g * math.cos(alpha) * span

    contact_angle = math.nan
    if i_c is not None:
        # the contact angle is measured from the local ground at the strike
        th = float(series(result, "theta")[i_c]) - ground_angle(cfg.terrain,
                                                               float(series(result, "x")[i_c]))
        c, s = math.cos(th), math.sin(th)
        corners = [(cx * c - cy * s, cx * s + cy * c) for cx, cy in cfg.body.corners]
        ox, oy = min(corners, key=lambda o: o[1])
        contact_angle = math.degrees(math.atan2(-oy, abs(ox)))

    # the attitude on the local ground at the landing and at the end of the run
    theta = series(result, "theta")
    xs = series(result, "x")
    if i_land is not None:
        land_th = float(wrap_angle(theta[i_land] - ground_angle(cfg.terrain, float(xs[i_land]))))
        end_th = float(wrap_angle(theta[-1] - ground_angle(cfg.terrain, float(xs[-1]))))
    stop = i_land if i_land is not None else len(t)
    i_apex = i_h + int(np.argmax(y[i_h:stop]))
    apex_reached = i_apex < stop - 1
    return {
        "contact_time": float(t[i_c] - t0) if i_c is not None else math.nan,
        "time": float(t[i_h] - t0),
        "velocity": float(math.hypot(vx, vy)),
        "vx": float(vx),
        "vy": float(vy),
        "angle_deg": float(math.degrees(math.atan2(vy, vx))),
        "contact_angle_deg": float(contact_angle),
        "apex_height": float(y[i_apex]),
        "apex_reached": bool(apex_reached),
        "landing_time": float(t[i_land] - t0) if i_land is not None else None,
        "landing_x": float(series(result, "x")[i_land]) if i_land is not None else None,
        "from_corner": 1.0 if i_c is not None else 0.0,
        "launch_tilt_deg": _pose_at(tilt, i_h),
        "landing_theta": land_th if i_land is not None else None,
        "end_theta": end_th if i_land is not None else None,
        "tipped": bool(abs(end_th) > TIP_ANGLE) if i_land is not None else None,
    }


def hop_distance(result: SimulationResult, hop: dict[str, float] | None) -> float:
    """Progress along the ground from lift-off to landing (m); NaN without a landed hop.

    On flat ground the CoM's x travel; on a profile the arc length between the CoM's foot
    points (docs/terrain.md).
    """
    if hop is None or hop.get("landing_time") is None:
        return math.nan
    t0 = result.config.command.t_start
    t = result.time
    s = _ground_series(result)[0]
    return float(np.interp(hop["landing_time"] + t0, t, s) - np.interp(hop["time"] + t0, t, s))
