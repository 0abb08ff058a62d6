"""The paper's claims on the preset robot, on ensemble means over 8 initial eccentric phases.

Measured exactly as ``bimodal identify geometry`` scores a candidate (and as
``bimodal reproduce`` reports them), against the one table of claims
(:data:`bimodal.analysis.paper.CLAIMS`). A claim the model does not reproduce is a strict
xfail naming the gap (docs/model.md, "Identified geometry"): if it starts to hold, the test
fails and the gap must come out of the docs.
"""

import math
import tomllib
from pathlib import Path

import pytest

from bimodal.lab.identify_geometry import (
    SCORED,
    CandidateTask,
    Settings,
    apply_geometry,
    check_geometry,
    evaluate,
    geometry_of,
)
from bimodal.model.params import Config, hopping_preset, vibration_preset

IDENTIFIED = Path(__file__).resolve().parents[1] / "docs" / "identification" / "geometry.toml"

GAPS = {
    "decreasing_in_g_0.092": "under the printed model at 0.092 N the velocity rises from"
                             " 1.25e-3 to 1.5e-3 G (3.00 against 3.12 mm/s): not monotonic",
    "micro_hop_height": "in the steady window the highest tip at 7.5e-4 G is 0.51 +- 0.11 mm,"
                        " below 1-3 mm; the 2-5 mm micro-hops come 3.7-4.9 s into a run, in"
                        " the start-up transient",
    "hop_angle": "mean hop angles 71.9-73.2 deg against 77.3 deg +- 3.1 %",
    "contact_time": "the corner strikes at 0.259 +- 0.001 s, just below 0.26-0.30 s",
}


def _param(key):
    if key in GAPS:
        return pytest.param(key, marks=pytest.mark.xfail(
            strict=True, reason=f"documented gap (docs/model.md): {GAPS[key]}"))
    return key


@pytest.fixture(scope="module")
def record():
    vib, hop = vibration_preset(), hopping_preset()
    rec = evaluate(CandidateTask(0, geometry_of(vib), vib, hop, Settings()))
    assert rec["status"] == "ok" and not rec["errors"], rec["errors"]
    return rec


@pytest.mark.parametrize("key", [_param(k) for k in SCORED])
def test_claim_holds_on_ensemble_means(record, key):
    assert record["claims"][key]["holds"], record["claims"][key]


def test_one_robot_for_both_modes():
    vib, hop = vibration_preset(), hopping_preset()
    assert geometry_of(vib) == geometry_of(hop) == geometry_of(Config())
    assert vib.motor.theta_M0 == hop.motor.theta_M0 == 0.0   # no per-preset phase
    check_geometry(vib)                                      # physically possible


def test_the_presets_are_the_committed_identification():
    data = tomllib.loads(IDENTIFIED.read_text())
    (rx, ry), _ = data["elastic"]["roots"]
    x = (rx, data["body"]["com_x"], data["body"]["com_y"], data["motor"]["axis_x"],
         data["motor"]["axis_y"])
    assert ry == -0.5 * Config().body.height
    assert geometry_of(vibration_preset()) == x
    assert apply_geometry(Config(), x) == Config()


def test_the_eccentric_weight_keeps_its_wall():
    m, b = Config().motor, Config().body
    room = 0.5 * b.width - 0.0325 - max(abs(m.axis_x), abs(m.axis_y))
    assert room >= 0.002 and math.isfinite(room)
