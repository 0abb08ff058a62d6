"""Reading measured tables: named CSV columns converted to SI, with one-line errors.

Used by motion capture (:mod:`.mocap`), the parameter identification and the CLI: a file
that is not a readable CSV, a missing or non-numeric column, an unknown unit or a time
column that does not increase is refused with a :class:`~bimodal.errors.MeasurementError`
that names the file, the column and the row.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pandas as pd

from bimodal.errors import MeasurementError
from bimodal.util.outputs import check_input

MAX_TABLE_BYTES = 2**30
"""Largest measurement CSV read (1 GiB): more is not a recording of this robot."""
LENGTH_UNITS = {"m": 1.0, "cm": 1e-2, "mm": 1e-3, "um": 1e-6, "px": math.nan}
TIME_UNITS = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "min": 60.0}
ANGLE_UNITS = {"rad": 1.0, "deg": math.pi / 180.0}
"""Unit -> factor to SI of each kind of variable (``px`` needs a calibration)."""


def unit_kind(name: str) -> str:
    if name == "time":
        return "time"
    if name in ("theta", "theta_M", "angle"):
        return "angle"
    return "length"


def unit_factor(name: str, unit: str, where: str) -> float:
    table = {"time": TIME_UNITS, "angle": ANGLE_UNITS, "length": LENGTH_UNITS}[unit_kind(name)]
    f = table.get(unit)
    if f is None or not math.isfinite(f):
        allowed = ", ".join(k for k, v in table.items() if math.isfinite(v))
        raise MeasurementError(f"{where}: unit {unit!r} for {name} is not known: choose one of"
                               f" {allowed}")
    return f


def check_time(t: np.ndarray, where: str) -> None:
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


def read_csv(p: Path, where: str, delimiter: str | None) -> pd.DataFrame:
    """Read a CSV file, or raise MeasurementError naming ``where``."""
    check_input(p, where, where=where, max_bytes=MAX_TABLE_BYTES, error=MeasurementError,
                hint="give a CSV file")
    if p.is_dir():
        raise MeasurementError(f"{where} is a folder, not a CSV file")
    if not p.is_file():
        raise MeasurementError(f"{where} does not exist")
    try:
        return pd.read_csv(p, sep=delimiter, comment="#", skipinitialspace=True)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise MeasurementError(f"{where} is not a readable CSV: {exc}") from None


def missing_columns(where: str, missing: list[str], df: pd.DataFrame) -> MeasurementError:
    return MeasurementError(f"{where} lacks the column(s) {', '.join(missing)}; it has"
                            f" {', '.join(map(str, df.columns)) or 'none'}")


def numeric_column(df: pd.DataFrame, col: str, where: str) -> np.ndarray:
    """A column as floats (empty cells NaN), or an error naming the first non-number."""
    values = pd.to_numeric(df[col], errors="coerce").to_numpy(dtype=float)
    bad = np.isnan(values) & df[col].notna().to_numpy()
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise MeasurementError(f"{where}: column {col!r} has a non-numeric value"
                               f" {df[col].iloc[i]!r} at row {i + 1}")
    return values


def open_table(path: str | Path, kind: str, delimiter: str | None,
               columns: Mapping[str, str] | None, units: Mapping[str, str] | None
               ) -> tuple[str, pd.DataFrame, dict[str, str], dict[str, str]]:
    """(where, table, columns, units): the file read, named as ``kind 'path'`` in errors."""
    p = Path(path)
    where = f"{kind} {str(p)!r}"
    return where, read_csv(p, where, delimiter), dict(columns or {}), dict(units or {})


def require_columns(df: pd.DataFrame, cols: Mapping[str, str], where: str,
                    also: Mapping[str, str] | None = None) -> None:
    """Raise naming every variable whose column (``cols``: variable -> column) the file
    lacks; ``also`` are further variable -> column mappings that must exist if given."""
    missing = [f"{n} (column {c!r})" if c != n else n for n, c in cols.items()
               if c not in df.columns]
    missing += [f"{n} (column {c!r})" for n, c in (also or {}).items()
                if n not in cols and c not in df.columns]
    if missing:
        raise missing_columns(where, missing, df)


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
    where, df, columns, units = open_table(path, "file", delimiter, columns, units)
    cols = {n: columns.get(n, n) for n in names}
    require_columns(df, cols, where)
    out = {}
    for n, c in cols.items():
        values = numeric_column(df, c, where)
        out[n] = values * (unit_factor(n, units[n], where) if n in units else 1.0)
    keep = np.logical_and.reduce([np.isfinite(a) for a in out.values()])
    out = {n: a[keep] for n, a in out.items()}
    if increasing == "time":
        check_time(out["time"], where)
    elif increasing is not None:
        check_increasing(out[increasing], increasing, where)
    return out


def check_increasing(a: np.ndarray, name: str, where: str) -> None:
    bad = np.flatnonzero(np.diff(a) < 0)
    if bad.size:
        i = int(bad[0])
        raise MeasurementError(f"{where}: {name} decreases at row {i + 2}")
