"""Register ``bimodal/Bimodal-v0`` with Gymnasium (idempotent, cheap: nothing is built).

Three ways reach this function:

- ``import gymnasium`` in any interpreter where bimodal is installed: the startup hook
  ``_bimodal_gymnasium`` (a ``.pth`` file in site-packages, see that module) calls the
  ``gymnasium.envs`` entry point ``bimodal = "bimodal.envs.registration:register_envs"``
  right after Gymnasium is imported. Gymnasium 0.26-0.29 loaded that entry-point group
  itself; Gymnasium 1.x no longer does, which is why the hook exists. So
  ``gym.make("bimodal/Bimodal-v0")`` works with no import of ours, also in the fresh
  interpreters of ``AsyncVectorEnv`` and Stable-Baselines3's ``SubprocVecEnv``.
- ``import bimodal.envs``;
- ``gym.make("bimodal.envs:bimodal/Bimodal-v0")`` (Gymnasium imports the module).
"""

from __future__ import annotations

ENV_ID = "bimodal/Bimodal-v0"
ENTRY_POINT = "bimodal.envs.bimodal_env:BimodalEnv"
MAX_EPISODE_STEPS = 600
"""The registration's step limit (Gymnasium's ``TimeLimit``): the environment's default
``max_time`` (300 s) over its default ``decision_interval`` (0.5 s). ``gym.make(...,
max_episode_steps=N)`` sets another; the environment also truncates at ``max_time``."""


def register_envs() -> None:
    """Register the environments this package provides, unless already registered."""
    import gymnasium as gym

    if ENV_ID not in gym.registry:
        gym.register(id=ENV_ID, entry_point=ENTRY_POINT, max_episode_steps=MAX_EPISODE_STEPS)
