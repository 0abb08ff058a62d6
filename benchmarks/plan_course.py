"""The course benchmark of docs/planning.md (issue 24): a step ahead, a goal beyond it.

Run: python benchmarks/plan_course.py [--seeds 20] [--heights 0.03 0.01] [--workers 1]
     [--max-wall S] [--no-landing-control]

The hopping preset at 1.25e-3 G on flat ground with a step of each height whose face is
0.3 m ahead of the start's CoM, goal 0.6 m beyond the face (0.9 m from the start).
For each height and seed (the executed run's initial eccentric phase) it runs the
terrain-aware planner (time-minimal) and its three baselines (bimodal.planning.
terrain_plan.MODES): crawl-only, hop-only, scripted. The planner's hops land with the
landing controller (planning/landing.py; ``--no-landing-control``: without it, the ramp and
the brake as the baselines' hops). Success: within 5 % of the distance
(45 mm) and not tipped over. Prints a markdown table (its first line the measured
marker of tests/test_doc_tables.py), then the wall time.

Where the planner's analysis finds no obstacle that crawling cannot pass with every
force of the crawl map, its plan is the crawl-only MDP with the same map and nothing
removed, so its trips are those of crawl-only; they are not run twice (the table says so).
"""

from __future__ import annotations

import argparse
import math
import sys
import time

DISTANCE = 0.9
STEP_X = 0.3


def sd(v) -> float:
    import numpy as np

    return float(np.std(v, ddof=1)) if len(v) > 1 else math.nan


def main() -> None:
    from bimodal import hopping_preset
    from bimodal.core import source_digest
    from bimodal.model.params import presets_digest
    from bimodal.planning import load_or_build
    from bimodal.planning.surrogate import tipped_over
    from bimodal.planning.terrain_plan import MODES, analyse_course, ground_class, run_course

    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--heights", type=float, nargs="+", default=[0.03, 0.01],
                    help="step heights (m), space-separated")
    ap.add_argument("--workers", type=int, default=1, help="processes building the map")
    ap.add_argument("--max-wall", type=float, default=0.0,
                    help="start no new seed after this many s (0: no limit); the marker"
                         " then names the seeds run")
    ap.add_argument("--no-landing-control", action="store_true",
                    help="the planner's hops without the landing controller")
    args = ap.parse_args()
    landing = not args.no_landing_control
    heights = list(args.heights)
    t_start = time.perf_counter()
    notes = []
    courses = {}
    for H in heights:
        cfg = hopping_preset().replace(**{"terrain.kind": "step", "terrain.step_height": H,
                                          "terrain.step_x": STEP_X})
        s = load_or_build(ground_class(cfg), max_workers=args.workers)
        course = analyse_course(cfg, DISTANCE, s, "time", landing=landing)
        same = all(o.passable and len(o.crawl_forces) == len(s.grid.forces)
                   for o in course.obstacles)
        courses[H] = (course, same)
        for o in course.obstacles:
            if o.passable:
                notes.append(f"{H * 1e3:g} mm: crawling clears the step with every force of"
                             " the map in every probe; the planner crawls across (its trips"
                             " are crawl-only's)" if same else
                             f"{H * 1e3:g} mm: crawling clears the step with"
                             f" {', '.join(f'{f:g}' for f in o.crawl_forces)} N")
            elif o.hop is not None:
                h = o.hop
                notes.append(f"{H * 1e3:g} mm: no force of the map crawls over it; the planner"
                             f" hops {h.F_Md:g} N, {h.T_Md * 1e3:g} mN m from a"
                             f" {h.gap * 1e3:g} mm gap"
                             f"{' with the landing controller' if landing else ''}, which"
                             f" cleared it upright in {h.p_success:.0%} of the probe's phases")
        print(f"{H * 1e3:g} mm analysed ({time.perf_counter() - t_start:.0f} s)",
              file=sys.stderr, flush=True)
    done: dict = {(H, m): [] for H in heights for m in MODES}
    seeds = 0
    for seed in range(args.seeds):
        if args.max_wall and time.perf_counter() - t_start > args.max_wall:
            break
        for H in heights:
            course, same = courses[H]
            for mode in MODES:
                if mode == "planned" and same:
                    continue
                r = run_course(course, mode=mode, minimize="time", tolerance=2e-3, seed=seed)
                tipped = r.status == "tipped" or tipped_over(r.result.data["theta"].values[-1])
                ok = (not tipped) and abs(r.reached_m - DISTANCE) <= 0.05 * DISTANCE
                done[(H, mode)].append((ok, tipped, r))
                print(f"{H * 1e3:g} mm {mode} seed {seed}: reached {r.reached_m:.4f} m,"
                      f" {r.status}, {r.time_s:.0f} s, {r.energy_J:.3f} J,"
                      f" {len(r.segments)} segments"
                      f" [{time.perf_counter() - t_start:.0f} s]", file=sys.stderr, flush=True)
            if same:
                done[(H, "planned")] = done[(H, "crawl-only")]
        seeds += 1
    rows = [(H, m, done[(H, m)]) for H in heights for m in MODES]
    hs = " ".join(f"{h:g}" for h in heights)
    flag = "" if landing else " --no-landing-control"
    print(f"<!-- measured: benchmarks/plan_course.py --seeds {seeds} --heights {hs}{flag},"
          f" core sha256 {source_digest()[:12]}, presets sha256"
          f" {presets_digest()[:12]} -->")
    print("| step | policy | success | tipped | error (mm), median [min, max] | time (s),"
          " mean ± sd | energy (J), mean ± sd | hops per trip |")
    print("|---|---|---|---|---|---|---|---|")
    import numpy as np

    for H, mode, res in rows:
        n = len(res)
        err = np.array([(r.reached_m - DISTANCE) * 1e3 for _, _, r in res])
        t = np.array([r.time_s for _, _, r in res])
        e = np.array([r.energy_J for _, _, r in res])
        hops = np.mean([sum(s.kind == "hop" for s in r.segments) for _, _, r in res])
        print(f"| {H * 1e3:g} mm | {mode} | {sum(o for o, _, _ in res)}/{n} |"
              f" {sum(tp for _, tp, _ in res)}/{n} | {np.median(err):+.0f} [{err.min():+.0f},"
              f" {err.max():+.0f}] | {t.mean():.0f} ± {sd(t):.0f} | {e.mean():.2f} ± {sd(e):.2f} |"
              f" {hops:.1f} |")
    print()
    for n in notes:
        print(f"- {n}")
    print(f"\nwall time {time.perf_counter() - t_start:.0f} s")


if __name__ == "__main__":
    main()
