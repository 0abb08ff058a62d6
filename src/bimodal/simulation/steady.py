"""End a vibration run once its steady state has converged (docs/model.md, "Convergence").

A run that settles into a steady gait after its motor ramp gains nothing from more
simulated time: :func:`continue_run` integrates it in chunks of whole motor periods
(``every``: half a half-window) and, after each, compares the two halves of the last
analysis window (each ``half`` seconds long, a whole number of motor periods). The
change between the halves,
extrapolated linearly to the full run's window (``k = max(1, (until - end) / half)``
halves later), must stay within half the tolerance (the other half is margin for what
the extrapolation misses):

- the mean CoM velocity: ``k |v2 - v1| <= (atol_velocity + rtol max(|v1|, |v2|)) / 2``;
- the contact fraction of every rod tip: ``k |c2 - c1| <= atol_contact / 2``;
- the highest tip: ``k |h2 - h1| <= (atol_height + rtol max(h1, h2)) / 2``;
- the stick-slip of every rod: the same dominant frequency in both halves
  (:func:`~bimodal.analysis.metrics.dominant_stick_frequency`), and stick phases that
  differ in number by at most one;
- and the body touches the ground (a rod tip or a corner) in every motor period of the
  window: a long flight (at 1.25e-3 G a micro-hop can last a second) keeps its velocity
  and contact, and its apex makes the two halves' highest tips alike.

When all this holds at two successive tests (one alone is too often a coincidence of an
irregular gait) the run stops and the analysis window is those halves
(``steady_window`` attribute of the result, which :func:`bimodal.analysis.metrics.
steady_window` takes): a window of the same length as the full run's, only earlier. A run
that never converges runs to its end and is the same run bit for bit. The chunks leave the
kernel's per-step arithmetic alone (the global step count, ``P_CHUNK``), so a stopped run
is a bit-identical prefix of the full run, and the decision is a function of the run
alone: the same configuration stops at the same step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from bimodal.analysis.metrics import MIN_STICK_PERIODS, dominant_stick_frequency, stick_phases
from bimodal.core import layout as L

RTOL = 0.01
"""Relative tolerance of the velocity and tip-height checks (-): 1% of the value."""

ATOL_VELOCITY = 1e-5
"""Absolute velocity tolerance (m/s): the stationary threshold of the mode classifier
(:data:`bimodal.analysis.metrics.STATIONARY_SPEED`), below which speeds are not told apart."""

ATOL_CONTACT = 2e-3
"""Contact-fraction tolerance (-): a fifth of the 1% air fraction that makes micro-hopping."""

ATOL_HEIGHT = 1e-5
"""Absolute tip-height tolerance (m): 10 micrometres."""

MARGIN = 0.5
"""The extrapolated change must stay within this fraction of each tolerance."""

PASSES = 2
"""Successive tests that must pass before a run stops."""


@dataclass(frozen=True)
class SteadyStop:
    """When and how to test a run for a converged steady state.

    Attributes
    ----------
    first : float
        The first time a run may stop (s): the ramp's end plus two halves.
    until : float
        The end of the full run (s): where its window lies, for the extrapolation.
    half : float
        Length of each half of the analysis window (s), whole motor periods.
    every : float
        Interval between tests (s): whole motor periods.
    period : float
        The motor period (s): the slots of the touch test and the shortest stick phase
        that counts; when the motor does not turn, a twentieth of the window.
    periodic : bool
        False when the motor does not turn (``every`` is then no period).
    rtol, atol_velocity, atol_contact, atol_height : float
        Tolerances of the three checks (module docstring).
    """

    first: float
    until: float
    half: float
    every: float
    period: float
    periodic: bool = True
    rtol: float = RTOL
    atol_velocity: float = ATOL_VELOCITY
    atol_contact: float = ATOL_CONTACT
    atol_height: float = ATOL_HEIGHT

    def converged(self, out: np.ndarray, end: float) -> bool:
        """True when the two halves before ``end`` agree (``out``: the rows recorded so far)."""
        t = out[:, L.O_T]
        a, m, b = end - 2.0 * self.half, end - self.half, end
        if t[0] > a or t[-1] < b:
            return False
        # the rows of the window and one either side (what interpolation at its ends reads)
        i0 = max(0, int(np.searchsorted(t, a)) - 1)
        out = out[i0:int(np.searchsorted(t, b, side="right")) + 1]
        t = out[:, L.O_T]
        n_rods = (out.shape[1] - L.NO_BASE) // L.NOR
        xa, xm, xb = np.interp((a, m, b), t, out[:, L.O_X]).tolist()
        v1 = (xm - xa) / (m - a)
        v2 = (xb - xm) / (b - m)
        k = max(1.0, (self.until - end) / self.half) / MARGIN
        if k * abs(v2 - v1) > self.atol_velocity + self.rtol * max(abs(v1), abs(v2)):
            return False
        first, second = (t >= a) & (t <= m), (t >= m) & (t <= b)
        # a flight longer than a period is no steady gait, even when both halves agree (the
        # highest tip on the two sides of a long hop's apex, its constant velocity)
        cols = [L.NO_BASE + i * L.NOR + L.OR_MODE for i in range(n_rods)]
        touch = (out[:, cols] != 0.0).any(axis=1) | (out[:, L.O_NCORNER] > 0.0)
        span = (t >= a) & (t < b)
        slots = round(2.0 * self.half / self.period)
        hit = np.floor((t[span & touch] - a) / self.period).astype(np.int64)
        if slots > 0:
            seen = np.zeros(slots, dtype=bool)
            seen[np.clip(hit, 0, slots - 1)] = True
            if not seen.all():
                return False
        for i in range(n_rods):
            col = L.NO_BASE + i * L.NOR
            air = out[:, col + L.OR_AIRT]
            c1 = (np.interp(m, t, air) - np.interp(a, t, air)) / (m - a)
            c2 = (np.interp(b, t, air) - np.interp(m, t, air)) / (b - m)
            if k * abs(c2 - c1) > self.atol_contact:
                return False
        tips = out[:, L.NO_BASE + L.OR_TIPY::L.NOR][:, :n_rods]
        h1, h2 = float(tips[first].max()), float(tips[second].max())
        if k * abs(h2 - h1) > self.atol_height + self.rtol * max(h1, h2, 0.0):
            return False
        # stick-slip: the same dominant frequency and (within one) as many stick phases
        dt = float(t[1] - t[0]) if t.size > 1 else 1.0
        min_len = max(1, round(MIN_STICK_PERIODS * self.period / dt)) if self.periodic else 1
        for col in cols:
            c1, c2 = out[first, col], out[second, col]
            if (dominant_stick_frequency(c1, dt, min_len)
                    != dominant_stick_frequency(c2, dt, min_len)
                    or abs(stick_phases(c1, min_len) - stick_phases(c2, min_len)) > 1):
                return False
        return True


def continue_run(run, inp, q: np.ndarray, rs: np.ndarray, cs: np.ndarray, out: np.ndarray,
                 k: int, n_steps: int, stride: int, rule: SteadyStop | None
                 ) -> tuple[int, int, int, tuple[float, float] | None]:
    """Integrate from the state (q, rs, cs) at step ``q[Q_STEP]`` (not yet evaluated) to step
    ``n_steps``, writing rows into ``out`` from row ``k`` on (rows before it: the run so
    far), as ``run`` would from the start; with ``rule``, stop at the first test time at
    which it finds the steady state converged.

    Returns (rows, status, step, window): rows of ``out`` filled, the kernel's status, the
    step at which the run ended, and the converged analysis window (start, end) in s, or
    None when the run went to its end (or a hop or a divergence ended it). The run is the
    same bit for bit as one call of ``run`` over all its steps.
    """
    dt = float(inp.p[L.P_DT])
    done = int(q[L.Q_STEP])
    p = inp.p.copy()
    p[L.P_CHUNK] = 1.0     # a chunk leaves its last step to the next one
    j = passes = 0
    while rule is not None:
        end = rule.first + j * rule.every
        j += 1
        # the first recorded step at or after the test time, so x(end) is interpolated; a
        # chunk records its steps but its last, so it runs one step past that one
        target = math.ceil(end / (dt * stride) - 1e-9) * stride
        if target >= n_steps:
            break
        if target < done:
            continue
        rows, status, step = run(p, inp.rods, inp.corners, inp.prof, q, rs, cs,
                                 target + 1 - done, stride, out[k:])
        k += rows
        done += step
        if status != L.ST_OK or done <= target:   # diverged, or a hop's tail ended the run
            return k, int(status), done, None
        passes = passes + 1 if rule.converged(out[:k], end) else 0
        if passes >= PASSES:
            # the run ends at its sample at step `target`, as a run of `target` steps does
            return k, int(status), target, (end - 2.0 * rule.half, end)
    p[L.P_CHUNK] = 0.0
    rows, status, step = run(p, inp.rods, inp.corners, inp.prof, q, rs, cs, n_steps - done,
                             stride, out[k:])
    return k + rows, int(status), done + step, None
