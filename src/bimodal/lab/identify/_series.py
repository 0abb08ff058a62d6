"""Pieces of measured time series shared by the identifications: two series as arrays of one
shape, the runs of a mask (flight arcs, slides) and the finite-values check."""

from __future__ import annotations

import numpy as np

from bimodal.errors import IdentificationError


def paired(first, second, least: int, message: str) -> tuple[np.ndarray, np.ndarray]:
    """``first`` and ``second`` as float arrays, refused with ``message`` unless they have one
    shape and at least ``least`` samples."""
    a = np.asarray(first, dtype=float)
    b = np.asarray(second, dtype=float)
    if a.shape != b.shape or a.size < least:
        raise IdentificationError(message)
    return a, b


def runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """[start, stop) index ranges of the runs of True."""
    d = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1), strict=True))


def check_finite(name: str, values: np.ndarray) -> None:
    if not np.isfinite(values).all():
        i = int(np.flatnonzero(~np.isfinite(values))[0])
        raise IdentificationError(f"{name}[{i}] = {values.flat[i]!r} is not finite")
