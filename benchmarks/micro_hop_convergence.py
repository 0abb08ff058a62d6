"""Is the micro-hop height (Sec. 3.3, Fig. 10) converged in the step, once its spread over
initial phases is counted? (docs/model.md, "Claims at a converged step").

    python benchmarks/micro_hop_convergence.py [--phases 32] [--workers 2] [--duration 20]

The claim is the highest tip in the steady window at F_Md = 0.219 N, 7.5e-4 G (the vibration
preset), an ensemble mean over initial eccentric phases. The 8-phase mean moved 1.25, 1.15,
0.87 mm at dt = 1e-4, 5e-5, 2.5e-5 s; this asks whether those moves are larger than the
ensemble's own sampling error. For each step it runs ``--phases`` phases and prints the mean,
the standard deviation, the standard error of the mean, the fraction of members within the
paper's 1-3 mm band, and for each halving the change of the mean in units of the combined
standard error (|m1 - m2| / sqrt(se1^2 + se2^2): about 2 or less is what sampling alone gives
19 times in 20 if the step changes nothing). ``--duration`` longer opens a longer window
(the window is the run after the ramp and settling). Prints a markdown table under the
marker docs carry (tests/test_doc_tables.py). Nothing is asserted.
"""

from __future__ import annotations

import argparse
import math
import time
from concurrent.futures import ProcessPoolExecutor

from measured import marker

STEPS = (1e-4, 5e-5, 2.5e-5)


def _height(args: tuple[float, float, float]) -> tuple[float, str]:
    from bimodal import simulate, vibration_preset

    dt, phase, duration = args
    cfg = vibration_preset(0.219).replace(**{"environment.gravity": 7.5e-4, "sim.dt": dt,
                                             "sim.duration": duration,
                                             "motor.theta_M0": phase})
    m = simulate(cfg).metrics()
    return m.max_tip_height * 1e3, m.mode


def main() -> None:
    import numpy as np


    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--phases", type=int, default=32)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--duration", type=float, default=20.0)
    a = ap.parse_args()
    phases = [2 * math.pi * k / a.phases for k in range(a.phases)]
    t0 = time.perf_counter()
    rows = {}
    with ProcessPoolExecutor(a.workers) as pool:
        for dt in STEPS:
            got = list(pool.map(_height, [(dt, p, a.duration) for p in phases]))
            rows[dt] = (np.array([h for h, _ in got]), [m for _, m in got])
    wall = time.perf_counter() - t0
    args = f" --phases {a.phases}" + ("" if a.duration == 20.0 else f" --duration {a.duration:g}")
    print(marker(f"micro_hop_convergence.py{args}"))
    print("| dt (s) | members | micro-hopping | mean (mm) | sd (mm) | se of the mean (mm) |"
          " within 1-3 mm | change from the coarser step / combined se |")
    print("|---|---|---|---|---|---|---|---|")
    prev = None
    for dt in STEPS:
        h, modes = rows[dt]
        mean, sd = float(h.mean()), float(h.std(ddof=1))
        se = sd / math.sqrt(h.size)
        within = float(np.mean((h >= 1.0) & (h <= 3.0)))
        change = "" if prev is None else f"{abs(mean - prev[0]) / math.hypot(se, prev[1]):.2f}"
        print(f"| {dt:g} | {h.size} | {modes.count('micro-hopping')} | {mean:.3f} | {sd:.3f} |"
              f" {se:.3f} | {within:.2f} | {change} |")
        prev = (mean, se)
    print(f"\n{wall:.0f} s wall, {a.workers} workers, runs of {a.duration:g} s")


if __name__ == "__main__":
    main()
