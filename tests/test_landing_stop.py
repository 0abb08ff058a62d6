"""The hopping preset's run lasts until its hop has landed (issue 24: `simulate --preset
hopping` printed `hop_distance nan mm`): ``sim.stop_after_landing`` ends it 2 s after the
landing, ``sim.duration`` (30 s) is the cap."""

import math
import re

import pytest
from typer.testing import CliRunner

from bimodal.cli.app import app
from bimodal.model.params import HOP_AFTER_LANDING, hopping_preset
from bimodal.simulation import simulate


@pytest.fixture(scope="module")
def hop():
    return simulate(hopping_preset())


def test_the_default_hop_lands_and_the_run_stops_after_it(hop):
    m = hop.metrics()
    assert m.mode == "rotational-hopping"
    assert m.hop["landing_time"] is not None and math.isfinite(m.hop_distance)
    assert m.hop_distance > 0.05   # a hop, not a shuffle: 0.31 m at 1.25e-3 G
    t0 = hop.config.command.t_start
    end = float(hop.time[-1])
    # the run ends HOP_AFTER_LANDING after the landing (to a sample), well before the cap
    assert end == pytest.approx(t0 + m.hop["landing_time"] + HOP_AFTER_LANDING,
                                abs=2 * hop.config.sim.output_dt)
    assert end < hop.config.sim.duration
    # attitudes are taken modulo a turn and tipped agrees with them
    for key in ("landing_theta", "end_theta"):
        assert -math.pi <= m.hop[key] < math.pi
    assert m.hop["tipped"] == (abs(m.hop["end_theta"]) > 0.6)


def test_without_the_stop_the_run_goes_to_its_duration():
    cfg = hopping_preset().replace(**{"sim.stop_after_landing": "none", "sim.duration": 14.0})
    res = simulate(cfg)
    assert float(res.time[-1]) == pytest.approx(14.0)


def test_simulate_prints_the_landing_or_says_there_was_none():
    runner = CliRunner()
    out = runner.invoke(app, ["simulate", "--preset", "hopping"]).output
    assert re.search(r"^landing +at ", out, re.M) and "nan mm" not in out, out
    out = runner.invoke(app, ["simulate", "--preset", "hopping", "--duration", "3"]).output
    assert re.search(r"^landing +none: the run ended in flight", out, re.M), out
    assert re.search(r"^hop_distance +not landed within the run$", out, re.M), out
