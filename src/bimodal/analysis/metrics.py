"""Measurements a researcher takes from a run: steady velocity, tip height, contact,
stick-slip, and the locomotion mode (Sec. 3.1.2; rotational hopping in :mod:`bimodal.analysis.hop`).

The steady-state window opens when the run is steady (:mod:`bimodal.analysis.steady_state`:
the MSER truncation of its block statistics after the motor ramp, ramp time
J_M omega_Md / T_Md, Fig. 1(b)), never before ``sim.settle_time`` after the ramp, and spans a
whole number of motor periods, so the centrifugal force's own oscillation averages out of the
velocity; with less than one period left it spans what is left.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from bimodal.model.vocabulary import Contact, Mode

if TYPE_CHECKING:
    from bimodal.simulation.result import SimulationResult

STATIONARY_SPEED = 1e-5
"""|velocity| below this (m/s, = 0.01 mm/s) is ``stationary``."""

AIR_FRACTION = 0.01
"""A tip in the air for at least this fraction of the window makes the mode ``micro-hopping``."""

STICK = int(Contact.STICK)
SLIP = int(Contact.SLIP_FORWARD)  # and SLIP_BACKWARD above it

MICRO_HOP_BAND_DEG = 15.0
"""Micro-hopping keeps the attitude within this band of the rest attitude (deg) over the
window: the vibration preset's micro-hops stay within 2 deg, the map's within 9 deg
(:data:`bimodal.analysis.hop.HOP_TILT_DEG` is the same number: a lift-off beyond it is a hop)."""

TUMBLE_DEG = 90.0
"""A body that turned further than this from its rest attitude (deg), at any time of the
run, onto a side or over, without a hop, ``tumbled``."""

WHEELIE_CONTACT = 0.1
"""A rod touching for at most this fraction of the window while another keeps contact
(at least 1 - air fraction) is held off the ground: a ``wheelie``."""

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
    # the whole run (docs/energy.md): energy drawn, mechanical only for the ideal motor,
    # electrical for the pid motor; per metre of |x(end) - x(start)|, and E / (M g d)
    energy_J: float = math.nan
    cost_of_transport: float = math.nan
    cost_of_transport_mgd: float = math.nan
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
    """Whole motor periods from the start of the steady state to the end of the run (see
    the module docstring).

    ``settle_time`` given: the window opens exactly that long after the ramp (a fixed
    window, as a measurement clipped to its recording needs). A run that stopped once its
    steady state converged (``bimodal.simulation.steady``) carries the window it converged
    over (``steady_window`` attribute): that is the window, unless ``settle_time`` is given.
    """
    cfg = result.config
    converged = result.data.attrs.get("steady_window")
    if converged is not None and settle_time is None:
        return Window(float(converged[0]), float(converged[1]))
    t = result.time
    if settle_time is None:
        from .steady_state import steady_start

        start = steady_start(result)[0]
    else:
        start = cfg.command.t_start + cfg.ramp_time + settle_time
    end = float(t[-1])
    if start >= end:
        start = float(t[0])
    period = cfg.motor_period
    if math.isfinite(period):
        n = math.floor((end - start) / period + 1e-9)
        if n >= 1:
            end = start + n * period
    return Window(start, end)


def series(result: SimulationResult, name: str) -> np.ndarray:
    """The values of one variable of a run (the variable's own array: a DataArray would be
    built anew for each of the dozens the analysis of a run reads)."""
    return result.data.variables[name].values


def _interp(t: np.ndarray, v: np.ndarray, at: float) -> float:
    return float(np.interp(at, t, v))


def mean_velocity(result: SimulationResult, window: Window) -> float:
    """Mean dx/dt over the window: (x(end) - x(start)) / length (m/s)."""
    t = result.time
    x = series(result, "x")
    return (_interp(t, x, window.end) - _interp(t, x, window.start)) / window.length


def ground_velocity(result: SimulationResult, window: Window) -> float:
    """Mean progress along the ground over the window, (s(end) - s(start)) / length (m/s)."""
    if result.config.terrain.kind == "flat" or "s" not in result.data:
        return mean_velocity(result, window)   # s is x on flat ground
    t = result.time
    s = series(result, "s")
    return (_interp(t, s, window.end) - _interp(t, s, window.start)) / window.length


def contact_fractions(result: SimulationResult, window: Window) -> list[float]:
    """Fraction of the window each tip touches the ground (from the exact air-time counter)."""
    t = result.time
    air = series(result, "air_time")
    out = []
    for i in range(air.shape[1]):
        a = _interp(t, air[:, i], window.end) - _interp(t, air[:, i], window.start)
        # rounded: the counter sums dt per step, so 'never in the air' is exactly 1
        out.append(round(min(1.0, max(0.0, 1.0 - a / window.length)), 9))
    return out


def stick_phases(contact: np.ndarray, min_len: int) -> int:
    """Number of runs of 'stick' samples at least ``min_len`` long that end in a slip."""
    c = np.asarray(contact)
    if c.size == 0:
        return 0
    stick = np.concatenate(([False], c == STICK, [False]))
    edges = np.flatnonzero(stick[1:] != stick[:-1])   # run starts and ends, alternately
    starts, ends = edges[0::2], edges[1::2]           # ends: the first sample after a run
    counted = (ends - starts >= min_len) & (ends < c.size)
    return int(np.count_nonzero(c[ends[counted]] >= SLIP))


def _window_contact(result: SimulationResult, window: Window,
                    min_periods: float) -> tuple[np.ndarray, float, int]:
    """Contact states in the window, the sample interval (s) and the shortest stick phase
    that counts (samples)."""
    t = result.time
    m = (t >= window.start) & (t <= window.end)
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 1.0
    period = result.config.motor_period
    min_len = max(1, round(min_periods * period / dt)) if math.isfinite(period) else 1
    return series(result, "contact")[m], dt, min_len


def stick_slip_frequency(result: SimulationResult, window: Window,
                         min_periods: float = MIN_STICK_PERIODS) -> list[float]:
    """Stick-slip frequency of each rod (Hz): the dominant frequency of its stick indicator
    (1 while stuck, 0 otherwise) over the window, found as the largest peak of its spectrum.

    A rod counts as sticking and slipping only if it has at least one stick phase of
    ``min_periods`` motor periods that ends in a slip; otherwise its frequency is 0 (always
    stuck, always sliding, or only chattering at the sampling rate). The spectrum, unlike a
    count of phases, is not thrown off by a cycle that sticks twice or not at all.
    """
    return _stick_slip(*_window_contact(result, window, min_periods))


def _stick_slip(contact: np.ndarray, dt: float, min_len: int) -> list[float]:
    return [dominant_stick_frequency(contact[:, i], dt, min_len)
            for i in range(contact.shape[1])]


def dominant_stick_frequency(contact: np.ndarray, dt: float, min_len: int) -> float:
    """The stick-slip frequency of one rod's contact states sampled every ``dt`` s (Hz;
    :func:`stick_slip_frequency`)."""
    if len(contact) < 4 or stick_phases(contact, min_len) == 0:
        return 0.0
    x = (contact == STICK).astype(float)
    spectrum = np.abs(np.fft.rfft(x - x.mean()))
    freqs = np.fft.rfftfreq(len(x), dt)
    return round(float(freqs[1 + int(np.argmax(spectrum[1:]))]), 9)


def stick_rate(result: SimulationResult, window: Window,
               min_periods: float = MIN_STICK_PERIODS) -> list[float]:
    """Stick phases per second of each rod (Hz): runs of 'stick' samples at least
    ``min_periods`` motor periods long that end in a slip. At most the motor frequency when
    the rod sticks once per cycle; lower when it sticks in only some cycles."""
    contact, _dt, min_len = _window_contact(result, window, min_periods)
    return _stick_rate(contact, min_len, window)


def _stick_rate(contact: np.ndarray, min_len: int, window: Window) -> list[float]:
    return [stick_phases(contact[:, i], min_len) / window.length for i in range(contact.shape[1])]


def tip_heights(result: SimulationResult) -> np.ndarray:
    """Height of each rod tip above the local ground, along its normal (m); (time, rod)."""
    tip_y = series(result, "tip_y")
    if result.config.terrain.kind == "flat":
        return tip_y
    from bimodal.model.terrain import to_ground

    return to_ground(result.config.terrain, series(result, "tip_x"), tip_y)[1]


def max_tip_height(result: SimulationResult, window: Window) -> float:
    """Highest tip above the (local) ground in the window (m)."""
    t = result.time
    m = (t >= window.start) & (t <= window.end)
    return float(tip_heights(result)[m].max()) if m.any() else 0.0


def vibration_mode(velocity: float, contact: list[float],
                   air_fraction: float = AIR_FRACTION, tilt_deg: float = 0.0,
                   front: int | None = None) -> str:
    """The mode of a run that neither hopped, flew nor tumbled, from its steady velocity,
    contact fractions and largest attitude excursion ``tilt_deg`` over the window:

    - ``stationary``: |velocity| below :data:`STATIONARY_SPEED`;
    - ``crawling``: every tip touches for more than 1 - ``air_fraction`` of the window;
    - ``wheelie``: the front rod (index ``front`` in ``contact``; None: not known, no
      wheelie) touches for at most :data:`WHEELIE_CONTACT` of the window, held off the
      ground, while another keeps contact (Sec. 5.3.2, "lifting the front elastic body
      like a motorcycle wheelie"): vibration propulsion;
    - ``micro-hopping``: a tip leaves the ground (Sec. 3.1.2) with the attitude within
      :data:`MICRO_HOP_BAND_DEG`;
    - ``tilted``: a tip leaves the ground with the attitude beyond that band (a body pitched
      onto its front rod with the rear one up is this, not a wheelie).
    """
    if abs(velocity) < STATIONARY_SPEED:
        return Mode.STATIONARY.value
    if min(contact) > 1.0 - air_fraction:
        return Mode.CRAWLING.value
    if front is not None and len(contact) > 1 and contact[front] <= WHEELIE_CONTACT and max(
            c for i, c in enumerate(contact) if i != front) > 1.0 - air_fraction:
        return Mode.WHEELIE.value
    if abs(tilt_deg) <= MICRO_HOP_BAND_DEG:
        return Mode.MICRO_HOPPING.value
    return Mode.TILTED.value


def front_rod(config: Any, velocity: float = 0.0) -> int:
    """Index of the front rod: the root furthest forward in the body frame, forward being
    the direction of travel (+X unless the velocity is negative)."""
    xs = [r[0] for r in config.elastic.roots]
    return int(np.argmin(xs)) if velocity < 0 else int(np.argmax(xs))


def observed_rods(result: SimulationResult) -> list[int]:
    """Indices of the rods whose tips the run observed: every rod of a simulation; for a
    measurement (``source == "measurement"``), the rods its ``measured_rods`` attribute
    declares."""
    if result.data.attrs.get("source") != "measurement":
        return list(range(result.n_rods))
    return list(json.loads(result.data.attrs.get("measured_rods", "[]")))


def analyse(result: SimulationResult, settle_time: float | None = None,
            air_fraction: float = AIR_FRACTION) -> Metrics:
    """All steady-state metrics and the mode of a run, simulated or measured.

    A measurement declares what it observed (``source`` and ``measured_rods``
    attributes, :mod:`bimodal.lab.mocap`); it goes through the same analysis, with the
    window clipped to the recording, the contact fraction, stick-slip frequency and
    tip height of an unobserved rod NaN, and a mode that claims no more than was seen:
    ``stationary`` from the velocity alone, ``micro-hopping`` if an observed tip leaves
    the ground, ``crawling`` only if every tip was observed and touches, else
    ``undetermined``.
    """
    if result.data.attrs.get("source") != "measurement":
        return _analyse_complete(result, settle_time, air_fraction)
    cfg = result.config
    t0 = float(result.time[0])
    w = steady_window(result, settle_time)
    if w.start < t0:
        # the recording starts after the window would open: open it with the recording
        settle_time = t0 - cfg.command.t_start - cfg.ramp_time
    m = _analyse_complete(result, settle_time, air_fraction)
    known = observed_rods(result)
    cf = [c if i in known else math.nan for i, c in enumerate(m.contact_fraction)]
    ss = [f if i in known else math.nan for i, f in enumerate(m.stick_slip_hz)]
    win = (result.time >= m.window.start) & (result.time <= m.window.end)
    heights = series(result, "tip_y")[win][:, known] if known else np.empty((0, 0))
    top = float(heights.max()) if heights.size else math.nan
    if abs(m.velocity_x) < STATIONARY_SPEED:
        mode = Mode.STATIONARY.value
    elif not known:
        mode = Mode.UNDETERMINED.value  # the CoM alone cannot tell crawling from micro-hopping
    else:
        mode = vibration_mode(m.velocity_x, [cf[i] for i in known], air_fraction)
        if mode == Mode.CRAWLING.value and len(known) < result.n_rods:
            mode = Mode.UNDETERMINED.value
    extra = {**m.extra, "source": "measurement", "measured_rods": known}
    return dataclasses.replace(m, mode=mode, contact_fraction=cf, stick_slip_hz=ss,
                               max_tip_height=top, extra=extra)


def _analyse_complete(result: SimulationResult, settle_time: float | None = None,
                      air_fraction: float = AIR_FRACTION) -> Metrics:
    """All steady-state metrics and the mode of a run that observed everything.

    Modes, in this order (docs/model.md, "Locomotion modes"): ``rotational-hopping`` (a hop
    off a corner or a rod, :func:`bimodal.analysis.hop.detect_hop`), ``ballistic`` (the
    robot flew longer than any micro-hop without such a hop, as the vibration preset does
    at Ryugu), ``tumbling`` (turned beyond :data:`TUMBLE_DEG` at some time of the run
    without either), else the vibration modes of :func:`vibration_mode`.
    ``extra["notes"]`` says when the run ended with the robot still in flight (too short to
    see it land); ``extra["lifted_rod"]`` names the rod a wheelie holds up.
    """
    from .hop import (
        ballistic_limit,
        flights,
        hop_distance,
        hop_of,
        long_flight,
        pose_of,
        tilt_deg,
    )

    w = steady_window(result, settle_time)
    v = mean_velocity(result, w)
    vg = ground_velocity(result, w)
    cf = contact_fractions(result, w)
    # the flights and the attitude, read by several of the tests below, computed once
    spans = flights(result)
    tilt = tilt_deg(result)
    hop = hop_of(result, spans, tilt)
    notes = []
    extra: dict[str, Any] = {}
    if hop is not None:
        mode = Mode.ROTATIONAL_HOPPING.value
        if hop.get("landing_time") is None:
            notes.append(f"the run ended before the hop landed (lift-off at {hop['time']:.4g} s,"
                         f" apex {'reached' if hop['apex_reached'] else 'not yet reached'}):"
                         " run longer (sim.duration) to see the landing")
    elif (flight := long_flight(result, spans=spans)) is not None:
        mode = Mode.BALLISTIC.value
        start, span, landed = flight
        notes.append(f"the robot left the surface at {start:.4g} s and flew {span:.4g} s"
                     + (" before landing" if landed else
                        ", still in flight when the run ended: run longer (sim.duration) to"
                        " see it land"))
    else:
        turned = float(np.abs(tilt).max()) if tilt.size else 0.0
        if turned > TUMBLE_DEG:
            mode = Mode.TUMBLING.value
            notes.append(f"the body turned {turned:.0f} deg from its rest attitude without a"
                         " hop")
        else:
            t = result.time
            m = (t >= w.start) & (t <= w.end)
            # the pose (modulo a turn) over the window
            band = float(np.abs(pose_of(tilt[m])).max()) if m.any() else 0.0
            # along the ground (= x on flat ground)
            front = front_rod(result.config, vg)
            mode = vibration_mode(vg, cf, air_fraction, band, front=front)
            if mode == Mode.WHEELIE.value:
                extra["lifted_rod"] = front
                notes.append(f"the front rod (rod {front}) held off the ground")
            if mode != Mode.STATIONARY.value and m.any() and not np.any(
                    result["omega_M"].values[m] != 0.0):
                # nothing drives it: the body slides or topples off an unstable rest
                notes.append(f"the motor did not turn in the window, yet the robot moved at"
                             f" {vg * 1e3:.3g} mm/s: that is not locomotion (it is not at"
                             f" rest on its rods: it slides or topples)")
        unfinished = next(((s, e) for s, e in spans if e is None), None)
        t = result.time
        if unfinished is not None and t[unfinished[0]] <= w.start:
            # airborne over the whole window: the window saw no gait, and the flight has not
            # lasted long enough to be called ballistic; say so rather than name a mode alone
            start = float(t[unfinished[0]])
            notes.append(f"no rod tip or corner touched the ground in the analysis window: the"
                         f" robot left the surface at {start:.4g} s and was still in flight at"
                         f" the end ({float(t[-1]) - start:.4g} s; a flight over"
                         f" {ballistic_limit(result):.4g} s is ballistic), so {mode} is not"
                         " a measured gait: run longer (sim.duration) to see it land")
    from .energy import energy_budget

    budget = energy_budget(result)
    contact, dt, min_len = _window_contact(result, w, MIN_STICK_PERIODS)
    return Metrics(mode=mode, velocity_x=v, max_tip_height=max_tip_height(result, w),
                   contact_fraction=cf, stick_slip_hz=_stick_slip(contact, dt, min_len),
                   window=w, hop=hop, stick_rate_hz=_stick_rate(contact, min_len, w),
                   extra={**extra, "notes": notes} if notes else extra, energy_J=budget.energy_J,
                   cost_of_transport=budget.cost_of_transport,
                   cost_of_transport_mgd=budget.cost_of_transport_mgd, velocity_ground=vg,
                   hop_distance=hop_distance(result, hop))
