"""The Fig. 17 map's claims about its regions, as pure functions over a mode map.

Each function takes a map dataset of a sweep over F_Md and T_Md (``bimodal.sweep.sweep``,
with or without ``phases=``, or its :func:`~bimodal.sweep.majority_view`, or a map built by
hand) and returns a :class:`MapMeasure`: the one number the claims table
(:data:`bimodal.analysis.paper.CLAIMS`) holds against its band, and a line of text saying
what it is made of. They simulate nothing.

The map's cells are read as follows:

- the **mode** of a cell is ``mode_majority`` when the map has it (the most frequent mode
  over the initial phases), else ``mode``;
- its **agreement** is ``mode_probability`` (the fraction of the phases in that mode), 1 for
  a map without members;
- the **vibration region** is the cells whose mode is a vibration mode
  (:data:`~bimodal.model.vocabulary.VIBRATION_MODES`: crawling, micro-hopping, wheelie), the
  **hopping region** those whose mode is ``rotational-hopping``; ``tumbling``, ``tilted``,
  ``stationary`` and the rest are in neither;
- the **crawling fraction** of a cell is the fraction of its phases that crawl
  (``mode_fraction``), 1 or 0 for a map without members.

The claims (docs/model.md, "The synthetic map"):

- :func:`regions_connected`, :func:`interior_agreement`: Sec. 5.3.2, "a clear boundary
  between the locomotion modes" (the paper's simulation);
- :func:`hopping_above_vibration`: the hopping region lies above the vibration region in
  T_Md at every F_Md > 0 (Sec. 5.3.2 and Fig. 17(b), the paper's simulation);
- :func:`crawling_not_rising`, :func:`crawling_at`, :func:`micro_hopping_at`: Sec. 5.3.1, in
  the experiment's vibration region "the crawling motion was shifted to the micro-hopping
  motion while increasing the centrifugal force", micro-hopping "under F_Md = 5.86, 9.16 N"
  (the paper's experiment, checked on the simulated 5 x 5 grid of its conditions).

>>> m = mode_map([["micro-hopping", "rotational-hopping"], ["crawling", "rotational-hopping"]],
...              force=[1.0, 2.0], torque=[0.001, 0.02])
>>> hopping_above_vibration(m).value
1.0
>>> crawling_not_rising(m).value     # crawling 0 % at 1 N, 100 % at 2 N: it rises
1.0
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from bimodal.model.vocabulary import MODES, VIBRATION_MODES, Mode

HOPPING = Mode.ROTATIONAL_HOPPING.value
CRAWLING = Mode.CRAWLING.value
MICRO_HOPPING = Mode.MICRO_HOPPING.value

AGREEMENT = 0.75
"""Least fraction of phases that agree on a cell's mode away from the boundary."""

EXPERIMENT_FORCES = (0.37, 1.47, 3.30, 5.86, 9.16)
"""F_Md of the experiment (Sec. 5.1), N."""
EXPERIMENT_TORQUES = (0.00158, 0.00316, 0.00632, 0.0126, 0.0253)
"""T_Md of the experiment (Sec. 5.1), N m."""


@dataclass(frozen=True)
class MapMeasure:
    """The number a map claim is held to, what it is made of, and the details."""

    value: float
    text: str
    detail: dict[str, Any] = field(default_factory=dict)


# --- reading a map ---------------------------------------------------------------------

def _dim(ds: Any, short: str, key: str) -> str:
    for d in ds.dims:
        if d in (short, key) or ds[d].attrs.get("key") == key:
            return str(d)
    raise ValueError(f"the map has no {short} axis ({key}): its axes are"
                     f" {', '.join(map(str, ds.dims))}")


def _grid(ds: Any) -> tuple[np.ndarray, ...]:
    """(force, torque, modes, agreement, crawling fraction, micro-hopping fraction) of a map;
    the 2-D arrays are indexed [force, torque], both axes sorted increasing."""
    from bimodal.model.vocabulary import decode

    fd = _dim(ds, "force", "command.F_Md")
    td = _dim(ds, "torque", "command.T_Md")
    ds = ds.sortby([fd, td])
    var = "mode_majority" if "mode_majority" in ds else "mode"
    modes = decode(ds[var]).transpose(fd, td).values.astype(str)
    if "mode_probability" in ds:
        agree = ds["mode_probability"].transpose(fd, td).values.astype(float)
    else:
        agree = np.ones(modes.shape)

    def fraction(name: str) -> np.ndarray:
        if "mode_fraction" in ds and name in list(ds["mode_class"].values.astype(str)):
            return ds["mode_fraction"].sel(mode_class=name).transpose(fd, td).values.astype(
                float)
        return (modes == name).astype(float)

    return (ds[fd].values.astype(float), ds[td].values.astype(float), modes, agree,
            fraction(CRAWLING), fraction(MICRO_HOPPING))


def mode_map(codes_or_names: Any, modes: Sequence[str] | None = None, *,
             force: Sequence[float], torque: Sequence[float],
             probability: Any = None, crawling: Any = None, micro_hopping: Any = None) -> Any:
    """A small map dataset built by hand (for tests and examples): dims ``force`` and
    ``torque``; ``mode_majority`` from names (``codes_or_names`` as a (force, torque) array of
    names, or of indices into ``modes``); optional ``mode_probability`` and the
    crawling / micro-hopping ``mode_fraction``."""
    import xarray as xr

    arr = np.asarray(codes_or_names)
    if modes is not None and arr.dtype.kind in "fiu":
        names = np.asarray(modes, dtype=object)[arr.astype(int)]
    else:
        names = arr.astype(object)
    shape = (len(force), len(torque))
    names = names.reshape(shape) if names.size == np.prod(shape) else names
    if names.shape != shape:
        raise ValueError(f"modes of shape {names.shape}, expected {shape}")
    code = {m: i for i, m in enumerate(MODES)}
    codes = np.vectorize(lambda s: code.get(str(s), -1))(names).astype(np.int8)
    flags = np.array([-1, *range(len(MODES))], dtype=np.int8)
    dims = ("force", "torque")
    coords = {"force": ("force", np.asarray(force, float), {"key": "command.F_Md"}),
              "torque": ("torque", np.asarray(torque, float), {"key": "command.T_Md"})}
    ds = xr.Dataset({"mode_majority": (dims, codes, {
        "flag_values": flags, "flag_meanings": " ".join(["none", *MODES])})}, coords=coords)
    if probability is not None:
        ds["mode_probability"] = (dims, np.broadcast_to(np.asarray(probability, float), shape))
    if crawling is not None or micro_hopping is not None:
        crawl = (np.broadcast_to(np.asarray(crawling, float), shape) if crawling is not None
                 else (names == CRAWLING).astype(float))
        micro = (np.broadcast_to(np.asarray(micro_hopping, float), shape)
                 if micro_hopping is not None else (names == MICRO_HOPPING).astype(float))
        ds["mode_fraction"] = ((*dims, "mode_class"), np.stack([crawl, micro], axis=-1))
        ds = ds.assign_coords(mode_class=("mode_class", [CRAWLING, MICRO_HOPPING]))
    return ds


# --- connected sets ----------------------------------------------------------------------

def components(mask: Any) -> list[int]:
    """Sizes of the 4-neighbour connected sets of the True cells of a 2-D mask, largest
    first.

    >>> components([[1, 1, 0], [0, 0, 0], [1, 0, 1]])
    [2, 1, 1]
    """
    m = np.asarray(mask, bool)
    seen = np.zeros_like(m)
    sizes = []
    for start in zip(*np.nonzero(m), strict=True):
        if seen[start]:
            continue
        seen[start] = True
        stack, n = [start], 0
        while stack:
            i, j = stack.pop()
            n += 1
            for a, b in ((i - 1, j), (i + 1, j), (i, j - 1), (i, j + 1)):
                if 0 <= a < m.shape[0] and 0 <= b < m.shape[1] and m[a, b] and not seen[a, b]:
                    seen[a, b] = True
                    stack.append((a, b))
        sizes.append(n)
    return sorted(sizes, reverse=True)


def interior(modes: Any) -> np.ndarray:
    """Cells whose 4 neighbours (those inside the grid) all share their mode: the cells
    away from any boundary between modes.

    >>> interior([["a", "a", "b"], ["a", "a", "b"]]).astype(int).tolist()
    [[1, 0, 0], [1, 0, 0]]
    """
    m = np.asarray(modes).astype(str)
    ok = np.ones(m.shape, bool)
    ok[1:, :] &= m[1:, :] == m[:-1, :]
    ok[:-1, :] &= m[:-1, :] == m[1:, :]
    ok[:, 1:] &= m[:, 1:] == m[:, :-1]
    ok[:, :-1] &= m[:, :-1] == m[:, 1:]
    return ok


def _sizes(s: list[int]) -> str:
    if not s:
        return "none"
    return (f"{len(s)} set{'s' if len(s) != 1 else ''} ("
            + ", ".join(str(n) for n in s) + " cells)")


# --- the claims -------------------------------------------------------------------------

def regions_connected(ds: Any) -> MapMeasure:
    """Sec. 5.3.2, a clear boundary: the vibration region and the hopping region are each one
    4-neighbour connected set of cells. The value is ``|n_vib - 1| + |n_hop - 1|`` (``n``: the
    number of connected sets of each region; 0 when the claim holds, and an empty region
    counts one)."""
    _f, _t, modes, *_ = _grid(ds)
    vib = components(np.isin(modes, VIBRATION_MODES))
    hop = components(modes == HOPPING)
    value = abs(len(vib) - 1) + abs(len(hop) - 1)
    return MapMeasure(float(value), f"vibration: {_sizes(vib)}; hopping: {_sizes(hop)}",
                      {"vibration": vib, "hopping": hop})


def interior_agreement(ds: Any, threshold: float = AGREEMENT) -> MapMeasure:
    """Sec. 5.3.2, a clear boundary: away from the boundary (cells whose 4 neighbours share
    their mode, :func:`interior`) at least ``threshold`` of the phases agree on the mode. The
    value is the least agreement over those cells (NaN if there are none)."""
    force, torque, modes, agree, *_ = _grid(ds)
    inside = interior(modes)
    if not inside.any():
        return MapMeasure(float("nan"), "no cell away from the boundary", {"cells": 0})
    a = agree[inside]
    low = inside & (agree < threshold)
    where = [f"({force[i]:g} N, {torque[j] * 1e3:g} mN m) {modes[i, j]} {agree[i, j]:.2f}"
             for i, j in zip(*np.nonzero(low), strict=True)]
    text = (f"least {a.min():.2f} over {int(inside.sum())} cells away from the boundary;"
            f" {len(where)} below {threshold:.2f}")
    if where:
        text += ": " + "; ".join(where[:6]) + ("; ..." if len(where) > 6 else "")
    return MapMeasure(float(a.min()), text, {"cells": int(inside.sum()), "below": len(where)})


def hopping_above_vibration(ds: Any) -> MapMeasure:
    """The hopping region lies above the vibration region in T_Md at every F_Md > 0: at each
    force, both regions have cells and every hopping cell's torque exceeds every vibration
    cell's. The value is the fraction of the forces F_Md > 0 where it does."""
    force, torque, modes, *_ = _grid(ds)
    good, bad = 0, []
    cols = [i for i in range(len(force)) if force[i] > 0]
    for i in cols:
        vib = torque[np.isin(modes[i], VIBRATION_MODES)]
        hop = torque[modes[i] == HOPPING]
        if not vib.size or not hop.size:
            bad.append(f"{force[i]:g} N: no {'vibration' if not vib.size else 'hopping'} cell")
        elif hop.min() > vib.max():
            good += 1
        else:
            bad.append(f"{force[i]:g} N: hops from {hop.min() * 1e3:g}, vibration up to"
                       f" {vib.max() * 1e3:g} mN m")
    if not cols:
        return MapMeasure(float("nan"), "no force F_Md > 0", {})
    text = f"{good} of {len(cols)} forces"
    if bad:
        text += "; " + "; ".join(bad[:6]) + ("; ..." if len(bad) > 6 else "")
    return MapMeasure(good / len(cols), text, {"forces": len(cols), "fails": bad})


def _vibration_rows(ds: Any):
    force, torque, modes, _agree, crawl, micro = _grid(ds)
    return force, torque, modes, np.isin(modes, VIBRATION_MODES), crawl, micro


def tied(ds: Any) -> np.ndarray:
    """Cells [force, torque] whose most frequent mode is shared by another mode (a tie, which
    ``mode_majority`` breaks by the mode's code); all False for a map without members."""
    fd = _dim(ds, "force", "command.F_Md")
    td = _dim(ds, "torque", "command.T_Md")
    ds = ds.sortby([fd, td])
    if "mode_fraction" not in ds or ds.sizes.get("mode_class", 0) < 2:
        return np.zeros((ds.sizes[fd], ds.sizes[td]), bool)
    f = np.sort(ds["mode_fraction"].transpose(fd, td, "mode_class").values, axis=-1)
    return np.isclose(f[..., -1], f[..., -2]) & (f[..., -1] > 0)


def crawling_not_rising(ds: Any) -> MapMeasure:
    """Sec. 5.3.1: within the vibration region the crawling fraction does not rise with
    F_Md along each T_Md. The value is the largest rise of the crawling fraction from one
    vibration cell to the next larger force's vibration cell of the same torque (NaN if no
    torque has two vibration cells)."""
    force, torque, _modes, vib, crawl, _micro = _vibration_rows(ds)
    rises, rows = [], []
    for j in range(len(torque)):
        idx = np.nonzero(vib[:, j])[0]
        if idx.size < 2:
            continue
        c = crawl[idx, j]
        rises.append(float(np.max(np.diff(c))))
        rows.append(f"{torque[j] * 1e3:g} mN m: " + ", ".join(f"{x:.0%}" for x in c)
                    + f" at {', '.join(f'{force[i]:g}' for i in idx)} N")
    if not rises:
        return MapMeasure(float("nan"), "no torque with two vibration cells", {})
    return MapMeasure(max(rises), "crawling " + "; ".join(rows), {"rises": rises})


def _majority_at(ds: Any, forces: Sequence[float], name: str) -> MapMeasure:
    force, torque, modes, vib, crawl, micro = _vibration_rows(ds)
    frac = crawl if name == CRAWLING else micro
    cells = []
    for F in forces:
        i = int(np.argmin(np.abs(force - F)))
        if abs(force[i] - F) > 1e-6 * max(1.0, abs(F)):
            raise ValueError(f"F_Md = {F} N is not on the map (forces {force.tolist()})")
        cells += [(i, j) for j in range(len(torque)) if vib[i, j]]
    if not cells:
        return MapMeasure(float("nan"), "no vibration cell at "
                          + ", ".join(f"{F:g}" for F in forces) + " N", {"cells": 0})
    tie = tied(ds)
    hits = sum(modes[i, j] == name and not tie[i, j] for i, j in cells)
    text = f"{hits} of {len(cells)} vibration cells: " + "; ".join(
        f"({force[i]:g} N, {torque[j] * 1e3:g} mN m) {modes[i, j]}"
        f"{' (a tie)' if tie[i, j] else ''}, {name} {frac[i, j]:.0%}" for i, j in cells)
    return MapMeasure(hits / len(cells), text, {"cells": len(cells), "hits": hits})


def crawling_at(ds: Any, forces: Sequence[float] = (EXPERIMENT_FORCES[0],)) -> MapMeasure:
    """Sec. 5.3.1: crawling is the majority mode at the smallest force (0.37 N). The value is
    the fraction of the vibration cells at ``forces`` whose majority mode is crawling, not
    tied with another mode (:func:`tied`; NaN if no cell there is in the vibration
    region)."""
    return _majority_at(ds, forces, CRAWLING)


def micro_hopping_at(ds: Any, forces: Sequence[float] = EXPERIMENT_FORCES[3:]) -> MapMeasure:
    """Sec. 5.3.1: "the micro-hopping motion was observed under F_Md = 5.86, 9.16 N". The
    value is the fraction of the vibration cells at ``forces`` whose majority mode is
    micro-hopping, not tied (NaN if no cell there is in the vibration region)."""
    return _majority_at(ds, forces, MICRO_HOPPING)


# --- the map's velocity claims (Sec. 5.3.2), on a majority view ----------------------------

VIBRATION_TORQUE = 0.005
"""Sec. 5.3.2: "vibration propulsion below 5 mN m" (N m)."""
VELOCITY_ROW = 0.0015
"""T_Md of the row the proportional-velocity claim is read on (N m)."""


def _axes(view: Any) -> tuple[str, str, np.ndarray, Any]:
    from bimodal.model.vocabulary import decode

    fdim = _dim(view, "force", "command.F_Md")
    tdim = _dim(view, "torque", "command.T_Md")
    return fdim, tdim, view[tdim].values, decode(view["mode"])


def vibration_below(view: Any, torque: float = VIBRATION_TORQUE) -> MapMeasure:
    """Sec. 5.3.2: every cell with F_Md > 0 and T_Md <= ``torque`` is in a vibration mode.
    The value is the fraction that is (F_Md = 0, no motor force, cannot propel at all)."""
    fdim, tdim, tq, mode = _axes(view)
    force = view[fdim].values
    low = mode.sel({tdim: tq[tq <= torque + 1e-12], fdim: force[force > 0]})
    vib = np.isin(low.values.astype(str), list(VIBRATION_MODES))
    if not vib.size:   # no cell of the map is there (NaN, as numpy's mean, without its warning)
        return MapMeasure(float("nan"), f"no cell with F_Md > 0 and T_Md <= {torque * 1e3:g}"
                          " mN m", {"cells": 0})
    return MapMeasure(float(vib.mean()), f"{vib.sum()} of {vib.size} cells",
                      {"cells": int(vib.size)})


def velocity_proportional(view: Any, torque: float = VELOCITY_ROW) -> MapMeasure:
    """Sec. 5.3.2: the vibration velocity grows in proportion to F_Md. The value is R^2 of a
    straight line through the mean x velocity of the vibration cells (F_Md > 0) of the row
    nearest ``torque``."""
    from bimodal.analysis.claims import r_squared

    fdim, tdim, _tq, mode = _axes(view)
    row = view.sel({tdim: torque}, method="nearest")
    f = row[fdim].values
    vel = row["velocity_x"].values
    vp = np.isin(mode.sel({tdim: torque}, method="nearest").values.astype(str),
                 list(VIBRATION_MODES))
    ok = np.isfinite(vel) & (f > 0) & vp
    r2 = r_squared(f[ok], vel[ok])
    return MapMeasure(r2, f"R^2 = {r2:.3f} over {int(ok.sum())} cells", {"cells": int(ok.sum())})


def hop_velocity_flat(view: Any) -> MapMeasure:
    """Sec. 5.3.2: the hop velocity varies less over the map than the vibration velocity.
    The value is CV(hopping cells) - CV(vibration cells) of the mean speed (NaN with fewer
    than two cells of either)."""
    _f, _t, _tq, mode = _axes(view)
    v = view["velocity"].values
    names = mode.values.astype(str)
    rh = v[(names == HOPPING) & np.isfinite(v)]
    vp = v[np.isin(names, list(VIBRATION_MODES)) & np.isfinite(v)]
    if rh.size < 2 or vp.size < 2:
        return MapMeasure(float("nan"), f"{rh.size} hopping and {vp.size} vibration cells", {})
    cv_rh = float(np.std(rh) / abs(np.mean(rh)))
    cv_vp = float(np.std(vp) / abs(np.mean(vp)))
    return MapMeasure(cv_rh - cv_vp, f"CV {cv_rh:.2f} (hopping) vs {cv_vp:.2f} (vibration)",
                      {"cv_hopping": cv_rh, "cv_vibration": cv_vp})


MAP_CLAIMS = {"map_vibration_below_5mNm": ("view", vibration_below),
              "map_velocity_proportional": ("view", velocity_proportional),
              "map_hop_velocity_flat": ("view", hop_velocity_flat),
              "map_regions_connected": ("map", regions_connected),
              "map_interior_agreement": ("map", interior_agreement),
              "map_hopping_above_vibration": ("map", hopping_above_vibration)}
"""The Fig. 17(b) map's claims: key -> (what the function reads: the majority ``view`` or the
ensemble ``map``, the function)."""

EXPERIMENT_CLAIMS = {"exp_crawling_not_rising": crawling_not_rising,
                     "exp_crawling_at_0.37N": crawling_at,
                     "exp_micro_hopping_at_5.86_9.16N": micro_hopping_at}
"""The claims of the experiment's 25 conditions (Fig. 17(a)), on their ensemble map."""


def measure_map(ds: Any, view: Any) -> dict[str, MapMeasure]:
    """Every claim of :data:`MAP_CLAIMS` on an ensemble map ``ds`` and its majority ``view``
    (a hop-velocity claim with too few cells is left out, as ``bimodal reproduce`` does)."""
    out = {}
    for key, (reads, fn) in MAP_CLAIMS.items():
        m = fn(view if reads == "view" else ds)
        if key == "map_hop_velocity_flat" and not np.isfinite(m.value):
            continue
        out[key] = m
    return out


def measure_experiment(ds: Any) -> dict[str, MapMeasure]:
    """Every claim of :data:`EXPERIMENT_CLAIMS` on the 25 conditions' ensemble map."""
    return {key: fn(ds) for key, fn in EXPERIMENT_CLAIMS.items()}
