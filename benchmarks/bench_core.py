"""Speed of the compiled core: steps per second and the wall time of one 20 s vibration run.

Run: python benchmarks/bench_core.py   (prints figures; nothing is asserted)
"""

from __future__ import annotations

import time

import numpy as np

from bimodal.core import layout as L
from bimodal.core.integrator import run
from bimodal.params import hopping_preset, vibration_preset
from bimodal.simulation import initial_state, pack, simulate


def core_rate(cfg, repeats: int = 3) -> float:
    """Steps per second of the bare kernel (no Python around it), best of ``repeats``."""
    inp = pack(cfg)
    n = round(cfg.sim.duration / cfg.sim.dt)
    stride = round(cfg.sim.output_dt / cfg.sim.dt)
    best = np.inf
    for _ in range(repeats):
        q, rs, cs = initial_state(cfg, inp)
        out = np.zeros((n // stride + 1, L.NO_BASE + L.NOR * inp.rods.shape[0]))
        t0 = time.perf_counter()
        run(inp.p, inp.rods, inp.corners, inp.prof, q, rs, cs, n, stride, out)
        best = min(best, time.perf_counter() - t0)
    return n / best


def main() -> None:
    t0 = time.perf_counter()
    simulate(vibration_preset().replace(**{"sim.duration": 0.01}))
    print(f"first call (compile or load cache): {time.perf_counter() - t0:.2f} s")
    for label, cfg in [
        ("vibration F=0.219 N, g=1.25e-3 G, 20 s", vibration_preset(0.219)),
        ("vibration F=0.092 N, g=1.0e-3 G, 20 s",
         vibration_preset(0.092).replace(**{"environment.gravity": 1e-3})),
        ("hopping T=0.132 N m, 1.5 s", hopping_preset()),
    ]:
        rate = core_rate(cfg)
        t0 = time.perf_counter()
        simulate(cfg)
        wall = time.perf_counter() - t0
        print(f"{label}: {rate / 1e6:.2f} M steps/s (kernel), simulate() wall {wall:.3f} s")


if __name__ == "__main__":
    main()
