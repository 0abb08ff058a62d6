"""Compiled core: small numba kernels on plain floats and arrays.

Nothing here knows about files, plots, units at the interface or the CLI. The
typed layer (:mod:`bimodal.simulation`) packs a :class:`~bimodal.params.Config`
into the arrays described in :mod:`bimodal.core.layout` and calls
:func:`bimodal.core.integrator.run`.
"""
