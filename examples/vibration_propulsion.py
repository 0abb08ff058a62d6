"""Vibration propulsion (paper Sec. 3) at the paper's crawling (1.25e-3 G) and micro-hopping
(7.5e-4 G) conditions. The model micro-hops at both from phase 0 (docs/model.md, "Identified
geometry"); it crawls at 0.092 N and 1e-3 G from some phases.

Run: python examples/vibration_propulsion.py [OUT_DIR]
(default OUT_DIR: examples-out/vibration_propulsion/)
"""

import sys
from pathlib import Path

from bimodal import simulate, vibration_preset

# a folder of its own (default examples-out/vibration_propulsion/), never the current one
out = Path(sys.argv[1] if len(sys.argv) > 1 else "examples-out/vibration_propulsion")
out.mkdir(parents=True, exist_ok=True)
for g in (1.25e-3, 7.5e-4):
    cfg = vibration_preset(0.219).replace(**{"environment.gravity": g, "sim.duration": 12.0})
    result = simulate(cfg)
    m = result.metrics()
    print(f"g = {g:g} G: {m.mode}, {m.velocity_x * 1e3:.2f} mm/s,"
          f" max tip height {m.max_tip_height * 1e3:.2f} mm,"
          f" front-rod stick-slip {m.stick_slip_hz[0]:.2f} Hz")
    result.save(out / f"vibration_{g:g}.nc")
    result.plot(["x", "tip_y", "N"], out=out / f"vibration_{g:g}.png")
