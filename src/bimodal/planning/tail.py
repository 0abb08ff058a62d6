"""The outcome of a short segment, from the ratios the map's ensembles show (issue 24).

The planner's Gaussian (mean and spread of a cell's four phases, the spread at least
``REL_SD`` of the mean) is right for the long drives, whose phases agree within a few
per cent, and too narrow for short segments: a pulse's displacement changes steeply and
not monotonically with its drive time (at 0.25 N with the 3 mN m ramp the map holds
11.4 mm at 0.5 s, 33.3 mm at 1 s and 29.5 mm at 2 s), and the planner asks for drive
times between the map's, interpolated linearly.

The tail model replaces the Gaussian of every segment predicted to move less than
:data:`SHORT` by an empirical distribution of the ratio ``moved / predicted``, read from
the map's own ensembles by leaving data out (split-conformal style scores):

- **between the map's drive times** (the interpolated actions): each crawling cell
  (F_Md, T_Md, t_brake) inside the drive-time axis is predicted by interpolating its two
  neighbours' means, as the planner interpolates, and each of its phases' displacement is
  divided by that prediction;
- **on the map's drive times**: each phase's displacement divided by the mean of the
  cell's other phases (the leave-one-out prediction).

Only cells whose prediction is below :data:`SHORT` give scores; identical cells (a pulse
that brakes before the ramp reaches any force's speed runs the same for every F_Md) count
once. Each set of scores becomes :data:`BINS`-weighted nodes (the mean of the scores in
each probability bin of their empirical distribution: the outer bins hold the tails), and
a segment's outcome is its predicted mean times a node. Hops and tipped phases give no
score (their risk is the map's p_tip).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from bimodal.planning.surrogate import Surrogate

SHORT = 0.05
"""Segments predicted to move less than this (m) get the ensemble's ratio distribution."""
BINS = (0.05, 0.20, 0.50, 0.20, 0.05)
"""Probability bins of the score distribution; each gives one node (the scores' mean in it)."""
POOL = True
"""One distribution for every short segment, on or between the map's drive times: the
scores of both leave-out predictions pooled (from rest, a cell's phases agree more than
the same pulse does after another segment; the leave-a-cell-out scores cover that)."""
MIN_SCORES = 8
"""Fewer scores than this: no tail model for that kind of action (the Gaussian is kept)."""


@dataclass(frozen=True)
class TailModel:
    """Nodes and weights of ``moved / predicted`` for short segments, on and between the
    map's drive times, and how many scores each set came from."""

    on_nodes: tuple[float, ...]
    on_weights: tuple[float, ...]
    between_nodes: tuple[float, ...]
    between_weights: tuple[float, ...]
    on_scores: tuple[float, ...]
    between_scores: tuple[float, ...]
    short_m: float = SHORT

    @property
    def n_on(self) -> int:
        return len(self.on_scores)

    @property
    def n_between(self) -> int:
        return len(self.between_scores)

    def scores(self, on_map: bool) -> np.ndarray | None:
        """The raw scores behind :meth:`nodes` (None where there is no tail model)."""
        if not (self.on_nodes if on_map else self.between_nodes):
            return None
        return np.array(self.on_scores if on_map else self.between_scores)

    def nodes(self, on_map: bool) -> tuple[np.ndarray, np.ndarray] | None:
        """(ratios, weights) for an action on (True) or between the map's drive times."""
        q, w = ((self.on_nodes, self.on_weights) if on_map else
                (self.between_nodes, self.between_weights))
        if not q:
            return None
        return np.array(q), np.array(w)

    def to_json(self) -> dict[str, Any]:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.__dict__.items()}


def quantile_nodes(scores: np.ndarray, bins: tuple[float, ...] = BINS
                   ) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """The mean of the sorted scores within each probability bin (a bin's share of a score
    on its edge is split), and the bins' weights."""
    x = np.sort(np.asarray(scores, dtype=float))
    n = len(x)
    edges = np.concatenate([[0.0], np.cumsum(bins)]) * n
    nodes = []
    for lo, hi in itertools.pairwise(edges):
        # weight of each score i (occupying [i, i+1)) inside [lo, hi)
        i = np.arange(n)
        w = np.clip(np.minimum(i + 1, hi) - np.maximum(i, lo), 0.0, None)
        nodes.append(float((w * x).sum() / w.sum()))
    return tuple(nodes), tuple(float(b) / float(sum(bins)) for b in bins)


def ensemble_scores(s: Surrogate) -> tuple[np.ndarray, np.ndarray]:
    """(on-map scores, between-map scores) of :func:`tail_model` from ``s.members``."""
    if s.members is None:
        return np.array([]), np.array([])
    tb = np.array(s.grid.brake_times)
    on, between = [], []
    seen: set[tuple] = set()
    for i in range(len(s.grid.forces)):
        for j in range(len(s.grid.torques)):
            if s.kind(i, j) != "crawl":
                continue
            m = s.members[i, j]                     # (brake_times, members), NaN = tipped
            for k in range(len(tb)):
                row = m[k]
                key = tuple(np.round(np.nan_to_num(row, nan=9e9), 7))
                if key in seen:
                    continue
                seen.add(key)
                ok = row[np.isfinite(row)]
                if len(ok) >= 2:
                    for a in range(len(ok)):
                        pred = (ok.sum() - ok[a]) / (len(ok) - 1)
                        if 1e-4 < pred < SHORT:
                            on.append(ok[a] / pred)
                if 0 < k < len(tb) - 1:
                    lo = np.nanmean(m[k - 1])
                    hi = np.nanmean(m[k + 1])
                    w = (tb[k] - tb[k - 1]) / (tb[k + 1] - tb[k - 1])
                    pred = (1 - w) * lo + w * hi
                    if np.isfinite(pred) and 1e-4 < pred < SHORT:
                        between.extend((ok / pred).tolist())
    return np.array(on), np.array(between)


_CACHE: dict[tuple[str, int], TailModel] = {}


def tail_model(s: Surrogate) -> TailModel:
    """The tail model of ``s`` (empty node sets where fewer than :data:`MIN_SCORES`)."""
    ck = (s.key, id(s.members))
    if ck in _CACHE and _CACHE[ck].short_m == SHORT:
        return _CACHE[ck]
    on, between = ensemble_scores(s)
    if POOL:
        on = between = np.concatenate([on, between])
    qo, wo = quantile_nodes(on) if len(on) >= MIN_SCORES else ((), ())
    qb, wb = quantile_nodes(between) if len(between) >= MIN_SCORES else ((), ())
    tm = TailModel(qo, wo, qb, wb, tuple(on.tolist()), tuple(between.tolist()), SHORT)
    if len(_CACHE) > 8:
        _CACHE.clear()
    _CACHE[ck] = tm
    return tm
