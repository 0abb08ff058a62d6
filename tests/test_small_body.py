"""Mode and hop outside the paper's gravity range: truthful labels at Ryugu and 67P."""

import numpy as np
import pytest

from bimodal.analysis import analyse
from bimodal.analysis.hop import ballistic_limit, detect_hop, flights
from bimodal.model.gravity import parse_gravity
from bimodal.model.params import hopping_preset, vibration_preset
from bimodal.simulation import simulate


@pytest.fixture(scope="module")
def hop_run():
    return simulate(hopping_preset().replace(**{"sim.duration": 1.5}))


@pytest.mark.parametrize("body, duration", [("ryugu", 25.0), ("67p", 20.0)])
def test_vibration_preset_on_a_small_body_is_ballistic_not_a_hop(body, duration):
    cfg = vibration_preset().replace(**{"environment.gravity": parse_gravity(body),
                                        "sim.duration": duration})
    r = simulate(cfg)
    m = analyse(r)
    assert m.mode == "ballistic"
    assert m.hop is None
    t = r.time
    longest = max((t[e] if e is not None else t[-1]) - t[s] for s, e in flights(r))
    assert longest > ballistic_limit(r) >= 5.0
    assert "flew" in m.extra["notes"][0]


def test_a_run_that_ends_in_flight_says_it_is_too_short_to_see_the_landing():
    cfg = vibration_preset().replace(**{"environment.gravity": parse_gravity("ryugu"),
                                        "sim.duration": 12.0})
    m = analyse(simulate(cfg))
    assert m.mode == "ballistic"
    assert "still in flight when the run ended" in m.extra["notes"][0]


def test_a_hop_at_ryugu_goes_up_and_the_short_run_says_it_did_not_land():
    cfg = hopping_preset().replace(**{"environment.gravity": parse_gravity("ryugu"),
                                      "sim.duration": 1.5})
    m = analyse(simulate(cfg))
    assert m.mode == "rotational-hopping"
    assert m.hop["vy"] > 0 and 0 < m.hop["angle_deg"] < 180
    assert m.hop["landing_time"] is None
    assert "before the hop landed" in m.extra["notes"][0]


def test_a_lift_off_moving_down_is_not_a_hop(hop_run):
    assert detect_hop(hop_run)["vy"] > 0
    ds = hop_run.data.copy(deep=True)
    (i_h, _), = [f for f in flights(hop_run) if f[0] > 0][:1]
    # make the flight descend: mirror it about the lift-off height (in y and in the height
    # above the ground, which are the same on flat ground)
    for name in ("y", "height"):
        y = ds[name].values
        y[i_h:] = 2 * y[i_h] - y[i_h:]
        ds[name].values[:] = y
    from bimodal.simulation.result import SimulationResult

    assert detect_hop(SimulationResult(hop_run.config, ds)) is None


def test_paper_gravity_modes_are_unchanged(hop_run):
    assert analyse(hop_run).mode == "rotational-hopping"
    m = analyse(simulate(vibration_preset().replace(**{"sim.duration": 6.0})))
    assert m.mode in ("crawling", "micro-hopping") and not m.extra
    assert np.isfinite(m.velocity_x)
