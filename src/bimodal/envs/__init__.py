"""Gymnasium environments (optional extra ``bimodal[rl]``).

Importing this module registers ``bimodal/Bimodal-v0``::

    import gymnasium as gym
    import bimodal.envs  # noqa: F401  (registers the environment)
    env = gym.make("bimodal/Bimodal-v0", target=0.5, reward="energy")

or, without the import, ``gym.make("bimodal.envs:bimodal/Bimodal-v0")``. The
environment itself is :class:`bimodal.envs.bimodal_env.BimodalEnv` (docs/planning.md,
"Gymnasium environment").
"""

from __future__ import annotations

ENV_ID = "bimodal/Bimodal-v0"

try:
    import gymnasium as _gym
except ImportError as exc:  # pragma: no cover - depends on the installation
    raise ImportError("bimodal.envs needs gymnasium: pip install 'bimodal[rl]'") from exc

if ENV_ID not in _gym.registry:
    _gym.register(id=ENV_ID, entry_point="bimodal.envs.bimodal_env:BimodalEnv")

__all__ = ["ENV_ID"]
