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

from bimodal import __version__
from bimodal.core import layout as L
from bimodal.model.config_io import from_toml, to_toml
from bimodal.model.params import Config
from bimodal.model.vocabulary import CONTACT_FLAGS, UNKNOWN_CONTACT, Contact

if TYPE_CHECKING:
    import pandas as pd
    import xarray as xr
    from matplotlib.figure import Figure

    from bimodal.analysis.metrics import Metrics

CONTACT_NAMES = tuple(CONTACT_FLAGS.split())
"""Names of the contact codes 0-3 (:class:`~bimodal.model.vocabulary.Contact`)."""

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
    # cumulative energy terms (docs/energy.md)
    "drive_work": (L.O_EMOTOR, "J", "cumulative mechanical work of the motor on the robot,"
                                    " int Q_M omega_M dt (the ideal motor's energy input)"),
    "electrical_energy": (L.O_EELEC, "J", "cumulative electrical energy int V I dt (pid motor;"
                                          " 0 for the ideal motor)"),
    "copper_loss": (L.O_ECOPPER, "J", "cumulative copper loss int I^2 R_M dt (pid motor)"),
    "rod_damping_loss": (L.O_LROD, "J", "cumulative rod joint damping (Eq. 11) and rod energy"
                                        " released at lift-off"),
    "corner_damping_loss": (L.O_LCDAMP, "J", "cumulative corner dashpot loss (Eqs. 23-24)"),
    "corner_slide_loss": (L.O_LCSLIDE, "J", "cumulative corner slider loss and corner energy"
                                            " released at separation (Eq. 24)"),
    "tip_friction_loss": (L.O_LFRIC, "J", "cumulative friction work at the rod tips"),
    "tip_friction_negative": (L.O_LFNEG, "J", "cumulative negative friction parts of slip"
                                              " steps (<= 0): flagged, not in the losses"),
    "energy_drawn": (L.O_EDRAWN, "J", "cumulative energy drawn, braking not recovered:"
                                      " positive drive work (ideal motor, mechanical only) or"
                                      " positive electrical energy (pid)"),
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
    "contact": (L.OR_MODE, "-", ", ".join(f"{c.value} {c.label}" for c in Contact)),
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
        n_rods = (out.shape[1] - L.NO_BASE) // L.NOR
        body = {name: out[:, col].copy() for name, (col, _u, _d) in BODY_VARS.items()}
        rods = {name: out[:, [L.NO_BASE + i * L.NOR + col for i in range(n_rods)]].copy()
                for name, (col, _u, _d) in ROD_VARS.items()}
        ds = run_dataset(config, out[:, L.O_T].copy(), body, rods, status=status)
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
        # the variable, not a DataArray: the analysis asks for it dozens of times per run
        return self.data.variables["time"].values

    @property
    def n_rods(self) -> int:
        return int(self.data.sizes["rod"])

    def to_dataframe(self) -> pd.DataFrame:
        """Wide table indexed by time; rod variables become ``name_i`` columns."""
        import pandas as pd

        cols: dict[str, np.ndarray] = {}
        for name, da in self.data.data_vars.items():
            if da.dims == ("time",):
                cols[name] = da.values
            else:
                for i in range(da.sizes["rod"]):
                    cols[f"{name}_{i}"] = da.values[:, i]
        return pd.DataFrame(cols, index=pd.Index(self.time, name="time"))

    def metrics(self, **kwargs: Any) -> Metrics:
        """Analysis of this run (:func:`bimodal.analysis.metrics.analyse`; a measurement
        declares what it observed, and what it did not see is NaN)."""
        from bimodal.analysis.metrics import analyse

        return analyse(self, **kwargs)

    def plot(self, *args: Any, **kwargs: Any) -> Figure:
        """Plot time series (:func:`bimodal.views.plotting.plot_result`; lazy matplotlib)."""
        from bimodal.views.plotting import plot_result

        return plot_result(self, *args, **kwargs)

    def animate(self, out: str | Path, **kwargs: Any) -> Path:
        """Write an MP4 or GIF animation (:func:`bimodal.views.animation.animate`)."""
        from bimodal.views.animation import animate

        return animate(self, out, **kwargs)

    # --- files -----------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        """Write to ``.nc`` (netCDF via h5netcdf) or ``.csv`` (config in ``#`` header lines).

        The file is written atomically (:mod:`bimodal.util.outputs`); a failed write raises
        :class:`~bimodal.util.outputs.OutputError` and leaves no partial file behind.
        """
        from bimodal.util.outputs import atomic_path, write_bytes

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
            from bimodal.errors import ConfigError

            raise ConfigError(f"output file {str(p)!r}: the suffix must be .nc or .csv")
        return p


def load_result(path: str | Path) -> SimulationResult:
    """Read a result saved by :meth:`SimulationResult.save`.

    Raises
    ------
    bimodal.errors.MissingFileError
        The file does not exist (a ``FileNotFoundError`` too).
    bimodal.errors.InputFileError
        It is not a saved run (not netCDF/CSV, a sweep map, no config), in one line.
    """
    from bimodal.errors import BimodalError, InputFileError, MissingFileError
    from bimodal.util.outputs import check_input

    p = Path(path)
    # first: a name too long for the file system makes exists() itself raise
    check_input(p, "run", where=f"result file {str(p)!r}", hint="give a saved run")
    if not p.exists():
        raise MissingFileError(f"result file {str(p)!r} does not exist")
    if p.is_dir():
        raise InputFileError(f"result file {str(p)!r} is a folder, not a saved run")
    if p.suffix not in (".nc", ".csv"):
        raise InputFileError(f"result file {str(p)!r}: the suffix must be .nc or .csv")
    try:
        if p.suffix == ".nc":
            ds = _open_netcdf(p)
            check_single_run(ds, p)
            result = SimulationResult(from_toml(ds.attrs["config"]), ds)
        else:
            result = _load_csv(p)
        check_series(result.data, p)
        return result
    except BimodalError:
        raise
    except Exception as exc:  # any parser's complaint about a foreign file: one line
        raise InputFileError(f"result file {str(p)!r} is not a run saved by bimodal:"
                          f" {type(exc).__name__}: {_first_line(exc)}") from None


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0][:200] if text else ""


def _open_netcdf(p: Path) -> xr.Dataset:
    """A netCDF file loaded into memory, or InputFileError if it is not netCDF/HDF5."""
    from bimodal.errors import InputFileError
    from bimodal.util.outputs import check_input

    check_input(p, "run", where=f"result file {str(p)!r}", hint="give a saved run")
    with open(p, "rb") as fh:
        magic = fh.read(8)
    if magic != b"\x89HDF\r\n\x1a\n":
        raise InputFileError(f"file {str(p)!r} is not a netCDF-4 file (no HDF5 signature)")
    import xarray as xr

    with xr.open_dataset(p, engine="h5netcdf") as ds:
        return ds.load()


def check_single_run(ds: xr.Dataset, p: Path | str) -> None:
    """Refuse a dataset that is not one saved run (a sweep map, a foreign file)."""
    from bimodal.errors import InputFileError

    if "fingerprint" in ds.attrs or "grid" in ds.attrs or "mode" in ds.data_vars:
        raise InputFileError(f"{str(p)!r} is a sweep map, not a single run: plot it with"
                          " 'bimodal plot map'")
    missing = [v for v in ("x", "y", "theta", "tip_x", "tip_y") if v not in ds.variables]
    if "config" not in ds.attrs or "time" not in ds.dims or missing:
        raise InputFileError(f"{str(p)!r} is not a run saved by bimodal (no config or time series)")


DRAWN_VARS = ("x", "y", "theta", "root_x", "root_y", "tip_x", "tip_y")
"""Positions the plots, the viewer and the animation draw: never infinite; in a simulated
run never NaN either (a measurement leaves what it did not see NaN)."""
MAX_POSITION = {name: 1e9 if name == "theta" else 1e6 for name in DRAWN_VARS}
"""Largest magnitude of each drawn position (m; theta in rad, unwrapped): a run beyond 1000
km (or a billion radians) is a damaged file, and the viewer's float32 would overflow."""


def check_series(ds: xr.Dataset, p: Path | str) -> None:
    """Refuse a run the views cannot show, in one line: fewer than two samples, a time that
    is not finite or does not increase, positions that are infinite (or NaN in a simulated
    run)."""
    from bimodal.errors import InputFileError

    t = np.asarray(ds["time"].values, dtype=float)
    where = f"run {str(p)!r}"
    if t.size < 2:
        raise InputFileError(f"{where} has {t.size} time sample{'s' * (t.size != 1)}: a run"
                             " needs at least two")
    bad = ~np.isfinite(t)
    if bad.any():
        k = int(np.argmax(bad))
        raise InputFileError(f"{where}: time {t[k]} at sample {k} is not a finite number")
    back = np.diff(t) <= 0
    if back.any():
        k = int(np.argmax(back)) + 1
        raise InputFileError(f"{where}: time does not increase at sample {k}"
                             f" ({t[k - 1]:.9g} s, then {t[k]:.9g} s)")
    measured = ds.attrs.get("source", "simulation") != "simulation"
    for name in DRAWN_VARS:
        if name not in ds.variables:
            continue
        v = np.asarray(ds[name].values, dtype=float)
        bad = np.isinf(v) if measured else ~np.isfinite(v)
        if bad.any():
            k = np.unravel_index(int(np.argmax(bad)), v.shape)[0]
            raise InputFileError(f"{where}: {name} = {v[bad].flat[0]} at t = {t[k]:.9g} s"
                                 f" (sample {k}) is not a finite number")
        with np.errstate(invalid="ignore"):
            far = np.abs(v) > MAX_POSITION[name]
        if far.any():  # finite but beyond any run: the views would overflow (float32)
            k = np.unravel_index(int(np.argmax(far)), v.shape)[0]
            raise InputFileError(f"{where}: {name} = {v[far].flat[0]:.6g} at t = {t[k]:.9g} s"
                                 f" (sample {k}) is out of range: must be within"
                                 f" +-{MAX_POSITION[name]:g} ({'rad' if 'theta' in name else 'm'})")


def _check_rows(text: str, p: Path) -> None:
    """Refuse a CSV whose data rows are not whole (a file truncated mid-row): pandas would
    read the missing fields as NaN, and contact codes as 0."""
    from bimodal.errors import InputFileError

    lines = [line for line in text.splitlines() if line and not line.startswith("#")]
    if not lines:
        return
    width = lines[0].count(",")
    for k, line in enumerate(lines[1:], start=1):
        if line.count(",") != width:
            raise InputFileError(f"result file {str(p)!r}: data row {k} has"
                                 f" {line.count(',') + 1} fields, the header"
                                 f" {width + 1} (a truncated or edited file)")
    if not text.endswith("\n"):
        raise InputFileError(f"result file {str(p)!r}: the last data row has no line end"
                             " (a file truncated mid-row)")


def _load_csv(p: Path) -> SimulationResult:
    from bimodal.util.outputs import check_input

    check_input(p, "run", where=f"result file {str(p)!r}", hint="give a saved run")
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
        from bimodal.errors import InputFileError

        raise InputFileError(f"result file {str(p)!r} is not a run saved by bimodal (no"
                          " '# config:' header lines)")
    config = from_toml("\n".join(cfg_lines))
    _check_rows(text, p)
    import pandas as pd

    df = pd.read_csv(io.StringIO(text), comment="#", index_col="time")
    ds = _dataset_from_frame(df, config, status, message)
    ds.attrs["source"] = source
    return SimulationResult(config, ds)


def _column(df: pd.DataFrame, name: str) -> np.ndarray:
    """A body variable from a CSV; one added after the file was written gets its flat-ground
    value (terrain: s = x, height = y, no edge contact) or NaN (energy terms)."""
    if name in df.columns:
        return df[name].to_numpy()
    if name in TERRAIN_VARS:
        base = {"s": "x", "height": "y"}.get(name)
        return df[base].to_numpy() if base else np.zeros(len(df))
    return np.full(len(df), np.nan)


def _dataset_from_frame(df: pd.DataFrame, config: Config, status: int,
                        message: str) -> xr.Dataset:
    n_rods = sum(1 for c in df.columns if c.startswith("tip_x_"))
    body = {name: _column(df, name) for name in BODY_VARS}
    rods = {name: np.stack([df[f"{name}_{i}"].to_numpy() for i in range(n_rods)], axis=1)
            for name in ROD_VARS}
    return run_dataset(config, df.index.to_numpy(), body, rods, status=status, message=message)


def run_dataset(config: Config, time: np.ndarray, body: dict[str, np.ndarray],
                rods: dict[str, np.ndarray], *, status: int = 0, message: str = "",
                source: str = "simulation", var_sources: dict[str, str] | None = None,
                unknown_contact: bool = False, attrs: dict[str, Any] | None = None
                ) -> xr.Dataset:
    """The one layout of a run's dataset (simulated, loaded or measured).

    ``body`` holds every :data:`BODY_VARS` series over ``time``, ``rods`` every
    :data:`ROD_VARS` array (time x rod). A measurement passes ``var_sources`` (variable
    -> ``measured``, ``derived`` or ``not measured``), ``unknown_contact`` (code -1 for
    a tip it did not see) and its own dataset ``attrs``.
    """
    variables: dict[str, Any] = {}

    def meta(name: str, unit: str, desc: str) -> dict[str, Any]:
        a: dict[str, Any] = {"units": unit, "long_name": desc}
        if var_sources is not None:
            a["source"] = var_sources[name]
        return a

    for name, (_col, unit, desc) in BODY_VARS.items():
        variables[name] = ("time", body[name], meta(name, unit, desc))
    n_rods = 0
    for name, (_col, unit, desc) in ROD_VARS.items():
        arr = rods[name]
        n_rods = arr.shape[1]
        a = meta(name, unit, desc)
        if name == "contact":
            arr = arr.astype(np.int8)
            first = UNKNOWN_CONTACT if unknown_contact else 0
            a["flag_values"] = np.arange(first, 4, dtype=np.int8)
            a["flag_meanings"] = " ".join((["unknown"] if unknown_contact else [])
                                          + list(CONTACT_NAMES))
        variables[name] = (("time", "rod"), arr, a)
    import xarray as xr

    ds = xr.Dataset(variables, coords={"time": ("time", time, {"units": "s"}),
                                       "rod": np.arange(n_rods)})
    ds.attrs.update({"config": to_toml(config), "bimodal_version": __version__,
                     "status": status, "message": message, "source": source, **(attrs or {})})
    return ds
