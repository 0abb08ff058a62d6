"""Measurements taken from a run (steady velocity, tip height, contact, stick-slip, the
locomotion mode; rotational hops in :mod:`.hop`) and the paper's claims (:mod:`.paper`).

Layer 3: imports the model; takes results as data (the result type only for type checking).
"""

from .metrics import (
    Metrics,
    Window,
    analyse,
    contact_fractions,
    max_tip_height,
    mean_velocity,
    steady_window,
    stick_rate,
    stick_slip_frequency,
    vibration_mode,
)

__all__ = ["Metrics", "Window", "analyse", "contact_fractions", "max_tip_height",
           "mean_velocity", "steady_window", "stick_rate", "stick_slip_frequency",
           "vibration_mode"]
