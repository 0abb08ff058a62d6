"""The sweep result as an :class:`xarray.Dataset`, and its files (netCDF, optionally zarr).

One dimension per axis (plus ``rod`` for per-rod numbers). Categorical variables are
small integers with CF ``flag_values`` / ``flag_meanings`` attributes: ``mode`` (-1 none,
0 stationary, 1 crawling, 2 micro-hopping, 3 rotational-hopping, ...) and ``status``
(-1 missing, 0 ok, 1 diverged, 2 error); :func:`mode_names` and :func:`decode` turn
them back into names.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from bimodal import __version__
from bimodal.errors import BimodalError, InputFileError, MissingDependencyError
from bimodal.model.config_io import to_toml
from bimodal.model.params import Config, ConfigError
from bimodal.model.vocabulary import MODES, VIBRATION_MODES, flag_names
from bimodal.util.outputs import check_input

from .cell import HOP_FIELDS, ROD_FIELDS, SCALAR_FIELDS, STATUSES, DurationPolicy
from .grid import Grid

VELOCITY_DEFINITION = ("velocity: Fig. 17 locomotion velocity along X, the steady mean"
                       " velocity_x in stationary, crawling and micro-hopping cells and the"
                       " hop's horizontal velocity hop_vx in rotational-hopping cells")


def _coord(axis) -> tuple[str, np.ndarray, dict[str, Any]]:
    vals = list(axis.values)
    # strings for choice fields (motor.model), else float or int numbers
    arr = np.array(vals, dtype=str) if isinstance(vals[0], str) else np.array(vals)
    attrs = {"key": axis.key, "long_name": axis.long_name}
    if arr.dtype.kind != "U":
        attrs["units"] = axis.units
    return axis.name, arr, attrs


def build_dataset(grid: Grid, records: Mapping[int, Mapping[str, Any]], base: Config,
                  policy: DurationPolicy, fingerprint: str = "") -> xr.Dataset:
    """Assemble the records of a sweep (by C-order cell number) into a Dataset.

    Cells without a record get status ``missing`` (-1) and NaN numbers.
    """
    shape = grid.shape
    n = grid.n_cells
    dims = grid.names
    n_rod = max([len(r.get("contact_fraction") or []) for r in records.values()]
                + [base.elastic.n])
    extra_modes = sorted({str(r["mode"]) for r in records.values()
                          if r.get("mode") and r["mode"] not in MODES})
    mode_list = list(MODES) + extra_modes
    mode_code = {m: i for i, m in enumerate(mode_list)}
    status_code = {s: i for i, s in enumerate(STATUSES)}

    hop_fields = dict(HOP_FIELDS)
    for r in records.values():
        for k in r:
            if k.startswith("hop_") and k[4:] not in hop_fields and k not in SCALAR_FIELDS:
                hop_fields[k[4:]] = ("-", f"hop {k[4:]} (bimodal.analysis.hop)")
    scal = {k: np.full(n, np.nan) for k in SCALAR_FIELDS}
    hop = {k: np.full(n, np.nan) for k in hop_fields}
    rod = {k: np.full((n, n_rod), np.nan) for k in ROD_FIELDS}
    mode = np.full(n, -1, dtype=np.int8)
    status = np.full(n, -1, dtype=np.int8)
    capped = np.zeros(n, dtype=np.int8)
    message = np.full(n, "", dtype=object)
    for flat, r in records.items():
        for k in SCALAR_FIELDS:
            scal[k][flat] = r.get(k, np.nan)
        for k in hop_fields:
            hop[k][flat] = r.get(f"hop_{k}", np.nan)
        for k in ROD_FIELDS:
            v = r.get(k) or []
            rod[k][flat, :len(v)] = v
        if r.get("mode") is not None:
            mode[flat] = mode_code[str(r["mode"])]
        status[flat] = status_code.get(r.get("status"), status_code["error"])
        capped[flat] = bool(r.get("capped"))
        message[flat] = str(r.get("message") or "")

    def var(arr, units, desc, extra_dims=()):
        return (dims + extra_dims, arr.reshape(shape + arr.shape[1:]),
                {"units": units, "long_name": desc} if units is not None else
                {"long_name": desc})

    data: dict[str, Any] = {}
    for k, (u, d) in SCALAR_FIELDS.items():
        data[k] = var(scal[k], u, d)
    for k, (u, d) in ROD_FIELDS.items():
        data[k] = var(rod[k], u, d, ("rod",))
    for k, (u, d) in hop_fields.items():
        data[f"hop_{k}"] = var(hop[k], u, d)
    data["mode"] = var(mode, None, "locomotion mode")
    data["mode"][2].update({"flag_values": np.arange(-1, len(mode_list), dtype=np.int8),
                            "flag_meanings": " ".join(["none", *mode_list])})
    data["status"] = var(status, None, "run status")
    data["status"][2].update({"flag_values": np.arange(-1, len(STATUSES), dtype=np.int8),
                              "flag_meanings": " ".join(["missing", *STATUSES])})
    data["capped"] = var(capped, "-", "1 when the duration cap shortened the cell")
    data["message"] = (dims, message.astype(str).reshape(shape),
                       {"long_name": "divergence or error message ('' when ok)"})

    coords = {name: (name, arr, attrs) for name, arr, attrs in map(_coord, grid.axes)}
    for axis in grid.axes:
        if axis.labels:
            # a coordinate, not an attribute, so it stays aligned when the map is sorted
            coords[f"{axis.name}_label"] = (axis.name, np.array(axis.labels, dtype=str),
                                            {"long_name": f"names of the {axis.name} values"})
    coords["rod"] = ("rod", np.arange(n_rod))
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update({
        "title": "bimodal parameter sweep (synthetic mode map, Nagaoka et al. 2021 Fig. 17)",
        "config": to_toml(base),
        "bimodal_version": __version__,
        "dt": base.sim.dt,
        "grid": json.dumps(grid.to_json()),
        "duration_policy": json.dumps(policy.to_json()),
        "fingerprint": fingerprint,
        "mode_names": " ".join(mode_list),
        "vibration_modes": " ".join(VIBRATION_MODES),
        "velocity_definition": VELOCITY_DEFINITION,
        "n_ok": int((status == 0).sum()),
        "n_diverged": int((status == 1).sum()),
        "n_error": int((status == 2).sum()),
    })
    return ds


def mode_names(ds: xr.Dataset) -> dict[int, str]:
    """Code -> name of the ``mode`` variable."""
    return flag_names(ds["mode"])


def save_map(ds: xr.Dataset, path: str | Path) -> Path:
    """Write a sweep result: ``.nc`` (netCDF-4 via h5netcdf) or ``.zarr`` (needs zarr).

    The file is written under a temporary name in the same folder and renamed, so a
    crash or a full disk never leaves a half-written map under the final name; a failed
    write raises :class:`~bimodal.util.outputs.OutputError` naming the file and the cause.
    """
    from bimodal.util.outputs import atomic_path, write_bytes

    if not isinstance(ds, xr.Dataset):
        raise TypeError(f"save_map: ds must be a sweep map (an xarray.Dataset from"
                        f" bimodal.sweep or bimodal.load_map), not {type(ds).__name__}")
    p = Path(path)
    if p.suffix == ".nc":
        # built in memory, then written by Python: HDF5 crashes on a full disk
        write_bytes(p, ds.to_netcdf(engine="h5netcdf"))
    elif p.suffix == ".zarr":
        require_zarr()
        with atomic_path(p, is_dir=True) as tmp:
            # format 2: fixed-length strings (message, string axes) have a stable spec there
            ds.to_zarr(tmp, mode="w", zarr_format=2, consolidated=True)
    else:
        raise ConfigError(f"output {str(p)!r}: the suffix must be .nc or .zarr")
    return p


def require_zarr() -> None:
    """Raise :class:`ConfigError` unless the zarr package can be imported."""
    try:
        import zarr  # noqa: F401
    except ImportError:
        raise MissingDependencyError("writing .zarr needs the zarr package (pip install zarr);"
                          " use a .nc file instead") from None


def load_map(path: str | Path) -> xr.Dataset:
    """Read a sweep result written by :func:`save_map` (loaded into memory).

    Raises :class:`ConfigError` in one line for a missing file, a file that is not
    netCDF/zarr, a single run or any other dataset that is not a sweep map.
    """
    p = Path(path)
    check_input(p, "map", where=f"map file {str(p)!r}", hint="give a map file (.nc or .zarr)")
    if not p.exists():
        raise InputFileError(f"map file {str(p)!r} does not exist")
    try:
        if p.suffix == ".zarr" or (p.is_dir() and (p / ".zgroup").exists()):
            with xr.open_zarr(p) as ds:
                ds = ds.load()
        elif p.is_dir():
            raise InputFileError(f"map file {str(p)!r} is a folder, not a map")
        else:
            with open(p, "rb") as fh:
                magic = fh.read(8)
            if magic != b"\x89HDF\r\n\x1a\n":
                raise InputFileError(f"map file {str(p)!r} is not a netCDF-4 file (no HDF5"
                                  " signature)")
            with xr.open_dataset(p, engine="h5netcdf") as ds:
                ds = ds.load()
    except BimodalError:
        raise
    except Exception as exc:  # a foreign or damaged file: one line, not a traceback
        text = (str(exc).strip().splitlines() or [""])[0][:200]
        raise InputFileError(f"map file {str(p)!r} cannot be read: {type(exc).__name__}:"
                          f" {text}") from None
    check_map(ds, p)
    return ds


def check_map(ds: xr.Dataset, p: Path | str) -> None:
    """Refuse a dataset that is not a sweep map (a single run, a foreign file)."""
    if "time" in ds.dims and "config" in ds.attrs and "mode" not in ds.data_vars:
        raise InputFileError(f"{str(p)!r} is a single run, not a map: animate it with"
                          " 'bimodal animate', or make a map with 'bimodal sweep'")
    missing = [v for v in ("mode", "status", "velocity") if v not in ds.data_vars]
    if missing or "flag_meanings" not in ds["mode"].attrs:
        raise InputFileError(f"{str(p)!r} is not a bimodal sweep map (it lacks"
                          f" {', '.join(missing) or 'the mode names'})")
