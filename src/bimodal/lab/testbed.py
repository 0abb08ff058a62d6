"""The experimental rig: plate inclination for a planar microgravity (Sec. 2.2).

On the inclined air-bearing plate the testbed floats freely in the plate's X-Y
plane, so the only gravity it feels in that plane is the component of Earth's
gravity along the plate: a plate whose Y axis rises by ``angle`` above the
horizontal gives ``g = G sin(angle)`` along -Y (Sec. 2.2.1). The same holds for
the cross slope: a plate whose +X end is lower by ``angle_x`` gives
``g_x = G sin(angle_x)`` along +X (``environment.gravity_x``). Each angle is the
elevation of one in-plane axis above the horizontal, which makes both formulas
exact whatever order the two tilts are applied in.

The paper keeps the Y microgravity within +-5 % of its target and the X one at
about 1e-5 G (Sec. 2.2.3); :func:`plate_setting` turns those into angles and
into the rise of a plate edge of given length, which is what one sets with shims.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

from bimodal.model.gravity import G0, SMALL_BODIES, parse_gravity
from bimodal.model.params import ConfigError

TOLERANCE = 0.05
"""Relative tolerance on the Y microgravity (Sec. 2.2.3: +-5 %)."""

CROSS_GRAVITY = 1e-5
"""Residual gravity along X on the rig (Sec. 2.2.3: about 1e-5 G)."""

CROSS_FRACTION = 0.01
"""Default residual X gravity as a fraction of the target, where 1e-5 G is not small: at
Ryugu's 1.5e-5 G the rig's 1e-5 G would be 66 % of the target (the report warns above 10 %)."""


def default_cross_gravity(gravity: float) -> float:
    """The residual X gravity to level to (G): the rig's 1e-5 G, or 1 % of the target when
    that is smaller (the smallest bodies)."""
    return min(CROSS_GRAVITY, CROSS_FRACTION * gravity) if gravity > 0 else CROSS_GRAVITY

PLATE_LENGTH = 1.0
"""Side of the stone plate (Sec. 2.2.1: 1 m x 1 m), m."""


def inclination_for_gravity(gravity: float) -> float:
    """Plate inclination for a planar gravity, asin(g / G).

    Parameters
    ----------
    gravity : float
        Planar gravity in G (1 G = 9.80665 m/s^2), 0 <= gravity <= 1.

    Returns
    -------
    float
        Inclination of the plate axis above the horizontal (rad).
    """
    if isinstance(gravity, bool) or not isinstance(gravity, numbers.Real) \
            or not math.isfinite(gravity) or not 0.0 <= gravity <= 1.0:
        raise ConfigError(f"gravity = {gravity!r} cannot be made by inclining a plate on Earth:"
                          " it must be between 0 and 1 G")
    return math.asin(gravity)


def gravity_for_inclination(angle: float) -> float:
    """Planar gravity of a plate inclined by ``angle``, sin(angle) in G.

    Parameters
    ----------
    angle : float
        Inclination of the plate axis above the horizontal (rad), 0 <= angle <= pi/2.

    Returns
    -------
    float
        Gravity along the plate in G.
    """
    if isinstance(angle, bool) or not isinstance(angle, numbers.Real) \
            or not math.isfinite(angle) or not 0.0 <= angle <= math.pi / 2:
        raise ConfigError(f"angle = {angle!r} rad is out of range: must be between 0 and"
                          " pi/2 rad (90 deg)")
    return math.sin(angle)


def angle_tolerance(gravity: float, tolerance: float = TOLERANCE) -> tuple[float, float]:
    """Inclination band that keeps the gravity within ``gravity (1 +- tolerance)``.

    Parameters
    ----------
    gravity : float
        Target planar gravity in G.
    tolerance : float
        Relative tolerance on the gravity (-), 0 <= tolerance < 1.

    Returns
    -------
    (float, float)
        Lowest and highest inclination (rad).
    """
    if not 0.0 <= tolerance < 1.0:
        raise ConfigError(f"tolerance = {tolerance!r} is out of range: must be >= 0 and < 1")
    hi_g = gravity * (1.0 + tolerance)
    if hi_g > 1.0:
        raise ConfigError(f"gravity = {gravity!r} G with tolerance {tolerance:g} exceeds 1 G")
    return inclination_for_gravity(gravity * (1.0 - tolerance)), inclination_for_gravity(hi_g)


@dataclass(frozen=True)
class PlateSetting:
    """How to incline the plate for one planar gravity (angles in rad, lengths in m)."""

    gravity: float
    """Target gravity along -Y (G)."""
    angle: float
    """Inclination of the plate's Y axis above the horizontal (rad)."""
    angle_lo: float
    """Lowest inclination within the tolerance (rad)."""
    angle_hi: float
    """Highest inclination within the tolerance (rad)."""
    tolerance: float
    """Relative gravity tolerance (-)."""
    gravity_x: float
    """Target residual gravity along X (G)."""
    angle_x: float
    """Inclination of the plate's X axis below the horizontal, toward +X (rad)."""
    plate_length: float
    """Length over which the edge rises are given (m)."""

    @property
    def rise(self) -> float:
        """Rise of the plate along Y over ``plate_length`` (m)."""
        return self.plate_length * math.sin(self.angle)

    @property
    def rise_x(self) -> float:
        """Drop of the plate's +X end over ``plate_length`` (m)."""
        return self.plate_length * math.sin(self.angle_x)

    @property
    def normal_gravity(self) -> float:
        """Gravity pressing the testbed on its air bearing, sqrt(1 - g^2 - g_x^2) in G."""
        return math.sqrt(max(0.0, 1.0 - self.gravity**2 - self.gravity_x**2))


def plate_setting(gravity: str | float, tolerance: float = TOLERANCE,
                  gravity_x: float | None = None,
                  plate_length: float = PLATE_LENGTH) -> PlateSetting:
    """Plate inclination, its tolerance band and the cross-slope tilt for a target gravity.

    Parameters
    ----------
    gravity : str or float
        Target planar gravity in G, or a small body's name (``ryugu``, see
        :mod:`bimodal.model.gravity`).
    tolerance : float
        Relative tolerance on the gravity (-); Sec. 2.2.3 uses 0.05.
    gravity_x : float, optional
        Residual gravity wanted along X in G (Sec. 2.2.3: about 1e-5); default
        :func:`default_cross_gravity` of the target.
    plate_length : float
        Plate length for the edge rises (m); the paper's plate is 1 m.

    Returns
    -------
    PlateSetting
    """
    g = parse_gravity(gravity)
    if not (math.isfinite(plate_length) and 0.0 < plate_length <= 100.0):
        raise ConfigError(f"plate_length = {plate_length!r} is out of range: must be > 0 and"
                          " <= 100 (m)")
    angle = inclination_for_gravity(g)   # the target's own check first: it names the value given
    lo, hi = angle_tolerance(g, tolerance)
    if gravity_x is None:
        gravity_x = default_cross_gravity(g)
    gx = abs(gravity_x)
    angle_x = math.copysign(inclination_for_gravity(gx), gravity_x)
    return PlateSetting(gravity=g, angle=angle, angle_lo=lo, angle_hi=hi,
                        tolerance=tolerance, gravity_x=gravity_x, angle_x=angle_x,
                        plate_length=plate_length)


def sig4(value: float) -> str:
    """``value`` to four significant digits, trailing zeros kept (``0.07162``, ``0.0005730``)."""
    if value == 0.0:
        return "0.000"
    return f"{value:#.4g}".rstrip(".")


def body_table() -> list[tuple[str, float, float]]:
    """(name, surface gravity in G, plate inclination in rad) for each preset small body."""
    return [(name, g, inclination_for_gravity(g)) for name, g in SMALL_BODIES.items()]


def describe(setting: PlateSetting) -> list[str]:
    """Human-readable lines for a :class:`PlateSetting` (angles in degrees, 4 digits)."""
    s = setting
    deg = math.degrees
    half = 0.5 * (s.angle_hi - s.angle_lo)
    mm = 1e3
    lines = [
        f"gravity         {s.gravity:.4g} G = {s.gravity * G0:.4g} m/s^2 along -Y",
        f"inclination     {sig4(deg(s.angle))} deg   (rise {s.rise * mm:.4g} mm over"
        f" {s.plate_length:g} m of plate along Y)",
        f"tolerance       +-{s.tolerance * 100:g} % of g: {sig4(deg(s.angle_lo))} to"
        f" {sig4(deg(s.angle_hi))} deg  (+-{sig4(deg(half))} deg,"
        f" +-{half * s.plate_length * mm:.3g} mm of rise)",
        f"cross slope     {sig4(deg(s.angle_x))} deg for {s.gravity_x:.3g} G along +X   (+X end"
        f" {s.rise_x * mm:.3g} mm lower over {s.plate_length:g} m)",
    ]
    if s.gravity > 0 and abs(s.gravity_x) > 0.1 * s.gravity:
        # on the smallest bodies the rig's residual X tilt is no longer negligible
        lines.append(f"warning         the X gravity is {abs(s.gravity_x) / s.gravity:.0%} of the"
                     " target: level the cross slope better")
    return lines
