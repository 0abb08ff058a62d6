"""The API refuses what it cannot use in one sentence (issue 22, class 12): a config that is
not a Config, a grid that is not a mapping, a checkpoint in a missing folder; and it takes
numpy numbers wherever it takes Python numbers."""

import numpy as np
import pytest

import bimodal
from bimodal.errors import CheckpointError


@pytest.mark.parametrize("fn", [bimodal.simulate, bimodal.simulate_ensemble, bimodal.Simulator])
@pytest.mark.parametrize("bad, hint", [(None, "not NoneType"), ({}, "not dict; for a dict"),
                                       ("vibration", "bimodal.preset('vibration')"),
                                       (3, "not int")])
def test_a_config_that_is_not_a_config_is_a_type_error(fn, bad, hint):
    with pytest.raises(TypeError, match=r"config must be a bimodal\.Config") as err:
        fn(bad)
    assert hint in str(err.value) and len(str(err.value).splitlines()) == 1


def test_sweep_checks_its_config_and_grid():
    with pytest.raises(TypeError, match=r"config must be a bimodal\.Config"):
        bimodal.sweep("hopping", {"force": [1.0]})
    with pytest.raises(TypeError, match="the grid must be a mapping"):
        bimodal.sweep(bimodal.hopping_preset(), ["force"])


def test_a_checkpoint_in_a_missing_folder_is_refused_before_work(tmp_path):
    with pytest.raises(CheckpointError, match="does not exist"):
        bimodal.sweep(bimodal.hopping_preset(), {"force": [1.0]}, "serial",
                      checkpoint=tmp_path / "nodir" / "x.jsonl", duration=0.01)


@pytest.mark.parametrize("value", [np.float32(0.01), np.float64(0.01), np.int64(0)])
def test_numpy_numbers_are_numbers(value):
    sim = bimodal.Simulator(bimodal.vibration_preset())
    sim.step(value)
    assert sim.t == pytest.approx(float(value))
    cfg = bimodal.vibration_preset().replace(**{"sim.duration": np.float32(0.5),
                                               "body.M": np.float64(2.0)})
    assert type(cfg.sim.duration) is float and cfg.body.M == 2.0
