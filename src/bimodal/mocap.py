"""Motion-capture import: measured trajectories as a :class:`~bimodal.result.SimulationResult`.

A CSV of time, CoM x, CoM y (height above the ground), attitude theta and,
optionally, the motor angle theta_M and rod-tip positions ``tip_x_<i>``,
``tip_y_<i>`` (as :mod:`bimodal.tracking` writes them), sampled at any rate,
even an irregular one, becomes the same result object a simulation returns, so
the same analyses and plots run on it:

- measured columns are converted to SI and kept as they are;
- velocities are derived by :func:`numpy.gradient` (second-order, uneven steps
  allowed), angles are unwrapped first (trackers report them modulo 2 pi);
- rod roots and corner contacts follow from the pose and the configuration's
  geometry; the contact state of a measured tip from its height and speed;
- what cannot be known (forces, energy, the shape of an unmeasured rod) is NaN,
  and an unknown contact state is -1.

Every variable carries a ``source`` attribute (``measured``, ``derived`` or
``not measured``); the dataset's ``source`` attribute is ``measurement``. Use
:func:`analyse_measurement` rather than :func:`bimodal.analysis.analyse` on such a
result: it decides the mode only where the data allow it.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import xarray as xr

from . import __version__
from .analysis import (
    AIR_FRACTION,
    STATIONARY_SPEED,
    Metrics,
    analyse,
    steady_window,
    vibration_mode,
)
from .config_io import to_toml
from .params import Config, vibration_preset
from .result import BODY_VARS, CONTACT_NAMES, ROD_VARS, SimulationResult


class MeasurementError(ValueError):
    """A measurement file or array is unusable; the message names the file and the problem."""


REQUIRED = ("time", "x", "y", "theta")
OPTIONAL = ("theta_M",)

LENGTH_UNITS = {"m": 1.0, "cm": 1e-2, "mm": 1e-3, "um": 1e-6, "px": math.nan}
TIME_UNITS = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "min": 60.0}
ANGLE_UNITS = {"rad": 1.0, "deg": math.pi / 180.0}

CONTACT_HEIGHT = 1e-4
"""A measured tip lower than this (m) touches the ground: the 0.1 mm mocap accuracy (Sec. 2.2.1)."""

STICK_SPEED = 2e-3
"""A touching tip slower than this (m/s) sticks; faster, it slips."""

UNKNOWN_CONTACT = -1
"""Contact code of a rod whose tip was not measured."""


def _kind(name: str) -> str:
    if name == "time":
        return "time"
    if name in ("theta", "theta_M", "angle"):
        return "angle"
    return "length"


def _factor(name: str, unit: str, where: str) -> float:
    table = {"time": TIME_UNITS, "angle": ANGLE_UNITS, "length": LENGTH_UNITS}[_kind(name)]
    f = table.get(unit)
    if f is None or not math.isfinite(f):
        allowed = ", ".join(k for k, v in table.items() if math.isfinite(v))
        raise MeasurementError(f"{where}: unit {unit!r} for {name} is not known: choose one of"
                               f" {allowed}")
    return f


def _check_time(t: np.ndarray, where: str) -> None:
    if t.size < 2:
        raise MeasurementError(f"{where}: needs at least 2 samples, got {t.size}")
    if not np.isfinite(t).all():
        i = int(np.flatnonzero(~np.isfinite(t))[0])
        raise MeasurementError(f"{where}: time is missing or not finite at row {i + 1}")
    bad = np.flatnonzero(np.diff(t) <= 0.0)
    if bad.size:
        i = int(bad[0])
        raise MeasurementError(f"{where}: time is not increasing at row {i + 2}"
                               f" (t = {t[i + 1]:.6g} s after {t[i]:.6g} s)")


def _var(values: np.ndarray, dims: tuple[str, ...] | str, unit: str, desc: str,
         source: str) -> tuple:
    return (dims, values, {"units": unit, "long_name": desc, "source": source})


def _tip_contact(t: np.ndarray, tx: np.ndarray, ty: np.ndarray, contact_height: float,
                 stick_speed: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Contact code, cumulative air time and slip count of one measured tip."""
    v = np.gradient(tx, t)
    code = np.where(ty > contact_height, 0,
                    np.where(np.abs(v) < stick_speed, 1, np.where(v > 0, 2, 3))).astype(np.int8)
    # air time counted over each interval from the state at its start (as the core does)
    air = np.concatenate([[0.0], np.cumsum(np.diff(t) * (code[:-1] == 0))])
    onsets = np.concatenate([[0], np.cumsum((code[1:] >= 2) & (code[:-1] == 1))])
    return code, air, onsets.astype(float)


def from_arrays(time: np.ndarray, x: np.ndarray, y: np.ndarray, theta: np.ndarray,
                theta_M: np.ndarray | None = None,
                tips: Mapping[int, tuple[np.ndarray, np.ndarray]] | None = None,
                config: Config | None = None, source_file: str = "<arrays>",
                contact_height: float = CONTACT_HEIGHT, stick_speed: float = STICK_SPEED,
                unwrap: bool = True, message: str = "") -> SimulationResult:
    """Wrap measured arrays (SI units) in a :class:`SimulationResult`.

    Parameters
    ----------
    time : array
        Sample times (s), strictly increasing, any spacing.
    x, y : array
        CoM position in the inertial frame (m); y is the height above the ground.
    theta : array
        Attitude, counter-clockwise (rad).
    theta_M : array, optional
        Motor angle relative to the body (rad).
    tips : mapping, optional
        Rod index -> (tip x, tip height) arrays (m).
    config : Config, optional
        The robot's configuration (geometry for roots and corners, the motor
        command for the analysis window); default the vibration preset.
    source_file : str
        Name used in error messages and stored as an attribute.
    contact_height : float
        A tip lower than this touches the ground (m).
    stick_speed : float
        A touching tip slower than this sticks (m/s).
    unwrap : bool
        Unwrap the angles before differentiating them.
    message : str
        Stored in the ``message`` attribute (e.g. how many rows were dropped).

    Returns
    -------
    SimulationResult
        With ``data.attrs["source"] == "measurement"``.
    """
    cfg = config if config is not None else vibration_preset()
    where = f"measurement {source_file!r}"
    t = np.asarray(time, dtype=float)
    _check_time(t, where)
    arrays = {"x": x, "y": y, "theta": theta}
    if theta_M is not None:
        arrays["theta_M"] = theta_M
    body: dict[str, np.ndarray] = {}
    for name, a in arrays.items():
        a = np.asarray(a, dtype=float)
        if a.shape != t.shape:
            raise MeasurementError(f"{where}: {name} has {a.size} samples, time has {t.size}")
        if not np.isfinite(a).all():
            i = int(np.flatnonzero(~np.isfinite(a))[0])
            raise MeasurementError(f"{where}: {name} is missing or not finite at row {i + 1}")
        if unwrap and name in ("theta", "theta_M"):
            a = np.unwrap(a)
        body[name] = a
    tips = dict(tips or {})
    n_rods = max([cfg.elastic.n, *[i + 1 for i in tips]])
    nt = t.size
    nan = np.full(nt, np.nan)
    v: dict[str, Any] = {}
    for name, (_col, unit, desc) in BODY_VARS.items():
        v[name] = _var(nan.copy(), "time", unit, desc, "not measured")
    for name in ("x", "y", "theta"):
        v[name] = _var(body[name], "time", BODY_VARS[name][1], BODY_VARS[name][2], "measured")
    # the testbed's ground is flat: progress along it is x, height above it y, and no
    # terrain corner exists for an edge to touch (docs/terrain.md)
    for name, src in (("s", "x"), ("height", "y")):
        v[name] = _var(body[src].copy(), "time", BODY_VARS[name][1], BODY_VARS[name][2],
                       "derived")
    v["edge_contacts"] = _var(np.zeros(nt), "time", "-", BODY_VARS["edge_contacts"][2],
                              "derived")
    for d, name in (("vx", "x"), ("vy", "y"), ("omega", "theta")):
        v[d] = _var(np.gradient(body[name], t), "time", BODY_VARS[d][1], BODY_VARS[d][2],
                    "derived")
    if "theta_M" in body:
        v["theta_M"] = _var(body["theta_M"], "time", "rad", BODY_VARS["theta_M"][2], "measured")
        v["omega_M"] = _var(np.gradient(body["theta_M"], t), "time", "rad/s",
                            BODY_VARS["omega_M"][2], "derived")
    c, s = np.cos(body["theta"]), np.sin(body["theta"])
    corner_h = np.stack([body["y"] + cx * s + cy * c for cx, cy in cfg.body.corners], axis=1)
    v["corner_contacts"] = _var((corner_h <= 0.0).sum(axis=1).astype(float), "time", "-",
                                BODY_VARS["corner_contacts"][2], "derived")

    rod: dict[str, np.ndarray] = {name: np.full((nt, n_rods), np.nan) for name in ROD_VARS}
    rod["contact"] = np.full((nt, n_rods), UNKNOWN_CONTACT, dtype=np.int8)
    for i, (rx, ry) in enumerate(cfg.rod_roots):
        rod["root_x"][:, i] = body["x"] + rx * c - ry * s
        rod["root_y"][:, i] = body["y"] + rx * s + ry * c
    for i, (tx, ty) in tips.items():
        tx = np.asarray(tx, dtype=float)
        ty = np.asarray(ty, dtype=float)
        if tx.shape != t.shape or ty.shape != t.shape:
            raise MeasurementError(f"{where}: tip {i} has a different number of samples than"
                                   " time")
        if not (np.isfinite(tx).all() and np.isfinite(ty).all()):
            raise MeasurementError(f"{where}: tip {i} has missing values")
        rod["tip_x"][:, i] = tx
        rod["tip_y"][:, i] = ty
        code, air, slips = _tip_contact(t, tx, ty, contact_height, stick_speed)
        rod["contact"][:, i] = code
        rod["air_time"][:, i] = air
        rod["slip_count"][:, i] = slips
    measured_rods = sorted(tips)
    for name, (_col, unit, desc) in ROD_VARS.items():
        if name in ("root_x", "root_y"):
            src = "derived"
        elif name in ("tip_x", "tip_y") and measured_rods:
            src = "measured"
        elif name in ("contact", "air_time", "slip_count") and measured_rods:
            src = "derived"
        else:
            src = "not measured"
        attrs = {"units": unit, "long_name": desc, "source": src}
        if name == "contact":
            attrs["flag_values"] = np.arange(-1, 4, dtype=np.int8)
            attrs["flag_meanings"] = "unknown " + " ".join(CONTACT_NAMES)
        v[name] = (("time", "rod"), rod[name], attrs)
    ds = xr.Dataset(v, coords={"time": ("time", t, {"units": "s"}), "rod": np.arange(n_rods)})
    ds.attrs.update({"config": to_toml(cfg), "bimodal_version": __version__, "status": 0,
                     "message": message, "source": "measurement", "source_file": source_file,
                     "measured_rods": json.dumps(measured_rods),
                     "contact_height": contact_height, "stick_speed": stick_speed})
    return SimulationResult(cfg, ds)


def _read_csv(p: Path, where: str, delimiter: str | None) -> pd.DataFrame:
    """Read a CSV file, or raise MeasurementError naming ``where``."""
    if p.is_dir():
        raise MeasurementError(f"{where} is a folder, not a CSV file")
    if not p.is_file():
        raise MeasurementError(f"{where} does not exist")
    try:
        return pd.read_csv(p, sep=delimiter, comment="#", skipinitialspace=True)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise MeasurementError(f"{where} is not a readable CSV: {exc}") from None


def _missing_columns(where: str, missing: list[str], df: pd.DataFrame) -> MeasurementError:
    return MeasurementError(f"{where} lacks the column(s) {', '.join(missing)}; it has"
                            f" {', '.join(map(str, df.columns)) or 'none'}")


def _numeric_column(df: pd.DataFrame, col: str, where: str) -> np.ndarray:
    """A column as floats (empty cells NaN), or an error naming the first non-number."""
    values = pd.to_numeric(df[col], errors="coerce").to_numpy(dtype=float)
    bad = np.isnan(values) & df[col].notna().to_numpy()
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise MeasurementError(f"{where}: column {col!r} has a non-numeric value"
                               f" {df[col].iloc[i]!r} at row {i + 1}")
    return values


def load_mocap(path: str | Path, config: Config | None = None,
               columns: Mapping[str, str] | None = None, units: Mapping[str, str] | None = None,
               delimiter: str = ",", contact_height: float = CONTACT_HEIGHT,
               stick_speed: float = STICK_SPEED, unwrap: bool = True) -> SimulationResult:
    """Read a motion-capture CSV into a :class:`SimulationResult`.

    Parameters
    ----------
    path : str or Path
        CSV file; lines starting with ``#`` are comments.
    config : Config, optional
        The robot's configuration (default: the vibration preset).
    columns : mapping, optional
        Variable -> CSV column name, for variables named differently in the file:
        ``time``, ``x``, ``y``, ``theta`` (required), ``theta_M``, ``tip_x_<i>``,
        ``tip_y_<i>`` (optional; used when present, an error when named here but
        absent).
    units : mapping, optional
        Variable -> unit: time in s, ms, us or min; lengths in m, cm, mm or um;
        angles in rad or deg. Default SI. A length unit given for ``tip`` applies
        to every tip column.
    delimiter : str
        Field separator.
    contact_height : float
        A measured tip lower than this touches the ground (m).
    stick_speed : float
        A touching tip slower than this sticks (m/s).
    unwrap : bool
        Unwrap the angles before differentiating them.

    Returns
    -------
    SimulationResult
        Rows with a missing required value are dropped (counted in ``message``).
    """
    p = Path(path)
    where = f"measurement {str(p)!r}"
    df = _read_csv(p, where, delimiter)
    columns = dict(columns or {})
    units = dict(units or {})
    cols = {name: columns.get(name, name) for name in REQUIRED}
    missing = [f"{n} (column {c!r})" if c != n else n for n, c in cols.items()
               if c not in df.columns]
    for name, col in columns.items():
        if name not in cols and col not in df.columns:
            missing.append(f"{name} (column {col!r})")
    if missing:
        raise _missing_columns(where, missing, df)
    for name in (*OPTIONAL, *_tip_names(df.columns, columns, where)):
        col = columns.get(name, name)
        if col in df.columns:
            cols[name] = col
    data: dict[str, np.ndarray] = {}
    for name, col in cols.items():
        values = _numeric_column(df, col, where)
        unit = units.get(name, units.get("tip") if name.startswith("tip_") else None)
        data[name] = values * (_factor(name, unit, where) if unit else 1.0)
    for key in units:
        if key not in cols and key != "tip":
            raise MeasurementError(f"{where}: a unit is given for {key!r}, which is not a"
                                   f" loaded column ({', '.join(cols)})")
    keep = np.ones(len(df), dtype=bool)
    for name in cols:
        keep &= np.isfinite(data[name])
    dropped = int((~keep).sum())
    if dropped == len(df):
        raise MeasurementError(f"{where} has no complete row of {', '.join(cols.values())}")
    data = {k: a[keep] for k, a in data.items()}
    tips: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    for name in cols:
        if name.startswith("tip_x_"):
            i = int(name[len("tip_x_"):])
            if f"tip_y_{i}" not in cols:
                raise MeasurementError(f"{where}: tip_x_{i} is given without tip_y_{i}")
            tips[i] = (data[name], data[f"tip_y_{i}"])
    message = f"dropped {dropped} row(s) with missing values" if dropped else ""
    return from_arrays(data["time"], data["x"], data["y"], data["theta"], data.get("theta_M"),
                       tips, config, str(p), contact_height, stick_speed, unwrap, message)


def read_table(path: str | Path, names: tuple[str, ...] | list[str],
               columns: Mapping[str, str] | None = None, units: Mapping[str, str] | None = None,
               increasing: str | None = "time", delimiter: str = ",") -> dict[str, np.ndarray]:
    """Read named columns of a CSV, converted to SI, with the checks of :func:`load_mocap`.

    Parameters
    ----------
    path : str or Path
        CSV file; ``#`` starts a comment.
    names : sequence of str
        Variables to read (``time``, lengths, ``angle``...).
    columns : mapping, optional
        Variable -> column name where they differ.
    units : mapping, optional
        Variable -> unit (see :func:`load_mocap`; ``angle`` takes rad or deg).
    increasing : str, optional
        A variable that must increase strictly (default ``time``; None: none).
    delimiter : str
        Field separator.

    Returns
    -------
    dict
        Variable -> float array (SI); rows with a missing value are dropped.
    """
    p = Path(path)
    where = f"file {str(p)!r}"
    df = _read_csv(p, where, delimiter)
    columns = dict(columns or {})
    units = dict(units or {})
    cols = {n: columns.get(n, n) for n in names}
    missing = [f"{n} (column {c!r})" if c != n else n for n, c in cols.items()
               if c not in df.columns]
    if missing:
        raise _missing_columns(where, missing, df)
    out = {}
    for n, c in cols.items():
        values = _numeric_column(df, c, where)
        out[n] = values * (_factor(n, units[n], where) if n in units else 1.0)
    keep = np.logical_and.reduce([np.isfinite(a) for a in out.values()])
    out = {n: a[keep] for n, a in out.items()}
    if increasing == "time":
        _check_time(out["time"], where)
    elif increasing is not None:
        _check_increasing(out[increasing], increasing, where)
    return out


def _check_increasing(a: np.ndarray, name: str, where: str) -> None:
    bad = np.flatnonzero(np.diff(a) < 0)
    if bad.size:
        i = int(bad[0])
        raise MeasurementError(f"{where}: {name} decreases at row {i + 2}")


MAX_ROD_INDEX = 15
"""Highest rod index of a tip column (a config has at most 16 rods, elastic.roots)."""


def _tip_names(df_columns, columns: Mapping[str, str], where: str = "") -> list[str]:
    names = set()
    for c in [*map(str, df_columns), *columns]:
        for prefix in ("tip_x_", "tip_y_"):
            suffix = c[len(prefix):]
            if not c.startswith(prefix) or not suffix.isdigit():
                continue
            if not suffix.isascii():  # str.isdigit() accepts '²', which int() refuses
                raise MeasurementError(f"{where or 'the measurement'}: column {c!r}: the rod"
                                       " index after the prefix must be the digits 0-9")
            if int(suffix) > MAX_ROD_INDEX:
                raise MeasurementError(f"{where or 'the measurement'}: column {c!r} names"
                                       f" rod {int(suffix)}: rod indices must be between 0"
                                       f" and {MAX_ROD_INDEX}")
            names.add(c)
    return sorted(names)


def measured_rods(result: SimulationResult) -> list[int]:
    """Indices of the rods whose tips were measured (all rods of a simulation)."""
    if result.data.attrs.get("source") != "measurement":
        return list(range(result.n_rods))
    return list(json.loads(result.data.attrs.get("measured_rods", "[]")))


def analyse_measurement(result: SimulationResult, settle_time: float | None = None,
                        air_fraction: float = AIR_FRACTION) -> Metrics:
    """:func:`bimodal.analysis.analyse`, made safe for measured data.

    The window is clipped to the recording; the contact fraction, stick-slip
    frequency and tip height of an unmeasured rod are NaN; the mode is
    ``stationary`` from the velocity alone, ``micro-hopping`` if a measured tip
    leaves the ground, ``crawling`` only if every tip was measured and touches,
    and ``undetermined`` otherwise. A simulation result is analysed as usual.

    Parameters
    ----------
    result : SimulationResult
        A measurement (``source == "measurement"``) or a simulation.
    settle_time : float, optional
        Time after the motor ramp before the window opens (s); default
        ``sim.settle_time``.
    air_fraction : float
        Air fraction of a tip that makes the mode micro-hopping (-).

    Returns
    -------
    Metrics
    """
    if result.data.attrs.get("source") != "measurement":
        return analyse(result, settle_time, air_fraction)
    cfg = result.config
    t0 = float(result.time[0])
    w = steady_window(result, settle_time)
    if w.start < t0:
        # the recording starts after the window would open: open it with the recording
        settle_time = t0 - cfg.command.t_start - cfg.ramp_time
    m = analyse(result, settle_time, air_fraction)
    known = measured_rods(result)
    cf = [c if i in known else math.nan for i, c in enumerate(m.contact_fraction)]
    ss = [f if i in known else math.nan for i, f in enumerate(m.stick_slip_hz)]
    win = (result.time >= m.window.start) & (result.time <= m.window.end)
    heights = result["tip_y"].values[win][:, known] if known else np.empty((0, 0))
    top = float(heights.max()) if heights.size else math.nan
    if abs(m.velocity_x) < STATIONARY_SPEED:
        mode = "stationary"
    elif not known:
        mode = "undetermined"    # the CoM alone cannot tell crawling from micro-hopping
    else:
        mode = vibration_mode(m.velocity_x, [cf[i] for i in known], air_fraction)
        if mode == "crawling" and len(known) < result.n_rods:
            mode = "undetermined"
    extra = {**m.extra, "source": "measurement", "measured_rods": known}
    return dataclasses.replace(m, mode=mode, contact_fraction=cf, stick_slip_hz=ss,
                               max_tip_height=top, extra=extra)


def observe_as(simulated: SimulationResult, measured: SimulationResult) -> SimulationResult:
    """The simulation seen the way the recording saw the robot, for a like-for-like comparison.

    A measurement knows a tip's contact state only from its height and speed (see
    :func:`from_arrays`), which reads a slow slip as a stick; the simulation knows its exact
    state. Compared directly, identical motions gave different stick-slip frequencies. So
    the simulation is sampled at the recording's times (those within the run), keeps only
    the columns the recording has (``theta_M`` and tips where measured), and its contact
    states are derived by the same rule with the same thresholds.

    Parameters
    ----------
    simulated : SimulationResult
        A simulation (its exact states are ignored here).
    measured : SimulationResult
        A measurement from :func:`load_mocap` or :func:`from_arrays`.

    Returns
    -------
    SimulationResult
        A measurement-like result (``source == "measurement"``, ``source_file`` names the
        simulation); analyse it with :func:`analyse_measurement`.
    """
    ts = simulated.time
    t = measured.time
    t = t[(t >= ts[0]) & (t <= ts[-1])]
    if t.size < 2:
        raise MeasurementError("the recording and the simulation overlap in fewer than 2"
                               " samples: check --duration and the recording's times")

    def at(a: np.ndarray) -> np.ndarray:
        return np.interp(t, ts, a)

    d = simulated.data
    theta_M = (at(d["theta_M"].values)
               if measured["theta_M"].attrs.get("source") == "measured" else None)
    tips = {i: (at(d["tip_x"].values[:, i]), at(d["tip_y"].values[:, i]))
            for i in measured_rods(measured) if i < simulated.n_rods}
    a = measured.data.attrs
    return from_arrays(t, at(d["x"].values), at(d["y"].values), at(d["theta"].values), theta_M,
                       tips, simulated.config, "simulation",
                       float(a.get("contact_height", CONTACT_HEIGHT)),
                       float(a.get("stick_speed", STICK_SPEED)), unwrap=False)


def compare_rows(simulated: Metrics, measured: Metrics) -> list[tuple[str, str, str]]:
    """(quantity, simulated, measured) text rows for printing metrics side by side."""

    def mm(v: float) -> str:
        return "n/a" if not math.isfinite(v) else f"{v * 1e3:.4g}"

    def lst(vals: list[float], fmt: str) -> str:
        return ", ".join("n/a" if not math.isfinite(v) else format(v, fmt) for v in vals)

    rows = [("mode", simulated.mode, measured.mode),
            ("velocity_x (mm/s)", mm(simulated.velocity_x), mm(measured.velocity_x)),
            ("max tip height (mm)", mm(simulated.max_tip_height), mm(measured.max_tip_height)),
            ("contact fraction", lst(simulated.contact_fraction, ".3f"),
             lst(measured.contact_fraction, ".3f")),
            ("stick-slip (Hz)", lst(simulated.stick_slip_hz, ".3g"),
             lst(measured.stick_slip_hz, ".3g")),
            ("window (s)", f"{simulated.window.start:.3g}-{simulated.window.end:.3g}",
             f"{measured.window.start:.3g}-{measured.window.end:.3g}")]
    for key in sorted(set(simulated.hop or {}) | set(measured.hop or {})):
        a = (simulated.hop or {}).get(key)
        b = (measured.hop or {}).get(key)
        rows.append((f"hop {key}", "n/a" if not isinstance(a, int | float) else f"{a:.4g}",
                     "n/a" if not isinstance(b, int | float) else f"{b:.4g}"))
    return rows


def plot_comparison(simulated: SimulationResult, measured: SimulationResult,
                    path: str | Path) -> Path:
    """Overlay a simulation and a measurement (x, y, theta; tip heights if measured).

    Parameters
    ----------
    simulated, measured : SimulationResult
    path : str or Path
        Figure file; the suffix picks the format (.png, .pdf, .svg).

    Returns
    -------
    Path
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rods = measured_rods(measured)
    panels = [("x", 1e3, "CoM x (mm)"), ("y", 1e3, "CoM y (mm)"),
              ("theta", 180 / math.pi, "theta (deg)")]
    n = len(panels) + (1 if rods else 0)
    fig, axes = plt.subplots(n, 1, sharex=True, figsize=(7, 2.0 * n + 0.6))
    for ax, (name, f, label) in zip(axes, panels, strict=False):
        ax.plot(simulated.time, simulated[name].values * f, lw=1.0, label="simulation")
        ax.plot(measured.time, measured[name].values * f, lw=1.0, ls="--", label="measurement")
        ax.set_ylabel(label)
    if rods:
        ax = axes[-1]
        for i in rods:
            ax.plot(simulated.time, simulated["tip_y"].values[:, i] * 1e3, lw=1.0,
                    label=f"simulation, tip {i}")
            ax.plot(measured.time, measured["tip_y"].values[:, i] * 1e3, lw=1.0, ls="--",
                    label=f"measurement, tip {i}")
        ax.set_ylabel("tip height (mm)")
    axes[0].legend(loc="best", fontsize="small")
    axes[-1].set_xlabel("time (s)")
    fig.tight_layout()
    from .outputs import save_figure

    p = Path(path)
    try:
        save_figure(fig, p)
    finally:
        plt.close(fig)
    return p
