"""Issue 22, class 11: inputs that used to give a plausible-looking wrong answer with status 0.

Each is now refused with the package's error (a one-line message naming the value), or,
where the answer stands but cannot be trusted, carries a note that says why.
"""

import math

import numpy as np
import pytest
from typer.testing import CliRunner

from bimodal.cli.app import app
from bimodal.errors import ConfigError, IdentificationError
from bimodal.lab.identify import kinetic_friction, static_friction

runner = CliRunner()


def _slide(acc: float = -0.002):
    t = np.linspace(0.0, 1.0, 50)
    return t, 0.02 * t + 0.5 * acc * t**2


@pytest.mark.parametrize("last", [90.0, 95.0, 179.0])
def test_onset_angles_of_90_deg_or_more_are_refused(last):
    # tan(92.5 deg) = -22.9 used to come out as mu_s
    angles = np.radians([10.0, 80.0, last])
    with pytest.raises(IdentificationError, match=r"out of range: must be >= 0 and < 90 deg"):
        static_friction(angles, np.array([0.0, 0.0, 0.01]))


def test_onset_nan_displacement_and_negative_angles_are_refused():
    with pytest.raises(IdentificationError, match="not finite"):
        static_friction(np.radians([10.0, 20.0]), np.array([0.0, math.nan]))
    with pytest.raises(IdentificationError, match="out of range"):
        static_friction(np.radians([-10.0, 20.0]), np.array([0.0, 0.01]))


def test_onset_below_90_deg_still_works():
    s = static_friction(np.radians([10.0, 20.0, 30.0]), np.array([0.0, 0.0, 0.01]))
    assert s.mu == pytest.approx(math.tan(math.radians(25.0)))


@pytest.mark.parametrize("deg", [90.0, -90.0, 135.0, math.nan, math.inf])
def test_slide_at_90_deg_or_not_finite_is_refused(deg):
    # cos(90 deg) ~ 6e-17 used to give mu_k = 1.5e16; nan gave nan
    t, x = _slide()
    with pytest.raises(IdentificationError, match="inclination"):
        kinetic_friction(t, x, math.radians(deg), 1.25e-3)


def test_slide_faster_than_gravity_allows_is_refused_not_a_negative_mu():
    t, x = _slide(acc=+0.01)            # speeds up on level ground: no friction does that
    with pytest.raises(IdentificationError, match=r"mu_k = .* < 0"):
        kinetic_friction(t, x, 0.0, 1.25e-3)
    t, x = _slide(acc=-0.002)
    assert kinetic_friction(t, x, 0.0, 1.25e-3).mu == pytest.approx(0.002 / (1.25e-3 * 9.80665),
                                                                     rel=1e-6)


def test_cli_slide_angle_90_exits_2(tmp_path):
    t, x = _slide()
    p = tmp_path / "slide.csv"
    np.savetxt(p, np.c_[t, x], delimiter=",", header="time,x", comments="")
    for angle in ("90", "nan"):
        res = runner.invoke(app, ["identify", "friction", "--slide", str(p), "--angle", angle])
        assert res.exit_code == 2 and "inclination" in res.output, res.output
        assert "mu_k =" not in res.output


@pytest.fixture(scope="module")
def env():
    pytest.importorskip("gymnasium")
    from bimodal.envs.bimodal_env import BimodalEnv
    from bimodal.model.params import hopping_preset

    e = BimodalEnv(hopping_preset().replace(**{"sim.dt": 2e-4}), decision_interval=0.01,
                   action_units="physical")
    e.reset(seed=0)
    return e


@pytest.mark.parametrize("action", [5.0, [5.0], [5.0, 0.01], [1.0, 0.01, 0.0, 0.0],
                                    [math.nan, 0.01, 0.0], np.float32(5.0)])
def test_gym_action_of_the_wrong_shape_or_not_finite_is_refused(env, action):
    # 5.0 used to broadcast to [5, 0.03, 1] after clipping: a brake
    with pytest.raises(ConfigError, match="expected 3 finite numbers"):
        env.step(action)


def test_gym_action_of_three_numbers_steps(env):
    obs, reward, *_ = env.step(np.array([5.0, 0.01, 0.0], dtype=np.float32))
    assert np.isfinite(obs).all() and math.isfinite(reward)


@pytest.mark.parametrize("name", ["energy_weight", "time_weight", "goal_bonus"])
@pytest.mark.parametrize("value", [math.nan, math.inf, -1.0, "0.1"])
def test_gym_weights_must_be_finite_and_not_negative(name, value):
    pytest.importorskip("gymnasium")
    from bimodal.envs.bimodal_env import BimodalEnv

    with pytest.raises(ConfigError, match=name):
        BimodalEnv(**{name: value})


@pytest.mark.parametrize("args, field", [(["--phases", "0"], "phases = 0"),
                                         (["--phases", "-3"], "phases = -3"),
                                         (["--preset", ""], "preset = ''")])
def test_simulate_phases_0_and_an_empty_preset_are_refused(args, field):
    res = runner.invoke(app, ["simulate", "--duration", "0.01", *args])
    assert res.exit_code == 2, res.output
    assert field in res.output and "velocity" not in res.output


def test_plot_map_unknown_axis_on_a_one_axis_map_is_refused(tmp_path):
    from bimodal.model.params import vibration_preset
    from bimodal.sweep import save_map, sweep

    p = tmp_path / "line.nc"
    save_map(sweep(vibration_preset(), {"force": [0.1, 0.2]}, "serial", duration=0.05), p)
    for opt in ("--x", "--y"):
        res = runner.invoke(app, ["plot", "map", str(p), "--out", str(tmp_path / "m.png"),
                                  opt, "nope"])
        assert res.exit_code == 2 and "'nope' is not an axis" in res.output, res.output
        assert not (tmp_path / "m.png").exists()
    res = runner.invoke(app, ["plot", "map", str(p), "--out", str(tmp_path / "m.png"),
                              "--y", "force"])
    assert res.exit_code == 2 and "one axis" in res.output, res.output


def test_a_run_in_flight_over_its_whole_window_says_so():
    # at Ryugu the vibration preset leaves the surface at 1.19 s; a 5 s run's window
    # (3.7-4.7 s) sees only flight, too short to be called ballistic
    from bimodal.model.params import vibration_preset
    from bimodal.simulation import simulate

    cfg = vibration_preset().replace(**{"environment.gravity": "ryugu", "sim.duration": 5.0})
    m = simulate(cfg).metrics()
    notes = m.extra.get("notes", [])
    assert any("no rod tip or corner touched the ground in the analysis window" in n
               for n in notes), (m.mode, notes)
    # a run on the ground keeps no such note
    m = simulate(vibration_preset().replace(**{"sim.duration": 3.0})).metrics()
    assert not m.extra.get("notes")
