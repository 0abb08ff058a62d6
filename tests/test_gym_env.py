"""The Gymnasium environment: the checker passes, seeds repeat, episodes end as documented."""

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

import bimodal.envs  # noqa: E402,F401  (registers bimodal/Bimodal-v0)
from bimodal import ConfigError  # noqa: E402
from bimodal.envs.bimodal_env import BimodalEnv  # noqa: E402


def test_check_env_passes():
    from gymnasium.utils.env_checker import check_env

    env = gym.make("bimodal/Bimodal-v0", target=0.2, decision_interval=0.2)
    check_env(env.unwrapped, skip_render_check=True)


def test_make_without_importing_first():
    env = gym.make("bimodal.envs:bimodal/Bimodal-v0", target=0.1)
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)


def _episode(seed, actions):
    env = BimodalEnv(target=0.2, decision_interval=0.5)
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


def test_progress_reward_is_the_distance_gained():
    env = BimodalEnv(target=0.5, decision_interval=1.0)
    obs0, _ = env.reset(seed=0)
    total = 0.0
    for _ in range(8):
        obs, r, _, _, info = env.step(np.array([2.0, 0.003, 0.0], dtype=np.float32))
        total += r
    assert total == pytest.approx(obs0[0] - obs[0], abs=1e-6)  # obs[0]: remaining distance
    assert info["x"] > 0.01  # it crawled forward


def test_reaching_the_target_terminates():
    env = BimodalEnv(target=0.01, decision_interval=0.5, tolerance=0.01)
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
