"""Rotational hopping (paper Sec. 4): one hop at T_Md = 0.132 N m, with an animation.

Run: python examples/rotational_hopping.py [OUT_DIR]
(default OUT_DIR: examples-out/rotational_hopping/)
"""

import sys
from pathlib import Path

from bimodal import hopping_preset, simulate

# a folder of its own (default examples-out/rotational_hopping/), never the current one
out = Path(sys.argv[1] if len(sys.argv) > 1 else "examples-out/rotational_hopping")
out.mkdir(parents=True, exist_ok=True)
result = simulate(hopping_preset(0.132).replace(**{"sim.duration": 1.0}))
hop = result.metrics().hop
print(f"edge contact at {hop['contact_time']:.3f} s, lift-off at {hop['time']:.3f} s")
print(f"hop velocity {hop['velocity']:.4f} m/s at {hop['angle_deg']:.1f} deg,"
      f" contact angle {hop['contact_angle_deg']:.1f} deg")
result.to_dataframe().to_csv(out / "hop.csv")
result.animate(out / "hop.gif", speed=0.5, fps=20)
print(f"wrote {out}/")
