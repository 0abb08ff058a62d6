"""Running the model: pack a configuration for the compiled core, start from the static
equilibrium, integrate (:mod:`.engine`), and hold the time series (:mod:`.result`);
ensembles over initial phase and tolerances (:mod:`.ensemble`), the interruptible run and
the memory estimate.

Layer 5: imports the core, the model, the analysis and the views.
"""

from .engine import (
    DT_TESTED,
    AccuracyWarning,
    CoreInputs,
    SimulationDiverged,
    SimulationInterrupted,
    accuracy_warnings,
    initial_state,
    pack,
    simulate,
    static_equilibrium,
)

__all__ = ["DT_TESTED", "AccuracyWarning", "CoreInputs", "SimulationDiverged",
           "SimulationInterrupted", "accuracy_warnings", "initial_state", "pack", "simulate",
           "static_equilibrium"]
