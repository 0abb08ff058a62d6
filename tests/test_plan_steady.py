"""Beyond the map's longest drive the planner predicts from a measured steady drive
(issue 24): the map's last cell plus the long runs' displacement (ramp as it ran, the
steady speed after it, found by MSER), and nothing where no steady window was measured."""


import pytest

from bimodal import hopping_preset
from bimodal.planning import SurrogateGrid, load_or_build
from bimodal.planning.executor import _segment
from bimodal.planning.planner import Policy, actions
from bimodal.planning.surrogate import planning_config
from bimodal.simulation.simulator import Simulator

SHORT = SurrogateGrid(forces=(0.25, 1.0), torques=(0.003,), brake_times=(1.0, 2.0, 4.0),
                      phases=2)


@pytest.fixture(scope="module")
def short(tmp_path_factory):
    import os

    os.environ["BIMODAL_CACHE_DIR"] = str(tmp_path_factory.mktemp("cache"))
    try:
        yield load_or_build(hopping_preset(), SHORT, executor="serial")
    finally:
        del os.environ["BIMODAL_CACHE_DIR"]


def test_steady_drive_is_measured_after_the_ramp(short):
    sd = short.steady[(0, 0)]
    assert sd.valid and sd.t_steady >= sd.ramp_end
    assert sd.t[-1] - sd.t_steady >= 8.0 and sd.v > 0


def test_beyond_the_map_matches_a_simulated_long_segment(short):
    pol = Policy(short, 0.5, "time", 2e-3)
    tb = 24.0   # six times the map's longest drive
    a = next(x for x in pol.actions if x.i == 0 and x.t_brake == tb)
    mean, spread = pol.predicted(a)
    cfg = planning_config(short.config)
    for seed in (0, 1):
        sim = Simulator(cfg)
        sim.reset(seed=seed)
        x0 = sim.state.x
        _segment(sim, a.F_Md, a.T_Md, tb, short.grid.settle)
        moved = sim.state.x - x0
        assert abs(moved - mean) <= spread, (seed, moved, mean, spread)


def test_no_extrapolation_without_a_steady_window(short):
    from dataclasses import replace

    assert max(a.t_brake for a in actions(short)) > 4.0
    # no steady drive measured: nothing beyond the map's longest drive
    assert max(a.t_brake for a in actions(short.with_steady({}))) == 4.0
    # a drive still ramping at the map's end, or with too short a steady window: none
    ramping = {k: replace(v, ramp_end=5.0) for k, v in short.steady.items()}
    assert max(a.t_brake for a in actions(short.with_steady(ramping))) == 4.0
    short_window = {k: replace(v, valid=False) for k, v in short.steady.items()}
    assert max(a.t_brake for a in actions(short.with_steady(short_window))) == 4.0
