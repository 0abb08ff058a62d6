"""Measurements a researcher takes from a run: steady velocity, tip height, contact,
stick-slip, and the locomotion mode (Sec. 3.1.2; rotational hopping in :mod:`bimodal.hop`).

The steady-state window opens ``sim.settle_time`` after the motor ramp ends
(ramp time J_M omega_Md / T_Md, Fig. 1(b)) and spans a whole number of motor
periods, so the centrifugal force's own oscillation averages out of the
velocity; with less than one period left it spans what is left.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from .result import SimulationResult

STATIONARY_SPEED = 1e-5
"""|velocity| below this (m/s, = 0.01 mm/s) is ``stationary``."""

AIR_FRACTION = 0.01
"""A tip in the air for at least this fraction of the window makes the mode ``micro-hopping``."""

MIN_STICK_PERIODS = 0.05
"""A stick phase counts toward the stick-slip frequency if it lasts this many motor periods."""


@dataclass(frozen=True)
class Window:
    """The analysis window (s)."""

    start: float
    end: float

    @property
    def length(self) -> float:
        return self.end - self.start


@dataclass(frozen=True)
class Metrics:
    """Steady-state measurements of one run (SI units)."""

    mode: str
    velocity_x: float
    max_tip_height: float
    contact_fraction: list[float]
    stick_slip_hz: list[float]
    window: Window
    hop: dict[str, Any] | None = None
    stick_rate_hz: list[float] = field(default_factory=list)
    extra: dict[str, Any] = field(default_factory=dict)
    velocity_ground: float = math.nan
    """Mean velocity along the ground (m/s): progress ``s`` per second (docs/terrain.md);
    on flat ground it equals ``velocity_x``."""
    hop_distance: float = math.nan
    """Progress along the ground from a hop's lift-off to its landing (m), NaN without one."""

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["window"] = [self.window.start, self.window.end]
        return d


def steady_window(result: SimulationResult, settle_time: float | None = None) -> Window:
    """Whole motor periods after the ramp plus the settling time (see module docstring)."""
    cfg = result.config
    t = result.time
    settle = cfg.sim.settle_time if settle_time is None else settle_time
    start = cfg.command.t_start + cfg.ramp_time + settle
    end = float(t[-1])
    if start >= end:
        start = float(t[0])
    period = cfg.motor_period
    if math.isfinite(period):
        n = math.floor((end - start) / period + 1e-9)
        if n >= 1:
            end = start + n * period
    return Window(start, end)


def _interp(t: np.ndarray, v: np.ndarray, at: float) -> float:
    return float(np.interp(at, t, v))


def mean_velocity(result: SimulationResult, window: Window) -> float:
    """Mean dx/dt over the window: (x(end) - x(start)) / length (m/s)."""
    t = result.time
    x = result["x"].values
    return (_interp(t, x, window.end) - _interp(t, x, window.start)) / window.length


def ground_velocity(result: SimulationResult, window: Window) -> float:
    """Mean progress along the ground over the window, (s(end) - s(start)) / length (m/s)."""
    if result.config.terrain.kind == "flat" or "s" not in result.data:
        return mean_velocity(result, window)   # s is x on flat ground
    t = result.time
    s = result["s"].values
    return (_interp(t, s, window.end) - _interp(t, s, window.start)) / window.length


def contact_fractions(result: SimulationResult, window: Window) -> list[float]:
    """Fraction of the window each tip touches the ground (from the exact air-time counter)."""
    t = result.time
    air = result["air_time"].values
    out = []
    for i in range(air.shape[1]):
        a = _interp(t, air[:, i], window.end) - _interp(t, air[:, i], window.start)
        # rounded: the counter sums dt per step, so 'never in the air' is exactly 1
        out.append(round(min(1.0, max(0.0, 1.0 - a / window.length)), 9))
    return out


def stick_phases(contact: np.ndarray, min_len: int) -> int:
    """Number of runs of 'stick' samples at least ``min_len`` long that end in a slip."""
    count = 0
    run = 0
    for c in contact:
        if c == 1:
            run += 1
        else:
            if c >= 2 and run >= min_len:
                count += 1
            run = 0
    return count


def _window_contact(result: SimulationResult, window: Window,
                    min_periods: float) -> tuple[np.ndarray, float, int]:
    """Contact states in the window, the sample interval (s) and the shortest stick phase
    that counts (samples)."""
    t = result.time
    m = (t >= window.start) & (t <= window.end)
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 1.0
    period = result.config.motor_period
    min_len = max(1, round(min_periods * period / dt)) if math.isfinite(period) else 1
    return result["contact"].values[m], dt, min_len


def stick_slip_frequency(result: SimulationResult, window: Window,
                         min_periods: float = MIN_STICK_PERIODS) -> list[float]:
    """Stick-slip frequency of each rod (Hz): the dominant frequency of its stick indicator
    (1 while stuck, 0 otherwise) over the window, found as the largest peak of its spectrum.

    A rod counts as sticking and slipping only if it has at least one stick phase of
    ``min_periods`` motor periods that ends in a slip; otherwise its frequency is 0 (always
    stuck, always sliding, or only chattering at the sampling rate). The spectrum, unlike a
    count of phases, is not thrown off by a cycle that sticks twice or not at all.
    """
    contact, dt, min_len = _window_contact(result, window, min_periods)
    out = []
    for i in range(contact.shape[1]):
        c = contact[:, i]
        if len(c) < 4 or stick_phases(c, min_len) == 0:
            out.append(0.0)
            continue
        x = (c == 1).astype(float)
        spectrum = np.abs(np.fft.rfft(x - x.mean()))
        freqs = np.fft.rfftfreq(len(x), dt)
        out.append(round(float(freqs[1 + int(np.argmax(spectrum[1:]))]), 9))
    return out


def stick_rate(result: SimulationResult, window: Window,
               min_periods: float = MIN_STICK_PERIODS) -> list[float]:
    """Stick phases per second of each rod (Hz): runs of 'stick' samples at least
    ``min_periods`` motor periods long that end in a slip. At most the motor frequency when
    the rod sticks once per cycle; lower when it sticks in only some cycles."""
    contact, _dt, min_len = _window_contact(result, window, min_periods)
    return [stick_phases(contact[:, i], min_len) / window.length for i in range(contact.shape[1])]


def tip_heights(result: SimulationResult) -> np.ndarray:
    """Height of each rod tip above the local ground, along its normal (m); (time, rod)."""
    tip_y = result["tip_y"].values
    if result.config.terrain.kind == "flat":
        return tip_y
    from .terrain import to_ground

    return to_ground(result.config.terrain, result["tip_x"].values, tip_y)[1]


def max_tip_height(result: SimulationResult, window: Window) -> float:
    """Highest tip above the (local) ground in the window (m)."""
    t = result.time
    m = (t >= window.start) & (t <= window.end)
    return float(tip_heights(result)[m].max()) if m.any() else 0.0


def vibration_mode(velocity: float, contact: list[float],
                   air_fraction: float = AIR_FRACTION) -> str:
    """``stationary``, ``micro-hopping`` (a tip leaves the ground, Sec. 3.1.2) or ``crawling``."""
    if abs(velocity) < STATIONARY_SPEED:
        return "stationary"
    if min(contact) <= 1.0 - air_fraction:
        return "micro-hopping"
    return "crawling"


def analyse(result: SimulationResult, settle_time: float | None = None,
            air_fraction: float = AIR_FRACTION) -> Metrics:
    """All steady-state metrics and the mode of a run.

    Modes: ``rotational-hopping`` (a hop off an edge, :func:`bimodal.hop.detect_hop`),
    ``ballistic`` (the robot flew longer than any micro-hop without such a hop, as the
    vibration preset does at Ryugu), else the vibration modes. ``extra["notes"]`` says
    when the run ended with the robot still in flight (too short to see it land).
    """
    from .hop import detect_hop, hop_distance, long_flight

    w = steady_window(result, settle_time)
    v = mean_velocity(result, w)
    vg = ground_velocity(result, w)
    cf = contact_fractions(result, w)
    hop = detect_hop(result)
    notes = []
    if hop is not None:
        mode = "rotational-hopping"
        if hop.get("landing_time") is None:
            notes.append(f"the run ended before the hop landed (lift-off at {hop['time']:.4g} s,"
                         f" apex {'reached' if hop['apex_reached'] else 'not yet reached'}):"
                         " run longer (sim.duration) to see the landing")
    elif (flight := long_flight(result)) is not None:
        mode = "ballistic"
        start, span, landed = flight
        notes.append(f"the robot left the surface at {start:.4g} s and flew {span:.4g} s"
                     + (" before landing" if landed else
                        ", still in flight when the run ended: run longer (sim.duration) to"
                        " see it land"))
    else:
        mode = vibration_mode(vg, cf, air_fraction)   # along the ground (= x on flat ground)
    return Metrics(mode=mode, velocity_x=v, max_tip_height=max_tip_height(result, w),
                   contact_fraction=cf, stick_slip_hz=stick_slip_frequency(result, w),
                   window=w, hop=hop, stick_rate_hz=stick_rate(result, w),
                   extra={"notes": notes} if notes else {}, velocity_ground=vg,
                   hop_distance=hop_distance(result, hop))
