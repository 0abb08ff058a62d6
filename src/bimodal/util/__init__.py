"""Plumbing with no physics: atomic output files, and the lifeline that ends orphaned workers.

Layer 0: imports nothing from the package except :mod:`bimodal.errors`.
"""
