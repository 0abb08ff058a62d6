"""Vibration propulsion at the conditions of Sec. 3.1.1 (Fig. 3, 8, 9, 10), vibration preset."""

import numpy as np
import pytest

from bimodal.analysis import analyse
from bimodal.params import vibration_preset
from bimodal.simulation import simulate

GRAVITIES = (7.5e-4, 1.0e-3, 1.25e-3, 1.5e-3)


def metrics(F=0.219, g=1.25e-3, **kw):
    cfg = vibration_preset(F).replace(**{"environment.gravity": g, "sim.duration": 20.0, **kw})
    return analyse(simulate(cfg))


@pytest.fixture(scope="module")
def by_gravity():
    return {g: metrics(g=g) for g in GRAVITIES}


def test_velocity_positive_decreasing_and_linear_in_gravity(by_gravity):
    v = np.array([by_gravity[g].velocity_x for g in GRAVITIES])
    assert (v > 0).all()
    assert (np.diff(v) < 0).all()
    fit = np.polyfit(GRAVITIES, v, 1)
    r2 = 1 - ((v - np.polyval(fit, GRAVITIES)) ** 2).sum() / ((v - v.mean()) ** 2).sum()
    assert r2 >= 0.9


def test_velocity_increases_with_force_at_1e3_g(by_gravity):
    v = [metrics(F, 1e-3).velocity_x for F in (0.092, 0.164)] + [by_gravity[1e-3].velocity_x]
    assert v[0] < v[1] < v[2]


def test_micro_hopping_about_2_mm_at_7_5e4_g(by_gravity):
    m = by_gravity[7.5e-4]
    assert m.mode == "micro-hopping"
    assert 1.5e-3 <= m.max_tip_height <= 3.0e-3


def test_crawling_with_2_hz_stick_slip_at_1_25e3_g(by_gravity):
    m = by_gravity[1.25e-3]
    assert m.mode == "crawling"
    assert min(m.contact_fraction) == 1.0
    assert m.stick_slip_hz[0] == pytest.approx(2.0, abs=0.2)   # front rod, as in Fig. 9


@pytest.mark.xfail(strict=True, reason="documented gap (docs/model.md): the rear tip sticks in"
                   " only about a quarter of the motor cycles; the paper shows the front rod only")
def test_rear_rod_sticks_in_most_cycles(by_gravity):
    m = by_gravity[1.25e-3]
    assert m.stick_slip_hz[1] == pytest.approx(2.0, abs=0.2)   # in step with the motor ...
    assert m.stick_rate_hz[1] >= 1.5                           # ... in most of its cycles


CRAWL = [(0.219, 1.25e-3), (0.219, 1.5e-3), (0.092, 1e-3)]


@pytest.mark.parametrize("F,g", CRAWL)
def test_crawling_metrics_converge_when_dt_is_halved(F, g):
    a = metrics(F, g)
    b = metrics(F, g, **{"sim.dt": 5e-5})
    assert a.mode == b.mode == "crawling"
    assert b.velocity_x == pytest.approx(a.velocity_x, rel=0.01)
    assert b.contact_fraction == a.contact_fraction
    assert b.stick_slip_hz[0] == pytest.approx(a.stick_slip_hz[0], rel=0.01)


@pytest.mark.xfail(strict=False, reason="micro-hopping at 0.219 N is irregular (docs/model.md,"
                   " 'Convergence'): its velocity moves 4-6% between dt and dt/2")
@pytest.mark.parametrize("g", [7.5e-4, 1e-3])
def test_micro_hopping_metrics_converge_when_dt_is_halved(by_gravity, g):
    a = by_gravity[g]
    b = metrics(g=g, **{"sim.dt": 5e-5})
    assert b.velocity_x == pytest.approx(a.velocity_x, rel=0.01)
    assert b.max_tip_height == pytest.approx(a.max_tip_height, rel=0.01)


def test_crawling_depends_on_the_initial_eccentric_phase():
    # the steady state at 1.25e-3 G is multistable: the identified phase reaches the
    # crawling state, phase 0 a micro-hopping one (docs/model.md, "Identified geometry")
    m = metrics(**{"motor.theta_M0": 0.0})
    assert m.mode == "micro-hopping"
