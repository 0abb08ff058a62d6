"""Choose the next segment: dynamic programming over the remaining distance.

The state is the distance r still to go (the robot at rest between segments); an
action is a segment (F_Md, T_Md, t_brake) of the surrogate, t_brake on a finer grid
than the map's (linear interpolation between its points; beyond the longest one only
where the drive's steady window was measured: the map's last cell plus the measured
long drive, the ramp as it ran and the steady speed after it). Its outcome is Gaussian with
the surrogate's mean and spread, or for a segment predicted to move less than
:data:`~bimodal.planning.tail.SHORT`, the predicted mean times the ratio nodes the map's
ensembles give (planning/tail.py, ``tail="ensemble"``); with probability p_tip the robot
ends tipped over (a failure). The value function

    V(r) = 0                                   for |r| <= tolerance (arrived)
    V(r) = FAIL + |r| FAIL                     for r < -tolerance (overshot: it cannot back up)
    V(r) = min_a  c(a) + p_tip FAIL + (1 - p_tip) E[V(r - d_a)]     otherwise

is found by value iteration on a grid of r (``STEP``), the expectation by 3-point
Gauss-Hermite quadrature (or over the tail model's nodes). c(a) is the segment's duration
(``minimize="time"``) or its energy (``"energy"``). In closed loop the executor corrects
the surrogate with what the executed segments did (per force and torque: the mean ratio
of measured to predicted displacement, and the spread of that ratio) and solves again.
This is the MDP of stochastic hopping planners (Hockman and Pavone) on one dimension,
with the crawl's precision and the hop's landing spread in one action set.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import numpy as np

from bimodal.model.params import ConfigError
from bimodal.planning.surrogate import Surrogate, stop_time

FAIL = 1.0e4
"""Cost of a failure (tipped over, overshot), in s or J: far above any plan's cost."""
STEP = 1.0e-3
"""Grid of the remaining distance (m)."""
EXTRA_DRIVE = (24.0, 32.0, 48.0, 64.0, 96.0, 128.0, 192.0, 256.0)
"""Drive times beyond the map (s): offered only for drives whose steady window was
measured (:class:`~bimodal.planning.surrogate.SteadyDrive`), predicted from it."""
REL_SD = 0.2
"""Least spread of a segment's displacement, as a fraction of its mean. The map's spread
over a few phases from the static equilibrium understates how differently a segment
does from the state the last one left (measured in closed loop: 15-35 % for short
pulses); the executor's corrections raise it further where that is seen."""
TAILS = ("ensemble", "gauss")
"""Outcome models: ``ensemble``, short segments from the map's ensembles (planning/tail.py),
the rest Gaussian; ``gauss``, every segment Gaussian (the planner before issue 24's tail)."""
TAIL = "ensemble"
"""The default outcome model."""
_GH_X, _GH_W = np.polynomial.hermite_e.hermegauss(3)
_GH_W = _GH_W / _GH_W.sum()


@dataclass(frozen=True)
class Action:
    """One candidate segment and what the surrogate predicts for it."""

    i: int           # force index
    key: tuple[int, int]  # (torque index, peak-speed class): segments that do the same
    j: int           # torque index
    F_Md: float
    T_Md: float
    t_brake: float   # drive time before braking (s)
    duration: float  # drive + brake + settle (s)
    d_mean: float
    d_sd: float
    energy: float
    p_tip: float
    kind: str


def actions(s: Surrogate) -> list[Action]:
    """Every candidate segment of the surrogate (finer t_brake grid, extrapolated)."""
    g = s.grid
    tb_map = np.array(g.brake_times)
    fine = sorted(set(np.round(np.geomspace(tb_map[0], tb_map[-1], 16), 4)) | set(tb_map)
                  | {t for t in EXTRA_DRIVE if t > tb_map[-1]})
    out = []
    for i, F in enumerate(g.forces):
        for j, T in enumerate(g.torques):
            d, sd, e, pt = s.d_mean[i, j], s.d_sd[i, j], s.e_mean[i, j], s.p_tip[i, j]
            kind = s.kind(i, j)
            for tb in fine:
                if tb <= tb_map[-1]:
                    k = int(np.searchsorted(tb_map, tb, side="right") - 1)
                    k = min(k, len(tb_map) - 2) if len(tb_map) > 1 else 0
                    if len(tb_map) == 1:
                        dm, dsd, em, p = d[0], sd[0], e[0], pt[0]
                    else:
                        w = (tb - tb_map[k]) / (tb_map[k + 1] - tb_map[k])
                        dm = (1 - w) * d[k] + w * d[k + 1]
                        dsd = (1 - w) * sd[k] + w * sd[k + 1]
                        em = (1 - w) * e[k] + w * e[k + 1]
                        p = max(pt[k], pt[k + 1]) if 0 < w < 1 else pt[k if w == 0 else k + 1]
                else:
                    # beyond the map: only with a measured steady drive (surrogate.steady):
                    # the map's last cell plus what the long runs did from there (their
                    # ramp as measured, the steady speed past the runs' end); none else
                    sd_ = (s.steady or {}).get((i, j))
                    if sd_ is None or not sd_.valid or tb_map[-1] < sd_.ramp_end:
                        continue
                    ddm, ddsd, dem = sd_.advance(float(tb_map[-1]), float(tb))
                    dm = d[-1] + ddm
                    dsd = math.hypot(sd[-1], ddsd)
                    em = e[-1] + max(dem, 0.0)
                    p = pt[-1]
                if not (np.isfinite(dm) and np.isfinite(em)):
                    continue
                dur = tb + stop_time(s.config, F, T, tb) + g.settle
                jm = s.config.motor.J_M
                peak = min(math.sqrt(F / (s.config.motor.m_e * s.config.motor.r_e)),
                           T * tb / jm)
                key = (j, round(2.0 * math.log2(max(peak, 1e-3))))
                out.append(Action(i, key, j, F, T, float(tb), float(dur), float(dm), float(dsd),
                                  float(em), float(p), kind))
    return out


def check_inputs(distance: float, minimize: str, tolerance: float) -> None:
    """One-line :class:`ConfigError` for a bad target, objective or tolerance."""
    if minimize not in ("time", "energy"):
        raise ConfigError(f"minimize = {minimize!r} is not known: choose time or energy")
    if (isinstance(distance, bool) or not isinstance(distance, numbers.Real)
            or not (math.isfinite(distance) and 0.0 < distance <= 100.0)):
        raise ConfigError(f"distance = {distance!r} is out of range: must be > 0 and <= 100 m")
    if (isinstance(tolerance, bool) or not isinstance(tolerance, numbers.Real)
            or not (math.isfinite(tolerance) and 0.0 < tolerance < distance)):
        raise ConfigError(f"tolerance = {tolerance!r} is out of range: must be > 0 and below"
                          f" the distance ({distance:g} m)")


class Policy:
    """The value function of one target and objective; ``best(r)`` is the next segment."""

    def __init__(self, s: Surrogate, distance: float, minimize: str = "time",
                 tolerance: float = 2e-3,
                 corrections: dict[tuple[int, int], tuple[float, float]] | None = None,
                 tail: str = TAIL):
        check_inputs(distance, minimize, tolerance)
        if tail not in TAILS:
            raise ConfigError(f"tail = {tail!r} is not known: choose {' or '.join(TAILS)}")
        self.surrogate = s
        self.distance = distance
        self.minimize = minimize
        self.tolerance = tolerance
        self.tail = tail
        self.actions = actions(s)
        if not self.actions:
            raise ConfigError("the surrogate map has no usable segment (every cell failed)")
        a = self.actions
        # corrections learnt in closed loop: per (force, torque) a scale of the predicted
        # displacement and an extra spread (m), from the segments executed so far
        self.corrections = dict(corrections or {})
        scale = np.array([self.corrections.get(x.key, (1.0, 0.0))[0] for x in a])
        extra = np.array([self.corrections.get(x.key, (1.0, 0.0))[1] for x in a])
        self._mu = scale * np.array([x.d_mean for x in a])
        base = np.maximum(np.array([x.d_sd for x in a]), REL_SD * np.abs(self._mu))
        self._sd = np.sqrt((scale * np.maximum(base, 1e-4)) ** 2 + extra ** 2)
        self._nodes, self._w, self._ratio = self._outcomes(extra)
        self._tail_rows = np.array([k for k, q in enumerate(self._ratio) if q is not None],
                                   dtype=np.int64)
        self._p = np.array([x.p_tip for x in a])
        self._c = np.array([x.duration if minimize == "time" else x.energy for x in a])
        # a tiny time weight breaks ties between equally cheap segments
        self._c = self._c + 1e-6 * np.array([x.duration for x in a])
        lo = -max(0.2, 4 * float(np.max(self._sd)))
        hi = distance + 0.05
        self.r = np.arange(lo, hi + STEP, STEP)
        self.V = self._solve()

    def _outcomes(self, extra: np.ndarray) -> tuple[np.ndarray, np.ndarray, list]:
        """(actions, K) displacement nodes and weights of each action's outcome, and per
        action the tail model's scores (None: Gaussian). Gaussian: 3-point Gauss-Hermite
        (the other nodes weigh 0); short segments with ``tail="ensemble"``: the predicted
        mean times the ratio nodes of planning/tail.py, widened about their mean by the
        learnt extra spread."""
        from bimodal.planning.tail import BINS, tail_model

        k = max(len(_GH_X), len(BINS))
        n_a = len(self.actions)
        nodes = np.repeat(self._mu[:, None], k, axis=1)
        nodes[:, :len(_GH_X)] = self._mu[:, None] + self._sd[:, None] * _GH_X[None, :]
        w = np.zeros((n_a, k))
        w[:, :len(_GH_X)] = _GH_W[None, :]
        ratio: list = [None] * n_a
        if self.tail == "gauss":
            return nodes, w, ratio
        tm = tail_model(self.surrogate)
        on_map = set(self.surrogate.grid.brake_times)
        for idx, x in enumerate(self.actions):
            if not (0.0 < x.d_mean < tm.short_m and x.kind == "crawl"):
                continue
            on = x.t_brake in on_map
            got = tm.nodes(on)
            if got is None:
                continue
            q, qw = got
            nd = self._mu[idx] * q
            m = float((qw * nd).sum())
            var = float((qw * (nd - m) ** 2).sum())
            if extra[idx] > 0 and var > 0:
                nd = m + (nd - m) * math.sqrt(1.0 + extra[idx] ** 2 / var)
            nodes[idx, :len(q)] = nd
            w[idx] = 0.0
            w[idx, :len(q)] = qw
            ratio[idx] = tm.scores(on)
        return nodes, w, ratio

    def _terminal(self, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        done = np.abs(r) <= self.tolerance
        over = r < -self.tolerance
        return done, over

    def _outcome_values(self, V: np.ndarray, r: np.ndarray) -> np.ndarray:
        """(actions, len(r)) expectation of V(r - d) over each action's outcome nodes.

        V is linear between the points of the grid ``self.r``; below the grid a
        point is an overshoot (``FAIL * (1 - r)``), above it further than planned (V at
        the grid's top). The Gaussian actions' nodes past the third weigh 0 and are
        skipped."""
        n3 = len(_GH_X)
        out = self._interp_sum(V, r, self._nodes[:, :n3], self._w[:, :n3])
        if self._nodes.shape[1] > n3 and self._tail_rows.size:
            k = self._tail_rows
            out[k] += self._interp_sum(V, r, self._nodes[k, n3:], self._w[k, n3:])
        return out

    def _interp_sum(self, V: np.ndarray, r: np.ndarray, nodes: np.ndarray,
                    w: np.ndarray) -> np.ndarray:
        pts = r[None, None, :] - nodes[:, :, None]
        vals = np.interp(pts.ravel(), self.r, V, left=np.nan, right=np.nan).reshape(pts.shape)
        vals = np.where(np.isnan(vals) & (pts < self.r[0]), FAIL * (1 - pts), vals)
        vals = np.where(np.isnan(vals), V[-1], vals)
        return (vals * w[:, :, None]).sum(axis=1)

    def _expect(self, V: np.ndarray, r: np.ndarray) -> np.ndarray:
        """(actions, len(r)) matrix of c + p FAIL + (1 - p) E[V(r - d)]."""
        ev = self._outcome_values(V, r)
        return self._c[:, None] + self._p[:, None] * FAIL + (1 - self._p[:, None]) * ev

    def _solve(self) -> np.ndarray:
        r = self.r
        done, over = self._terminal(r)
        V = np.where(done, 0.0, np.where(over, FAIL * (1 + np.abs(r)), FAIL))
        free = ~(done | over)
        for _ in range(200):
            q = self._expect(V, r[free])
            new = V.copy()
            new[free] = np.minimum(q.min(axis=0), FAIL)
            if np.max(np.abs(new - V)) < 1e-9:
                V = new
                break
            V = new
        return V

    def best(self, r: float) -> tuple[Action | None, float]:
        """The segment to run with ``r`` metres to go, and its expected cost-to-go;
        None when already within the tolerance or when nothing is better than failing."""
        if abs(r) <= self.tolerance or r < -self.tolerance:
            return None, 0.0
        q = self._expect(self.V, np.array([r]))[:, 0]
        k = int(np.argmin(q))
        if q[k] >= FAIL:
            return None, float(q[k])
        return self.actions[k], float(q[k])

    def predicted(self, a: Action) -> tuple[float, float]:
        """(mean, spread) of ``a``'s displacement with the corrections applied (m): of its
        outcome nodes (the Gaussian's mean and spread, or the tail model's)."""
        k = self.actions.index(a)
        m = float((self._w[k] * self._nodes[k]).sum())
        return m, float(math.sqrt(max((self._w[k] * (self._nodes[k] - m) ** 2).sum(), 0.0)))

    def expected_cost(self, r: float) -> float:
        """V(r): the expected cost to go from r (s or J)."""
        return float(np.interp(r, self.r, self.V))
