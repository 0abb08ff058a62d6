"""The rest balance converges at any axial stiffness k_a (issue 20: the inextensible rod as
a stiff spring must not break the rest solve). Above 1e6 N/m it goes by continuation in the
stiffness; the rest pose converges to the inextensible one as the penalty elastic.k_rigid
grows."""

import pytest

from bimodal.model.params import hopping_preset, vibration_preset
from bimodal.simulation.engine import static_equilibrium


@pytest.mark.parametrize("preset", [vibration_preset, hopping_preset])
def test_rest_solve_converges_at_any_axial_stiffness(preset):
    ref = static_equilibrium(preset().replace(**{"elastic.k_rigid": 1e7}))
    for k in (1e9, 1e11, 1e12):
        eq = static_equilibrium(preset().replace(**{"elastic.k_rigid": k}))
        # a rod that is 1e2-1e5 times stiffer sinks 1/100 to 1/1e5 less: < 0.1 um; at 1e12 N/m
        # the solve's conditioning adds up to 0.16 um in x (measured on the presets' robot)
        assert eq["y"] == pytest.approx(ref["y"], abs=1e-7)
        assert eq["x"] == pytest.approx(ref["x"], abs=2.5e-7)
        assert abs(eq["theta"]) < 1e-4


def test_softer_rod_sinks_more():
    soft = static_equilibrium(vibration_preset().replace(**{"elastic.rod": "extensible",
                                                            "elastic.k_a": 1.5e4}))
    stiff = static_equilibrium(vibration_preset().replace(**{"elastic.k_rigid": 1e12}))
    # the 1.5e4 N/m wire shortens under the robot's weight: 1.4 um at 1.25e-3 G
    assert 1e-7 < stiff["y"] - soft["y"] < 1e-5
