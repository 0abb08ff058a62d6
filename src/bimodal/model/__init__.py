"""The static model: configuration sections (:mod:`.params`), gravity, the algorithm
registry (:mod:`.registry`), the shared vocabulary of modes, contact states and measured
quantities (:mod:`.vocabulary`), and the TOML files that hold a configuration.

Layer 2: imports :mod:`bimodal.errors`, :mod:`bimodal.util` and :mod:`bimodal.core`'s
layout constants only. Nothing here runs a simulation.
"""
