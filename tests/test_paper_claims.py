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
    "hop_angle": "mean hop angles 71.1-72.6 deg against 77.3 deg +- 3.1 % (74.9-79.7 deg); the"
                 " search found no robot that reaches the band and keeps the vibration claims",
    "contact_angle": "the corner strikes at 59.1-60.1 deg against 53-58 deg (the paper's"
                     " 55-56): the identified CoM and corner trade it for the other claims",
    "exp_crawling_at_0.37N": "at 0.37 N every vibration cell of the 25 conditions micro-hops"
                             " (crawling 0-25 % of the phases): no crawling majority",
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
    from bimodal.model.config_io import load_config

    data = tomllib.loads(IDENTIFIED.read_text())
    assert set(data) == {"body", "motor", "elastic", "ground"}   # only the identified keys
    for preset in (vibration_preset(), hopping_preset()):
        assert load_config(IDENTIFIED, preset) == preset
    x = geometry_of(load_config(IDENTIFIED, Config()))
    assert geometry_of(vibration_preset()) == x
    assert apply_geometry(Config(), x) == Config()


def test_the_eccentric_weight_keeps_its_wall():
    m, b = Config().motor, Config().body
    room = 0.5 * b.width - 0.0325 - max(abs(m.axis_x), abs(m.axis_y))
    assert room >= 0.002 and math.isfinite(room)


@pytest.mark.slow
def test_micro_hop_height_is_converged_in_the_step_within_its_spread():
    # docs/model.md, "Claims at a converged step": with 32 phases the quarter step's mean is
    # inside the 1-3 mm band and within two combined standard errors of the default step's
    # (8 phases could not tell: their standard error is as large as the moves)
    import numpy as np

    from bimodal.simulation.ensemble import simulate_ensemble

    s = Settings()   # the claim's condition as the score reads it: 0.219 N, 7.5e-4 G
    stats = []
    for dt in (1e-4, 2.5e-5):
        cfg = vibration_preset(0.219).replace(**{"sim.dt": dt, "sim.duration": s.vib_duration,
                                                 "environment.gravity": 7.5e-4})
        h = np.array([m.max_tip_height for m in simulate_ensemble(cfg, 32).metrics]) * 1e3
        stats.append((h.mean(), h.std(ddof=1) / np.sqrt(h.size)))
    (m1, se1), (m4, se4) = stats
    assert 1.0 <= m4 <= 3.0, f"{m4:.3f} mm"
    assert abs(m4 - m1) <= 2.0 * np.hypot(se1, se4), (stats, "a step effect beyond sampling")
