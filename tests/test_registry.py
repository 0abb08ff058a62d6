"""The algorithm registry: one table of choice name -> core code, and the config agrees."""

import dataclasses

import pytest

from bimodal.core import layout as L
from bimodal.model import params
from bimodal.model.registry import CHOICES, code, names
from bimodal.simulation.engine import pack


def _choice_fields():
    for section in dataclasses.fields(params.Config):
        cls = section.default_factory
        for f in dataclasses.fields(cls):
            if f.metadata.get("kind") == "choice":
                yield f"{section.name}.{f.name}", f


def test_config_choices_that_reach_the_core_are_the_registry_s():
    core_keys = {"motor.model", "motor.inertial_force", "motor.rotor_load", "elastic.friction",
                 "ground.corner_slip"}
    fields = dict(_choice_fields())
    assert core_keys <= set(fields)
    assert set(CHOICES) == core_keys
    for key in core_keys:
        assert tuple(fields[key].metadata["choices"]) == names(key), key
        assert fields[key].default == names(key)[0], key


@pytest.mark.parametrize("key", list(CHOICES))
def test_codes_are_distinct_and_packed(key):
    codes = [code(key, n) for n in names(key)]
    assert len(set(codes)) == len(codes)
    slot = {"motor.model": (L.P_MOTOR, None), "motor.inertial_force": (L.P_INERTIAL, None),
            "motor.rotor_load": (L.P_RLOAD, None),
            "ground.corner_slip": (L.P_CSLIP, None), "elastic.friction": (None, L.R_FRIC)}[key]
    for name in names(key):
        inp = pack(params.Config().replace(**{key: name}))
        got = inp.p[slot[0]] if slot[0] is not None else inp.rods[0, slot[1]]
        assert got == code(key, name)
