"""Planning on rough ground: one map per terrain class, built on realizations no trip uses.

The trip on 2 mm RMS ground within 5 % (docs/planning.md, Limits) is measured by
benchmarks/plan_rough.py over several terrain seeds; the test here that runs it is slow.
"""

from __future__ import annotations

import numpy as np
import pytest

from bimodal import ConfigError, hopping_preset
from bimodal.planning import SurrogateGrid
from bimodal.planning import surrogate as sg

ROUGH = {"terrain.kind": "rough", "terrain.rms": 0.002, "terrain.correlation_length": 0.01}


def test_a_rough_ground_plans_with_its_class_map():
    a = hopping_preset().replace(**ROUGH, **{"terrain.seed": 0})
    b = hopping_preset().replace(**ROUGH, **{"terrain.seed": 7})
    ca, ga = sg.class_map_inputs(a)
    cb, gb = sg.class_map_inputs(b)
    # every seed of a class shares one map, built on seeds no trip of 0..99 uses
    assert sg.map_key(ca, ga) == sg.map_key(cb, gb)
    assert ga.terrain_seeds == sg.CLASS_SEEDS and ca.terrain.seed == sg.CLASS_SEEDS[0]
    assert ga.phases == sg.CLASS_PHASES and ga.torques == sg.CLASS_TORQUES
    # another class (RMS) has another map
    c = hopping_preset().replace(**{**ROUGH, "terrain.rms": 0.001})
    assert sg.map_key(*sg.class_map_inputs(c)) != sg.map_key(ca, ga)
    # flat ground and a grid naming its own seeds are left alone (the flat map's key too)
    flat = hopping_preset()
    assert sg.class_map_inputs(flat) == (flat, sg.SurrogateGrid())
    own = SurrogateGrid(terrain_seeds=(3,))
    assert sg.class_map_inputs(a, own) == (a, own)
    assert "terrain_seeds" not in sg.SurrogateGrid().to_json()


@pytest.mark.parametrize("seeds", [(1, 1), (-1,), (True,), (2, 1)])
def test_bad_terrain_seeds_are_refused(seeds):
    with pytest.raises(ConfigError, match="terrain_seeds"):
        SurrogateGrid(terrain_seeds=seeds)


def test_the_class_map_counts_each_realization_as_members():
    cfg = hopping_preset().replace(**ROUGH, **{"terrain.seed": 0})
    grid = SurrogateGrid(forces=(0.25,), torques=(0.003,), brake_times=(0.5,), phases=2,
                         terrain_seeds=(100, 101))
    ds = sg.build_map(cfg, grid, executor="serial")
    s = sg.from_map(cfg, grid, ds, "k", "test")
    assert s.members.shape == (1, 1, 1, 4)
    # seed-major: the first two members are seed 100's phases
    d = ds["displacement"].transpose("force", "torque", "command.t_brake", "terrain.seed",
                                     "member").values
    assert np.allclose(s.members[0, 0, 0], d[0, 0, 0].ravel())
    assert s.d_mean[0, 0, 0] == pytest.approx(float(np.mean(d)))
    # two realizations differ (the ground under the rods is not the same)
    assert not np.allclose(d[0, 0, 0, 0], d[0, 0, 0, 1])


@pytest.mark.slow
@pytest.mark.parametrize("hop_choice", [
    pytest.param(None, marks=pytest.mark.xfail(
        strict=True, reason="documented gap (docs/planning.md, 'Session 13'): the default"
        " band choice stalls 62.6 mm short on terrain seed 0 (no hop with P(past the band)"
        " <= 0.1 there); it arrives on 17 of seeds 0-19 and 7 of 8 held out")),
    "two-sd"])
def test_the_rough_trip_arrives_within_5_percent(hop_choice):
    # the trip on terrain seed 0 with the stall hops on (without them the crawls
    # stall, -806 mm of 1 m): two-sd arrives there (-9.5 mm, docs/planning.md "The rough
    # trip with stall hops"; on 11 of seeds 0-19 and 4 of 8 held out), the default band
    # choice does not (on 17 and 7)
    from bimodal.planning import plan

    cfg = hopping_preset().replace(**ROUGH, **{"terrain.seed": 0})
    res = plan(cfg, 1.0, minimize="time", max_workers=2, hop_choice=hop_choice)
    assert abs(res.error_m) <= 0.05, res.to_dict()


@pytest.mark.parametrize("terrain", [
    {"terrain.kind": "rough", "terrain.rms": 0.002, "terrain.correlation_length": 0.01},
    {"terrain.kind": "step", "terrain.step_height": 0.01, "terrain.step_x": 0.08},
])
def test_the_simulator_runs_on_the_ground_profile(terrain):
    # Simulator.reset dropped the ground's profile knots (CoreInputs.prof): on rough ground
    # and on a step the rod tips ran on flat ground (tip_y 0) while simulate() ran on the
    # profile, so the planner's trips and probes did not see the ground its map was built on
    import bimodal
    from bimodal.planning.surrogate import planning_config
    from bimodal.simulation.simulator import MotorCommand, Simulator

    cfg = planning_config(hopping_preset().replace(**terrain)).replace(
        **{"command.F_Md": 1.0, "command.T_Md": 0.003, "command.t_brake": "none",
           "sim.duration": 1.5})
    ref = bimodal.simulate(cfg).data
    sim = Simulator(cfg)
    sim.reset()
    sim.step(1.5, MotorCommand(F_Md=1.0, T_Md=0.003))
    got = sim.result().data
    assert np.array_equal(got["tip_y"].values[0], ref["tip_y"].values[0])
    assert float(got["x"].values[-1]) == float(ref["x"].values[-1])
    assert float(got["y"].values[-1]) == float(ref["y"].values[-1])
