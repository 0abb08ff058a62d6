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


# --- rel4: the same kinds of input, other values ------------------------------------------
@pytest.mark.parametrize("grid, words", [
    ({"force": None}, "the values must be text"), ({"force": {1: 2}}, "not dict"),
    ({"force": object()}, "not object"), ({3: [1.0]}, "axis name must be text")])
def test_grid_axes_of_the_wrong_type_are_type_errors_in_one_sentence(grid, words):
    with pytest.raises(TypeError, match=words) as err:
        bimodal.sweep(bimodal.hopping_preset(), grid, "serial", duration=0.01)
    assert len(str(err.value).splitlines()) == 1


@pytest.mark.parametrize("text", ["0:10:1e-6", "0:1:0", "1,,2", "1:2:x"])
def test_a_bad_axis_text_names_its_axis(text):
    from bimodal.errors import ConfigError

    with pytest.raises(ConfigError, match=r"^grid axis 'force': "):
        bimodal.sweep(bimodal.hopping_preset(), {"force": text}, "serial", duration=0.01)


def test_the_api_raises_the_packages_errors_not_raw_ones(tmp_path):
    from bimodal.errors import BimodalError, ConfigError, MissingFileError, SimulationError

    with pytest.raises(MissingFileError, match="does not exist") as err:
        bimodal.load_result(tmp_path / "nofile.nc")
    assert isinstance(err.value, FileNotFoundError) and err.value.exit_code == 2
    res = bimodal.simulate(bimodal.vibration_preset().replace(**{"sim.duration": 0.01}))
    with pytest.raises(ConfigError, match=r"suffix must be \.nc or \.csv"):
        res.save(tmp_path / "x.txt")
    with pytest.raises(TypeError, match="plot_map: ds must be a sweep map"):
        bimodal.plot_map(None)
    from bimodal.views.animation import check_frames

    with pytest.raises(ConfigError, match="--speed"):
        check_frames(0.0, 1.0, 0.0)
    assert issubclass(SimulationError, RuntimeError) and issubclass(ConfigError, ValueError)
    assert issubclass(MissingFileError, BimodalError)


def test_a_gym_action_that_is_not_numbers_is_refused_in_one_line():
    pytest.importorskip("gymnasium")
    from bimodal.envs.bimodal_env import BimodalEnv
    from bimodal.errors import ConfigError

    env = BimodalEnv()
    env.reset(seed=0)
    for bad in ("go", [1.0, None, 0.0], [[1.0], [2.0, 3.0]]):
        with pytest.raises(ConfigError, match="is not allowed: expected 3 finite numbers"):
            env.step(bad)
