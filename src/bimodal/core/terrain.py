"""The ground profile y = h(x): height, slope and curvature at a point (docs/terrain.md).

The paper's ground is the line y = 0. Here it is a model element chosen by
``p[P_TKIND]``:

- ``TERRAIN_FLAT``: h = 0, h' = 0. Every contact routine is written so that with
  these values each operation reduces bit for bit to the flat arithmetic;
- ``TERRAIN_SLOPE``: h = x tan(alpha), analytic;
- ``TERRAIN_GRID`` (step, rough, measured profile): a C1 cubic Hermite curve
  (Catmull-Rom tangents) through heights ``prof[k, 0]`` at x_k = x0 + k dx. C1
  matters: the contact potentials use the local normal, and a normal that jumps
  at a knot (a piecewise-linear profile) makes the ground springs' energy jump
  when a pressed corner crosses the knot. Beyond the grid the curve continues
  straight with the end slope. ``prof[k, 1]`` is the arc length at knot k (for
  the measurement "progress along the ground").

The local frame at x: normal n = (-h', 1) / sqrt(1 + h'^2), tangent t = (n_y, -n_x),
pointing to +X along the surface.
"""

from __future__ import annotations

import math

from .jit import inline_kernel, kernel
from .layout import (
    P_TCOS,
    P_TDX,
    P_TKIND,
    P_TSIN,
    P_TTAN,
    P_TX0,
    TERRAIN_FLAT,
    TERRAIN_SLOPE,
)


@inline_kernel
def surface(x, p, prof):
    """Ground height h(x), slope h'(x) and curvature term h''(x) at x (m, -, 1/m)."""
    kind = p[P_TKIND]
    if kind == TERRAIN_FLAT:
        return 0.0, 0.0, 0.0
    if kind == TERRAIN_SLOPE:
        m = p[P_TTAN]
        return x * m, m, 0.0
    x0 = p[P_TX0]
    dx = p[P_TDX]
    n = prof.shape[0]
    u = (x - x0) / dx
    if u <= 0.0:
        m0 = (prof[1, 0] - prof[0, 0]) / dx
        return prof[0, 0] + m0 * (x - x0), m0, 0.0
    if u >= n - 1:
        m1 = (prof[n - 1, 0] - prof[n - 2, 0]) / dx
        return prof[n - 1, 0] + m1 * (x - x0 - (n - 1) * dx), m1, 0.0
    k = int(u)
    if k > n - 2:
        k = n - 2
    t = u - k
    h0 = prof[k, 0]
    h1 = prof[k + 1, 0]
    # Catmull-Rom tangents (one-sided at the ends), in height per knot spacing
    m0 = 0.5 * (h1 - prof[k - 1, 0]) if k > 0 else h1 - h0
    m1 = 0.5 * (prof[k + 2, 0] - h0) if k < n - 2 else h1 - h0
    t2 = t * t
    t3 = t2 * t
    h = ((2.0 * t3 - 3.0 * t2 + 1.0) * h0 + (t3 - 2.0 * t2 + t) * m0
         + (-2.0 * t3 + 3.0 * t2) * h1 + (t3 - t2) * m1)
    dh = ((6.0 * t2 - 6.0 * t) * (h0 - h1) + (3.0 * t2 - 4.0 * t + 1.0) * m0
          + (3.0 * t2 - 2.0 * t) * m1) / dx
    d2h = ((12.0 * t - 6.0) * (h0 - h1) + (6.0 * t - 4.0) * m0 + (6.0 * t - 2.0) * m1) / (dx * dx)
    return h, dh, d2h


@inline_kernel
def height(x, p, prof):
    """Ground height h(x) (m)."""
    h, _dh, _d2h = surface(x, p, prof)
    return h


@kernel
def frame(dh):
    """(c, n_x, n_y) of the local frame for slope h': c = n_y = 1 / sqrt(1 + h'^2)."""
    c = 1.0 / math.sqrt(1.0 + dh * dh)
    return c, -dh * c, c


@kernel
def arc_length(x, p, prof):
    """Arc length of the profile from x = 0 to x (m, negative for x < 0).

    On a grid, ``prof[k, 1]`` holds the excess E_k = S(x_k) - x_k of the arc length over
    x at knot k; between knots E is interpolated linearly, so s = x + E(x) is continuous
    and increasing, and on a level grid (every E = 0) s is x exactly. Beyond the grid the
    ground is level and E constant.
    """
    kind = p[P_TKIND]
    if kind == TERRAIN_FLAT:
        return x
    if kind == TERRAIN_SLOPE:
        return x / p[P_TCOS]
    n = prof.shape[0]
    u = (x - p[P_TX0]) / p[P_TDX]
    if u <= 0.0:
        return x + prof[0, 1]
    if u >= n - 1:
        return x + prof[n - 1, 1]
    k = int(u)
    if k > n - 2:
        k = n - 2
    t = u - k
    return x + (prof[k, 1] + t * (prof[k + 1, 1] - prof[k, 1]))


@kernel
def ground_coordinates(x, y, p, prof):
    """(s, d) of a point: arc length s to its foot point on the profile and its height d
    above the ground along the normal there (m). Flat: (x, y); slope: the exact rotation."""
    kind = p[P_TKIND]
    if kind == TERRAIN_FLAT:
        return x, y
    if kind == TERRAIN_SLOPE:
        ca = p[P_TCOS]
        sa = p[P_TSIN]
        return x * ca + y * sa, y * ca - x * sa
    # foot point: (xf - x) + (h(xf) - y) h'(xf) = 0, by Newton from xf = x
    xf = x
    for _ in range(20):
        h, dh, d2h = surface(xf, p, prof)
        f = (xf - x) + (h - y) * dh
        fp = 1.0 + dh * dh + (h - y) * d2h
        if fp <= 0.1:
            fp = 1.0 + dh * dh   # far from the ground, in a hollow: a plain Gauss-Newton step
        step = f / fp
        xf -= step
        if abs(step) < 1e-12:
            break
    h, dh, _ = surface(xf, p, prof)
    _c, nx, ny = frame(dh)
    return arc_length(xf, p, prof), (x - xf) * nx + (y - h) * ny


@kernel
def slope_angle(p):
    """alpha of a uniform slope (rad); 0 otherwise."""
    if p[P_TKIND] == TERRAIN_SLOPE:
        return math.atan2(p[P_TSIN], p[P_TCOS])
    return 0.0


@kernel
def ground_coordinates_many(xs, ys, p, prof, s_out, d_out):
    """:func:`ground_coordinates` of many points, into s_out and d_out."""
    for k in range(xs.shape[0]):
        s_out[k], d_out[k] = ground_coordinates(xs[k], ys[k], p, prof)


@kernel
def slopes_many(xs, p, prof, out):
    """Slope h'(x) of many points, into out."""
    for k in range(xs.shape[0]):
        out[k] = surface(xs[k], p, prof)[1]
