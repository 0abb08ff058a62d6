"""Compiled core: small numba kernels on plain floats and arrays.

Nothing here knows about files, plots, units at the interface or the CLI. The
typed layer (:mod:`bimodal.simulation`) packs a :class:`~bimodal.model.params.Config`
into the arrays described in :mod:`bimodal.core.layout` and calls
:func:`bimodal.core.integrator.run`.

Compilation is cached on disk. Numba keys its cache on each function's own
source file only, so a kernel whose callee or index constant changed in another
file would load stale machine code. Our kernels are therefore cached in a folder
named by a hash of all the core's sources (under ``$XDG_CACHE_HOME/bimodal`` or
``~/.cache/bimodal``), unless ``NUMBA_CACHE_DIR`` is set. This is done with a
cache locator that claims the files of this folder only: other numba code in the
process keeps numba's own settings (no process-wide ``numba.config`` change).

The cache is the same for every copy of the same core on a machine: numba's own
locators put a hash of the source file's absolute path into the cache folder (and
older numba versions also its modification time into the index), so a fresh clone, a
second checkout or an installed wheel recompiled the same kernels. Here the folder is
the digest alone and a file's freshness stamp is the hash of its content, so a core
compiles once per machine, numba version and core version.

numba itself is imported only when a kernel module is (``layout`` holds plain constants):
``import bimodal`` needs the layout, not the compiler, and stays light. A finder on
``sys.meta_path`` registers the locator just before the first kernel module runs (its
``@njit(cache=True)`` consults the locators then), and removes itself.
"""

import hashlib
import importlib.abc
import os
import sys
from pathlib import Path

_HERE = Path(__file__).resolve().parent


def source_digest() -> str:
    """SHA-256 of the core's sources: what a result computed by the kernels depends on."""
    digest = hashlib.sha256()
    for src in sorted(_HERE.glob("*.py")):
        digest.update(src.name.encode())
        digest.update(src.read_bytes())
    return digest.hexdigest()


def _cache_dir() -> Path:
    import numba

    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "bimodal"
    return base / f"numba-{numba.__version__}-{source_digest()[:16]}"


def _register_cache_locator() -> None:
    try:
        from numba.core import caching
        mixin, base = caching._SourceFileBackedLocatorMixin, caching._CacheLocator
        impl = getattr(caching, "CacheImpl", None) or caching._CacheImpl
        locators = impl._locator_classes
    except AttributeError:  # a numba without these internals: its default cache
        return
    cache_dir = str(_cache_dir())

    class CoreCacheLocator(mixin, base):
        """Cache of the kernels in this folder, in :func:`_cache_dir`."""

        def __init__(self, py_func, py_file):
            self._py_file = py_file
            self._lineno = py_func.__code__.co_firstlineno
            self._cache_path = os.path.join(cache_dir, self.get_suitable_cache_subpath(py_file))

        def get_cache_path(self):
            return self._cache_path

        def get_source_stamp(self):
            # the content, not the path or modification time: a clone is the same source
            with open(self._py_file, "rb") as fh:
                return hashlib.sha256(fh.read()).hexdigest()

        @classmethod
        def get_suitable_cache_subpath(cls, py_file):
            # numba's default appends a hash of the folder's absolute path; the digest in
            # cache_dir already names this core, so every checkout shares one folder
            return "core"

        @classmethod
        def from_function(cls, py_func, py_file):
            if os.environ.get("NUMBA_CACHE_DIR") or Path(py_file).resolve().parent != _HERE:
                return None
            return super().from_function(py_func, py_file)

    if not any(getattr(c, "__qualname__", "").endswith("CoreCacheLocator") for c in locators):
        locators.insert(0, CoreCacheLocator)


# modules of this folder that do not import numba
_PLAIN = {f"{__name__}.layout"}


class _LocatorOnFirstKernel(importlib.abc.MetaPathFinder):
    """Registers the cache locator before the first kernel module is imported."""

    def find_spec(self, name, path=None, target=None):
        if name.startswith(__name__ + ".") and name not in _PLAIN:
            _remove_finder()
            _register_cache_locator()
        return None  # the regular finders import the module


def _remove_finder() -> None:
    sys.meta_path[:] = [f for f in sys.meta_path if not isinstance(f, _LocatorOnFirstKernel)]


sys.meta_path.insert(0, _LocatorOnFirstKernel())
