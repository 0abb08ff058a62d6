"""The algorithm choices of the model: config name -> code the compiled core branches on.

One table, read by the config (its allowed values, :mod:`.params`), by the packer that
writes the codes into the core's arrays (:func:`bimodal.simulation.engine.pack`) and by
the docs. The codes are constants of :mod:`bimodal.core.layout`. To add a friction law:
give it a code in ``core/layout.py`` (``FRIC_*``), branch on it in ``core/rod.py``, and
add its name here; the config accepts it and the packer writes it from then on
(docs/architecture.md).
"""

from __future__ import annotations

from types import MappingProxyType

from bimodal.core import layout as L

CHOICES = MappingProxyType({
    # config key: {name: core code}; the first name is the default
    "motor.model": MappingProxyType({"ideal": L.MOTOR_IDEAL, "pid": L.MOTOR_PID}),
    "motor.inertial_force": MappingProxyType({"momentum": L.INERTIAL_MOMENTUM,
                                              "eq4": L.INERTIAL_EQ4}),
    "motor.rotor_load": MappingProxyType({"coupled": L.LOAD_COUPLED, "none": L.LOAD_NONE}),
    "elastic.friction": MappingProxyType({"apparent-capped": L.FRIC_CAPPED,
                                          "coulomb": L.FRIC_COULOMB,
                                          "apparent": L.FRIC_APPARENT}),
    "ground.corner_slip": MappingProxyType({"sustained": L.CSLIP_SUSTAINED,
                                            "literal": L.CSLIP_LITERAL}),
})
"""Every algorithm choice: config key -> {name: core code}."""


def names(key: str) -> tuple[str, ...]:
    """Allowed names of the choice ``key`` (the config's allowed values)."""
    return tuple(CHOICES[key])


def code(key: str, name: str) -> float:
    """The core's code for ``name`` of the choice ``key`` (a float: it goes into ``p``)."""
    return float(CHOICES[key][name])
