"""A run's time series straight from the core's output array, for the analysis alone.

A sweep analyses each run once and keeps only its record, so the
:class:`xarray.Dataset` of :class:`~.result.SimulationResult` (about 40 variables, their
metadata and the configuration as TOML) would be built for nothing: it was a tenth of a
map's CPU time (issue 21). :class:`RunArrays` holds the same arrays the dataset would hold
(the same column copies, each made when the analysis first reads it, ``contact`` as int8,
the same attributes but the TOML) behind the
few accessors the analysis reads (``time``, ``config``, ``n_rods``, ``result[name]``,
``result.data.variables[name].values``, ``name in result.data``, ``result.data.attrs``),
so :func:`bimodal.analysis.analyse` gives the same numbers bit for bit
(tests/test_run_arrays.py). :meth:`RunArrays.to_result` builds the full result.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from bimodal import __version__
from bimodal.core import layout as L
from bimodal.model.params import Config

from .result import BODY_VARS, ROD_VARS, SimulationResult, run_dataset

if TYPE_CHECKING:
    from bimodal.analysis.metrics import Metrics


@dataclass(frozen=True)
class Series:
    """One variable: its values (what ``Dataset.variables[name]`` offers the analysis)."""

    values: np.ndarray


class Columns(Mapping[str, Series]):
    """The variables of a run, each copied out of the core's output when first read (the
    analysis reads a third of them): the same contiguous copy the dataset holds."""

    def __init__(self, out: np.ndarray):
        self._out = out
        n_rods = (out.shape[1] - L.NO_BASE) // L.NOR
        self._cols: dict[str, int | list[int]] = {
            name: col for name, (col, _u, _d) in BODY_VARS.items()}
        self._cols.update({name: [L.NO_BASE + i * L.NOR + col for i in range(n_rods)]
                           for name, (col, _u, _d) in ROD_VARS.items()})
        self._cols["time"] = L.O_T
        self._done: dict[str, Series] = {"rod": Series(np.arange(n_rods))}

    def __getitem__(self, name: str) -> Series:
        got = self._done.get(name)
        if got is None:
            arr = self._out[:, self._cols[name]].copy()   # KeyError for an unknown name
            got = self._done[name] = Series(arr.astype(np.int8) if name == "contact" else arr)
        return got

    def __contains__(self, name: object) -> bool:
        return name in self._cols or name in self._done

    def __iter__(self) -> Iterator[str]:
        return iter([*self._cols, "rod"])

    def __len__(self) -> int:
        return len(self._cols) + 1


@dataclass
class Frame:
    """The dataset's face towards the analysis: variables by name and the attributes."""

    variables: Mapping[str, Series]
    attrs: dict[str, Any] = field(default_factory=dict)

    def __contains__(self, name: object) -> bool:
        return name in self.variables

    def __getitem__(self, name: str) -> Series:
        return self.variables[name]


@dataclass(frozen=True)
class RunArrays:
    """The time series of one simulated run without a Dataset (see the module docstring).

    Attributes
    ----------
    config : Config
        The configuration that produced it.
    data : Frame
        Variables (the body's and the rods', ``time`` and ``rod``) and attributes.
    """

    config: Config
    data: Frame

    @classmethod
    def from_core(cls, config: Config, out: np.ndarray, status: int = 0) -> RunArrays:
        """The arrays :meth:`SimulationResult.from_core` puts into its dataset (``out``: the
        run's rows, which the caller no longer writes into)."""
        attrs = {"bimodal_version": __version__, "status": status, "message": "",
                 "source": "simulation"}
        # a view of the rows: the caller hands the buffer over and writes no more into it
        return cls(config, Frame(Columns(out), attrs))

    def __getitem__(self, name: str) -> Series:
        return self.data.variables[name]

    @property
    def time(self) -> np.ndarray:
        return self.data.variables["time"].values

    @property
    def n_rods(self) -> int:
        return int(self.data.variables["rod"].values.size)

    def metrics(self, **kwargs: Any) -> Metrics:
        """Analysis of this run (:func:`bimodal.analysis.metrics.analyse`), the same numbers
        as :meth:`SimulationResult.metrics` of the full result."""
        from bimodal.analysis.metrics import analyse

        return analyse(self, **kwargs)

    def to_result(self) -> SimulationResult:
        """The full :class:`SimulationResult` of these arrays (the same numbers)."""
        v = self.data.variables
        body = {name: v[name].values for name in BODY_VARS}
        rods = {name: v[name].values for name in ROD_VARS}
        a = self.data.attrs
        extra = {k: val for k, val in a.items()
                 if k not in ("bimodal_version", "status", "message", "source")}
        ds = run_dataset(self.config, self.time, body, rods, status=a["status"],
                         message=a["message"], source=a["source"], attrs=extra)
        return SimulationResult(self.config, ds)
