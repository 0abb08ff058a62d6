"""Plots of sweep results: the synthetic mode map of Fig. 17(b) and its 1-D and faceted kin.

matplotlib is imported inside the functions (never when this module is imported) and
drawn with the Agg canvas directly, without pyplot, so plotting neither needs a display
nor changes the backend of a program that imports bimodal.
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from bimodal.model.params import ConfigError
from bimodal.model.vocabulary import Mode

if TYPE_CHECKING:
    import xarray as xr
    from matplotlib.figure import Figure

MODE_MARKERS = {Mode.STATIONARY.value: ".", Mode.CRAWLING.value: "s",
                Mode.MICRO_HOPPING.value: "^", Mode.ROTATIONAL_HOPPING.value: "o",
                Mode.BALLISTIC.value: "*", Mode.TUMBLING.value: "v", Mode.WHEELIE.value: "D",
                Mode.TILTED.value: "<", Mode.UNDETERMINED.value: "d", "none": "x"}
"""Marker of each locomotion mode (``none``: the cell diverged or failed); every
:class:`~bimodal.model.vocabulary.Mode` has one (tests/test_vocabulary.py)."""

_AXIS_DISPLAY = {
    # key: (label, factor to display units, display units)
    "command.F_Md": ("F_Md", 1.0, "N"),
    "command.T_Md": ("T_Md", 1e3, "mN m"),
    "environment.gravity": ("g", 1.0, "G"),
}

_UNIT_DISPLAY = {"m/s": (1e3, "mm/s"), "m": (1e3, "mm")}

ROUNDING = 1e-9
"""A coloured value below this in display units (mm/s, mm, ...) is a rounding error: 0."""


def _dim_for(ds: Any, name: str | None) -> str | None:
    """A dimension of ``ds`` named by its name, short name or dotted config key."""
    if name is None:
        return None
    from bimodal.model.vocabulary import AXIS_SHORT_NAMES as SHORT_NAMES

    key = SHORT_NAMES.get(name, name)
    for d in ds.dims:
        if d == name or ds[d].attrs.get("key") == key:
            return str(d)
    dims = [d for d in ds.dims if d != "rod"]
    raise ConfigError(f"{name!r} is not an axis of this map: axes are {', '.join(dims)}")


def _axis_info(ds: Any, dim: str) -> tuple[str, float, str, bool]:
    """(label, scale, units, numeric) for showing a grid axis."""
    c = ds[dim]
    key = c.attrs.get("key", dim)
    numeric = c.dtype.kind in "fiu"
    if key in _AXIS_DISPLAY:
        label, scale, units = _AXIS_DISPLAY[key]
    else:
        label, scale, units = dim, 1.0, c.attrs.get("units", "")
    return label, scale, units, numeric


def axis_labels(ds: Any, dim: str) -> list[str]:
    """Text of each value of a grid axis: the name it was given (``ryugu``) if any, else
    the number in display units."""
    _, scale, _units, numeric = _axis_info(ds, dim)
    names = ds[f"{dim}_label"].values if f"{dim}_label" in ds.coords else None
    out = []
    for i, v in enumerate(ds[dim].values):
        text = f"{float(v) * scale:g}" if numeric else str(v)
        if names is not None and str(names[i]) != f"{float(v):g}":
            text = f"{names[i]} ({text})"
        out.append(text)
    return out


def sort_axes(ds: Any) -> Any:
    """The map with every numeric axis in increasing order (a grid given as
    ``gravity=7.5e-4,1.25e-3,ryugu`` is stored in that order)."""
    dims = [d for d in ds.dims if d != "rod" and ds[d].dtype.kind in "fiu"]
    unsorted = [d for d in dims if (np.diff(ds[d].values) < 0).any()]
    return ds.sortby(unsorted) if unsorted else ds


def _label(label: str, units: str) -> str:
    return f"{label} ({units})" if units and units != "-" else label


def _var_info(da: Any) -> tuple[str, float, str]:
    units = da.attrs.get("units", "")
    scale, shown = _UNIT_DISPLAY.get(units, (1.0, units))
    name = "velocity along X" if da.name == "velocity" else str(da.name)
    return name, scale, shown


def _marker_style(mk: str) -> dict[str, Any]:
    # open symbols read over any colour; '.' and 'x' have no face to leave open
    return {"color": "k"} if mk in (".", "x") else {"facecolors": "none", "edgecolors": "k"}


def _edges(v: np.ndarray) -> np.ndarray:
    """Cell edges around centres ``v`` (midpoints; half a step beyond the ends, but not past
    0: an axis of positive values, T_Md = 1.5 and 15 mN m, is not drawn down to -5)."""
    if len(v) == 1:
        half = 0.5 * abs(v[0]) if v[0] != 0 else 0.5
        return np.array([v[0] - half, v[0] + half])
    mid = 0.5 * (v[1:] + v[:-1])
    edges = np.concatenate([[2 * v[0] - mid[0]], mid, [2 * v[-1] - mid[-1]]])
    if (v > 0).all():
        edges = np.maximum(edges, 0.0)
    elif (v < 0).all():
        edges = np.minimum(edges, 0.0)
    return edges


def _outline(ax: Any, xe: np.ndarray, ye: np.ndarray, mask: np.ndarray, k: int = 16) -> None:
    """Heavy line along the cell edges around ``mask`` (ny, nx): a contour of the mask
    upsampled ``k`` times (nearest), so it follows the cells' staircase, not diagonals."""
    if not mask.any():
        return
    ny, nx = mask.shape
    fine = np.kron(mask.astype(float), np.ones((k, k)))
    fine = np.pad(fine, 1)  # zeros around: a region touching the border is closed too
    u = (np.arange(nx * k + 2) - 0.5) / k - 0.5
    w = (np.arange(ny * k + 2) - 0.5) / k - 0.5
    xs = np.interp(u, np.arange(nx + 1) - 0.5, xe)
    ys = np.interp(w, np.arange(ny + 1) - 0.5, ye)
    ax.contour(xs, ys, fine, levels=[0.5], colors="k", linewidths=2.5)


def _norm_and_cmap(values: np.ndarray) -> tuple[Any, str]:
    from matplotlib.colors import Normalize, TwoSlopeNorm

    finite = values[np.isfinite(values)]
    # rounding errors are 0: a map at standstill has a colour bar of 0, not of 1e-14 mm/s
    finite = np.where(np.abs(finite) < ROUNDING, 0.0, finite)
    if finite.size == 0:
        return Normalize(-1.0, 1.0), "viridis"
    lo, hi = float(finite.min()), float(finite.max())
    if lo < 0.0 < hi and min(-lo, hi) > 0.05 * max(-lo, hi):
        # real travel both ways: diverging colours, white at standstill
        return TwoSlopeNorm(vcenter=0.0, vmin=lo, vmax=hi), "RdBu_r"
    if lo == hi:
        lo, hi = lo - 1.0, hi + 1.0
    return Normalize(lo, hi), "viridis"


def _mode_strings(mode: Any) -> np.ndarray:
    from bimodal.model.vocabulary import decode

    return decode(mode).values.astype(str)


def _title(ds: Any, fixed: dict[str, Any]) -> str:
    parts = []
    dims = set(ds.dims)
    if not any(ds[d].attrs.get("key") == "environment.gravity" for d in dims):
        try:
            from bimodal.model.config_io import from_toml

            parts.append(f"g = {from_toml(ds.attrs['config']).environment.gravity:g} G")
        except Exception:  # a map without a readable config still plots
            pass
    parts += [_title_part(ds, d, v) for d, v in fixed.items()]
    return ", ".join(parts)


def _draw_map(ax: Any, ds: Any, sub: Any, var: str, xd: str, yd: str, norm: Any,
              cmap: Any, vscale: float, marker_size: float) -> Any:
    xl, xs, xu, xnum = _axis_info(ds, xd)
    yl, ys, yu, ynum = _axis_info(ds, yd)
    xv = ds[xd].values * xs if xnum else np.arange(ds.sizes[xd], dtype=float)
    yv = ds[yd].values * ys if ynum else np.arange(ds.sizes[yd], dtype=float)
    z = sub[var].transpose(yd, xd).values * vscale
    xe, ye = _edges(np.asarray(xv, float)), _edges(np.asarray(yv, float))
    mesh = ax.pcolormesh(xe, ye, np.ma.masked_invalid(z), norm=norm, cmap=cmap,
                         shading="flat")
    modes = _mode_strings(sub["mode"].transpose(yd, xd))
    from bimodal.model.vocabulary import VIBRATION_MODES

    _outline(ax, xe, ye, np.isin(modes, VIBRATION_MODES))
    X, Y = np.meshgrid(xv, yv)
    for name, mk in MODE_MARKERS.items():
        sel = modes == name
        if sel.any():
            ax.scatter(X[sel], Y[sel], marker=mk, s=marker_size, linewidths=0.6, label=name,
                       **_marker_style(mk))
    ax.set_xlim(xe[0], xe[-1])
    ax.set_ylim(ye[0], ye[-1])
    ax.set_xlabel(_label(xl, xu))
    ax.set_ylabel(_label(yl, yu))
    if not xnum or f"{xd}_label" in ds.coords:
        ax.set_xticks(xv, axis_labels(ds, xd), rotation=30 if xnum else 0)
    if not ynum or f"{yd}_label" in ds.coords:
        ax.set_yticks(yv, axis_labels(ds, yd))
    return mesh


def plot_map(ds: xr.Dataset, out: str | Path | None = None, *, x: str | None = None,
             y: str | None = None, var: str = "velocity", title: str | None = None,
             dpi: int = 150) -> Figure:
    """Fig. 17(b)-style map of a sweep result.

    Two axes: colour map of ``var`` over ``x`` and ``y`` (default F_Md across, T_Md up,
    T_Md in mN m), a heavy line around the vibration-propulsion cells (crawling and
    micro-hopping), a marker per cell for its mode and a colour bar with units
    (velocities in mm/s). One axis: a line plot of ``var`` with the mode markers and the
    vibration cells shaded. More axes: the axes other than ``x`` and ``y`` become facets,
    one map per combination, on one colour scale.

    Parameters
    ----------
    ds : xarray.Dataset
        A sweep result (:func:`bimodal.sweep.sweep` or :func:`bimodal.sweep.load_map`).
    out : str or Path, optional
        Save the figure there (format from the suffix, e.g. ``.png``, ``.pdf``).
    x, y : str, optional
        Axes shown across and up (name, short name or dotted key).
    var : str
        Variable coloured (default ``velocity``, the Fig. 17 velocity).
    title : str, optional
        Figure title (default: the fixed conditions, e.g. the gravity).
    dpi : int
        Resolution of a raster ``out`` (dots per inch).

    Returns
    -------
    matplotlib.figure.Figure
    """
    import xarray as xr
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    if not isinstance(ds, xr.Dataset):
        raise TypeError(f"plot_map: ds must be a sweep map (an xarray.Dataset from"
                        f" bimodal.sweep or bimodal.load_map), not {type(ds).__name__}")
    if "time" in ds.dims and "grid" not in ds.attrs:
        raise ConfigError("plot_map: ds is a single run's Dataset, not a sweep map: plot a"
                          " run with result.plot() (bimodal plot run)")
    if var not in ds.data_vars:
        raise ConfigError(f"variable {var!r} is not in the map: choose one of"
                          f" {', '.join(v for v in ds.data_vars if 'rod' not in ds[v].dims)}")
    if "rod" in ds[var].dims:
        raise ConfigError(f"variable {var!r} has one value per rod: pick a per-cell variable"
                          " such as velocity, velocity_x or max_tip_height")
    ds = sort_axes(ds)
    dims = [str(d) for d in ds[var].dims]
    vname, vscale, vunits = _var_info(ds[var])
    cbar_label = _label(vname, vunits)
    if len(dims) == 1:
        # a named axis is checked even where there is no choice: a typo is not ignored
        _dim_for(ds, x)
        if y is not None and _dim_for(ds, y) is not None:
            raise ConfigError(f"--y {y!r}: this map has one axis ({dims[0]}), shown across;"
                              " drop --y")
        fig = Figure(figsize=(6.4, 4.2), layout="constrained")
        FigureCanvasAgg(fig)
        ax = fig.add_subplot()
        _draw_line(ax, ds, var, dims[0], vscale)
        ax.set_ylabel(cbar_label)
        fig.suptitle(title if title is not None else _title(ds, {}))
    else:
        xd = _dim_for(ds, x) or next((d for d in dims if ds[d].attrs.get("key") ==
                                      "command.F_Md"), None)
        yd = _dim_for(ds, y) or next((d for d in dims if ds[d].attrs.get("key") ==
                                      "command.T_Md" and d != xd), None)
        xd = xd or next(d for d in dims if d != yd)
        yd = yd or next(d for d in dims if d != xd)
        if xd == yd:
            raise ConfigError(f"--x and --y name the same axis {xd!r}")
        facet_dims = [d for d in dims if d not in (xd, yd)]
        combos = list(itertools.product(*(range(ds.sizes[d]) for d in facet_dims)))
        n = len(combos)
        ncols = math.ceil(math.sqrt(n))
        nrows = math.ceil(n / ncols)
        fig = Figure(figsize=(6.4 * ncols ** 0.85, 5.2 * nrows ** 0.85), layout="constrained")
        FigureCanvasAgg(fig)
        axes = [fig.add_subplot(nrows, ncols, i + 1) for i in range(n)]
        norm, cmap_name = _norm_and_cmap(ds[var].values * vscale)
        import matplotlib

        cmap = matplotlib.colormaps[cmap_name].with_extremes(bad="0.75")  # failed: grey
        cells = ds.sizes[xd] * ds.sizes[yd]
        msize = float(np.clip(4000.0 / cells, 6.0, 60.0)) / ncols
        mesh = None
        for ax, combo in zip(axes, combos, strict=True):
            sel = {d: i for d, i in zip(facet_dims, combo, strict=True)}
            sub = ds.isel(sel) if sel else ds
            mesh = _draw_map(ax, ds, sub, var, xd, yd, norm, cmap, vscale, msize)
            if facet_dims:
                ax.set_title(", ".join(_title_part(ds, d, ds[d].values[i], i)
                                       for d, i in sel.items()), fontsize="medium")
        fig.colorbar(mesh, ax=axes, label=cbar_label, shrink=0.9)
        handles, labels = axes[0].get_legend_handles_labels()
        seen = dict(zip(labels, handles, strict=True))
        for a in axes[1:]:
            h, lab = a.get_legend_handles_labels()
            for hh, ll in zip(h, lab, strict=True):
                seen.setdefault(ll, hh)
        seen["vibration propulsion (outlined)"] = _line_handle()
        fig.legend(list(seen.values()), list(seen.keys()), loc="outside lower center",
                   ncols=min(len(seen), 3), fontsize="small", frameon=False)
        fig.suptitle(title if title is not None else _title(ds, {}))
    if out is not None:
        from bimodal.util.outputs import save_figure

        save_figure(fig, out, dpi=dpi)
    return fig


def _title_part(ds: Any, d: str, v: Any, index: int | None = None) -> str:
    label, scale, units, numeric = _axis_info(ds, d)
    val = f"{float(v) * scale:g}" if numeric else str(v)
    text = f"{label} = {val}" + (f" {units}" if units and units != "-" else "")
    if index is not None and f"{d}_label" in ds.coords:
        name = str(ds[f"{d}_label"].values[index])
        if name != f"{float(v):g}":
            text += f" ({name})"
    return text


def _line_handle() -> Any:
    from matplotlib.lines import Line2D

    return Line2D([], [], color="k", linewidth=2.5)


def _draw_line(ax: Any, ds: Any, var: str, dim: str, vscale: float) -> None:
    from bimodal.model.vocabulary import VIBRATION_MODES

    label, scale, units, numeric = _axis_info(ds, dim)
    xv = ds[dim].values * scale if numeric else np.arange(ds.sizes[dim], dtype=float)
    yv = ds[var].values * vscale
    ax.plot(xv, yv, color="0.3", linewidth=1.0, zorder=1)
    modes = _mode_strings(ds["mode"])
    xe = _edges(np.asarray(xv, float))
    for i, m in enumerate(modes):
        if m in VIBRATION_MODES:
            ax.axvspan(xe[i], xe[i + 1], color="0.9", zorder=0, linewidth=0)
    for name, mk in MODE_MARKERS.items():
        sel = modes == name
        if sel.any():
            ax.scatter(xv[sel], np.where(np.isfinite(yv[sel]), yv[sel], 0.0), marker=mk,
                       label=name, zorder=2, **_marker_style(mk))
    ax.set_xlabel(_label(label, units))
    if not numeric or f"{dim}_label" in ds.coords:
        ax.set_xticks(xv, axis_labels(ds, dim), rotation=30 if numeric else 0)
    ax.legend(fontsize="small", title="mode (vibration shaded)", title_fontsize="small")


