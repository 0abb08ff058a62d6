"""Motion-capture import: measured trajectories as a ``SimulationResult``.

A CSV of time, CoM x, CoM y (height above the ground), attitude theta and,
optionally, the motor angle theta_M and rod-tip positions ``tip_x_<i>``,
``tip_y_<i>`` (as :mod:`bimodal.lab.tracking` writes them), sampled at any rate,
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
``not measured``); the dataset's ``source`` attribute is ``measurement``. The one
analysis (:func:`bimodal.analysis.metrics.analyse`, also ``result.metrics()``) reads
those declarations and decides the mode only where the data allow it.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from bimodal.analysis.metrics import (
    analyse,
    observed_rods,
)
from bimodal.errors import MeasurementError
from bimodal.lab.tables import (
    check_time,
    numeric_column,
    open_table,
    require_columns,
    unit_factor,
)
from bimodal.model.params import Config, vibration_preset
from bimodal.model.vocabulary import UNKNOWN_CONTACT, Contact
from bimodal.simulation.result import BODY_VARS, ROD_VARS, SimulationResult, run_dataset

REQUIRED = ("time", "x", "y", "theta")
OPTIONAL = ("theta_M",)


CONTACT_HEIGHT = 1e-4
"""A measured tip lower than this (m) touches the ground: the 0.1 mm mocap accuracy (Sec. 2.2.1)."""

STICK_SPEED = 2e-3
"""A touching tip slower than this (m/s) sticks; faster, it slips."""



def _tip_contact(t: np.ndarray, tx: np.ndarray, ty: np.ndarray, contact_height: float,
                 stick_speed: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Contact code, cumulative air time and slip count of one measured tip."""
    v = np.gradient(tx, t)
    code = np.where(ty > contact_height, Contact.AIR,
                    np.where(np.abs(v) < stick_speed, Contact.STICK,
                             np.where(v > 0, Contact.SLIP_FORWARD, Contact.SLIP_BACKWARD))
                    ).astype(np.int8)
    # air time counted over each interval from the state at its start (as the core does)
    air = np.concatenate([[0.0], np.cumsum(np.diff(t) * (code[:-1] == Contact.AIR))])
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
    check_time(t, where)
    arrays = {"x": x, "y": y, "theta": theta}
    if theta_M is not None:
        arrays["theta_M"] = theta_M
    measured: dict[str, np.ndarray] = {}
    for name, a in arrays.items():
        a = np.asarray(a, dtype=float)
        if a.shape != t.shape:
            raise MeasurementError(f"{where}: {name} has {a.size} samples, time has {t.size}")
        if not np.isfinite(a).all():
            i = int(np.flatnonzero(~np.isfinite(a))[0])
            raise MeasurementError(f"{where}: {name} is missing or not finite at row {i + 1}")
        if unwrap and name in ("theta", "theta_M"):
            a = np.unwrap(a)
        measured[name] = a
    tips = dict(tips or {})
    n_rods = max([cfg.elastic.n, *[i + 1 for i in tips]])
    nt = t.size
    body: dict[str, np.ndarray] = {name: np.full(nt, np.nan) for name in BODY_VARS}
    sources = dict.fromkeys(BODY_VARS, "not measured")
    for name in ("x", "y", "theta"):
        body[name], sources[name] = measured[name], "measured"
    # the testbed's ground is flat: progress along it is x, height above it y, and no
    # terrain corner exists for an edge to touch (docs/terrain.md)
    for name, src in (("s", "x"), ("height", "y")):
        body[name], sources[name] = measured[src].copy(), "derived"
    body["edge_contacts"], sources["edge_contacts"] = np.zeros(nt), "derived"
    for d, name in (("vx", "x"), ("vy", "y"), ("omega", "theta")):
        body[d], sources[d] = np.gradient(measured[name], t), "derived"
    if "theta_M" in measured:
        body["theta_M"], sources["theta_M"] = measured["theta_M"], "measured"
        body["omega_M"], sources["omega_M"] = np.gradient(measured["theta_M"], t), "derived"
    c, s = np.cos(measured["theta"]), np.sin(measured["theta"])
    corner_h = np.stack([measured["y"] + cx * s + cy * c for cx, cy in cfg.body.corners], axis=1)
    body["corner_contacts"] = (corner_h <= 0.0).sum(axis=1).astype(float)
    sources["corner_contacts"] = "derived"

    rod: dict[str, np.ndarray] = {name: np.full((nt, n_rods), np.nan) for name in ROD_VARS}
    rod["contact"] = np.full((nt, n_rods), UNKNOWN_CONTACT, dtype=np.int8)
    for i, (rx, ry) in enumerate(cfg.rod_roots):
        rod["root_x"][:, i] = measured["x"] + rx * c - ry * s
        rod["root_y"][:, i] = measured["y"] + rx * s + ry * c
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
    for name in ROD_VARS:
        if name in ("root_x", "root_y"):
            sources[name] = "derived"
        elif name in ("tip_x", "tip_y") and measured_rods:
            sources[name] = "measured"
        elif name in ("contact", "air_time", "slip_count") and measured_rods:
            sources[name] = "derived"
        else:
            sources[name] = "not measured"
    ds = run_dataset(cfg, t, body, rod, message=message, source="measurement",
                     var_sources=sources, unknown_contact=True,
                     attrs={"source_file": source_file,
                            "measured_rods": json.dumps(measured_rods),
                            "contact_height": contact_height, "stick_speed": stick_speed})
    return SimulationResult(cfg, ds)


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
    where, df, columns, units = open_table(path, "measurement", delimiter, columns, units)
    p = Path(path)
    cols = {name: columns.get(name, name) for name in REQUIRED}
    require_columns(df, cols, where, also=columns)
    for name in (*OPTIONAL, *_tip_names(df.columns, columns, where)):
        col = columns.get(name, name)
        if col in df.columns:
            cols[name] = col
    data: dict[str, np.ndarray] = {}
    for name, col in cols.items():
        values = numeric_column(df, col, where)
        unit = units.get(name, units.get("tip") if name.startswith("tip_") else None)
        data[name] = values * (unit_factor(name, unit, where) if unit else 1.0)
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


measured_rods = observed_rods
"""Indices of the measured rods (:func:`~bimodal.analysis.metrics.observed_rods`)."""

analyse_measurement = analyse
"""Measured runs go through the one analysis (:func:`~bimodal.analysis.metrics.analyse`),
which reads what the recording declares it observed."""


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
