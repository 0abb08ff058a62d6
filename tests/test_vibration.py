"""Vibration propulsion at the conditions of Sec. 3.1.1 (Fig. 3, 8, 9, 10), vibration preset:
what single runs show and how the metrics converge. The paper's claims are checked on
ensemble means in tests/test_paper_claims.py.
"""

import numpy as np
import pytest

from bimodal.model.params import vibration_preset
from bimodal.simulation import simulate


def metrics(F=0.219, g=1.25e-3, **kw):
    cfg = vibration_preset(F).replace(**{"environment.gravity": g, "sim.duration": 20.0, **kw})
    return simulate(cfg).metrics()


def phase(k, n=8):
    return {"motor.theta_M0": 2 * np.pi * k / n}


@pytest.fixture(scope="module")
def crawl_runs():
    """The 8 phases at 0.092 N, 1e-3 G (20 s runs), each run once: its metrics over the
    steady window and over a window opened at a fixed 2 s settle (the tests below read the
    same runs; each used to simulate its own copy)."""
    out = []
    for k in range(8):
        r = simulate(vibration_preset(0.092).replace(**{"environment.gravity": 1e-3,
                                                        "sim.duration": 20.0, **phase(k)}))
        out.append((r.metrics(), r.metrics(settle_time=2.0)))
    return out


def test_crawling_from_every_initial_eccentric_phase(crawl_runs):
    # at 0.092 N, 1e-3 G every phase settles into crawling (docs/model.md, "Identified
    # geometry"). On the edition-1 robot some phases lifted the rear rod for a few seconds
    # after the ramp, which a window opened at a fixed 2 s settle took for micro-hopping; on
    # the presets' robot (edition 2) no phase does: both windows see crawling
    assert {m.mode for m, _ in crawl_runs} == {"crawling"}
    assert {fixed.mode for _, fixed in crawl_runs} == {"crawling"}


@pytest.mark.parametrize("k", [2, 4])
def test_crawling_metrics_converge_when_dt_is_halved(crawl_runs, k):
    a = crawl_runs[k][0]
    b = metrics(0.092, 1e-3, **{"sim.dt": 5e-5, **phase(k)})
    assert a.mode == b.mode == "crawling"
    # under the printed model the velocity moves by -1.0 % at dt / 2 and -0.7 % more at dt / 4
    # (phases 2 and 4, measured): converging, within issue 20's 5 % on halving dt
    assert b.velocity_x == pytest.approx(a.velocity_x, rel=0.02)
    assert b.contact_fraction == a.contact_fraction
    assert b.stick_slip_hz[0] == pytest.approx(a.stick_slip_hz[0], rel=0.01)


def test_crawling_rods_stick_and_slip_with_the_motor(crawl_runs):
    m = crawl_runs[2][0]
    assert m.mode == "crawling"
    assert min(m.contact_fraction) == 1.0
    assert m.stick_slip_hz == pytest.approx([2.0, 2.0], rel=0.05)   # the 2 Hz motor


def _ensemble(g, dt, n_phases, duration=60.0):
    """Micro-hopping statistic (docs/model.md, "Convergence"): the mean over n_phases initial
    eccentric phases, evenly spaced over a turn, of 60 s runs."""
    runs = [metrics(g=g, **{"sim.dt": dt, "sim.duration": duration, **phase(k, n_phases)})
            for k in range(n_phases)]
    return (np.mean([m.velocity_x for m in runs]), np.mean([m.max_tip_height for m in runs]))


@pytest.mark.parametrize("g", [7.5e-4, 1e-3])
def test_micro_hopping_velocity_converges_over_16_phases(g):
    v_a, _ = _ensemble(g, 1e-4, 16)
    v_b, _ = _ensemble(g, 5e-5, 16)
    assert v_b == pytest.approx(v_a, rel=0.02)


@pytest.fixture(scope="module")
def ensembles_32():
    return {(g, dt): _ensemble(g, dt, 32) for g in (7.5e-4, 1e-3) for dt in (1e-4, 5e-5)}


GAP = "documented gap (docs/model.md, 'Micro-hopping ensembles at 0.219 N'): "


@pytest.mark.slow
@pytest.mark.parametrize("g", [
    pytest.param(7.5e-4, marks=pytest.mark.xfail(strict=True, reason=GAP + (
        "the 32-phase mean velocity moves -2.33 % at dt / 2 (4.1 combined se) and -1.29 %"
        " more at dt / 4: a step effect on the presets' robot"))),
    1e-3])
def test_micro_hopping_velocity_converges_over_32_phases(ensembles_32, g):
    assert ensembles_32[(g, 5e-5)][0] == pytest.approx(ensembles_32[(g, 1e-4)][0], rel=0.02)


@pytest.mark.slow
@pytest.mark.parametrize("g", [
    7.5e-4,
    pytest.param(1e-3, marks=pytest.mark.xfail(strict=True, reason=GAP + (
        "at 1e-3 G most members barely lift (0.08-0.23 mm): the mean maximum tip height"
        " moves +70 % at dt / 2, 1.4 combined se, sampling of a near-zero extreme")))])
def test_micro_hopping_tip_height_converges_over_32_phases(ensembles_32, g):
    assert ensembles_32[(g, 5e-5)][1] == pytest.approx(ensembles_32[(g, 1e-4)][1], rel=0.02)


def test_a_single_micro_hopping_run_does_not_converge():
    # why the statistic above is an ensemble: one run's window maximum moves far more
    a = metrics(g=7.5e-4)
    b = metrics(g=7.5e-4, **{"sim.dt": 5e-5})
    assert a.mode == b.mode == "micro-hopping"
    assert abs(b.max_tip_height / a.max_tip_height - 1) > 0.1
