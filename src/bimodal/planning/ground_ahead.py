"""What the terrain planner reads of the ground ahead (issue 24): the terrain file, the
obstacles (a rise of more than :data:`MIN_RISE` over a body width: a step's face, or a
step-like rise of a profile) and the ground class a crawl map is built on (the ground with
its obstacles removed). :mod:`.terrain_plan` plans over them."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from bimodal.model.params import Config, ConfigError, Terrain

MIN_RISE = 2.0e-3
"""Least rise over a body width that makes an obstacle (m): below it, ground texture."""


def load_terrain(path: str | Path, base: Config) -> Config:
    """``base`` with the ``[terrain]`` table of the TOML file ``path`` (nothing else may be
    in it). One-line :class:`ConfigError` naming the file and the field."""
    from bimodal.model.config_io import read_toml_file

    name = f"--terrain {str(Path(path))!r}"
    data = read_toml_file(path, "--terrain", "give a TOML file with a [terrain] table")
    if data and not any(isinstance(v, dict) for v in data.values()):
        raise ConfigError(f"{name} has no [terrain] table: put its keys under [terrain]"
                          " (e.g. kind = \"step\")")
    other = sorted(set(data) - {"terrain"})
    if other:
        raise ConfigError(f"{name} has [{other[0]}]: a terrain file holds only a [terrain]"
                          " table (use --config for the rest)")
    if "terrain" not in data or not isinstance(data["terrain"], dict):
        raise ConfigError(f"{name} has no [terrain] table: give e.g. kind = \"step\"")
    return Config.from_dict({"terrain": data["terrain"]}, base)


def _rise_points(t: Terrain, x0: float, x1: float, width: float) -> list[tuple[float, float]]:
    """(x, rise) of step-like rises of a grid profile between x0 and x1 (m)."""
    from bimodal.model.terrain import heights

    dx = 1.0e-3
    xs = np.arange(x0 - width, x1 + width + dx, dx)
    h = heights(t, xs)
    n = int(round(width / dx))
    out = []
    k = n
    while k < xs.size - n:
        rise = float(np.median(h[k:k + n]) - np.median(h[k - n:k]))
        if abs(rise) > MIN_RISE:
            # the face: the steepest point from half a width behind k to the end of the
            # window ahead (the rise is in the window ahead; on a textured profile the
            # medians part by MIN_RISE up to a width before the face)
            lo = k - n // 2
            j = lo + int(np.argmax(np.abs(np.diff(h[lo:k + n]))))
            rise = float(np.median(h[j:j + n]) - np.median(h[j - n:j]))
            if abs(rise) > MIN_RISE:
                out.append((float(xs[j]), rise))
                k = j + n
                continue
        k += 1
    return out


def obstacles_ahead(config: Config, x_from: float, x_to: float) -> list[tuple[float, float]]:
    """(x of the face, rise) of every obstacle between x_from and x_to (m, world x)."""
    t = config.terrain
    if t.kind == "step":
        if abs(t.step_height) > MIN_RISE and x_from < t.step_x < x_to:
            return [(t.step_x, t.step_height)]
        return []
    if t.kind == "profile":
        return [(x, r) for x, r in _rise_points(t, x_from, x_to, config.body.width)
                if x_from < x < x_to]
    return []


def ground_class(config: Config) -> Config:
    """The config the crawl map is built on: the ground with its obstacles removed.

    A step's or a profile's class is flat ground, with the terrain section's other keys
    (unused on flat ground) at their defaults: every such course shares the flat map of
    the same robot (one cache key, not one per step height)."""
    if config.terrain.kind in ("step", "profile"):
        from dataclasses import fields

        default = Config().terrain
        return config.replace(**{f"terrain.{f.name}": getattr(default, f.name)
                                 for f in fields(default)})
    return config
