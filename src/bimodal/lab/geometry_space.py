"""What ``bimodal identify geometry`` searches: the robot's unpublished numbers, one vector.

The paper states the rods' inclination (70 deg) and natural length (20 mm), the body's mass,
inertia and 150 mm square, and says the rods are "attached onto the side of the testbed"
(Sec. 2.2.2, Fig. 2). It does not say where on the side, where the CoM sits, or where the
motor axis is; and for the corner contact it *assumes* the tangential stiffness ratio
k_x / k_y = 0.5 and a tangential damping (Sec. 4.3, Table 2). The vector ``x``
(:data:`NAMES`) holds those seven numbers:

- ``root_s``: where the pair of rods is attached, as a distance along the square's outline
  from the middle of its bottom face. ``s <= w/2`` puts the roots on the bottom face at
  ``(+-s, -h/2)``; ``s > w/2`` on the side faces at ``(+-w/2, -h/2 + (s - w/2))``. One
  coordinate over both faces, so the search moves around the corner continuously. The
  pair is symmetric about the square's centre (the CoM offset breaks it about the CoM).
- ``com_x``, ``com_y``: the CoM from the square's centre (m).
- ``axis_x``, ``axis_y``: the motor axis from the square's centre (m), inside the box that
  keeps the 65 mm eccentric weight 2 mm from every wall.
- ``kx_ratio``: the corner's tangential stiffness ``ground.k_x`` as a fraction of ``k_y``.
- ``zeta_x``: the corner's tangential damping ``ground.d_x`` as a fraction of the critical
  damping of the body on that spring, ``d_x = zeta_x 2 sqrt(M k_x)``.

The bounds and why: docs/identification.md, "Search space".

>>> from bimodal.model.params import vibration_preset
>>> cfg = apply_geometry(vibration_preset(), (0.080, 0.0, -0.01, 0.0, 0.0, 0.5, 0.0))
>>> cfg.elastic.roots          # 5 mm past the corner: on the side faces, 5 mm up
((0.075, -0.07), (-0.075, -0.07))
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from bimodal.model.params import Config, ConfigError

NAMES = ("root_s", "com_x", "com_y", "axis_x", "axis_y", "kx_ratio", "zeta_x")
"""The searched numbers, in the order of the vector ``x`` (lengths in m, the last two
dimensionless)."""

KEYS = {"root_s": "elastic.roots", "com_x": "body.com_x", "com_y": "body.com_y",
        "axis_x": "motor.axis_x", "axis_y": "motor.axis_y", "kx_ratio": "ground.k_x",
        "zeta_x": "ground.d_x"}
"""The config key each searched number sets."""

UNITS = {"root_s": "mm", "com_x": "mm", "com_y": "mm", "axis_x": "mm", "axis_y": "mm",
         "kx_ratio": "-", "zeta_x": "-"}
"""How the report shows each number (mm: the value times 1000)."""

WEIGHT_DIAMETER = 0.065
"""Diameter of the eccentric weight (m), Sec. 2.2.2."""
WALL = 0.002
"""Least wall between the eccentric weight and the body's outer surface (m)."""

ROOT_X_MIN = 0.02
"""Smallest root distance from the centre searched (m): the two rods stay 40 mm apart."""
TIP_CLEARANCE = 0.005
"""Least height of a natural (unloaded) rod tip below the bottom face (m): a root on a side
face sits at most ``h0 sin(phi0) - TIP_CLEARANCE`` above the bottom, so the robot stands on
its rods and not on its corners."""
COM_BOX = 0.03
"""The CoM is searched within +-30 mm of the square's centre (a prior, not a constraint)."""
KX_RATIO = (0.25, 1.0)
"""Bounds of k_x / k_y: 1 is the elastic (Mindlin) limit for Poisson's ratio 0 (the ratio is
2(1 - nu) / (2 - nu), 0.67-1 for nu in 0-0.5); the paper's assumed 0.5 lies inside; 0.25
admits a softer tangential layer (the plastic tape on the plate, Sec. 2.2.1)."""
ZETA_X = (0.0, 1.0)
"""Bounds of d_x as a fraction of critical damping 2 sqrt(M k_x): from undamped (the paper's
0.5 N s/m is 0.002 of critical) to critical."""


def axis_limit(side: float) -> float:
    """Largest |motor axis| from the centre along a side of length ``side`` (m): the 65 mm
    eccentric weight keeps :data:`WALL` to the outer surface."""
    return 0.5 * side - 0.5 * WEIGHT_DIAMETER - WALL


def side_limit(config: Config) -> float:
    """Highest root on a side face above the bottom face (m): the natural tip stays
    :data:`TIP_CLEARANCE` below the bottom."""
    e = config.elastic
    return max(0.0, e.h0 * math.sin(e.phi0) - TIP_CLEARANCE)


def roots_at(config: Config, s: float) -> tuple[tuple[float, float], tuple[float, float]]:
    """The pair of roots at outline distance ``s`` from the bottom face's middle (m)."""
    hw, hh = 0.5 * config.body.width, 0.5 * config.body.height
    if s <= hw:
        return (s, -hh), (-s, -hh)
    up = -hh + (s - hw)
    return (hw, up), (-hw, up)


def _on_surface(x: float, y: float, hw: float, hh: float, tol: float = 1e-9) -> bool:
    on_bottom_or_top = abs(abs(y) - hh) <= tol and abs(x) <= hw + tol
    on_side = abs(abs(x) - hw) <= tol and abs(y) <= hh + tol
    return on_bottom_or_top or on_side


def check_geometry(config: Config) -> None:
    """Raise :class:`~bimodal.model.params.ConfigError` unless the geometry is physically possible.

    The eccentric weight (65 mm diameter, Sec. 2.2.2) fits inside the square with at least
    2 mm of wall; every rod root lies on the square's surface; the CoM lies strictly inside.
    The message names the field, its value and the allowed range.
    """
    b, m = config.body, config.motor
    hw, hh = 0.5 * b.width, 0.5 * b.height
    for name, value, side in (("motor.axis_x", m.axis_x, b.width),
                              ("motor.axis_y", m.axis_y, b.height)):
        lim = axis_limit(side)
        if lim < 0:
            raise ConfigError(f"body side {side!r} m is too small for the {WEIGHT_DIAMETER} m"
                              f" eccentric weight with {WALL} m of wall")
        if abs(value) > lim + 1e-12:
            raise ConfigError(f"{name} = {value!r} puts the {WEIGHT_DIAMETER * 1e3:g} mm"
                              f" eccentric weight outside the body: must be between {-lim:.6g}"
                              f" and {lim:.6g} (m; half side - 32.5 mm - {WALL * 1e3:g} mm wall)")
    for name, value, half in (("body.com_x", b.com_x, hw), ("body.com_y", b.com_y, hh)):
        if not abs(value) < half:
            raise ConfigError(f"{name} = {value!r} puts the CoM outside the square: must be"
                              f" between {-half:.6g} and {half:.6g}, exclusive (m)")
    for i, (x, y) in enumerate(config.elastic.roots):
        if not _on_surface(x, y, hw, hh):
            raise ConfigError(f"elastic.roots[{i}] = [{x!r}, {y!r}] is off the body's surface:"
                              f" a root needs |y| = {hh:.6g} with |x| <= {hw:.6g}, or |x| ="
                              f" {hw:.6g} with |y| <= {hh:.6g} (m)")


def bounds(config: Config) -> list[tuple[float, float]]:
    """The search box for :data:`NAMES`, from the body's size and the rod."""
    hw = 0.5 * config.body.width
    ax, ay = axis_limit(config.body.width), axis_limit(config.body.height)
    return [(ROOT_X_MIN, hw + side_limit(config)), (-COM_BOX, COM_BOX), (-COM_BOX, COM_BOX),
            (-ax, ax), (-ay, ay), KX_RATIO, ZETA_X]


def critical_damping(config: Config, k_x: float) -> float:
    """2 sqrt(M k_x) (N s/m): the critical damping of the body on the corner's tangential
    spring."""
    return 2.0 * math.sqrt(config.body.M * k_x)


def apply_geometry(config: Config, x: Sequence[float]) -> Config:
    """``config`` with the vector ``x`` (:data:`NAMES`), checked by :func:`check_geometry`."""
    root_s, com_x, com_y, axis_x, axis_y, kx_ratio, zeta_x = (float(v) for v in x)
    k_x = kx_ratio * config.ground.k_y
    cfg = config.replace(**{"elastic.roots": roots_at(config, root_s), "body.com_x": com_x,
                            "body.com_y": com_y, "motor.axis_x": axis_x,
                            "motor.axis_y": axis_y, "ground.k_x": k_x,
                            "ground.d_x": zeta_x * critical_damping(config, k_x)})
    check_geometry(cfg)
    return cfg


def geometry_of(config: Config) -> tuple[float, ...]:
    """The vector ``x`` of a config whose roots are a pair symmetric about the square's
    centre, on the bottom face or on the side faces.

    Raises :class:`ConfigError` when the roots are not of that form (the search cannot
    represent them) or the geometry is impossible.
    """
    check_geometry(config)
    roots = config.elastic.roots
    hw, hh = 0.5 * config.body.width, 0.5 * config.body.height
    ok = (len(roots) == 2 and abs(roots[0][0] + roots[1][0]) <= 1e-12
          and abs(roots[0][1] - roots[1][1]) <= 1e-12 and roots[0][0] > 0)
    if ok and abs(roots[0][1] + hh) <= 1e-12:
        s = roots[0][0]
    elif ok and abs(roots[0][0] - hw) <= 1e-12 and roots[0][1] + hh >= 0:
        s = hw + roots[0][1] + hh
    else:
        raise ConfigError(f"elastic.roots = {[list(r) for r in roots]!r}: identify geometry"
                          f" searches a pair symmetric about the centre, on the bottom face"
                          f" [[x, {-hh:g}], [-x, {-hh:g}]] with x > 0, or on the side faces"
                          f" [[{hw:g}, y], [{-hw:g}, y]] with y >= {-hh:g}")
    b, m, g = config.body, config.motor, config.ground
    return (float(s), b.com_x, b.com_y, m.axis_x, m.axis_y, g.k_x / g.k_y,
            g.d_x / critical_damping(config, g.k_x))


def check_in_bounds(x: Sequence[float], box: Sequence[tuple[float, float]]) -> None:
    """Raise :class:`ConfigError` if a starting vector lies outside the search box."""
    for name, v, (lo, hi) in zip(NAMES, x, box, strict=True):
        if not lo - 1e-12 <= v <= hi + 1e-12:
            raise ConfigError(f"{KEYS[name]} ({name}) = {v!r} is outside the search box: must"
                              f" be between {lo:.6g} and {hi:.6g}")


def describe(x: Sequence[float]) -> str:
    """The vector as one line, lengths in mm."""
    return ", ".join(f"{n} {v * 1e3:.2f} mm" if UNITS[n] == "mm" else f"{n} {v:.3g}"
                     for n, v in zip(NAMES, x, strict=True))


def population_size(popsize: int) -> int:
    """Members of one DE generation (scipy: ``max(5, popsize * len(NAMES))``)."""
    return max(5, popsize * len(NAMES))
