"""bimodal: simulate, analyse and show the bimodal mobility of a microgravity robot.

The model is that of Nagaoka, Kaneko and Yoshida, "Bimodal mobility actuated by
inertial forces with surface elastic bodies in microgravity", Robotica (2021).
Every choice the paper leaves open is written down in ``docs/model.md``.
"""

__version__ = "0.1.0"

try:  # every import of this module: a Ctrl-C can come during any of them
    import importlib
    import importlib.util

    # the command line's startup hook, here too when the .pth has not run it (a checkout
    # run from src/ or installed before the hook): SIGINT then ends the start in one word
    if importlib.util.find_spec("_bimodal_startup") is not None:
        import _bimodal_startup  # noqa: F401
    from typing import Any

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
except KeyboardInterrupt:  # Ctrl-C while the command line starts: "interrupted", status 130
    from bimodal.util.startup import interrupted

    interrupted()

# name -> (module, attribute or None for the module itself); imported on first use, so
# `import bimodal` stays light (no numba, xarray or matplotlib until a run needs them)
_LAZY: dict[str, tuple[str, str | None]] = {
    "simulate": ("bimodal.simulation.engine", "simulate"),
    "SimulationDiverged": ("bimodal.simulation.engine", "SimulationDiverged"),
    "simulate_ensemble": ("bimodal.simulation.ensemble", "simulate_ensemble"),
    "Simulator": ("bimodal.simulation.simulator", "Simulator"),
    "MotorCommand": ("bimodal.simulation.simulator", "MotorCommand"),
    "SimulationResult": ("bimodal.simulation.result", "SimulationResult"),
    "load_result": ("bimodal.simulation.result", "load_result"),
    "Metrics": ("bimodal.analysis.metrics", "Metrics"),
    # the package, callable as the function: bimodal.sweep(...), bimodal.sweep.save_map(...)
    "sweep": ("bimodal.sweep", None),
    # the same: bimodal.design(...) and bimodal.design.load_design(...)
    "design": ("bimodal.design", None),
    "load_map": ("bimodal.sweep", "load_map"),
    "save_map": ("bimodal.sweep", "save_map"),
    "plan": ("bimodal.planning", "plan"),
    "plot_map": ("bimodal.views.plotting_map", "plot_map"),
    "write_view": ("bimodal.apps.viewer", "write_view"),
    "reproduce": ("bimodal.apps.reproduce", "reproduce"),
}

# every public name, the lazy ones included (tests/test_public_api.py keeps them in step)
__all__ = [
    "G0",
    "Body",
    "Command",
    "Config",
    "ConfigError",
    "Elastic",
    "Environment",
    "Ground",
    "Metrics",
    "Motor",
    "MotorCommand",
    "Sim",
    "SimulationDiverged",
    "SimulationResult",
    "Simulator",
    "design",
    "hopping_preset",
    "load_map",
    "load_result",
    "plan",
    "plot_map",
    "preset",
    "reproduce",
    "save_map",
    "simulate",
    "simulate_ensemble",
    "sweep",
    "vibration_preset",
    "write_view",
]


def __getattr__(name: str) -> Any:
    try:
        module, attr = _LAZY[name]
    except KeyError:
        raise AttributeError(f"module 'bimodal' has no attribute {name!r}") from None
    mod = importlib.import_module(module)
    value = mod if attr is None else getattr(mod, attr)
    globals()[name] = value  # once: later lookups do not come here
    return value


def __dir__() -> list[str]:
    # the lazy names too, for tab completion
    return sorted(set(globals()) | set(_LAZY))
