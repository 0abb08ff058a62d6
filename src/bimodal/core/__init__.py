"""Compiled core: small numba kernels on plain floats and arrays.

Nothing here knows about files, plots, units at the interface or the CLI. The
typed layer (:mod:`bimodal.simulation`) packs a :class:`~bimodal.params.Config`
into the arrays described in :mod:`bimodal.core.layout` and calls
:func:`bimodal.core.integrator.run`.

Compilation is cached on disk. Numba keys its cache on each function's own
source file only, so a kernel whose callee or index constant changed in another
file would load stale machine code. We therefore cache in a folder named by a
hash of all the core's sources (under ``$XDG_CACHE_HOME/bimodal`` or
``~/.cache/bimodal``), unless ``NUMBA_CACHE_DIR`` is set.
"""

import hashlib
import os
from pathlib import Path

import numba

if not os.environ.get("NUMBA_CACHE_DIR"):
    _here = Path(__file__).parent
    _digest = hashlib.sha256()
    for _src in sorted(_here.glob("*.py")):
        _digest.update(_src.name.encode())
        _digest.update(_src.read_bytes())
    _base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "bimodal"
    numba.config.CACHE_DIR = str(_base / f"numba-{numba.__version__}-{_digest.hexdigest()[:16]}")
