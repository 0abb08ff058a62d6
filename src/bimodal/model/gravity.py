"""Gravity at the interface: a number in G, or the name of a small body.

1 G = 9.80665 m/s^2 (:data:`G0`). A small body's surface gravity
is taken as G M / R^2 with its mass (or G M) and mean radius from the sources
below; rotation and shape change the local value by tens of percent, so these
are representative values, not a map.

- Ryugu: M = 4.50e11 kg, mean radius 448 m (Watanabe et al., Science 364, 268, 2019).
- Itokawa: M = 3.51e10 kg, mean radius 165 m (Fujiwara et al., Science 312, 1330, 2006).
- Bennu: G M = 4.892 m^3/s^2, mean radius 244 m (Scheeres et al., Nat. Astron. 3, 352, 2019;
  Lauretta et al., Nature 568, 55, 2019).
- 67P/Churyumov-Gerasimenko: M = 9.982e12 kg (Paetzold et al., Nature 530, 63, 2016),
  mean radius 1.65 km (Jorda et al., Icarus 277, 257, 2016).
"""

from __future__ import annotations

import numbers

from bimodal.errors import ConfigError

G0 = 9.80665
"""Standard gravity in m/s^2; ``environment.gravity`` is given in multiples of it."""

_GRAV_CONST = 6.674e-11  # m^3 kg^-1 s^-2

SMALL_BODIES: dict[str, float] = {
    "ryugu": _GRAV_CONST * 4.50e11 / 448.0**2 / G0,
    "itokawa": _GRAV_CONST * 3.51e10 / 165.0**2 / G0,
    "bennu": 4.892 / 244.0**2 / G0,
    "67p": _GRAV_CONST * 9.982e12 / 1650.0**2 / G0,
}
"""Surface gravity of small bodies in G."""

_ALIASES = {"67p/churyumov-gerasimenko": "67p", "churyumov-gerasimenko": "67p"}


def parse_gravity(value: str | float) -> float:
    """Gravity in G from a number (``1.25e-3``) or a body name (``ryugu``)."""
    if isinstance(value, numbers.Real) and not isinstance(value, bool):
        try:
            return float(value)
        except OverflowError:
            raise ConfigError(f"gravity = {str(value)[:20]}... is out of range") from None
    text = str(value).strip()
    try:
        return float(text)
    except ValueError:
        pass
    key = _ALIASES.get(text.lower(), text.lower())
    if key in SMALL_BODIES:
        return SMALL_BODIES[key]
    raise ConfigError(f"gravity = {text!r} is not a number in G nor a known body: choose one of"
                      f" {', '.join(SMALL_BODIES)}")
