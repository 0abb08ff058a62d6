"""The laboratory side: the air-floating testbed, motion capture, KCF video tracking and the
identification of parameters from measurements.

Layer 7: imports everything below it (simulation, sweeps), nothing above.
"""
