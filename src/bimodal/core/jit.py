"""The compiled core's two decorators: every kernel is compiled by one of them.

``kernel`` compiles a function once for each signature and caches it on disk
(:mod:`bimodal.core` says where). ``inline_kernel`` is the same function inlined
into its callers: used for the small functions of the step loop, where a call costs
more than the work (tuples of results written and copied through memory).

Both compile without numba's reference counting (``_nrt=False``): the kernels
allocate nothing (:func:`.integrator.run`, the one that does, keeps it), so the
counts are bookkeeping only, and with them every call and every row view
(``rs[i]``) cost two atomic operations: 44 % of the flat kernel's time, measured
with perf (docs/sweeps.md, "Speed"). Results are bit for bit the same. A kernel
that allocates fails to compile here, loudly, rather than running slower.
"""

from __future__ import annotations

from numba import njit

kernel = njit(cache=True, error_model="numpy", _nrt=False)
inline_kernel = njit(cache=True, error_model="numpy", _nrt=False, inline="always")
