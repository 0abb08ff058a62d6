"""Memory estimates: refuse a run or a sweep up front when it cannot fit.

A run records ``duration / output_dt`` samples of ``16 + 13 N`` values (N rods); the
result, the analysis and the file writers copy them a few times, so a run needs
about :data:`RUN_COPIES` times the recorded array. A sweep keeps a task and a
record per cell (:data:`BYTES_PER_CELL`) and each worker runs one cell at a time.
The budget is what the machine has available now (``MemAvailable``), or the
``BIMODAL_MEMORY_LIMIT`` environment variable (bytes, or with a K/M/G/T suffix).
"""

from __future__ import annotations

import math
import os

from bimodal.model.params import Config, ConfigError

RUN_COPIES = 3
"""Peak memory of a run as a multiple of its recorded array (the array, the result's
copy, the in-memory netCDF; measured: 2.2 GB for a 3000 s vibration run of 1.0 GB)."""

BYTES_PER_CELL = 4096
"""Memory a sweep holds per cell (task, record, result arrays), measured at about 3 kB."""

MIN_MEMORY_LIMIT = 2**20
"""Smallest BIMODAL_MEMORY_LIMIT accepted (bytes)."""

_SUFFIX = {"": 1, "K": 2**10, "M": 2**20, "G": 2**30, "T": 2**40}


def memory_budget() -> int:
    """Bytes a run or sweep may use: ``BIMODAL_MEMORY_LIMIT`` if set, else 80 % of the
    memory available now (8 GiB when that cannot be read)."""
    limit = os.environ.get("BIMODAL_MEMORY_LIMIT", "").strip().upper().removesuffix("B")
    if limit:
        num, unit = (limit[:-1], limit[-1]) if limit[-1] in _SUFFIX else (limit, "")
        try:
            value = float(num) * _SUFFIX[unit]
        except ValueError:
            raise ConfigError(f"BIMODAL_MEMORY_LIMIT = {limit!r} must be a number of bytes,"
                              " e.g. 2G") from None
        # below 1 MiB no run fits (and 0.5 would round to 0 bytes, a division by zero)
        if not (math.isfinite(value) and MIN_MEMORY_LIMIT <= value <= 2**60):
            raise ConfigError(f"BIMODAL_MEMORY_LIMIT = {limit!r} is out of range: must be"
                              " between 1M and 2^60 bytes (a number with a suffix K, M, G or T)")
        return int(value)
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(int(line.split()[1]) * 1024 * 0.8)
    except (OSError, ValueError, IndexError):
        pass
    return 8 * 2**30


def human(n: float) -> str:
    """Bytes as text: ``2.2 GB``."""
    for unit in ("B", "kB", "MB", "GB", "TB", "PB"):
        if abs(n) < 1000 or unit == "PB":
            return f"{n:.3g} {unit}"
        n /= 1000.0
    return f"{n:.3g} PB"  # pragma: no cover


def run_samples(config: Config) -> int:
    """Rows a run of ``config`` records (as :func:`~.engine.simulate` allocates)."""
    dt = config.sim.dt
    n_steps = round(config.sim.duration / dt)
    stride = max(1, round(config.sim.output_dt / dt))
    return n_steps // stride + 1


def run_bytes(config: Config) -> int:
    """Estimated peak memory of one run of ``config`` (bytes)."""
    from bimodal.core import layout as L

    return run_samples(config) * (L.NO_BASE + L.NOR * config.elastic.n) * 8 * RUN_COPIES


def check_run_memory(config: Config, *, workers: int = 1, what: str = "the run") -> int:
    """Refuse (ConfigError) a run whose estimate exceeds the budget; else return it.

    The message gives the estimate, the budget and the settings that would fit:
    a larger ``sim.output_dt`` or a shorter ``sim.duration``.
    """
    need = run_bytes(config) * workers
    budget = memory_budget()
    if need <= budget:
        return need
    s = config.sim
    factor = need / budget
    out_dt = _round_up(s.output_dt * factor * 1.05)
    duration = _round_down(s.duration / factor * 0.95)
    per = f" ({workers} workers at once)" if workers > 1 else ""
    # sim.output_dt is at most 10 s: suggest it only where it is allowed
    fix = (f"set sim.output_dt = {out_dt:.3g} or more (--set sim.output_dt={out_dt:.3g}), or"
           if out_dt <= 10.0 else "choose")
    raise ConfigError(
        f"{what} would need about {human(need)} of memory{per} ({run_samples(config)} samples"
        f" every sim.output_dt = {s.output_dt:g} s over sim.duration = {s.duration:g} s),"
        f" more than the {human(budget)} available: {fix} a sim.duration of at most"
        f" {duration:.3g} s")


def check_grid_memory(n_cells: int, *, what: str = "grid", unit: str = "cells",
                      fix: str = "coarser --grid steps, or split the sweep") -> int:
    """Refuse (ConfigError) a grid (or an ensemble: ``what``, ``unit``) whose cells alone
    would not fit in memory, before anything is built."""
    need = n_cells * BYTES_PER_CELL
    budget = memory_budget()
    if need > budget:
        fit = budget // BYTES_PER_CELL
        raise ConfigError(f"the {what} has {n_cells} {unit}, which would need about"
                          f" {human(need)} of memory before any runs, more than the"
                          f" {human(budget)} available: use at most {fit} {unit} ({fix})")
    return need


def _round_up(x: float) -> float:
    e = 10.0 ** (math.floor(math.log10(x)) - 1)
    return math.ceil(x / e) * e


def _round_down(x: float) -> float:
    if x <= 0:
        return 0.0
    e = 10.0 ** (math.floor(math.log10(x)) - 1)
    return math.floor(x / e) * e
