"""Ensemble sweeps: every cell run from N initial eccentric phases (``sweep(..., phases=N)``).

The phases are one more grid axis on ``motor.theta_M0`` (so checkpoints, resume and the
executors need nothing new); :func:`reduce_members` then renames that axis ``member`` (its
``phase`` coordinate keeps the angles) and adds, per cell:

- ``<var>_mean`` and ``<var>_sd`` (sample standard deviation, ddof 1; NaN members skipped)
  of every numeric variable;
- ``mode_fraction`` (dimension ``mode_class``): the fraction of members in each mode;
- ``mode_majority`` (coded like ``mode``) and ``mode_probability``: the most frequent mode
  (ties broken by the mode's code, so deterministically) and its fraction.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from bimodal.model.params import ConfigError
from bimodal.simulation.ensemble import phases_over_a_turn

PHASE_KEY = "motor.theta_M0"
MEMBER_DIM = "member"


def with_phase_axis(grid: Any, phases: int) -> dict[str, Any]:
    """The grid mapping with the phase axis added last; refuses a grid that sets the phase."""
    from .grid import Grid, canonical_key

    if isinstance(phases, bool) or not isinstance(phases, int) or not 1 <= phases <= 4096:
        raise ConfigError(f"--phases = {phases!r} is out of range: must be an integer from 1 to"
                          " 4096")
    if isinstance(grid, Grid):
        mapping = {a.name: list(a.values) for a in grid.axes}
    else:
        mapping = dict(grid)
    if any(canonical_key(str(k)) == PHASE_KEY for k in mapping):
        raise ConfigError("--phases sets motor.theta_M0: drop it from the grid")
    mapping[PHASE_KEY] = phases_over_a_turn(phases)
    return mapping


def _nan_stats(a: np.ndarray, axis: int) -> tuple[np.ndarray, np.ndarray]:
    finite = np.isfinite(a)
    n = finite.sum(axis=axis)
    s = np.where(finite, a, 0.0).sum(axis=axis)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(n > 0, s / np.maximum(n, 1), np.nan)
        dev = np.where(finite, a - np.expand_dims(mean, axis), 0.0)
        var = (dev * dev).sum(axis=axis) / np.maximum(n - 1, 1)
    sd = np.where(n > 1, np.sqrt(var), np.where(n == 1, 0.0, np.nan))
    return mean, sd


def reduce_members(ds: Any) -> Any:
    """Rename the phase axis to ``member`` and add the per-cell ensemble statistics."""
    import xarray as xr

    dim = next(d for d in ds.dims if ds[d].attrs.get("key") == PHASE_KEY)
    ds = ds.rename({dim: MEMBER_DIM})
    ds = ds.assign_coords(phase=(MEMBER_DIM, ds[MEMBER_DIM].values,
                                 {"units": "rad", "long_name": "initial eccentric phase"}))
    ds = ds.drop_vars(MEMBER_DIM)
    out = {}
    for name, da in ds.data_vars.items():
        if MEMBER_DIM not in da.dims or name in ("mode", "status") or da.dtype.kind != "f":
            continue
        axis = da.dims.index(MEMBER_DIM)
        mean, sd = _nan_stats(da.values, axis)
        dims = tuple(d for d in da.dims if d != MEMBER_DIM)
        attrs = dict(da.attrs)
        long_name = attrs.get("long_name", name)
        out[f"{name}_mean"] = xr.DataArray(mean, dims=dims, attrs={
            **attrs, "long_name": f"{long_name}: mean over the initial phases"})
        out[f"{name}_sd"] = xr.DataArray(sd, dims=dims, attrs={
            **attrs, "long_name": f"{long_name}: sample standard deviation over the phases"})
    codes = ds["mode"].values
    axis = ds["mode"].dims.index(MEMBER_DIM)
    flag_values = np.atleast_1d(ds["mode"].attrs["flag_values"])
    names = str(ds["mode"].attrs["flag_meanings"]).split()
    fractions = np.stack([(codes == v).mean(axis=axis) for v in flag_values], axis=-1)
    dims = tuple(d for d in ds["mode"].dims if d != MEMBER_DIM)
    out["mode_fraction"] = xr.DataArray(fractions, dims=(*dims, "mode_class"), attrs={
        "units": "1", "long_name": "fraction of the initial phases in each mode"})
    best = np.argmax(fractions, axis=-1)          # first (lowest code) on ties
    out["mode_majority"] = xr.DataArray(flag_values[best].astype(np.int8), dims=dims, attrs={
        "long_name": "most frequent locomotion mode over the initial phases",
        "flag_values": flag_values, "flag_meanings": " ".join(names)})
    out["mode_probability"] = xr.DataArray(np.take_along_axis(
        fractions, best[..., None], axis=-1)[..., 0], dims=dims, attrs={
        "units": "1", "long_name": "fraction of the initial phases in the majority mode"})
    ds = ds.assign(out).assign_coords(mode_class=("mode_class", names))
    ds.attrs["members"] = int(ds.sizes[MEMBER_DIM])
    return ds


def majority_view(ds: Any) -> Any:
    """A single-map view of an ensemble sweep for plotting: ``mode`` is the majority mode and
    each ``<var>`` its mean (a sweep without members is returned as it is)."""
    if MEMBER_DIM not in ds.dims:
        return ds
    view = ds.drop_dims(MEMBER_DIM)
    repl = {"mode": view["mode_majority"].rename("mode")}
    for name in list(view.data_vars):
        if name.endswith("_mean"):
            base = name[: -len("_mean")]
            repl[base] = view[name].rename(base)
    return view.assign(repl)
