"""The predicted distribution of a trip's arrival, from the planner's own segment models.

Monte Carlo over the policy as solved before the trip starts: each sample starts at the
remaining distance, takes the policy's segment for where it is (the best action at the
nearest point of the value function's 1 mm grid), draws the segment's outcome from the
same model the planner optimised (Gaussian with the mean and spread the planner uses, or
for a short segment the predicted mean times a score drawn from the tail model's
ensemble scores, planning/tail.py), ends tipped over with the segment's p_tip, and goes
on until it is within the tolerance, has overshot, or nothing is worth doing. The
executed trip re-plans with learnt corrections; the forecast is of the plan it starts
with. Quantiles of the arrival error (reached - target), of the time and of the energy.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from bimodal.planning.planner import Policy

QUANTILES = (0.05, 0.25, 0.5, 0.75, 0.95)
"""The quantiles reported (the 5-95 % interval is the stated 90 % interval)."""
SAMPLES = 4000
"""Monte Carlo samples of a forecast."""


@dataclass(frozen=True)
class ArrivalForecast:
    """The forecast of one trip: outcome probabilities and quantiles (:data:`QUANTILES`)
    of the arrival error (m, reached - target, over the samples not tipped over), the time
    (s) and the energy (J)."""

    samples: int
    p_reached: float
    p_overshot: float
    p_short: float
    p_tipped: float
    quantiles: tuple[float, ...]
    error_m: tuple[float, ...]
    time_s: tuple[float, ...]
    energy_J: tuple[float, ...]

    def interval(self) -> tuple[float, float]:
        """The stated 90 % interval of the arrival error (m)."""
        return self.error_m[0], self.error_m[-1]

    def to_dict(self) -> dict[str, Any]:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.__dict__.items()}


def forecast(policy: Policy, remaining: float | None = None, *, samples: int = SAMPLES,
             seed: int = 0, max_segments: int = 40) -> ArrivalForecast:
    """The arrival distribution of ``policy`` from ``remaining`` m to go (default: its
    whole distance), from ``samples`` Monte Carlo trips of its segment models."""
    rng = np.random.default_rng(seed)
    r0 = policy.distance if remaining is None else float(remaining)
    r, t, e, tipped = sample_trips(policy, np.full(samples, r0), rng, max_segments)
    return summarize(samples, -r, t, e, tipped, policy.tolerance)


def sample_trips(policy: Policy, remaining: np.ndarray, rng: np.random.Generator,
                 max_segments: int = 40) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                  np.ndarray]:
    """Monte Carlo trips of ``policy``, one from each distance of ``remaining`` (m): the
    distance left at the end (negative: overshot), the time (s), the energy (J) and whether
    the trip tipped over, one per sample (the draws of ``rng``, in the order :func:`forecast`
    has always made them)."""
    from bimodal.planning.planner import FAIL

    grid = policy.r
    q = policy._expect(policy.V, grid)            # (actions, grid)
    best = np.argmin(q, axis=0)
    worth = q[best, np.arange(len(grid))] < FAIL
    tol = policy.tolerance
    r = np.array(remaining, dtype=float)
    samples = len(r)
    t = np.zeros(samples)
    e = np.zeros(samples)
    live = np.ones(samples, bool)
    tipped = np.zeros(samples, bool)
    mu, sd, p = policy._mu, policy._sd, policy._p
    dur = np.array([a.duration for a in policy.actions])
    en = np.array([a.energy for a in policy.actions])
    for _ in range(max_segments):
        live &= (np.abs(r) > tol) & (r >= -tol)
        gi = np.clip(np.rint((r - grid[0]) / (grid[1] - grid[0])).astype(int), 0, len(grid) - 1)
        live &= worth[gi]
        if not live.any():
            break
        idx = np.where(live)[0]
        a = best[gi[idx]]
        d = mu[a] + sd[a] * rng.standard_normal(len(idx))
        for k in np.unique(a):
            sc = policy._ratio[k]
            if sc is not None:
                sel = a == k
                d[sel] = mu[k] * rng.choice(sc, size=int(sel.sum()))
        tip = rng.random(len(idx)) < p[a]
        r[idx] -= d
        t[idx] += dur[a]
        e[idx] += en[a]
        tipped[idx[tip]] = True
        live[idx[tip]] = False
    return r, t, e, tipped


def quantiles(x: np.ndarray) -> tuple[float, ...]:
    """The :data:`QUANTILES` of ``x`` (NaN for none)."""
    if not len(x):
        return (float("nan"),) * len(QUANTILES)
    return tuple(float(v) for v in np.quantile(x, QUANTILES))


def summarize(samples: int, err: np.ndarray, t: np.ndarray, e: np.ndarray,
              tipped: np.ndarray, tol: float) -> ArrivalForecast:
    """The forecast of sampled trips: arrival errors ``err`` (m, reached - target), times,
    energies and whether each tipped over; reached = within ``tol`` and upright."""
    ok = ~tipped
    reached = ok & (np.abs(err) <= tol)
    return ArrivalForecast(samples, float(reached.mean()), float((ok & (err > tol)).mean()),
                           float((ok & (err < -tol)).mean()), float(tipped.mean()), QUANTILES,
                           quantiles(err[ok]), quantiles(t), quantiles(e))
