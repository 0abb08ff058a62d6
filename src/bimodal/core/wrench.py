"""Moments of contact forces about the centre of mass (Eqs. 3 and 22)."""

from __future__ import annotations

from .jit import kernel


@kernel
def moment(fx, fy, dx, dy):
    """Moment about the CoM of the force (fx, fy) applied at offset (dx, dy) from it (N m)."""
    return fy * dx - fx * dy
