"""The planner's numbers for docs/planning.md: targets, objectives, seeds, naive policies.

Run: python benchmarks/bench_plan.py [--seeds 3] [--workers 2]
Builds (or loads from the cache) the default planning map of the hopping preset at
1.25e-3 G, then prints one line per run and the timings.
"""

import argparse
import time


def main() -> None:
    from bimodal import hopping_preset
    from bimodal.planning import Policy, load_or_build, naive_crawl, naive_hop, run_closed_loop
    from bimodal.planning.executor import summary_row

    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--workers", type=int, default=2, help="processes building the map")
    args = ap.parse_args()
    t0 = time.perf_counter()
    s = load_or_build(hopping_preset(), max_workers=args.workers)
    print(f"map: {s.source} ({time.perf_counter() - t0:.1f} s to load or build)")
    fmt = ("{policy:12s} {minimize:6s} seed {seed}: reached {reached_m:.4f} m (error"
           " {err:+7.2f} mm) in {time_s:6.1f} s, {energy_J:.4f} J, {segments:2d} segments,"
           " {hops} hops, {status}")
    for dist in (1.0, 0.05):
        print(f"--- target {dist} m, tolerance 2 mm")
        for seed in range(args.seeds):
            for obj in ("time", "energy"):
                t = time.perf_counter()
                pol = Policy(s, dist, obj, 2e-3)
                res = run_closed_loop(pol, dist, seed=seed)
                row = summary_row(res)
                print(fmt.format(seed=seed, err=row["error_m"] * 1e3, **row)
                      + f"  [{time.perf_counter() - t:.1f} s wall]")
            for name, res in (
                    ("crawl T=min", naive_crawl(s, dist, 2e-3, seed=seed)),
                    ("hop", naive_hop(s, dist, 2e-3, seed=seed))):
                row = summary_row(res)
                row["policy"] = "naive " + name
                print(fmt.format(seed=seed, err=row["error_m"] * 1e3, **row))
            # the naive crawl with the other gentle ramp torque of the map
            alt = naive_crawl(s, dist, 2e-3, seed=seed, torque=s.grid.torques[1])
            row = summary_row(alt)
            row["policy"] = f"naive crawl T={s.grid.torques[1]:g}"
            print(fmt.format(seed=seed, err=row["error_m"] * 1e3, **row))


if __name__ == "__main__":
    main()
