"""The paper's two operating points as configurations: :func:`vibration_preset` (Sec. 3.1.1)
and :func:`hopping_preset` (Sec. 4.2.1), and the digest of both that a measured table in
the docs carries."""

from __future__ import annotations

import math

from bimodal.errors import ConfigError

from .params import Command, Config, Environment, Motor, Sim


def vibration_preset(F_Md: float = 0.219) -> Config:
    """Sec. 3.1.1: omega_Md = 4 pi rad/s, T_Md = 0.002 N m, F_Md set through m_e.

    The robot is the same as :func:`hopping_preset`'s (the identified geometry,
    docs/model.md); the initial eccentric phase is the default 0, and the paper's claims
    are checked on ensembles over initial phases, never on one chosen phase."""
    cfg = Config(command=Command(omega_Md=4 * math.pi, T_Md=0.002, force_via="m_e"),
                 environment=Environment(gravity=1.25e-3))
    return cfg.with_force(F_Md)


HOP_CAP = 30.0
"""sim.duration of the hopping preset (s): the cap of a run that ends after the landing.
At 1.25e-3 G the preset's hop flies for 12.7 s (lift-off 0.57 s, landing 13.2 s)."""
HOP_AFTER_LANDING = 2.0
"""sim.stop_after_landing of the hopping preset (s): the landing's strikes and what follows."""


def hopping_preset(T_Md: float = 0.132) -> Config:
    """Sec. 4.2.1: r_e = 1 mm, rotating inertia 2.51e-4 kg m^2, 25 Hz, F_Md = 14.31 N."""
    omega = 2 * math.pi * 25.0
    motor = Motor(r_e=1.0e-3, J_M=2.51e-4, m_e=14.31 / (1.0e-3 * omega**2))
    cfg = Config(motor=motor,
                 command=Command(omega_Md=omega, T_Md=T_Md, force_via="omega_Md"),
                 environment=Environment(gravity=1.25e-3),
                 sim=Sim(duration=HOP_CAP, stop_after_landing=HOP_AFTER_LANDING))
    return cfg


PRESETS = {"vibration": vibration_preset, "hopping": hopping_preset}


def preset(name: str) -> Config:
    """A named preset: ``vibration`` (Sec. 3.1.1) or ``hopping`` (Sec. 4.2.1)."""
    try:
        return PRESETS[name]()
    except KeyError:
        raise ConfigError(f"preset = {name!r} is not known: choose one of"
                          f" {', '.join(PRESETS)}") from None


def presets_digest() -> str:
    """SHA-256 of both presets' full configurations (TOML): what a table measured on the presets
    depends on besides the core (the defaults, the identified geometry). A doc's ``measured``
    marker carries it with the core's digest (tests/test_doc_tables.py)."""
    import hashlib

    from .config_io import to_toml

    text = to_toml(vibration_preset()) + to_toml(hopping_preset())
    return hashlib.sha256(text.encode()).hexdigest()
