"""The Gymnasium environment: the checker passes with no warning, it registers itself in a
fresh interpreter, actions are normalized, frames render, seeds repeat (also in vectorized
rollouts), episodes end as documented."""

import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

import bimodal.envs  # noqa: E402  (registers bimodal/Bimodal-v0)
from bimodal import ConfigError  # noqa: E402
from bimodal.envs import render  # noqa: E402
from bimodal.envs.bimodal_env import BimodalEnv  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def test_check_env_passes_with_no_warning():
    from gymnasium.utils.env_checker import check_env

    env = gym.make("bimodal/Bimodal-v0", target=0.2, decision_interval=0.2)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a checker's warning fails the test
        check_env(env.unwrapped)  # with the render check: every declared mode is made
    assert env.spec.max_episode_steps == bimodal.envs.MAX_EPISODE_STEPS == 600


def test_make_in_a_fresh_interpreter_with_no_import():
    # the startup hook (src/_bimodal_gymnasium.py) must be the installed one
    import _bimodal_gymnasium

    installed = Path(_bimodal_gymnasium.__file__).read_text()
    assert installed == (ROOT / "src" / "_bimodal_gymnasium.py").read_text(), (
        "the installed startup hook is stale: pip install -e . again")
    code = ("import sys, gymnasium as gym\n"
            "assert 'numba' not in sys.modules  # registering built nothing\n"
            "env = gym.make('bimodal/Bimodal-v0', target=0.1)\n"
            "obs, _ = env.reset(seed=0)\n"
            "print(env.spec.max_episode_steps, env.observation_space.contains(obs))\n")
    out = subprocess.run([sys.executable, "-W", "error", "-c", code], cwd=ROOT.parent,
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["600", "True"]


def test_make_with_the_module_in_the_id():
    env = gym.make("bimodal.envs:bimodal/Bimodal-v0", target=0.1)
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)


def test_actions_are_normalized_and_map_to_physical_commands():
    env = BimodalEnv(target=0.2)
    box = env.action_space
    assert box.shape == (3,) and (box.low == -1).all() and (box.high == 1).all()
    assert env.physical_action([-1, -1, -1]) == (0.0, 0.0, False)
    assert env.physical_action([1, 1, 1]) == (10.0, pytest.approx(0.03), True)
    assert env.physical_action([0, 0, 0.01]) == (5.0, pytest.approx(0.015), True)
    assert env.physical_action([3, -3, 0]) == (10.0, 0.0, False)  # clipped to the box
    F, T, brake = env.physical_action(env.normalized_action(2.0, 0.003, False))
    assert (F, T, brake) == (pytest.approx(2.0), pytest.approx(0.003), False)
    phys = BimodalEnv(target=0.2, action_units="physical")
    assert (phys.action_space.low == 0).all() and phys.action_space.high[0] == 10.0
    assert phys.physical_action([2.0, 0.003, 0.6]) == (2.0, pytest.approx(0.003), True)


def test_physical_and_normalized_actions_drive_the_same_run():
    norm = BimodalEnv(target=0.2, decision_interval=0.5)
    phys = BimodalEnv(target=0.2, decision_interval=0.5, action_units="physical")
    a, _ = norm.reset(seed=3)
    b, _ = phys.reset(seed=3)
    for F, T, brake in [(2.0, 0.005, False)] * 3 + [(0.0, 0.005, True)]:
        # the same command: the normalized action mapped back, fed to the physical env
        cmd = norm.physical_action(norm.normalized_action(F, T, brake))
        a, ra, *_ = norm.step(norm.normalized_action(F, T, brake))
        # float64: the physical env gets exactly the command the normalized one computed
        b, rb, *_ = phys.step(np.array([cmd[0], cmd[1], float(cmd[2])]))
        np.testing.assert_array_equal(a, b)
        assert ra == rb
    assert a[0] < 0.2  # it moved toward the target


def test_rgb_array_frames_show_the_run():
    env = gym.make("bimodal/Bimodal-v0", target=0.2, render_mode="rgb_array")
    env.reset(seed=0)
    first = env.render()
    assert first.shape == (render.HEIGHT, render.WIDTH, 3) and first.dtype == np.uint8
    for _ in range(4):
        env.step(np.array([0.0, -0.5, -1.0], dtype=np.float32))
    later = env.render()
    assert later.shape == first.shape
    assert (later != first).any()  # the clock and the trace moved
    assert len(np.unique(later.reshape(-1, 3), axis=0)) > 20  # a drawing, not a blank


def test_human_mode_needs_a_display(monkeypatch):
    monkeypatch.setattr(sys, "platform", "linux")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(ConfigError, match="render_mode = 'human' needs a display"):
        BimodalEnv(render_mode="human")
    with pytest.raises(ConfigError, match="render_mode = 'video' is not known"):
        BimodalEnv(render_mode="video")
    # declared only where it can work (the checker makes every declared mode)
    assert ("human" in BimodalEnv.metadata["render_modes"]) == render.has_display() or (
        "human" not in bimodal.envs.bimodal_env.RENDER_MODES)


def _make(i):
    # a string id in the worker: a fresh (spawned) interpreter relies on the startup hook
    return lambda: gym.make("bimodal/Bimodal-v0", target=0.2, decision_interval=0.25)


def _rollout(vec, seeds):
    obs, _ = vec.reset(seed=seeds)
    out, rewards = [obs], []
    acts = np.array([[-0.6, -0.6, -1.0], [-0.2, -0.8, -1.0]], dtype=np.float32)
    for k in range(6):
        obs, rew, _, _, _ = vec.step(acts if k < 4 else -acts)
        out.append(obs)
        rewards.append(rew)
    vec.close()
    return np.array(out), np.array(rewards)


def test_vectorized_rollouts_sync_and_async_agree_exactly():
    from gymnasium.vector import AsyncVectorEnv, SyncVectorEnv

    a_obs, a_rew = _rollout(SyncVectorEnv([_make(i) for i in range(2)]), [11, 12])
    b_obs, b_rew = _rollout(AsyncVectorEnv([_make(i) for i in range(2)], context="spawn"),
                            [11, 12])
    c_obs, _ = _rollout(SyncVectorEnv([_make(i) for i in range(2)]), [11, 12])
    np.testing.assert_array_equal(a_obs, b_obs)  # bit for bit across processes
    np.testing.assert_array_equal(a_rew, b_rew)
    np.testing.assert_array_equal(a_obs, c_obs)  # and across repeats
    assert not np.array_equal(a_obs[:, 0], a_obs[:, 1])  # each sub-env its own seed
    assert (a_obs[-1, :, 0] < 0.2).all()  # both moved toward the target


def _episode(seed, actions):
    env = BimodalEnv(target=0.2, decision_interval=0.5, action_units="physical")
    obs, _ = env.reset(seed=seed)
    out = [obs]
    rewards = []
    for a in actions:
        obs, r, term, trunc, _ = env.step(np.array(a, dtype=np.float32))
        out.append(obs)
        rewards.append(r)
        if term or trunc:
            break
    return np.array(out), np.array(rewards)


def test_deterministic_under_a_seed():
    acts = [[2.0, 0.003, 0.0]] * 6 + [[0.0, 0.003, 1.0]] * 2
    a_obs, a_rew = _episode(5, acts)
    b_obs, b_rew = _episode(5, acts)
    c_obs, _ = _episode(6, acts)
    np.testing.assert_array_equal(a_obs, b_obs)
    np.testing.assert_array_equal(a_rew, b_rew)
    assert not np.array_equal(a_obs, c_obs)  # another seed, another initial phase


def test_reset_options_are_refused_not_ignored():
    # options={"gravity": ...} changed nothing and said nothing; {} is what vector envs pass
    env = BimodalEnv(target=0.1)
    env.reset(seed=1, options={})
    env.reset(seed=1, options=None)
    with pytest.raises(ConfigError, match=r"options = .*gravity.*no reset options"):
        env.reset(seed=1, options={"gravity": 1e-3})


def test_progress_reward_is_the_distance_gained():
    env = BimodalEnv(target=0.5, decision_interval=1.0, action_units="physical")
    obs0, _ = env.reset(seed=0)
    total = 0.0
    for _ in range(8):
        obs, r, _, _, info = env.step(np.array([2.0, 0.003, 0.0], dtype=np.float32))
        total += r
    assert total == pytest.approx(obs0[0] - obs[0], abs=1e-6)  # obs[0]: remaining distance
    assert info["x"] > 0.01  # it crawled forward


def test_reaching_the_target_terminates():
    env = BimodalEnv(target=0.01, decision_interval=0.5, tolerance=0.01,
                     action_units="physical")
    env.reset(seed=0)
    for _ in range(40):
        _, _, term, trunc, info = env.step(np.array([1.0, 0.003, 0.0], dtype=np.float32))
        if term or trunc:
            break
    assert term and info["reason"] == "reached"


def test_time_limit_truncates():
    env = BimodalEnv(target=1.0, decision_interval=0.5, max_time=1.0)
    env.reset(seed=0)
    env.step(np.zeros(3, dtype=np.float32))
    _, _, term, trunc, _ = env.step(np.zeros(3, dtype=np.float32))
    assert trunc and not term


def test_bad_arguments_name_the_field():
    with pytest.raises(ConfigError, match="target"):
        BimodalEnv(target=-1.0)
    with pytest.raises(ConfigError, match="reward"):
        BimodalEnv(reward="fun")
    with pytest.raises(ConfigError, match="action_units = 'newtons' is not known"):
        BimodalEnv(action_units="newtons")
