"""The course trip's forecast against its outcome (issue 24; docs/planning.md, "The
predicted arrival of a course").

Run: python benchmarks/course_forecast.py [--seeds 20] [--heights 0.03 0.01]
     [--rough-rms 0.001] [--no-learn] [--hop-choice band|band-escape|two-sd] [--workers 1]

The course of benchmarks/plan_course.py (the hopping preset at 1.25e-3 G, a step whose
face is 0.3 m ahead, goal 0.9 m, time-minimal, tolerance 2 mm), the planner only: before
each trip the arrival forecast of the plan it starts with
(planning/course_forecast.py, 4,000 samples), then the trip (seed = the executed run's
initial eccentric phase). On flat ground every seed has the same course and forecast; on
rough ground (``--rough-rms``: the ground of terrain seed = trip seed with the step on
it, the class map of that RMS) each seed its own. ``--no-learn``: the trips without the
corrections learnt from their executed crawls (run_course's ``learn``); ``--hop-choice``
the stall hops' and re-probes' choice (planning/hop_choice.py; default its default).
Success: within 5 % of the distance and upright. Prints one line per trip on stderr, then
a markdown table whose first line is the measured marker of tests/test_doc_tables.py.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np
from measured import marker

DISTANCE = 0.9
STEP_X = 0.3
ROUGH_L = 0.01


def main() -> None:
    import tempfile
    from pathlib import Path

    from bimodal import hopping_preset
    from bimodal.model.params import Terrain
    from bimodal.model.terrain import rough_with_step, write_profile_csv
    from bimodal.planning import load_or_build
    from bimodal.planning.surrogate import class_map_inputs, tipped_over
    from bimodal.planning.terrain_plan import analyse_course, ground_class, run_course

    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--heights", type=float, nargs="+", default=[0.03, 0.01])
    ap.add_argument("--rough-rms", type=float, default=0.0,
                    help="the step on rough ground of this RMS (m; 0: flat ground)")
    ap.add_argument("--no-learn", action="store_true",
                    help="trips without the corrections learnt from their executed crawls")
    ap.add_argument("--hop-choice", default=None,
                    help="how stall hops and re-probed hops are chosen (default: the default)")
    ap.add_argument("--workers", type=int, default=1, help="processes building a map")
    args = ap.parse_args()
    if not 1 <= args.seeds <= 1000:
        ap.error(f"--seeds = {args.seeds} is out of range: must be from 1 to 1000")
    if args.hop_choice is not None:
        from bimodal.planning.hop_choice import check_hop_choice

        check_hop_choice(args.hop_choice)
    if not 0.0 <= args.rough_rms <= 0.01:
        ap.error(f"--rough-rms = {args.rough_rms} is out of range: must be from 0 to 0.01 m")
    t0 = time.perf_counter()
    tmp = tempfile.TemporaryDirectory(prefix="course-forecast-")
    base = hopping_preset()
    rms = args.rough_rms
    s_rough = None
    if rms:
        rough = base.replace(**{"terrain.kind": "rough", "terrain.rms": rms,
                                "terrain.correlation_length": ROUGH_L})
        s_rough = load_or_build(*class_map_inputs(rough), max_workers=args.workers)

    def course_of(H: float, seed: int):
        if not rms:
            cfg = base.replace(**{"terrain.kind": "step", "terrain.step_height": H,
                                  "terrain.step_x": STEP_X})
            return analyse_course(cfg, DISTANCE, load_or_build(ground_class(cfg),
                                                               max_workers=args.workers),
                                  "time")
        x, y = rough_with_step(Terrain(kind="rough", rms=rms, correlation_length=ROUGH_L,
                                       seed=seed), H, STEP_X)
        path = Path(tmp.name) / f"course-{H:g}-{seed}.csv"
        write_profile_csv(path, x, y)
        cfg = base.replace(**{"terrain.kind": "profile", "terrain.file": str(path)})
        return analyse_course(cfg, DISTANCE, s_rough, "time")

    band = 0.05 * DISTANCE
    rows = []
    for H in args.heights:
        flat_course = None if rms else course_of(H, 0)
        out = []
        for seed in range(args.seeds):
            course = flat_course or course_of(H, seed)
            r = run_course(course, mode="planned", minimize="time", tolerance=2e-3, seed=seed,
                           learn=not args.no_learn, hop_choice=args.hop_choice)
            fc = r.forecast
            tipped = r.status == "tipped" or tipped_over(r.result.data["theta"].values[-1])
            lo, hi = fc.interval()
            err = r.reached_m - DISTANCE
            out.append((fc, err, tipped, not tipped and abs(err) <= band,
                        not tipped and abs(err) <= 2e-3, lo <= err <= hi and not tipped,
                        r.time_s, r.energy_J, len(r.segments)))
            print(f"{H * 1e3:g} mm seed {seed}: error {err * 1e3:+.1f} mm, {r.status},"
                  f" forecast P(within 5 %) {fc.p_within_band:.3f}, P(tipped) {fc.p_tipped:.3f},"
                  f" 90 % [{lo * 1e3:+.1f}, {hi * 1e3:+.1f}] mm [{time.perf_counter() - t0:.0f} s]",
                  file=sys.stderr, flush=True)
        rows.append((H, out))
    ground = (f" --rough-rms {rms:g}" if rms else "") + (" --no-learn" if args.no_learn else "") + (
        f" --hop-choice {args.hop_choice}" if args.hop_choice else "")
    hs = " ".join(f"{h:g}" for h in args.heights)
    print(marker(f"course_forecast.py --seeds {args.seeds} --heights {hs}{ground}"))
    print("| step | trips | forecast P(within 5 %), mean | within 5 % | forecast P(within 2 mm),"
          " mean | within 2 mm | forecast P(tipped), mean | tipped | forecast 90 % interval"
          " (mm), median of the trips' | error in its 90 % interval | time (s), mean ± sd |"
          " energy (J), mean ± sd | segments, mean |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    on = f" on {rms * 1e3:g} mm RMS" if rms else ""
    for H, out in rows:
        n = len(out)
        fcs = [o[0] for o in out]
        lo = np.median([f.interval()[0] for f in fcs]) * 1e3
        hi = np.median([f.interval()[1] for f in fcs]) * 1e3
        print(f"| {H * 1e3:g} mm{on} | {n} | {np.mean([f.p_within_band for f in fcs]):.3f} |"
              f" {sum(o[3] for o in out)}/{n} | {np.mean([f.p_reached for f in fcs]):.3f} |"
              f" {sum(o[4] for o in out)}/{n} | {np.mean([f.p_tipped for f in fcs]):.3f} |"
              f" {sum(o[2] for o in out)}/{n} | [{lo:+.1f}, {hi:+.1f}] |"
              f" {sum(o[5] for o in out)}/{n} | {np.mean([o[6] for o in out]):.0f} ±"
              f" {np.std([o[6] for o in out], ddof=1) if n > 1 else 0.0:.0f} |"
              f" {np.mean([o[7] for o in out]):.2f} ±"
              f" {np.std([o[7] for o in out], ddof=1) if n > 1 else 0.0:.2f} |"
              f" {np.mean([o[8] for o in out]):.1f} |")
    print(f"\n{time.perf_counter() - t0:.0f} s of wall time", file=sys.stderr)


if __name__ == "__main__":
    main()
