"""The static equilibrium on a ground profile (slope, step, rough, measured).

On flat ground :func:`bimodal.simulation.engine.static_equilibrium` lowers the level body
until its rods touch and solves the force balance. On a profile the same solve
(the core's :func:`~bimodal.core.statics.rest_wrench`, which puts the tips on the
profile and the corners' springs along the local normal) starts from a body
tilted to the mean slope under its footprint and lowered until its lowest rod tip
or corner touches; each rod whose natural tip is then within half a rod length of
the ground is planted at its natural x (docs/terrain.md, "initial state"). Where that
solve finds no rest, the robot starts :data:`DROP_START` above the ground and lands. On a
uniform slope this is the flat start rotated by the slope angle, so the slope run
and the flat run with tilted gravity start from the same state.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from bimodal.core.rod import natural_tip, root_position
from bimodal.core.terrain import height, surface
from bimodal.core.tip_terrain import tip_on_ground
from bimodal.model.params import Config, ConfigError

if TYPE_CHECKING:
    from bimodal.simulation.engine import CoreInputs

PLANT_REACH = 0.5
"""A rod is planted when its natural tip is within this many rod lengths of the ground."""

DROP_START = 1e-3
"""Where the robot cannot rest on its stuck rods, it starts this far (m) above touching."""


def footprint_slope(config: Config, inp: CoreInputs, x0: float) -> float:
    """Mean slope angle (rad) of the ground under the body's width around x0 (least squares)."""
    half = 0.5 * config.body.width
    xs = x0 + np.linspace(-half, half, 41)
    hs = np.array([height(float(x), inp.p, inp.prof) for x in xs])
    return math.atan(float(np.polyfit(xs - x0, hs, 1)[0]))


def _contact_points(config: Config, th: float) -> list[tuple[float, float]]:
    """Natural rod tips, then corners, relative to the CoM at attitude th (m)."""
    e = config.elastic
    pts = [natural_tip(0.0, 0.0, th, rx, ry, e.h0, e.phi0) for rx, ry in config.rod_roots]
    c, s = math.cos(th), math.sin(th)
    pts += [(cx * c - cy * s, cx * s + cy * c) for cx, cy in config.body.corners]
    return pts


def _normal_forces(config: Config, inp: CoreInputs, z: np.ndarray,
                   tips: list[tuple[int, float]], b: np.ndarray) -> list[float]:
    """Normal force (along the local normal) of each planted tip at pose z (N)."""
    out = []
    for i, px in tips:
        rx, ry = config.rod_roots[i]
        rootx, rooty = root_position(float(z[0]), float(z[1]), float(z[2]), rx, ry)
        res = tip_on_ground(px, rootx, rooty, float(z[2]), inp.rods[i], float(b[i]), 0.0, 0.0,
                            math.inf, inp.p, inp.prof)
        out.append(float(res[1]))
    return out


def static_equilibrium_on_terrain(config: Config, inp: CoreInputs,
                                  newton: Callable) -> dict:
    """Body pose at rest on its stuck rod tips on the ground profile (see module docstring).

    ``newton`` is the flat solver's Newton iteration (same residual, same tolerances).
    Returns x, y, theta, tips (rod index -> tip x) and the knee angles.
    """
    e = config.elastic
    x0 = config.sim.x0
    th0 = footprint_slope(config, inp, x0)
    pts = _contact_points(config, th0)
    y0 = max(height(x0 + ox, inp.p, inp.prof) - oy for ox, oy in pts)
    tips: list[tuple[int, float]] = []
    for i, (ox, oy) in enumerate(pts[:e.n]):
        gap = y0 + oy - height(x0 + ox, inp.p, inp.prof)
        if gap <= PLANT_REACH * e.h0:
            tips.append((i, x0 + ox))
    b_guess = np.zeros(e.n)
    g, g_x = config.environment.g, config.environment.g_x
    if g <= 0.0 and g_x == 0.0:
        return {"x": x0, "y": y0, "theta": th0, "tips": dict(tips), "b": b_guess}
    if not tips:
        raise ConfigError("no rod tip reaches the ground at rest (a corner is lower): check"
                          " elastic.roots, elastic.h0, elastic.phi0 and the terrain under"
                          f" sim.x0 = {x0:g} m")
    z_start = np.array([x0, y0, th0])
    for _attempt in range(e.n):
        z, b, res = newton(z_start.copy(), b_guess.copy(), tips, inp, config, g, g_x)
        if res > 1e-8:
            z = z_start.copy()
            b = b_guess.copy()
            for frac in np.geomspace(0.01, 1.0, 15):
                z, b, res = newton(z, b, tips, inp, config, g * frac, g_x * frac)
        if res > 1e-8:
            # no rest on the stuck rods here (very rough ground: a tip on a steep flank, a
            # corner on a bump): start just above the ground with the rods in the air and
            # let the robot land, a drop of DROP_START
            return {"x": x0, "y": y0 + DROP_START, "theta": th0, "tips": {}, "b": b_guess}
        n = _normal_forces(config, inp, z, tips, b)
        pulled = [k for k, v in enumerate(n) if v <= 0.0]
        if not pulled or len(tips) == 1:
            break
        # a rod that would have to pull the ground is not touching it: re-solve without it
        tips = [t for k, t in enumerate(tips) if k not in pulled]
    return {"x": float(z[0]), "y": float(z[1]), "theta": float(z[2]), "tips": dict(tips),
            "b": b}


def local_frame(x: float, inp: CoreInputs) -> tuple[float, float, float]:
    """(h, n_x, n_y) of the ground at x: its height and unit normal."""
    h, dh, _ = surface(x, inp.p, inp.prof)
    c = 1.0 / math.sqrt(1.0 + dh * dh)
    return h, -dh * c, c
