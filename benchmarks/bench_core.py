"""Speed of the compiled core: steps per second and the wall time of one 20 s vibration run,
and the cost of each ground profile kind (docs/terrain.md).

Run: python benchmarks/bench_core.py   (prints figures; nothing is asserted)
     python benchmarks/bench_core.py --terrain   # only the terrain table
"""

from __future__ import annotations

import time

import numpy as np

from bimodal.core import layout as L
from bimodal.core.integrator import run
from bimodal.model.params import hopping_preset, vibration_preset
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


def terrain_costs(repeats: int = 5) -> None:
    """Kernel rate of the 20 s vibration run on each profile kind, relative to flat.

    Two rows per kind where possible: the same dynamics as flat (a 0 deg slope, a rough
    profile of RMS 0, a level CSV profile: the motion is flat's, so the difference is the
    profile evaluation alone), and the kind's own motion (5 deg slope, 3 mm step, 1 mm
    rough, a measured-like transect), whose contact events (slips, touch-downs) differ.
    """
    import sys
    import tempfile
    from pathlib import Path

    from bimodal.model.terrain import rough_heights

    base = vibration_preset(0.219)
    tmp = Path(tempfile.mkdtemp())
    level = tmp / "level.csv"
    level.write_text("x,y\n" + "".join(f"{x:.6f},0\n" for x in np.linspace(-0.5, 2.5, 3001)))
    rough = base.terrain.__class__(kind="rough", rms=1e-3, correlation_length=0.01)
    x0, dx, h = rough_heights(rough)
    transect = tmp / "transect.csv"
    transect.write_text("x,y\n" + "".join(f"{x0 + k * dx:.7f},{v:.7e}\n"
                                          for k, v in enumerate(h)))
    cases = [
        ("flat", {}),
        ("slope 0 deg (flat motion)", {"terrain.kind": "slope", "terrain.slope_deg": 0.0}),
        ("rough RMS 0 (flat motion)", {"terrain.kind": "rough", "terrain.rms": 0.0}),
        ("profile, level CSV (flat motion)", {"terrain.kind": "profile",
                                              "terrain.file": str(level)}),
        ("slope 5 deg", {"terrain.kind": "slope", "terrain.slope_deg": 5.0}),
        ("step 3 mm at 0.09 m", {"terrain.kind": "step", "terrain.step_height": 3e-3,
                                 "terrain.step_x": 0.09}),
        ("rough 1 mm / 10 mm", {"terrain.kind": "rough", "terrain.rms": 1e-3,
                                "terrain.correlation_length": 0.01}),
        ("profile, CSV of that rough ground", {"terrain.kind": "profile",
                                               "terrain.file": str(transect)}),
    ]
    flat_rate = None
    print("terrain kind (vibration F=0.219 N, 20 s)   M steps/s   cost vs flat")
    for label, changes in cases:
        cfg = base.replace(**changes)
        core_rate(cfg, 1)  # compile or load
        rate = core_rate(cfg, repeats)
        flat_rate = flat_rate or rate
        print(f"  {label:<40s} {rate / 1e6:8.3f}   {flat_rate / rate - 1.0:+8.1%}")
        sys.stdout.flush()


def main() -> None:
    import sys

    if "--terrain" in sys.argv:
        terrain_costs()
        return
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
    terrain_costs()


if __name__ == "__main__":
    main()
