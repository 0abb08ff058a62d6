"""The flat-ground planner table of docs/planning.md: targets, objectives, seeds, forecasts.

Run: python benchmarks/bench_plan.py [--targets 1.0:5 0.05:10] [--first-seed 0]
     [--tail ensemble|gauss] [--naive] [--no-learn] [--workers 1]

Builds (or loads from the cache) the default planning map of the hopping preset at
1.25e-3 G, then runs the planner in closed loop (time- and energy-minimal, tolerance
2 mm) toward each target from the seeds first-seed ... first-seed + N - 1 (the executed
run's initial eccentric phase; a target written D:N runs N seeds, a bare D the
``--seeds`` default). ``--tail`` picks the outcome model (planning/planner.py TAILS:
``gauss``, the planner before issue 24's tail model). ``--no-learn``: the closed loop
without the corrections learnt from its executed segments (``run_closed_loop``'s
``learn``). ``--naive`` adds the naive
policies (always crawl at 8 N with the 1.5 and the 3 mN m ramp; always hop at 20 mN m).
Prints one line per run on stderr, then a markdown table whose first line is the
measured marker of tests/test_doc_tables.py. The forecast columns: the mean over the
runs of the predicted probability of arriving within the tolerance (planning/
forecast.py, the plan each trip starts with), and how many runs ended inside their
forecast's 90 % interval of the arrival error.
"""

from __future__ import annotations

import argparse
import math
import sys
import time

from measured import marker


def _targets(items: list[str], default: int) -> list[tuple[float, int]]:
    out = []
    for it in items:
        d, _, n = it.partition(":")
        out.append((float(d), int(n) if n else default))
    return out


def _sd(v) -> float:
    import numpy as np

    return float(np.std(v, ddof=1)) if len(v) > 1 else math.nan


def main() -> None:
    import numpy as np

    from bimodal import hopping_preset
    from bimodal.planning import Policy, load_or_build, naive_crawl, naive_hop, run_closed_loop
    from bimodal.planning.planner import TAILS

    ap = argparse.ArgumentParser()
    ap.add_argument("--targets", nargs="+", default=["1.0:5", "0.05:10"],
                    help="target distances (m), each D or D:N (N seeds)")
    ap.add_argument("--seeds", type=int, default=10, help="seeds of a target given as D")
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--tail", choices=TAILS, default="ensemble")
    ap.add_argument("--objectives", nargs="*", default=["time", "energy"],
                    help="planner objectives (none: only the naive policies)")
    ap.add_argument("--naive", action="store_true", help="also the naive policies")
    ap.add_argument("--no-learn", action="store_true",
                    help="the closed loop without the corrections learnt from its segments")
    ap.add_argument("--workers", type=int, default=1, help="processes building the map")
    args = ap.parse_args()
    targets = _targets(args.targets, args.seeds)
    t0 = time.perf_counter()
    s = load_or_build(hopping_preset(), max_workers=args.workers)
    print(f"map: {s.source} ({time.perf_counter() - t0:.1f} s to load or build)",
          file=sys.stderr, flush=True)
    rows = []
    for dist, n in targets:
        seeds = range(args.first_seed, args.first_seed + n)
        runs: dict[str, list] = {}
        for seed in seeds:
            for obj in args.objectives:
                t = time.perf_counter()
                res = run_closed_loop(Policy(s, dist, obj, 2e-3, tail=args.tail), dist,
                                      seed=seed, learn=not args.no_learn)
                runs.setdefault(f"planned, {obj}-minimal", []).append(res)
                fc = res.forecast
                print(f"{dist:g} m {obj} seed {seed}: error {res.error_m * 1e3:+.2f} mm,"
                      f" {res.status}, {res.time_s:.1f} s, {res.energy_J:.4f} J,"
                      f" {len(res.segments)} segments; forecast P(arrive) {fc.p_reached:.3f},"
                      f" 90 % [{fc.error_m[0] * 1e3:+.2f}, {fc.error_m[-1] * 1e3:+.2f}] mm"
                      f" [{time.perf_counter() - t:.1f} s wall]", file=sys.stderr, flush=True)
                for g in res.segments:
                    print(f"    {g.kind} F {g.F_Md:g} N, T {g.T_Md * 1e3:g} mN m, drive"
                          f" {g.t_brake:.3f} s: predicted {g.predicted_m * 1e3:.2f} +-"
                          f" {g.predicted_sd_m * 1e3:.2f} mm, moved {g.advanced_m * 1e3:.2f} mm",
                          file=sys.stderr)
            if args.naive:
                for name, res in (
                        ("naive crawl, 8 N, 1.5 mN m", naive_crawl(s, dist, 2e-3, seed=seed)),
                        ("naive crawl, 8 N, 3 mN m",
                         naive_crawl(s, dist, 2e-3, seed=seed, torque=s.grid.torques[1])),
                        ("naive hop, 20 mN m", naive_hop(s, dist, 2e-3, seed=seed))):
                    runs.setdefault(name, []).append(res)
                    print(f"{dist:g} m {name} seed {seed}: error {res.error_m * 1e3:+.1f} mm,"
                          f" {res.status}", file=sys.stderr, flush=True)
        for name, rs in runs.items():
            rows.append((dist, name, rs))
    tg = " ".join(f"{d:g}:{n}" for d, n in targets)
    extra = (f" --first-seed {args.first_seed}" if args.first_seed else "") + \
        (f" --tail {args.tail}" if args.tail != "ensemble" else "") + \
        (" --naive" if args.naive else "") + \
        (" --no-learn" if args.no_learn else "") + \
        (f" --objectives{''.join(' ' + o for o in args.objectives)}"
         if args.objectives != ["time", "energy"] else "")
    print(marker(f"bench_plan.py --targets {tg}{extra}"))
    print("| target | policy | seeds | within 2 mm | within 5 % | error (mm), median [min, max]"
          " | time (s), mean ± sd | energy (J), mean ± sd | segments | forecast P(within 2 mm)"
          " | in forecast's 90 % interval |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for dist, name, rs in rows:
        n = len(rs)
        err = np.array([r.error_m * 1e3 for r in rs])
        tt = np.array([r.time_s for r in rs])
        e = np.array([r.energy_J for r in rs])
        seg = np.mean([len(r.segments) for r in rs])
        ok = sum(r.status == "reached" for r in rs)
        five = sum(abs(r.error_m) <= 0.05 * dist and r.status != "tipped" for r in rs)
        if rs[0].forecast is not None:
            pf = f"{np.mean([r.forecast.p_reached for r in rs]):.3f}"
            cov = sum(r.forecast.error_m[0] <= r.error_m <= r.forecast.error_m[-1]
                      for r in rs)
            cv = f"{cov}/{n}"
        else:
            pf = cv = "-"
        etxt = (f"{np.median(err):+.2f} [{err.min():+.2f}, {err.max():+.2f}]" if dist < 0.2
                else f"{np.median(err):+.1f} [{err.min():+.1f}, {err.max():+.1f}]")
        print(f"| {dist:g} m | {name} | {args.first_seed}-{args.first_seed + n - 1} | {ok}/{n} |"
              f" {five}/{n} | {etxt} | {tt.mean():.1f} ± {_sd(tt):.1f} |"
              f" {e.mean():.4f} ± {_sd(e):.4f} | {seg:.1f} | {pf} | {cv} |")
    print(f"\nwall time {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
