"""Applications built on the library: ``reproduce`` (every figure of the paper with a
report), the browser viewer and the example data.

Layer 8: imports everything below it; only the CLI imports these.
"""
