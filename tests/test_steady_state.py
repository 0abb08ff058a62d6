"""The steady-state window (bimodal.analysis.steady_state): MSER truncation of block
statistics after the motor ramp, floored at sim.settle_time (docs/model.md)."""

import doctest

import numpy as np
import pytest

from bimodal.analysis import steady_state
from bimodal.analysis.metrics import analyse, steady_window
from bimodal.analysis.steady_state import (
    BLOCK_MIN,
    block_edges,
    block_statistics,
    mser_truncation,
    steady_start,
)
from bimodal.simulation import simulate
from bimodal.simulation.result import SimulationResult


def test_docstring_examples():
    failed, tried = doctest.testmod(steady_state, extraglobs={"np": np})[:2]
    assert tried >= 2 and failed == 0


def test_mser_cuts_a_transient_and_no_more():
    steady = 1.0 + 0.01 * (-1.0) ** np.arange(20)     # oscillates, does not drift
    assert mser_truncation(steady) == 0
    x = steady.copy()
    x[:3] = [9.0, 6.0, 3.0]                             # a start-up transient of 3 blocks
    assert mser_truncation(x) == 3


def test_mser_never_cuts_more_than_half():
    x = np.linspace(10.0, 0.0, 12)                      # drifts throughout
    assert mser_truncation(x) <= 6


@pytest.mark.parametrize("x", [np.ones(3), np.full(10, 0.25), np.array([1.0, np.nan, 2, 3, 4])])
def test_mser_nothing_to_cut(x):
    """Too few blocks, constant to round-off, or not finite: no truncation."""
    assert mser_truncation(x) == 0


def test_block_edges_whole_periods_of_at_least_block_min():
    e = block_edges(1.0, 11.3, 0.5)                     # 2 Hz motor: 2 periods = 1 s
    np.testing.assert_allclose(e, 1.0 + np.arange(11))
    e = block_edges(0.0, 3.0, 0.04)                     # 25 Hz: 25 periods
    np.testing.assert_allclose(np.diff(e), 1.0)
    assert e.size == 4
    e = block_edges(0.0, 5.0, 0.3)                      # 4 periods, 1.2 s, >= BLOCK_MIN
    np.testing.assert_allclose(np.diff(e), 1.2)
    assert np.diff(e).min() >= BLOCK_MIN
    assert e[-1] <= 5.0
    np.testing.assert_allclose(block_edges(0.0, 3.5, float("inf")), [0, 1, 2, 3])  # no motor
    np.testing.assert_allclose(block_edges(2.0, 1.0, 0.5), [2.0])     # nothing after start


@pytest.fixture(scope="module")
def crawl(vib):
    """A short run of the vibration preset; the tests overwrite its series."""
    return simulate(vib.replace(**{"sim.duration": 16.0}))


def _with(result: SimulationResult, **values: np.ndarray) -> SimulationResult:
    ds = result.data.copy(deep=True)
    for name, v in values.items():
        ds[name].values[...] = v
    return SimulationResult(result.config, ds)


def _constructed(result: SimulationResult, transient_until: float | None) -> SimulationResult:
    """Steady motion (10 mm/s, every tip touching, tips at 0.1 mm) after the ramp; with
    ``transient_until``, rod 0 is in the air half the time and the CoM moves at 40 mm/s
    until then."""
    cfg = result.config
    t = result.time
    ramp_end = cfg.command.t_start + cfg.ramp_time
    fast = np.zeros_like(t, dtype=bool) if transient_until is None else (
        (t > ramp_end) & (t < transient_until))
    v = np.where(fast, 0.04, 0.01)
    x = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t))])
    air = np.zeros(result.data["air_time"].shape)
    dt_air = np.where(fast, 0.5, 0.0)
    air[:, 0] = np.concatenate([[0.0], np.cumsum(dt_air[1:] * np.diff(t))])
    tip = np.full(result.data["tip_y"].shape, 1e-4)
    tip[fast, 0] = 5e-3
    return _with(result, x=x, air_time=air, tip_y=tip)


def test_block_statistics_of_a_constructed_run(crawl):
    r = _constructed(crawl, None)
    cfg = r.config
    edges = block_edges(cfg.command.t_start + cfg.ramp_time, float(r.time[-1]), cfg.motor_period)
    s = block_statistics(r, edges)
    assert set(s) == {"velocity", "max_tip_height"} | {f"contact_{i}" for i in range(r.n_rods)}
    np.testing.assert_allclose(s["velocity"], 0.01, rtol=1e-6)
    np.testing.assert_allclose(s["contact_0"], 1.0)
    np.testing.assert_allclose(s["max_tip_height"], 1e-4)


def test_a_steady_run_opens_at_the_floor(crawl):
    r = _constructed(crawl, None)
    cfg = r.config
    start, cuts = steady_start(r)
    assert set(cuts.values()) == {0}
    assert start == pytest.approx(cfg.command.t_start + cfg.ramp_time + cfg.sim.settle_time)
    assert steady_window(r).start == pytest.approx(start)


def test_a_transient_past_the_floor_is_cut(crawl):
    cfg = crawl.config
    ramp_end = cfg.command.t_start + cfg.ramp_time
    until = ramp_end + cfg.sim.settle_time + 3.0          # 3 s past the floor
    r = _constructed(crawl, until)
    start, cuts = steady_start(r)
    assert max(cuts.values()) > 0
    # the window opens at the first block boundary after the transient, not before it
    assert until <= start < until + BLOCK_MIN + 1e-9
    m = analyse(r)
    assert m.window.start == pytest.approx(start)
    assert m.velocity_x == pytest.approx(0.01, rel=1e-3)   # the transient's 40 mm/s is out
    assert m.contact_fraction[0] == pytest.approx(1.0)


def test_the_floor_is_the_least_settling_time(crawl):
    r = _constructed(crawl, None)
    cfg = r.config
    start, _ = steady_start(r, least_settle=5.0)
    assert start == pytest.approx(cfg.command.t_start + cfg.ramp_time + 5.0)


def test_a_given_settle_time_is_a_fixed_window(crawl):
    r = _constructed(crawl, crawl.config.command.t_start + crawl.config.ramp_time + 6.0)
    cfg = r.config
    w = steady_window(r, settle_time=1.0)
    assert w.start == pytest.approx(cfg.command.t_start + cfg.ramp_time + 1.0)


def test_a_real_run_opens_after_the_floor_and_within_half(crawl):
    cfg = crawl.config
    ramp_end = cfg.command.t_start + cfg.ramp_time
    start, cuts = steady_start(crawl)
    assert start >= ramp_end + cfg.sim.settle_time - 1e-9
    assert start <= ramp_end + 0.5 * (float(crawl.time[-1]) - ramp_end) + 1e-9
    assert set(cuts) == {"velocity", "max_tip_height", "contact_0", "contact_1"}
