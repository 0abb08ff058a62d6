"""The short-pulse tail model (planning/tail.py) and the arrival forecast (planning/forecast.py).

Fast tests on synthetic surrogates (no simulation): the leave-out scores are what the map's
phases say, the quantile nodes keep the scores' mean, a heavy upper tail makes the planner
approach in smaller steps than the Gaussian, and the forecast is deterministic, adds up
and follows the model. The claim of docs/planning.md (the 0.05 m time-minimal plan within
2 mm in at least 9 of 10 seeds, on seeds not used to choose the model) runs on the default
map and is marked slow.
"""

from __future__ import annotations

import numpy as np
import pytest

from bimodal import ConfigError, hopping_preset
from bimodal.planning import Policy, SurrogateGrid
from bimodal.planning.forecast import forecast
from bimodal.planning.surrogate import Surrogate
from bimodal.planning.tail import BINS, ensemble_scores, quantile_nodes, tail_model

GRID = SurrogateGrid(forces=(1.0,), torques=(0.003,), brake_times=(0.5, 1.0, 2.0), phases=4)


def synthetic(members: np.ndarray, key: str = "synthetic") -> Surrogate:
    """A one-pair surrogate (1 N, 3 mN m, t_brake 0.5/1/2 s) with the given phases (m)."""
    m = np.asarray(members, float).reshape(1, 1, 3, -1)
    shape = (1, 1, 3)
    return Surrogate(hopping_preset(), GRID, np.nanmean(m, -1), np.nanstd(m, -1, ddof=1),
                     np.full(shape, 0.01), np.zeros(shape),
                     np.full(shape, "crawling", dtype=object), key, "synthetic", members=m)


def test_quantile_nodes_keep_the_mean_and_order():
    rng = np.random.default_rng(3)
    x = rng.lognormal(0.0, 0.4, 37)
    q, w = quantile_nodes(x)
    assert len(q) == len(BINS) and sum(w) == pytest.approx(1.0)
    assert list(q) == sorted(q)
    assert float(np.dot(q, w)) == pytest.approx(float(x.mean()), rel=1e-12)
    assert q[0] >= x.min() and q[-1] <= x.max()
    # the outer node is the mean of the top 5 % of the scores
    top = np.sort(x)[::-1]
    k = 0.05 * len(x)
    expect = (top[:int(k)].sum() + (k - int(k)) * top[int(k)]) / k
    assert q[-1] == pytest.approx(expect, rel=1e-12)


def test_scores_are_the_leave_out_predictions():
    ph = [[0.010, 0.012, 0.011, 0.009],     # 0.5 s: mean 10.5 mm
          [0.030, 0.034, 0.026, 0.030],     # 1 s: mean 30 mm, between 10.5 and 40
          [0.040, 0.040, 0.040, 0.040]]     # 2 s
    s = synthetic(ph)
    on, between = ensemble_scores(s)
    # between: 1 s predicted from 0.5 s and 2 s by interpolation, as the planner does
    pred = 0.0105 + (0.040 - 0.0105) * (0.5 / 1.5)
    assert sorted(between) == pytest.approx(sorted(np.array(ph[1]) / pred))
    # on the map: each phase over the mean of the others (2 s: all equal, ratio 1)
    assert ph[0][1] / np.mean([0.010, 0.011, 0.009]) == pytest.approx(max(on[:4]))
    assert len(on) == 12
    # beyond SHORT no score (a 0.1 m cell)
    far = synthetic(np.array(ph) * 10.0, key="far")
    on2, between2 = ensemble_scores(far)
    assert len(on2) == 0 and len(between2) == 0


def test_tipped_phases_give_no_score():
    ph = np.array([[0.010, 0.012, np.nan, 0.009], [0.03] * 4, [0.04] * 4])
    on, _ = ensemble_scores(synthetic(ph, key="tip"))
    assert np.isfinite(on).all() and len(on) == 3 + 4 + 4


def test_unknown_tail_is_refused():
    with pytest.raises(ConfigError, match="tail = 'student' is not known"):
        Policy(synthetic(np.full((3, 4), 0.01)), 0.05, tail="student")


def heavy() -> Surrogate:
    # one phase in four moves twice as far: the Gaussian of the cell's mean and spread
    # (floored at 20 %) gives it little weight, the scores a top node near 2
    rows = []
    for d in (0.004, 0.008, 0.016):
        rows.append([d, d, d, 2.0 * d])
    return synthetic(rows, key="heavy")


def test_the_tail_makes_the_approach_cautious():
    s = heavy()
    g = Policy(s, 0.02, "time", 1e-3, tail="gauss")
    e = Policy(s, 0.02, "time", 1e-3, tail="ensemble")
    tm = tail_model(s)
    assert tm.on_nodes[-1] > 1.5
    # the same actions, other outcome models: every short action's nodes are mean x ratio
    k = next(i for i, a in enumerate(e.actions) if a.t_brake == 2.0)
    assert e._nodes[k, :len(BINS)] == pytest.approx(e._mu[k] * np.array(tm.on_nodes))
    assert g._w[k].sum() == pytest.approx(1.0) and e._w[k].sum() == pytest.approx(1.0)
    # from 21 mm to go the Gaussian risks a longer pulse than the tail model does
    ag, _ = g.best(0.021)
    ae, _ = e.best(0.021)
    assert ae.d_mean < ag.d_mean
    # and the tail model expects to need more time
    assert e.expected_cost(0.021) > g.expected_cost(0.021)


def test_forecast_adds_up_and_is_deterministic():
    s = heavy()
    p = Policy(s, 0.02, "time", 1e-3)
    a = forecast(p, samples=2000, seed=1)
    b = forecast(p, samples=2000, seed=1)
    assert a == b
    assert a.p_reached + a.p_overshot + a.p_short + a.p_tipped == pytest.approx(1.0)
    lo, hi = a.interval()
    assert lo <= a.error_m[2] <= hi
    assert list(a.time_s) == sorted(a.time_s) and a.time_s[0] > 0
    d = a.to_dict()
    assert set(d) >= {"p_reached", "error_m", "time_s", "energy_J", "quantiles"}


def test_forecast_of_a_sure_segment():
    # every phase of every cell moves the same: all scores are 1, so a short segment's
    # outcome is its mean (the Gaussian's 20 % floor does not apply) -> it arrives
    s = synthetic([[0.004] * 4, [0.008] * 4, [0.016] * 4], key="sure")
    p = Policy(s, 0.016, "time", 1e-3)
    f = forecast(p, samples=500, seed=0)
    assert f.p_reached == pytest.approx(1.0)
    assert abs(f.error_m[2]) < 1e-9


# --- the claim of docs/planning.md, on the default map -----------------------------------

@pytest.fixture(scope="module")
def full():
    from bimodal.planning import load_or_build

    return load_or_build(hopping_preset(), max_workers=2)


@pytest.mark.slow
def test_five_centimetres_time_minimal_within_2_mm_on_held_out_seeds(full):
    # seeds 10-19 were not used to choose the model (seeds 0-9 were)
    from bimodal.planning import run_closed_loop

    ok = 0
    for seed in range(10, 20):
        res = run_closed_loop(Policy(full, 0.05, "time", 2e-3), 0.05, seed=seed)
        ok += abs(res.error_m) <= 2e-3
    assert ok >= 9
