"""A small mode map (paper Sec. 5, Fig. 17): centrifugal force x reaction torque.

Run: python examples/sweep_map.py [OUT_DIR]
(default OUT_DIR: examples-out/sweep_map/)
"""

import sys
from pathlib import Path

import bimodal
from bimodal.views.plotting_map import plot_map

# a folder of its own (default examples-out/sweep_map/), never the current one
out = Path(sys.argv[1] if len(sys.argv) > 1 else "examples-out/sweep_map")
out.mkdir(parents=True, exist_ok=True)
if __name__ == "__main__":  # the process pool re-imports this file in its workers
    ds = bimodal.sweep(bimodal.hopping_preset(), {"force": "1:9:4", "torque": "0.0015,0.015,0.03"},
                       checkpoint=out / "map.nc.checkpoint.jsonl", overwrite=True)
    bimodal.sweep.save_map(ds, out / "map.nc")
    plot_map(ds, out / "map.png")
    print(ds["mode"].attrs.get("flag_meanings", ""), ds["velocity"].values.round(4).tolist())
