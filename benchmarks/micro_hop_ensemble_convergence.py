"""Do the micro-hopping ensemble statistics converge in the step? (docs/model.md,
"Convergence"; the statistics of tests/test_vibration.py's 16- and 32-phase tests).

    python benchmarks/micro_hop_ensemble_convergence.py [--phases 32] [--workers 2]
        [--duration 60] [--gravities 7.5e-4 1e-3]

The vibration preset at F_Md = 0.219 N, at each gravity, ``--phases`` initial eccentric
phases evenly spaced over a turn, ``--duration`` s runs, at dt = 1e-4, 5e-5 and 2.5e-5 s.
For each it prints the ensemble mean of the steady velocity and of the maximum tip height,
their standard errors, and for each halving the change of the mean in per cent and in units
of the combined standard error (|m1 - m2| / sqrt(se1^2 + se2^2): about 2 or less is what
sampling alone gives 19 times in 20 if the step changes nothing). A markdown table under
the marker docs carry (tests/test_doc_tables.py); nothing is asserted.
"""

from __future__ import annotations

import argparse
import math
import time
from concurrent.futures import ProcessPoolExecutor

from measured import marker

STEPS = (1e-4, 5e-5, 2.5e-5)


def _run(args: tuple[float, float, float, float]) -> tuple[float, float]:
    from bimodal import simulate, vibration_preset

    g, dt, phase, duration = args
    cfg = vibration_preset(0.219).replace(**{"environment.gravity": g, "sim.dt": dt,
                                             "sim.duration": duration,
                                             "motor.theta_M0": phase})
    m = simulate(cfg).metrics()
    return m.velocity_x * 1e3, m.max_tip_height * 1e3


def _stats(xs: list[float]) -> tuple[float, float]:
    n = len(xs)
    mean = sum(xs) / n
    sd = math.sqrt(sum((x - mean) ** 2 for x in xs) / (n - 1)) if n > 1 else 0.0
    return mean, sd / math.sqrt(n)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--phases", type=int, default=32)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--duration", type=float, default=60.0)
    ap.add_argument("--gravities", type=float, nargs="+", default=[7.5e-4, 1e-3])
    args = ap.parse_args()
    if args.phases < 2:
        ap.error(f"--phases {args.phases} is not allowed: at least 2 (a standard error)")
    if not 0 < args.duration <= 600:
        ap.error(f"--duration {args.duration} is not allowed: 0 < duration <= 600 s")
    t0 = time.monotonic()
    jobs = [(g, dt, 2 * math.pi * k / args.phases, args.duration)
            for g in args.gravities for dt in STEPS for k in range(args.phases)]
    with ProcessPoolExecutor(args.workers) as ex:
        out = list(ex.map(_run, jobs, chunksize=1))
    flags = "".join(f" --{k} {v:g}" for k, v in (("phases", args.phases),
                                               ("duration", args.duration))
                    if v != ap.get_default(k))
    if args.gravities != ap.get_default("gravities"):
        flags += " --gravities " + " ".join(f"{g:g}" for g in args.gravities)
    print(marker(f"micro_hop_ensemble_convergence.py{flags}"))
    print("| g (G) | dt (s) | phases | velocity (mm/s) | se | change from the coarser step"
          " (%, / combined se) | max tip height (mm) | se | change (%, / combined se) |")
    print("|---|---|---|---|---|---|---|---|---|")
    i = 0
    for g in args.gravities:
        prev = None
        for dt in STEPS:
            rows = out[i:i + args.phases]
            i += args.phases
            v = _stats([r[0] for r in rows])
            h = _stats([r[1] for r in rows])
            cells = []
            for now, before in ((v, prev and prev[0]), (h, prev and prev[1])):
                if before is None:
                    cells.append("")
                else:
                    pct = 100 * (now[0] - before[0]) / before[0]
                    z = abs(now[0] - before[0]) / math.hypot(now[1], before[1])
                    cells.append(f"{pct:+.2f} %, {z:.1f}")
            print(f"| {g:g} | {dt:g} | {args.phases} | {v[0]:.3f} | {v[1]:.3f} | {cells[0]} |"
                  f" {h[0]:.3f} | {h[1]:.3f} | {cells[1]} |")
            prev = (v, h)
    print(f"\nwall time {time.monotonic() - t0:.0f} s")


if __name__ == "__main__":
    main()
