"""Ending converged cells early (DurationPolicy.steady_stop, bimodal.simulation.steady).

An early-stopped cell must report what the full cell reports, within the rule's own
tolerances; the stopped run must be a bit-identical prefix of the full run, and its
analysis window a steady window of the full length after the ramp. Cells are Fig. 17 map
cells (hopping preset at 1.25e-3 G, 8 initial phases).
"""

from __future__ import annotations

import numpy as np
import pytest

from bimodal.errors import ConfigError
from bimodal.model.params import hopping_preset
from bimodal.simulation.engine import simulate
from bimodal.simulation.ensemble import phases_over_a_turn
from bimodal.simulation.steady import ATOL_CONTACT, ATOL_HEIGHT, ATOL_VELOCITY, RTOL
from bimodal.sweep.cell import CellTask, DurationPolicy, cell_config, run_cell

BASE = hopping_preset().replace(**{"environment.gravity": 1.25e-3})
PHASES = phases_over_a_turn(8)
ON, OFF = DurationPolicy(), DurationPolicy(steady_stop=False)


def _task(F: float, T: float, member: int, policy: DurationPolicy) -> CellTask:
    return CellTask(0, BASE, (("command.T_Md", T), ("motor.theta_M0", PHASES[member]),
                              ("command.F_Md", F)), policy)


def _close(a: float, b: float, atol: float) -> bool:
    return abs(a - b) <= atol + RTOL * abs(b)


def _compare(F: float, T: float, member: int) -> tuple[dict, dict]:
    early, full = run_cell(_task(F, T, member, ON)), run_cell(_task(F, T, member, OFF))
    assert early["status"] == full["status"] == "ok"
    return early, full


def _assert_within_tolerance(early: dict, full: dict) -> None:
    assert early["mode"] == full["mode"]
    for key in ("velocity", "velocity_x", "velocity_ground"):
        assert _close(early[key], full[key], ATOL_VELOCITY), (key, early[key], full[key])
    assert _close(early["max_tip_height"], full["max_tip_height"], ATOL_HEIGHT)
    assert np.allclose(early["contact_fraction"], full["contact_fraction"], rtol=0,
                       atol=ATOL_CONTACT)
    # the window is as long as the full run's (whole periods), so the spectrum's bins and
    # the stick counts compare like for like
    assert early["stick_slip_hz"] == full["stick_slip_hz"]
    assert early["stick_rate_hz"] == pytest.approx(full["stick_rate_hz"], abs=1.0 / (
        full["window_end"] - full["window_start"]) + 1e-9)


# (F_Md N, T_Md N m, member, stops): map runs that weaker rules got wrong (measured while
# the rule was designed), and stationary runs, the only ones of the 8-phase map that
# converge under this rule (168 of 3,528)
CELLS = [
    (0.0, 0.0, 3, True),      # stationary: stops 2 s early
    (0.0, 0.015, 6, True),    # stationary with a ramp torque set (the motor does not turn)
    # micro-hopping, the motor at speed from the start: a 1 s flight makes two halves agree
    # in velocity, contact and (either side of its apex) tip height: the halves alone
    # stopped it at 1.56 s with 0.02 instead of 6.79 mm/s
    (5.0, 0.0, 0, False),
    # crawling after a 15 s ramp that still slows by 3% after its halves agree to 0.25%:
    # without the stick-slip test, or with one pass and no margin, it stopped 1.3 s early
    (3.0, 0.0015, 4, False),
    # micro-hopping whose stick-slip peak moves between harmonics (37 and 62 Hz)
    (3.5, 0.0015, 5, False),
    # micro-hopping in a multistable cell: four of its eight members hop off an edge
    (6.5, 0.0015, 0, False),
]


@pytest.mark.parametrize(("F", "T", "member", "stops"), CELLS)
def test_early_stop_changes_no_metric_beyond_its_tolerance(F, T, member, stops):
    early, full = _compare(F, T, member)
    _assert_within_tolerance(early, full)
    assert (early["end_time"] < full["end_time"]) is stops
    if not stops:   # the same run, bit for bit
        assert {k: v for k, v in early.items() if k != "wall_time"} == {
            k: v for k, v in full.items() if k != "wall_time"}
        return
    # a valid steady window: after the ramp, as long as the full run's, ending where the
    # run ended
    cfg = cell_config(_task(F, T, member, ON))
    assert early["window_start"] >= cfg.command.t_start + cfg.ramp_time
    assert early["window_end"] == pytest.approx(early["end_time"], abs=1e-3)
    assert early["window_end"] - early["window_start"] == pytest.approx(
        full["window_end"] - full["window_start"])
    assert early["energy_J"] == full["energy_J"] == 0.0   # the motor does not turn


def test_stopped_run_is_a_bit_identical_prefix():
    cfg = cell_config(_task(0.0, 0.0, 3, ON))
    rule = ON.steady(cfg)
    early, again, full = simulate(cfg, steady=rule), simulate(cfg, steady=rule), simulate(cfg)
    n = early.time.size
    assert n < full.time.size
    for name in early.data.data_vars:
        assert np.array_equal(early[name].values, full[name].values[:n]), name
        assert np.array_equal(early[name].values, again[name].values), name
    assert list(early.data.attrs["steady_window"]) == list(again.data.attrs["steady_window"])
    assert "steady_window" not in full.data.attrs


def test_steady_stop_is_on_by_default_but_not_with_a_fixed_duration():
    cfg = cell_config(_task(0.0, 0.0, 0, OFF))
    assert ON.steady(cfg) is not None
    assert OFF.steady(cfg) is None
    assert DurationPolicy(fixed=3.0).steady(cfg) is None


def test_bad_steady_stop_is_refused():
    with pytest.raises(ConfigError, match=r"steady_stop = 'yes'"):
        DurationPolicy(steady_stop="yes")
