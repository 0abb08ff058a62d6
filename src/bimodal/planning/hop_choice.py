"""Which probed hop to take, weighed against the trip's success band (issue 24).

A trip succeeds when it ends within its **band** (5 % of the distance, the benchmarks'
success rule) of the target and upright. The robot cannot back up: a hop that lands past
``room + band`` is a failure nothing later can undo, one that lands short can be followed
by more crawls or hops. Three choices of :data:`HOP_CHOICES`, used by the stall hops
(:func:`.stall.choose_stall_hop`) and the obstacle's re-probed hop
(:func:`.course_hops.choose_obstacle_hop`):

- ``"two-sd"`` (the rule of issue 24's sessions 7-9): a hop fits when its mean advance
  here plus two standard deviations (the larger of here and pooled) stops short of the
  target itself (``room``);
- ``"band"``: from the pooled probes of the command (this state's, the trip's earlier
  ones', the class prior's) :func:`landing_odds` estimates ``p_over`` = P(advance > room +
  band) and ``p_in`` = P(|advance - room| <= band); a hop fits when ``p_over`` is at most
  :data:`BAND_MAX_OVER`, and one that arrives (success x ``p_in`` >= :data:`BAND_ARRIVAL`)
  is preferred over one that only advances;
- ``"band-escape"`` (session 11): ``"band"``, and a way out of a place the crawls cannot
  leave. When :data:`ESCAPE_STALLS` stalls in a row lie outside the band, within one band
  of each other, and none took a hop, crawling on has shown it does not get there: the
  hop most likely to end neither tipped nor past the band (success x (1 - ``p_over``),
  :func:`escape_odds`) is taken if that chance is at least :data:`BAND_ARRIVAL`. A stall
  inside the band is not probed at all (no hop is taken there under ``"band"`` either).

The estimate (:func:`landing_odds`): the pooled advances are shifted to this state's mean
(the location is this state's, the spread and the tail shape the pool's); the fraction
of them past ``room + band`` is shrunk toward a Gaussian tail by two pseudo-probes drawn
from it (Laplace's rule with the Gaussian as its prior: a small pool is not trusted to have
seen the tail), and ``p_over`` is never below that Gaussian's tail (mean here, the larger
standard deviation of here and the pool: the ``two-sd`` rule's Gaussian). ``p_in`` is the
smaller of the Gaussian's and the shrunk fraction (an arrival is not over-promised).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from bimodal.model.params import ConfigError

HOP_CHOICES = ("band", "band-escape", "two-sd")
"""How a probed hop is chosen (module docstring)."""
DEFAULT_HOP_CHOICE = "band"
"""The default of ``hop_choice`` in run_closed_loop, run_course, plan(), plan_course() and
``bimodal plan`` (``"two-sd"`` until session 13). By two rules written down before their
runs (docs/planning.md, "Session 13"): on the 1-D trip (1 m on 2 mm RMS rough ground) it
arrived within 5 % on 7 of 8 held-out terrain seeds against two-sd's 4 (17 and 11 of seeds
0-19); over the 30 mm step on 1 mm RMS ground on 15 of 20 with none tipped against 12 and 2
(over 10 mm: 16 against 13, on held-out seeds 15 each)."""
BAND_FRACTION = 0.05
"""The default success band: this fraction of the trip's distance (the benchmarks' rule)."""
BAND_MAX_OVER = 0.1
"""``"band"``: the largest estimated chance of landing past the band that a hop may carry.
The ``two-sd`` rule allowed a Gaussian 2.3 % past the target itself, which on rough ground
both blocked every hop at the stalls where the trips then stayed stuck (docs/planning.md:
1-D seeds 5-7, 40 segments at 80-200 mm short) and let 4 of 20 course trips run past the
band on a heavier tail than the Gaussian's. A stall near the goal that no hop leaves is a
failure too; 10 % accepts one probe past the band in ten or more pooled probes (not at the
first stall's four: (1 + 2 P_gauss) / 6 > 0.1), chosen before the measurements, not tuned
on them."""
BAND_ARRIVAL = 0.5
"""``"band"``: a hop whose success times ``p_in`` reaches this is an arrival, preferred
(highest first) over the hops that only advance: more likely to end the trip in the band
than not."""
ESCAPE_STALLS = 3
"""``"band-escape"``: stalls in a row outside the band, within one band of each other and
without a hop, after which crawling on is taken to have failed (the trips that stayed stuck
stalled 3-10 times at one place: docs/planning.md). Chosen before any run, not tuned."""
BAND_CHOICES = ("band", "band-escape")
"""The choices that weigh a hop against the band (:func:`landing_odds`)."""


def check_hop_choice(choice: object) -> str:
    """``choice`` if it is one of :data:`HOP_CHOICES`, else a one-line :class:`ConfigError`."""
    if choice not in HOP_CHOICES:
        raise ConfigError(f"hop_choice = {choice!r} is not known: choose one of"
                          f" {', '.join(HOP_CHOICES)}")
    return str(choice)


def resolve_band(band: float | None, distance: float, tolerance: float) -> float:
    """The trip's success band (m): ``band``, or when None :data:`BAND_FRACTION` of
    ``distance`` but not less than ``tolerance`` (a short trip's 5 % can be under it); a
    one-line :class:`ConfigError` unless tolerance <= band <= distance."""
    b = max(BAND_FRACTION * abs(distance), tolerance) if band is None else band
    if (isinstance(b, bool) or not isinstance(b, (int, float)) or not math.isfinite(b)
            or not tolerance <= b <= abs(distance)):
        raise ConfigError(f"band = {band!r} is out of range: must be between the tolerance"
                          f" ({tolerance:g} m) and the distance ({abs(distance):g} m)")
    return float(b)


def _phi(z: float) -> float:
    return 0.5 * math.erfc(-z / math.sqrt(2.0))


def _gauss_above(u: float, m: float, s: float) -> float:
    if s <= 0.0:
        return 1.0 if m > u else 0.0
    return 1.0 - _phi((u - m) / s)


def pooled_spread(here: Sequence[float], pool: Sequence[float]) -> float:
    """The larger of the standard deviations of ``here`` and ``pool`` (0 for fewer than 2)."""
    def sd(v: Sequence[float]) -> float:
        return float(np.std(v, ddof=1)) if len(v) > 1 else 0.0
    return max(sd(here), sd(pool))


def landing_odds(here: Sequence[float], pool: Sequence[float], room: float, band: float,
                 sd: float = 0.0) -> tuple[float, float]:
    """(p_over, p_in) of a hop whose probes from this state advanced ``here`` (m) and
    whose probes pooled over the trip (``here`` among them) advanced ``pool``, with
    ``room`` m left to the target and a success band of ``band`` m (module docstring);
    ``sd``: a floor of the Gaussian's standard deviation (a probe set's own, m)."""
    here = [float(a) for a in here]
    pool = [float(a) for a in pool] or here
    if not here:
        raise ValueError("landing_odds needs at least one probe from here")
    m = float(np.mean(here))
    s = max(sd, pooled_spread(here, pool))
    z = np.asarray(pool) - float(np.mean(pool)) + m
    n = len(z)
    hi, lo = room + band, room - band
    g_over = _gauss_above(hi, m, s)
    g_in = max(0.0, _gauss_above(lo, m, s) - g_over)
    k_over = int(np.sum(z > hi))
    k_in = int(np.sum((z >= lo) & (z <= hi)))
    p_over = max(g_over, (k_over + 2.0 * g_over) / (n + 2.0))
    p_in = min(g_in, (k_in + 2.0 * g_in) / (n + 2.0))
    return p_over, p_in


def escape_odds(p_success: float, p_over: float) -> float:
    """``"band-escape"``'s chance that a hop out of a stuck place neither tips (or stays)
    nor lands past the band: ``p_success`` x (1 - ``p_over``). A hop that lands short of
    the band leaves the trip to crawl or hop on, so it counts as a way out."""
    return p_success * (1.0 - p_over)
