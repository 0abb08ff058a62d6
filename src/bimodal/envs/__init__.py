"""Gymnasium environments (optional extra ``bimodal[rl]``).

``bimodal/Bimodal-v0`` is registered as soon as Gymnasium is imported (an entry point
and a startup hook, :mod:`bimodal.envs.registration`), so no import of ours is needed::

    import gymnasium as gym
    env = gym.make("bimodal/Bimodal-v0", target=0.5, reward="energy")

Importing this module registers it too (for an installation without the hook, such as a
source tree on ``PYTHONPATH``). The environment itself is
:class:`bimodal.envs.bimodal_env.BimodalEnv` (docs/planning.md, "Gymnasium environment").
Importing this module does not import the simulator (no numba): ``gym.make`` does.
"""

from __future__ import annotations

try:
    import gymnasium as _gym  # noqa: F401
except ImportError as exc:  # pragma: no cover - depends on the installation
    raise ImportError("bimodal.envs needs gymnasium: pip install 'bimodal[rl]'") from exc

from bimodal.envs.registration import ENV_ID, MAX_EPISODE_STEPS, register_envs

register_envs()

__all__ = ["ENV_ID", "MAX_EPISODE_STEPS", "register_envs"]
