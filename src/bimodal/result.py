"""The result of a run: labelled time series plus the configuration that produced them.

A :class:`SimulationResult` wraps an :class:`xarray.Dataset` with dimensions
``time`` and ``rod``. It converts to a pandas DataFrame, saves to netCDF
(h5netcdf) or CSV and loads back from either. Measured data (motion capture)
can be wrapped the same way so the same analyses run on it.
"""

from __future__ import annotations

import io
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd
import xarray as xr

from . import __version__
from .config_io import from_toml, to_toml
from .core import layout as L
from .params import Config

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from .analysis import Metrics

CONTACT_NAMES = ("air", "stick", "slip_forward", "slip_backward")

BODY_VARS = {
    "x": (L.O_X, "m", "CoM x"),
    "y": (L.O_Y, "m", "CoM height above the ground"),
    "theta": (L.O_TH, "rad", "attitude, counter-clockwise"),
    "vx": (L.O_VX, "m/s", "CoM velocity x"),
    "vy": (L.O_VY, "m/s", "CoM velocity y"),
    "omega": (L.O_W, "rad/s", "body angular velocity"),
    "theta_M": (L.O_THM, "rad", "motor angle relative to the body"),
    "omega_M": (L.O_WM, "rad/s", "motor speed relative to the body"),
    "F_Mx": (L.O_FMX, "N", "centrifugal force x (Eq. 4)"),
    "F_My": (L.O_FMY, "N", "centrifugal force y (Eq. 4)"),
    "T_react": (L.O_TREACT, "N m", "reaction torque on the body, -T_M (Eq. 6)"),
    "energy": (L.O_ENERGY, "J", "kinetic + gravitational + elastic energy"),
    "F_gx": (L.O_GFX, "N", "sum of corner tangential forces (Eq. 24)"),
    "F_gy": (L.O_GFY, "N", "sum of corner normal forces (Eq. 23)"),
    "corner_contacts": (L.O_NCORNER, "-", "number of corners touching the ground"),
    "s": (L.O_S, "m", "progress along the ground: arc length to the CoM's foot point"),
    "height": (L.O_HN, "m", "CoM height above the local ground, along its normal"),
    "edge_contacts": (L.O_NEDGE, "-", "ground corners (step edge, peaks) touching a body edge"),
}

TERRAIN_VARS = ("s", "height", "edge_contacts")
"""Body variables added with terrain (docs/terrain.md); a file saved before them is read
as flat ground: s = x, height = y, no edge contact."""

ROD_VARS = {
    "root_x": (L.OR_ROOTX, "m", "rod root x"),
    "root_y": (L.OR_ROOTY, "m", "rod root y"),
    "tip_x": (L.OR_TIPX, "m", "rod tip x"),
    "tip_y": (L.OR_TIPY, "m", "rod tip y (on flat ground: its height above the ground)"),
    "dphi1": (L.OR_DPHI1, "rad", "joint-1 deformation phi0 - phi_1 (Eq. 10)"),
    "dphi2": (L.OR_PHI2, "rad", "joint-2 deformation phi_2 (Eq. 10)"),
    "N": (L.OR_N, "N", "normal force on the tip (Eq. 12b)"),
    "F_f": (L.OR_F, "N", "friction force on the tip (Eq. 13)"),
    "contact": (L.OR_MODE, "-", "0 air, 1 stick, 2 slip forward, 3 slip backward"),
    "slip_count": (L.OR_SLIPS, "-", "cumulative number of stick-to-slip onsets"),
    "air_time": (L.OR_AIRT, "s", "cumulative time with the tip in the air"),
    "friction_work": (L.OR_WFRIC, "J", "cumulative work of tip friction"),
    "U": (L.OR_U, "J", "elastic energy of the rod (Eq. 18)"),
}


@dataclass(frozen=True)
class SimulationResult:
    """Time series of one run (or one measurement) and the configuration behind it."""

    config: Config
    data: xr.Dataset

    # --- construction --------------------------------------------------------
    @classmethod
    def from_core(cls, config: Config, out: np.ndarray, status: int = 0) -> SimulationResult:
        t = out[:, L.O_T].copy()
        n_rods = (out.shape[1] - L.NO_BASE) // L.NOR
        variables: dict[str, Any] = {}
        for name, (col, unit, desc) in BODY_VARS.items():
            variables[name] = ("time", out[:, col].copy(), {"units": unit, "long_name": desc})
        for name, (col, unit, desc) in ROD_VARS.items():
            cols = [L.NO_BASE + i * L.NOR + col for i in range(n_rods)]
            arr = out[:, cols].copy()
            attrs = {"units": unit, "long_name": desc}
            if name == "contact":
                arr = arr.astype(np.int8)
                attrs["flag_values"] = np.arange(4, dtype=np.int8)
                attrs["flag_meanings"] = " ".join(CONTACT_NAMES)
            variables[name] = (("time", "rod"), arr, attrs)
        ds = xr.Dataset(variables, coords={"time": ("time", t, {"units": "s"}),
                                           "rod": np.arange(n_rods)})
        ds.attrs.update({"config": to_toml(config), "bimodal_version": __version__,
                         "status": status, "message": "", "source": "simulation"})
        return cls(config, ds)

    def with_message(self, message: str) -> SimulationResult:
        ds = self.data.copy()
        ds.attrs["message"] = message
        return SimulationResult(self.config, ds)

    # --- access ----------------------------------------------------------------
    def __getitem__(self, name: str) -> xr.DataArray:
        return self.data[name]

    @property
    def time(self) -> np.ndarray:
        return self.data["time"].values

    @property
    def n_rods(self) -> int:
        return int(self.data.sizes["rod"])

    def to_dataframe(self) -> pd.DataFrame:
        """Wide table indexed by time; rod variables become ``name_i`` columns."""
        cols: dict[str, np.ndarray] = {}
        for name, da in self.data.data_vars.items():
            if da.dims == ("time",):
                cols[name] = da.values
            else:
                for i in range(da.sizes["rod"]):
                    cols[f"{name}_{i}"] = da.values[:, i]
        return pd.DataFrame(cols, index=pd.Index(self.time, name="time"))

    def metrics(self, **kwargs: Any) -> Metrics:
        """Analysis of this run (:func:`bimodal.analysis.analyse`; for measured data
        :func:`bimodal.mocap.analyse_measurement`, which leaves unmeasured quantities NaN)."""
        if self.data.attrs.get("source") == "measurement":
            from .mocap import analyse_measurement

            return analyse_measurement(self, **kwargs)
        from .analysis import analyse

        return analyse(self, **kwargs)

    def plot(self, *args: Any, **kwargs: Any) -> Figure:
        """Plot time series (:func:`bimodal.plotting.plot_result`; matplotlib loads lazily)."""
        from .plotting import plot_result

        return plot_result(self, *args, **kwargs)

    def animate(self, out: str | Path, **kwargs: Any) -> Path:
        """Write an MP4 or GIF animation (:func:`bimodal.animation.animate`)."""
        from .animation import animate

        return animate(self, out, **kwargs)

    # --- files -----------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        """Write to ``.nc`` (netCDF via h5netcdf) or ``.csv`` (config in ``#`` header lines).

        The file is written atomically (:mod:`bimodal.outputs`); a failed write raises
        :class:`~bimodal.outputs.OutputError` and leaves no partial file behind.
        """
        from .outputs import atomic_path, write_bytes

        p = Path(path)
        if p.suffix == ".nc":
            # built in memory, then written by Python: HDF5 crashes on a full disk, a
            # plain write just raises ENOSPC
            write_bytes(p, self.data.to_netcdf(engine="h5netcdf"))
        elif p.suffix == ".csv":
            header = [f"# bimodal {self.data.attrs.get('bimodal_version', __version__)}",
                      f"# source: {self.data.attrs.get('source', 'simulation')}",
                      f"# status: {self.data.attrs.get('status', 0)}",
                      f"# message: {self.data.attrs.get('message', '')}"]
            header += [f"# config: {line}" for line in self.data.attrs["config"].splitlines()]
            with atomic_path(p) as tmp, open(tmp, "w", encoding="utf-8", newline="") as fh:
                fh.write("\n".join(header) + "\n")
                # streamed by pandas: a long run's text is never held in memory whole
                self.to_dataframe().to_csv(fh, float_format="%.17g", lineterminator="\n")
        else:
            raise ValueError(f"output file {str(p)!r}: the suffix must be .nc or .csv")
        return p


def load_result(path: str | Path) -> SimulationResult:
    """Read a result saved by :meth:`SimulationResult.save`.

    Raises
    ------
    FileNotFoundError
        The file does not exist.
    bimodal.params.ConfigError
        It is not a saved run (not netCDF/CSV, a sweep map, no config), in one line.
    """
    from .params import ConfigError

    p = Path(path)
    if not p.exists():
        raise FileNotFoundError(f"result file {str(p)!r} does not exist")
    if p.is_dir():
        raise ConfigError(f"result file {str(p)!r} is a folder, not a saved run")
    if p.suffix not in (".nc", ".csv"):
        raise ConfigError(f"result file {str(p)!r}: the suffix must be .nc or .csv")
    try:
        if p.suffix == ".nc":
            ds = _open_netcdf(p)
            check_single_run(ds, p)
            return SimulationResult(from_toml(ds.attrs["config"]), ds)
        return _load_csv(p)
    except ConfigError:
        raise
    except Exception as exc:  # any parser's complaint about a foreign file: one line
        raise ConfigError(f"result file {str(p)!r} is not a run saved by bimodal:"
                          f" {type(exc).__name__}: {_first_line(exc)}") from None


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0][:200] if text else ""


def _open_netcdf(p: Path) -> xr.Dataset:
    """A netCDF file loaded into memory, or ConfigError if it is not netCDF/HDF5."""
    from .params import ConfigError

    with open(p, "rb") as fh:
        magic = fh.read(8)
    if magic != b"\x89HDF\r\n\x1a\n":
        raise ConfigError(f"file {str(p)!r} is not a netCDF-4 file (no HDF5 signature)")
    with xr.open_dataset(p, engine="h5netcdf") as ds:
        return ds.load()


def check_single_run(ds: xr.Dataset, p: Path | str) -> None:
    """Refuse a dataset that is not one saved run (a sweep map, a foreign file)."""
    from .params import ConfigError

    if "fingerprint" in ds.attrs or "grid" in ds.attrs or "mode" in ds.data_vars:
        raise ConfigError(f"{str(p)!r} is a sweep map, not a single run: plot it with"
                          " 'bimodal plot map'")
    missing = [v for v in ("x", "y", "theta", "tip_x", "tip_y") if v not in ds.variables]
    if "config" not in ds.attrs or "time" not in ds.dims or missing:
        raise ConfigError(f"{str(p)!r} is not a run saved by bimodal (no config or time series)")


def _load_csv(p: Path) -> SimulationResult:
    text = p.read_text()
    cfg_lines, status, message, source = [], 0, "", "simulation"
    for line in text.splitlines():
        if not line.startswith("#"):
            break
        if line.startswith("# config: "):
            cfg_lines.append(line[len("# config: "):])
        elif line.startswith("# status: "):
            status = int(line[len("# status: "):])
        elif line.startswith("# message: "):
            message = line[len("# message: "):]
        elif line.startswith("# source: "):
            source = line[len("# source: "):]
    if not cfg_lines:
        from .params import ConfigError

        raise ConfigError(f"result file {str(p)!r} is not a run saved by bimodal (no"
                          " '# config:' header lines)")
    config = from_toml("\n".join(cfg_lines))
    df = pd.read_csv(io.StringIO(text), comment="#", index_col="time")
    ds = _dataset_from_frame(df, config, status, message)
    ds.attrs["source"] = source
    return SimulationResult(config, ds)


def _dataset_from_frame(df: pd.DataFrame, config: Config, status: int,
                        message: str) -> xr.Dataset:
    n_rods = sum(1 for c in df.columns if c.startswith("tip_x_"))
    variables: dict[str, Any] = {}
    for name, (_col, unit, desc) in BODY_VARS.items():
        if name in TERRAIN_VARS and name not in df.columns:
            base = {"s": "x", "height": "y"}.get(name)
            col = df[base].to_numpy() if base else np.zeros(len(df))
        else:
            col = df[name].to_numpy()
        variables[name] = ("time", col, {"units": unit, "long_name": desc})
    for name, (_col, unit, desc) in ROD_VARS.items():
        arr = np.stack([df[f"{name}_{i}"].to_numpy() for i in range(n_rods)], axis=1)
        attrs = {"units": unit, "long_name": desc}
        if name == "contact":
            arr = arr.astype(np.int8)
            attrs["flag_values"] = np.arange(4, dtype=np.int8)
            attrs["flag_meanings"] = " ".join(CONTACT_NAMES)
        variables[name] = (("time", "rod"), arr, attrs)
    ds = xr.Dataset(variables, coords={"time": ("time", df.index.to_numpy(), {"units": "s"}),
                                       "rod": np.arange(n_rods)})
    ds.attrs.update({"config": to_toml(config), "bimodal_version": __version__,
                     "status": status, "message": message, "source": "simulation"})
    return ds
