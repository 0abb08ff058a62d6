"""The map's region claims (issue 26) on small maps built by hand: each passes and fails
where it should, and its value is what the claims table holds against its band."""

import math

import numpy as np
import pytest

from bimodal.analysis import map_claims as mc
from bimodal.analysis.paper import CLAIMS

V, H, T, S, C = "micro-hopping", "rotational-hopping", "tilted", "stationary", "crawling"
FORCES = [0.0, 2.0, 4.0]
TORQUES = [0.0, 0.005, 0.01, 0.02]


def _map(rows, **kw):
    """A map from rows written as printed: T_Md up (last row first), F_Md across."""
    names = np.array(rows[::-1], dtype=object).T          # -> [force, torque]
    torque = kw.pop("torque", TORQUES[: names.shape[1]])
    force = kw.pop("force", FORCES[: names.shape[0]])
    return mc.mode_map(names, force=force, torque=torque, **kw)


CLEAR = [[S, H, H],
         [S, H, H],
         [S, V, H],
         [S, V, V]]


def _holds(key, m):
    return CLAIMS[key].holds(m.value)


def test_components_and_interior():
    assert mc.components([[1, 0, 1], [1, 0, 1], [0, 1, 0]]) == [2, 2, 1]
    assert mc.components(np.zeros((2, 2))) == []
    # diagonal cells are not neighbours
    assert mc.components(np.eye(3)) == [1, 1, 1]
    inside = mc.interior(np.array([["a", "a", "a"], ["a", "a", "b"]]))
    assert inside.tolist() == [[True, True, False], [True, False, False]]


def test_clear_map_passes_every_simulation_claim():
    ds = _map(CLEAR, probability=1.0)
    m = mc.regions_connected(ds)
    assert m.value == 0 and _holds("map_regions_connected", m)
    assert m.detail == {"vibration": [3], "hopping": [5]}
    a = mc.interior_agreement(ds)
    assert a.value == 1.0 and _holds("map_interior_agreement", a)
    h = mc.hopping_above_vibration(ds)
    assert h.value == 1.0 and _holds("map_hopping_above_vibration", h)
    assert h.text == "2 of 2 forces"


def test_an_isolated_hopping_cell_breaks_the_boundary():
    rows = [[S, H, H],
            [S, V, H],
            [S, H, V],    # (2 N, 5 mN m) hops inside the vibration region
            [S, V, V]]
    ds = _map(rows)
    m = mc.regions_connected(ds)
    # vibration: (2 N, 0), (4 N, 0), (4 N, 5) and (2 N, 10) alone; hopping: (2 N, 5) alone
    assert m.detail["vibration"] == [3, 1] and m.detail["hopping"] == [3, 1]
    assert m.value == 2 and not _holds("map_regions_connected", m)
    h = mc.hopping_above_vibration(ds)
    assert h.value == 0.5 and not _holds("map_hopping_above_vibration", h)
    assert "2 N: hops from 5, vibration up to 10 mN m" in h.text


def test_an_empty_region_fails_connectedness():
    ds = _map([[S, V, V], [S, V, V]], torque=[0.0, 0.005])
    m = mc.regions_connected(ds)
    assert m.detail["hopping"] == [] and m.value == 1
    assert not _holds("map_regions_connected", m)
    h = mc.hopping_above_vibration(ds)
    assert h.value == 0.0 and "no hopping cell" in h.text


def test_interior_agreement_is_the_least_away_from_the_boundary():
    rows = [[H, H, H, H],
            [H, H, H, H],
            [V, V, V, V],
            [V, V, V, V]]
    kw = {"force": [1.0, 2.0, 3.0, 4.0]}
    assert mc.interior(_map(rows, **kw)["mode_majority"].values).sum() == 8   # rows 0 and 20
    p = np.full((4, 4), 1.0)
    p[1, 3] = 0.5     # (2 N, 20 mN m): away from the boundary and uncertain -> fails
    p[1, 1] = 0.25    # (2 N, 5 mN m): on the boundary -> not counted
    a = mc.interior_agreement(_map(rows, probability=p, **kw))
    assert a.value == 0.5 and not _holds("map_interior_agreement", a)
    assert a.detail == {"cells": 8, "below": 1}
    assert "(2 N, 20 mN m) rotational-hopping 0.50" in a.text
    p[1, 3] = 0.75    # the band is closed at 0.75
    assert _holds("map_interior_agreement", mc.interior_agreement(_map(rows, probability=p,
                                                                       **kw)))
    # a map without members agrees everywhere; a map with no interior cell is NaN
    assert mc.interior_agreement(_map(CLEAR)).value == 1.0
    chess = _map([[V, H], [H, V]], torque=[0.0, 0.005], force=[1.0, 2.0])
    assert math.isnan(mc.interior_agreement(chess).value)


def test_hopping_above_vibration_at_every_force():
    rows = [[S, T, H],
            [S, T, H],
            [S, V, V],
            [S, V, V]]   # 2 N never hops: tilted above its vibration cells
    h = mc.hopping_above_vibration(_map(rows))
    assert h.value == 0.5 and h.detail["fails"] == ["2 N: no hopping cell"]
    assert not _holds("map_hopping_above_vibration", h)
    # the F_Md = 0 column does not count, and the axes may come in any order
    ds = _map(CLEAR).isel(force=[2, 0, 1], torque=[3, 1, 0, 2])
    assert mc.hopping_above_vibration(ds).value == 1.0
    assert mc.regions_connected(ds).value == 0


# --- the experiment's 25 conditions (Sec. 5.3.1) ------------------------------------------

EF, ET = list(mc.EXPERIMENT_FORCES), list(mc.EXPERIMENT_TORQUES)


def _experiment(majority, crawl):
    """majority and crawling fraction given per torque row, lowest torque first."""
    names = np.array(majority, dtype=object).T
    c = np.array(crawl, float).T
    micro = np.where(np.isin(names, [C, V]), 1.0 - c, 0.0)
    return mc.mode_map(names, force=EF, torque=ET, crawling=c, micro_hopping=micro)


def test_crawling_gives_way_to_micro_hopping():
    maj = [[C, C, V, V, V],
           [C, V, V, V, V],
           [C, V, H, H, H],
           [H] * 5,
           [H] * 5]
    crawl = [[1.0, 0.75, 0.25, 0.0, 0.0],
             [0.75, 0.25, 0.25, 0.0, 0.0],
             [0.75, 0.0, 0.0, 0.0, 0.0],
             [0.0] * 5,
             [0.0] * 5]
    ds = _experiment(maj, crawl)
    r = mc.crawling_not_rising(ds)
    assert r.value == 0.0 and _holds("exp_crawling_not_rising", r)   # "does not rise": <= 0
    assert "1.58 mN m: 100%, 75%, 25%, 0%, 0% at 0.37, 1.47, 3.3, 5.86, 9.16 N" in r.text
    c = mc.crawling_at(ds)
    assert c.value == 1.0 and c.detail == {"cells": 3, "hits": 3}
    assert _holds("exp_crawling_at_0.37N", c)
    m = mc.micro_hopping_at(ds)
    assert m.value == 1.0 and m.detail == {"cells": 4, "hits": 4}
    assert _holds("exp_micro_hopping_at_5.86_9.16N", m)


def test_crawling_that_rises_or_is_missing_fails():
    maj = [[V, C, V, V, V],
           [V, V, V, H, H],
           [H] * 5, [H] * 5, [H] * 5]
    crawl = [[0.25, 0.75, 0.0, 0.0, 0.0],
             [0.0] * 5, [0.0] * 5, [0.0] * 5, [0.0] * 5]
    ds = _experiment(maj, crawl)
    r = mc.crawling_not_rising(ds)
    assert r.value == pytest.approx(0.5) and not _holds("exp_crawling_not_rising", r)
    c = mc.crawling_at(ds)
    assert c.value == 0.0 and not _holds("exp_crawling_at_0.37N", c)
    m = mc.micro_hopping_at(ds)                 # only (5.86, 1.58) and (9.16, 1.58) vibrate
    assert m.value == 1.0 and m.detail["cells"] == 2
    # no vibration cell at the large forces: the paper's micro-hopping is missing -> NaN, fails
    none = _experiment([[V, V, V, H, H]] + [[H] * 5] * 4, [[0.0] * 5] * 5)
    m = mc.micro_hopping_at(none)
    assert math.isnan(m.value) and not _holds("exp_micro_hopping_at_5.86_9.16N", m)
    # a crawling majority at 5.86 N fails the micro-hopping claim
    m = mc.micro_hopping_at(_experiment([[V, V, V, C, V]] + [[H] * 5] * 4,
                                        [[0, 0, 0, 1.0, 0]] + [[0.0] * 5] * 4))
    assert m.value == 0.5


def test_a_tie_is_not_a_majority():
    """mode_majority breaks a 50/50 tie by the mode's code (crawling before micro-hopping):
    the experiment's claims do not count a tied cell as a majority."""
    maj = [[C, V, V, V, V]] + [[H] * 5] * 4
    crawl = [[0.5, 0.0, 0.0, 0.0, 0.5]] + [[0.0] * 5] * 4
    ds = _experiment(maj, crawl)
    assert mc.tied(ds)[:, 0].tolist() == [True, False, False, False, True]
    c = mc.crawling_at(ds)
    assert c.value == 0.0 and "crawling (a tie), crawling 50%" in c.text
    assert mc.micro_hopping_at(ds).value == 0.5     # (9.16 N, 1.58 mN m) is a tie too
    assert not mc.tied(_map(CLEAR)).any()


def test_a_force_not_on_the_map_is_refused():
    with pytest.raises(ValueError, match=r"0\.37"):
        mc.crawling_at(_map(CLEAR))


def test_an_ensemble_map_from_a_sweep_reads_the_same(tmp_path):
    """The functions read a sweep's ensemble map and its majority view alike (one cheap
    simulated grid: 2 x 2 cells, 2 phases)."""
    from bimodal.model.params import hopping_preset
    from bimodal.sweep import majority_view, sweep

    ds = sweep(hopping_preset(), {"force": [0.37, 5.86], "torque": [0.00158, 0.0253]},
               executor="serial", phases=2, progress=False)
    for fn in (mc.regions_connected, mc.interior_agreement, mc.hopping_above_vibration,
               mc.crawling_not_rising, mc.crawling_at):
        a, b = fn(ds), fn(majority_view(ds))
        assert a.text == b.text
        assert a.value == b.value or (math.isnan(a.value) and math.isnan(b.value))


def test_the_new_claims_say_whose_result_they_are():
    for key in ("map_regions_connected", "map_interior_agreement",
                "map_hopping_above_vibration"):
        assert CLAIMS[key].basis == "simulation"
    for key in ("exp_crawling_not_rising", "exp_crawling_at_0.37N",
                "exp_micro_hopping_at_5.86_9.16N"):
        assert CLAIMS[key].basis == "experiment" and "5.3.1" in CLAIMS[key].source
