"""bimodal: simulate, analyse and show the bimodal mobility of a microgravity robot.

The model is that of Nagaoka, Kaneko and Yoshida, "Bimodal mobility actuated by
inertial forces with surface elastic bodies in microgravity", Robotica (2021).
Every choice the paper leaves open is written down in ``docs/model.md``.
"""

__version__ = "0.1.0"

from bimodal.model.params import (
    G0,
    Body,
    Command,
    Config,
    ConfigError,
    Elastic,
    Environment,
    Ground,
    Motor,
    Sim,
    hopping_preset,
    preset,
    vibration_preset,
)

__all__ = [
    "G0",
    "Body",
    "Command",
    "Config",
    "ConfigError",
    "Elastic",
    "Environment",
    "Ground",
    "Motor",
    "MotorCommand",
    "Sim",
    "SimulationResult",
    "Simulator",
    "hopping_preset",
    "load_result",
    "plan",
    "preset",
    "simulate",
    "simulate_ensemble",
    "vibration_preset",
]


def __getattr__(name: str):
    # keep `import bimodal` light: numba compilation happens on first simulate
    if name == "simulate":
        from bimodal.simulation.engine import simulate
        return simulate
    if name == "simulate_ensemble":
        from bimodal.simulation.ensemble import simulate_ensemble
        return simulate_ensemble
    if name in ("Simulator", "MotorCommand"):
        from bimodal.simulation import simulator
        return getattr(simulator, name)
    if name == "plan":
        from bimodal.planning import plan
        return plan
    if name == "sweep":
        import importlib

        return importlib.import_module(".sweep", __name__)  # callable module: bimodal.sweep(...)
    if name == "reproduce":
        from bimodal.apps.reproduce import reproduce
        return reproduce
    if name in ("SimulationResult", "load_result"):
        from bimodal.simulation.engine import result
        return getattr(result, name)
    raise AttributeError(name)
