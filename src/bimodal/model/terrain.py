"""Ground profiles as model data: build the core's terrain arrays from ``[terrain]``.

The compiled core (:mod:`bimodal.core.terrain`) evaluates the ground from a kind
code and a few numbers in the parameter vector p, plus an array of knot heights
on a uniform grid. This module makes those from a :class:`~bimodal.model.params.Terrain`:

- ``flat``: nothing (the core's flat branch, exactly the paper's y = 0);
- ``slope``: tan, cos, sin of the angle (evaluated analytically);
- ``step``: a smooth ramp H (3 u^2 - 2 u^3) of width ``step_width`` on a grid of
  ``step_width / 8``, flat beyond, and the step's top edge as a terrain corner that the
  body's edges can touch;
- ``rough``: Gaussian random heights with RMS ``rms`` and correlation function
  exp(-r^2 / l^2), seeded by ``seed``, on a grid of l / 8 from ``x_min`` to ``x_max``;
- ``profile``: a measured transect from a CSV of x,y (m), resampled linearly on a
  uniform grid at its smallest point spacing.

Beyond a grid the ground continues level at its end heights.

Every grid is interpolated by the core with a C1 cubic (docs/terrain.md, "profile").
"""

from __future__ import annotations

import csv
import functools
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bimodal.core import layout as L
from bimodal.model.params import ConfigError, Terrain
from bimodal.util.outputs import check_input

MAX_PROFILE_BYTES = 64 * 2**20
"""Largest terrain.file read (64 MiB: about 2 million x,y rows, MAX_KNOTS)."""
MAX_KNOTS = 2_000_000
"""Largest grid a profile may need (about 32 MB)."""

STEP_KNOTS_PER_WIDTH = 8
"""Knots per ``step_width`` across a step's face."""

ROUGH_KNOTS_PER_LENGTH = 8
"""Knots per correlation length of a rough profile."""


@dataclass(frozen=True)
class TerrainData:
    """What the core needs: the p entries (index -> value) and the knot array (n, 3):
    height, arc-length excess, 1 at a peak (a convex corner the body's edges touch)."""

    params: dict[int, float]
    prof: np.ndarray

    @property
    def kind(self) -> int:
        return int(self.params[L.P_TKIND])


def load_profile_csv(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Points (x, y) in m from a CSV with two numeric columns (an optional header line).

    Raises :class:`ConfigError` (one line, naming ``terrain.file``) when the file is
    missing, has fewer than 2 points, holds a value that is not a finite number, or
    is not strictly increasing in x.
    """
    p = Path(path)
    name = f"terrain.file = {str(path)!r}"
    check_input(p, "terrain.file", where=name, max_bytes=MAX_PROFILE_BYTES, error=ConfigError,
                hint="give a CSV file of x,y points")
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(f"{name} does not exist") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{name} cannot be read as text: {exc}") from None
    xs: list[float] = []
    ys: list[float] = []
    for lineno, row in enumerate(csv.reader(text.splitlines()), start=1):
        if not row or all(not c.strip() for c in row) or row[0].lstrip().startswith("#"):
            continue
        if len(row) < 2:
            raise ConfigError(f"{name}: line {lineno} has {len(row)} column: expected x,y")
        try:
            x, y = float(row[0]), float(row[1])
        except ValueError:
            if not xs and lineno == 1:
                continue  # a header line
            raise ConfigError(f"{name}: line {lineno} = {','.join(row)!r} is not two numbers"
                              " x,y (m)") from None
        if not (math.isfinite(x) and math.isfinite(y)):
            raise ConfigError(f"{name}: line {lineno} = {','.join(row)!r} is out of range:"
                              " x and y must be finite numbers (m)")
        xs.append(x)
        ys.append(y)
    if len(xs) < 2:
        raise ConfigError(f"{name} has {len(xs)} points: must have at least 2 (x,y rows)")
    xa = np.array(xs)
    ya = np.array(ys)
    bad = np.flatnonzero(np.diff(xa) <= 0.0)
    if bad.size:
        i = int(bad[0]) + 1
        raise ConfigError(f"{name}: x = {float(xa[i])!r} after x = {float(xa[i - 1])!r} is"
                          " out of order: x must be strictly increasing")
    if abs(xa).max() > 1e3 or abs(ya).max() > 1e3:
        raise ConfigError(f"{name} is out of range: |x| and |y| must be <= 1000 (m)")
    return xa, ya


def rough_heights(t: Terrain) -> tuple[float, float, np.ndarray]:
    """(x0, dx, heights) of the seeded rough profile: RMS ``t.rms`` over the grid, mean 0,
    Gaussian correlation exp(-r^2 / l^2) (white noise filtered by exp(-2 x^2 / l^2))."""
    ell = t.correlation_length
    dx = ell / ROUGH_KNOTS_PER_LENGTH
    n = int(math.ceil((t.x_max - t.x_min) / dx)) + 1
    half = 3 * ROUGH_KNOTS_PER_LENGTH   # kernel to +-3 l
    rng = np.random.default_rng(t.seed)
    noise = rng.standard_normal(n + 2 * half)
    k = np.arange(-half, half + 1) * dx
    kernel = np.exp(-2.0 * k * k / (ell * ell))
    z = np.convolve(noise, kernel, mode="valid")
    z -= z.mean()
    sd = float(z.std())
    h = z * (t.rms / sd) + 0.0   # + 0.0: an RMS of 0 gives +0.0 heights, never -0.0
    return t.x_min, dx, h


def rough_with_step(t: Terrain, step_height: float, step_x: float,
                    step_width: float = 1.0e-3) -> tuple[np.ndarray, np.ndarray]:
    """Points (x, y) (m) of the rough ground ``t`` with a step added: a profile to write as
    a ``terrain.file`` CSV (the kinds are one per config; docs/planning.md, "The course on
    rough ground").

    ``t`` is a ``rough`` terrain (its RMS, correlation length, seed and extent). The
    points are on a grid of ``step_width`` / 8 (the step kind's knots) from ``t.x_min`` to
    ``t.x_max``: the rough ground's height as the core evaluates it (its C1 cubic) plus
    the step kind's ramp H (3 u^2 - 2 u^3) across ``step_width``, centred at ``step_x``
    (so beyond the face the ground is the same texture, H higher).
    """
    if t.kind != "rough":
        raise ConfigError(f"terrain.kind = {t.kind!r} is not allowed here: the ground under"
                          " the step must be kind = 'rough'")
    for name, v, lo, hi in (("step_height", step_height, -0.5, 0.5),
                            ("step_x", step_x, t.x_min, t.x_max),
                            ("step_width", step_width, 1.0e-4, 0.05)):
        if not (math.isfinite(v) and lo <= v <= hi):
            raise ConfigError(f"{name} = {v!r} is out of range: must be {lo:g} to {hi:g} (m)")
    dx = step_width / STEP_KNOTS_PER_WIDTH
    n = int(math.floor((t.x_max - t.x_min) / dx + 1e-9)) + 1
    if n > MAX_KNOTS:
        raise ConfigError(f"step_width = {step_width!r} is out of range: the profile from"
                          f" terrain.x_min to terrain.x_max would need {n} points, more than"
                          f" {MAX_KNOTS}")
    xs = t.x_min + dx * np.arange(n)
    u = np.clip((xs - (step_x - 0.5 * step_width)) / step_width, 0.0, 1.0)
    ys = heights(t, xs) + step_height * (3.0 * u * u - 2.0 * u ** 3)
    return xs, ys


def write_profile_csv(path: str | Path, x: np.ndarray, y: np.ndarray) -> Path:
    """Write points as a ``terrain.file`` CSV (a header line, then x,y in m, exact
    round-trip digits), atomically."""
    from bimodal.util.outputs import write_text

    rows = "".join(f"{float(a)!r},{float(b)!r}\n" for a, b in zip(x, y, strict=True))
    return write_text(path, "x,y\n" + rows)


def _excess_arc(p: np.ndarray, x0: float, dx: float, h: np.ndarray) -> np.ndarray:
    """Excess arc length E_k = S(x_k) - x_k of the core's cubic, with S(0) = 0."""
    from bimodal.core.terrain import arc_length, surface

    prof = np.zeros((h.size, 3))
    prof[:, 0] = h
    # 3-point Gauss-Legendre per cell of sqrt(1 + h'^2) - 1 (written so that h' = 0 gives 0)
    nodes = (0.5 - 0.5 * math.sqrt(0.6), 0.5, 0.5 + 0.5 * math.sqrt(0.6))
    weights = (5.0 / 18.0, 8.0 / 18.0, 5.0 / 18.0)
    excess = np.zeros(h.size)
    for k in range(h.size - 1):
        xk = x0 + k * dx
        acc = 0.0
        for u, wgt in zip(nodes, weights, strict=True):
            d = surface(xk + u * dx, p, prof)[1]
            acc += wgt * (d * d / (math.sqrt(1.0 + d * d) + 1.0))
        excess[k + 1] = acc * dx
    prof[:, 1] = np.cumsum(excess)
    prof[:, 1] -= arc_length(0.0, p, prof)
    prof[:, 1] += 0.0
    return prof[:, 1]


def ground_top(h: np.ndarray) -> float:
    """A bound on the height of the ground through the knots h (m): what the core takes as
    the profile's highest point (``P_TTOP``: a corner above it needs no contact test).

    The Catmull-Rom cubic can rise above its knots next to a peak (the Hermite basis of
    a tangent reaches 4/27), so the bound is each segment's higher knot plus 4/27 of its two
    tangents, not the highest knot: with the highest knot a corner could pass through the
    cubic's crest between two knots unseen. Tangents as :func:`bimodal.core.terrain.surface`
    takes them (one-sided at the ends).
    """
    m = np.empty_like(h)
    m[1:-1] = 0.5 * (h[2:] - h[:-2])
    m[0] = h[1] - h[0]
    m[-1] = h[-1] - h[-2]
    top = np.maximum(h[:-1], h[1:]) + 4.0 / 27.0 * (np.abs(m[:-1]) + np.abs(m[1:]))
    return float(top.max())


def build_terrain(t: Terrain) -> TerrainData:
    """The core's terrain data for ``t`` (see the module docstring)."""
    params = {i: 0.0 for i in range(L.P_TKIND, L.P_TVY + 1)}
    if t.kind == "flat":
        params[L.P_TKIND] = float(L.TERRAIN_FLAT)
        return TerrainData(params, np.zeros((2, 3)))
    if t.kind == "slope":
        a = math.radians(t.slope_deg)
        params[L.P_TKIND] = float(L.TERRAIN_SLOPE)
        params[L.P_TTAN] = math.tan(a)
        params[L.P_TCOS] = math.cos(a)
        params[L.P_TSIN] = math.sin(a)
        return TerrainData(params, np.zeros((2, 3)))
    if t.kind == "step":
        w = t.step_width
        dx = w / STEP_KNOTS_PER_WIDTH
        n = 2 * STEP_KNOTS_PER_WIDTH + 1
        x0 = t.step_x - w
        xs = x0 + dx * np.arange(n)
        u = np.clip((xs - (t.step_x - 0.5 * w)) / w, 0.0, 1.0)
        h = t.step_height * (3.0 * u * u - 2.0 * u ** 3)
        kind = L.TERRAIN_GRID_VERTEX if t.step_height != 0.0 else L.TERRAIN_GRID
        params[L.P_TKIND] = float(kind)
        # the convex edge: the top of the face going up, its foot's top going down
        if t.step_height > 0.0:
            params[L.P_TVX], params[L.P_TVY] = t.step_x + 0.5 * w, t.step_height
        else:
            params[L.P_TVX], params[L.P_TVY] = t.step_x - 0.5 * w, 0.0
    elif t.kind == "rough":
        x0, dx, h = rough_heights(t)
        params[L.P_TKIND] = float(L.TERRAIN_GRID)
    else:
        if not t.file:
            raise ConfigError("terrain.file = '' is not allowed with terrain.kind = 'profile':"
                              " give a CSV of x,y points (m)")
        xa, ya = load_profile_csv(t.file)
        dx = float(np.diff(xa).min())
        n = int(math.floor((xa[-1] - xa[0]) / dx + 1e-9)) + 1
        if n > MAX_KNOTS:
            raise ConfigError(f"terrain.file = {t.file!r} is out of range: its smallest point"
                              f" spacing {dx:g} m over {xa[-1] - xa[0]:g} m needs {n} knots, more"
                              f" than {MAX_KNOTS}")
        x0 = float(xa[0])
        h = np.interp(x0 + dx * np.arange(n), xa, ya)
        params[L.P_TKIND] = float(L.TERRAIN_GRID)
    # two level knots at each end: the cubic's end tangent is 0 and the ground continues
    # level beyond the grid (C1)
    h = np.concatenate([[h[0], h[0]], h, [h[-1], h[-1]]])
    x0 -= 2.0 * dx
    params[L.P_TX0] = float(x0)
    params[L.P_TDX] = float(dx)
    params[L.P_TTOP] = ground_top(h)
    p = np.zeros(L.NP)
    for i, v in params.items():
        p[i] = v
    prof = np.zeros((h.size, 3))
    prof[:, 0] = h
    prof[:, 1] = _excess_arc(p, x0, dx, h)
    if kind_code(t) == L.TERRAIN_GRID:
        # the ground's convex corners that the body's edges can touch: its peaks (knots
        # strictly above both neighbours; the step's edge is its own vertex)
        peak = np.zeros(h.size, dtype=bool)
        peak[1:-1] = (h[1:-1] > h[:-2]) & (h[1:-1] > h[2:])
        prof[:, 2] = peak
    return TerrainData(params, prof)


def kind_code(t: Terrain) -> int:
    """The core's TERRAIN_* code of a terrain."""
    if t.kind == "flat":
        return L.TERRAIN_FLAT
    if t.kind == "slope":
        return L.TERRAIN_SLOPE
    if t.kind == "step" and t.step_height != 0.0:
        return L.TERRAIN_GRID_VERTEX
    return L.TERRAIN_GRID


@functools.lru_cache(maxsize=32)
def _ground_arrays(t: Terrain) -> tuple[np.ndarray, np.ndarray]:
    data = build_terrain(t)
    p = np.zeros(L.NP)
    for i, v in data.params.items():
        p[i] = v
    return p, data.prof


def ground_arrays(t: Terrain) -> tuple[np.ndarray, np.ndarray]:
    """(p, prof) of the core's ground evaluation for ``t`` (cached; do not modify)."""
    return _ground_arrays(t)


def to_ground(t: Terrain, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Ground coordinates of points: (arc length to the foot point, height along the normal)
    (m). Flat: (x, y) exactly; slope: the rotation into the slope's frame."""
    from bimodal.core.terrain import ground_coordinates_many

    xa = np.ascontiguousarray(x, dtype=np.float64).ravel()
    ya = np.ascontiguousarray(y, dtype=np.float64).ravel()
    if t.kind == "flat":
        return xa.reshape(np.shape(x)).copy(), ya.reshape(np.shape(y)).copy()
    p, prof = ground_arrays(t)
    s = np.empty_like(xa)
    d = np.empty_like(xa)
    ground_coordinates_many(xa, ya, p, prof, s, d)
    return s.reshape(np.shape(x)), d.reshape(np.shape(y))


def ground_angle(t: Terrain, x: float) -> float:
    """Angle of the ground line at x from +X (rad, positive uphill)."""
    if t.kind == "flat":
        return 0.0
    from bimodal.core.terrain import surface

    p, prof = ground_arrays(t)
    return math.atan(surface(float(x), p, prof)[1])


def heights(t: Terrain, x: np.ndarray) -> np.ndarray:
    """Ground height h(x) at many points (m), as the core evaluates it."""
    from bimodal.core.terrain import height

    xa = np.asarray(x, dtype=np.float64)
    if t.kind == "flat":
        return np.zeros_like(xa)
    p, prof = ground_arrays(t)
    return np.array([height(float(v), p, prof) for v in xa.ravel()]).reshape(xa.shape)
