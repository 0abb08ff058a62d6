"""Vibration propulsion at the conditions of Sec. 3.1.1 (Fig. 3, 8, 9, 10), vibration preset.

The preset's geometry was identified with the paper's Eq. 4 (docs/model.md, "Identified
geometry"); with the momentum-conserving eccentric weight (the default) several of the Sec. 3
results no longer hold for it. Each claim is checked under both readings: under Eq. 4 it must
hold; under the default, where it does not, it is a strict xfail naming the gap.
"""

import numpy as np
import pytest

from bimodal.analysis import analyse
from bimodal.analysis.paper import CLAIMS
from bimodal.model.params import vibration_preset
from bimodal.simulation import simulate

GRAVITIES = (7.5e-4, 1.0e-3, 1.25e-3, 1.5e-3)


EQ4 = {"motor.inertial_force": "eq4"}
GAP = ("documented gap (docs/model.md, 'Before and after'): the geometry was identified under"
       " Eq. 4; with the momentum-conserving eccentric weight")


def metrics(F=0.219, g=1.25e-3, **kw):
    cfg = vibration_preset(F).replace(**{"environment.gravity": g, "sim.duration": 20.0, **kw})
    return analyse(simulate(cfg))


@pytest.fixture(scope="module")
def eq4_by_gravity():
    return {g: metrics(g=g, **EQ4) for g in GRAVITIES}


@pytest.fixture(scope="module")
def momentum_by_gravity():
    return {g: metrics(g=g) for g in GRAVITIES}


def gap(reason):
    return pytest.param("momentum", marks=pytest.mark.xfail(strict=True, reason=f"{GAP} {reason}"))


@pytest.fixture
def by_gravity(request, eq4_by_gravity, momentum_by_gravity):
    return eq4_by_gravity if request.param == "eq4" else momentum_by_gravity


@pytest.mark.parametrize("by_gravity", ["eq4", gap("the speed rises again above 1e-3 G")],
                         indirect=True)
def test_velocity_positive_decreasing_and_linear_in_gravity(by_gravity):
    v = np.array([by_gravity[g].velocity_x for g in GRAVITIES])
    assert CLAIMS["velocity_positive"].holds(v.min() * 1e3)
    assert CLAIMS["decreasing_in_g_0.219"].holds(np.diff(v).max() * 1e3)
    fit = np.polyfit(GRAVITIES, v, 1)
    r2 = 1 - ((v - np.polyval(fit, GRAVITIES)) ** 2).sum() / ((v - v.mean()) ** 2).sum()
    assert CLAIMS["linear_in_g"].holds(r2)


@pytest.mark.parametrize("by_gravity", ["eq4", "momentum"], indirect=True)
def test_velocity_increases_with_force_at_1e3_g(by_gravity, request):
    kw = EQ4 if request.node.callspec.params["by_gravity"] == "eq4" else {}
    v = [metrics(F, 1e-3, **kw).velocity_x for F in (0.092, 0.164)] + [by_gravity[1e-3].velocity_x]
    assert CLAIMS["increasing_in_force"].holds(np.diff(v).min() * 1e3)


@pytest.mark.parametrize("by_gravity", ["eq4", gap("the tip rises 3.5 mm")], indirect=True)
def test_micro_hopping_about_2_mm_at_7_5e4_g(by_gravity):
    m = by_gravity[7.5e-4]
    assert m.mode == "micro-hopping"
    assert CLAIMS["micro_hop_height"].holds(m.max_tip_height * 1e3)


@pytest.mark.parametrize("by_gravity", ["eq4", gap("it micro-hops from every phase")],
                         indirect=True)
def test_crawling_with_2_hz_stick_slip_at_1_25e3_g(by_gravity):
    m = by_gravity[1.25e-3]
    assert m.mode == "crawling"
    assert CLAIMS["crawling_contact"].holds(min(m.contact_fraction))
    assert CLAIMS["stick_slip_hz"].holds(m.stick_slip_hz[0])   # front rod, as in Fig. 9


@pytest.mark.xfail(strict=True, reason="documented gap (docs/model.md): the rear tip sticks in"
                   " only about a quarter of the motor cycles; the paper shows the front rod only")
def test_rear_rod_sticks_in_most_cycles(eq4_by_gravity):
    m = eq4_by_gravity[1.25e-3]
    assert CLAIMS["stick_slip_hz"].holds(m.stick_slip_hz[1])   # in step with the motor ...
    assert m.stick_rate_hz[1] >= 1.5                           # ... in most of its cycles


CRAWL = [(0.219, 1.25e-3), (0.219, 1.5e-3), (0.092, 1e-3)]


@pytest.mark.parametrize("F,g", CRAWL)
def test_crawling_metrics_converge_when_dt_is_halved(F, g):
    a = metrics(F, g, **EQ4)
    b = metrics(F, g, **{"sim.dt": 5e-5, **EQ4})
    assert a.mode == b.mode == "crawling"
    assert b.velocity_x == pytest.approx(a.velocity_x, rel=0.01)
    assert b.contact_fraction == a.contact_fraction
    assert b.stick_slip_hz[0] == pytest.approx(a.stick_slip_hz[0], rel=0.01)


def test_crawling_at_0_092_n_converges_with_the_default_eccentric_weight():
    a = metrics(0.092, 1e-3)
    b = metrics(0.092, 1e-3, **{"sim.dt": 5e-5})
    assert a.mode == b.mode == "crawling"
    assert b.velocity_x == pytest.approx(a.velocity_x, rel=0.01)


def _ensemble(g, dt, n_phases, duration=60.0):
    """Micro-hopping statistic (docs/model.md, "Convergence"): the mean over n_phases initial
    eccentric phases, evenly spaced over a turn, of 60 s runs."""
    runs = [metrics(g=g, **{"sim.dt": dt, "sim.duration": duration,
                            "motor.theta_M0": 2 * np.pi * k / n_phases})
            for k in range(n_phases)]
    return (np.mean([m.velocity_x for m in runs]), np.mean([m.max_tip_height for m in runs]))


@pytest.mark.parametrize("g", [7.5e-4, 1e-3])
def test_micro_hopping_velocity_converges_over_16_phases(g):
    v_a, _ = _ensemble(g, 1e-4, 16)
    v_b, _ = _ensemble(g, 5e-5, 16)
    assert v_b == pytest.approx(v_a, rel=0.02)


@pytest.mark.slow
@pytest.mark.parametrize("g", [7.5e-4, 1e-3])
def test_micro_hopping_metrics_converge_over_32_phases(g):
    v_a, h_a = _ensemble(g, 1e-4, 32)
    v_b, h_b = _ensemble(g, 5e-5, 32)
    assert v_b == pytest.approx(v_a, rel=0.02)
    assert h_b == pytest.approx(h_a, rel=0.02)


def test_a_single_micro_hopping_run_does_not_converge():
    # why the statistic above is an ensemble: one run's window maximum moves far more
    a = metrics(g=7.5e-4, **EQ4)
    b = metrics(g=7.5e-4, **{"sim.dt": 5e-5, **EQ4})
    assert abs(b.max_tip_height / a.max_tip_height - 1) > 0.1


def test_crawling_depends_on_the_initial_eccentric_phase():
    # the steady state at 1.25e-3 G is multistable: the identified phase reaches the
    # crawling state, phase 0 a micro-hopping one (docs/model.md, "Identified geometry")
    m = metrics(**{"motor.theta_M0": 0.0, **EQ4})
    assert m.mode == "micro-hopping"
