"""The course benchmark of docs/planning.md (issue 24): a step ahead, a goal beyond it.

Run: python benchmarks/plan_course.py [--seeds 20] [--first-seed 0] [--heights 0.03 0.01]
     [--workers 1] [--max-wall S] [--no-landing-control]
     [--rough-rms 0.001 [--rough-correlation-length 0.01]]
     [--hop-landing auto|tangent|body-width] [--no-stall-hops] [--no-reprobe]
     [--no-micro-hops] [--no-class-prior] [--hop-choice band|band-escape|two-sd]

The hopping preset at 1.25e-3 G on flat ground with a step of each height whose face is
0.3 m ahead of the start's CoM, goal 0.6 m beyond the face (0.9 m from the start).
For each height and seed (the executed run's initial eccentric phase) it runs the
terrain-aware planner (time-minimal) and its three baselines (bimodal.planning.
terrain_plan.MODES): crawl-only, hop-only, scripted. The planner's hops land with the
landing controller (planning/landing.py; ``--no-landing-control``: without it, the ramp and
the brake as the baselines' hops), upright on the ground's tangent under the CoM on flat
ground and on its line over the body's width on rough ground (``--hop-landing``, default
``auto``: terrain_plan.HOP_LANDINGS); its crawls hop out of a stall (planning/stall.py's
rule; ``--no-stall-hops``: a stalled trip ends, as before), and where no stall hop fits
the map's micro-hopping drives join its crawls (``--no-micro-hops``: not); it probes the
obstacle's hops again from the state reached where that is not a probed take-off gap or the
ground is rough (planning/course_hops.py; ``--no-reprobe``: not); on rough ground its stall
hops' spread is pooled with their probes from rest on the class grounds
(stall.class_hop_probes; ``--no-class-prior``: not); the stall hops and the re-probed
obstacle hop are chosen by ``--hop-choice`` (planning/hop_choice.py: weighed against the 5 %
band, or mean + 2 sd short of the goal; default its DEFAULT_HOP_CHOICE). Success: within 5 % of
the distance (45 mm) and not tipped over. Prints a markdown table (its first line the measured
marker of tests/test_doc_tables.py), then the wall time.

With ``--rough-rms R`` the step stands on rough ground instead (docs/planning.md, "The
course on rough ground"): for trip seed K the ground is the rough profile of RMS R and the
correlation length given (terrain.seed = K, extent and correlation as docs/terrain.md's
rough kind) with the step added (model/terrain.rough_with_step), written as a
``kind = "profile"`` CSV in a temporary folder; every seed runs on its own ground, its
analysis (obstacles, probes) made on it, and the crawl map is the rough class map of
(R, correlation length) (surrogate.class_map_inputs: built on the realizations
CLASS_SEEDS, which no trip runs on). The trip seed is also the executed run's phase seed.

Where the planner's analysis finds no obstacle that crawling cannot pass with every
force of the crawl map, its plan is the crawl-only MDP with the same map and nothing
removed, so its trips are those of crawl-only (without stall hops, ``--no-stall-hops``);
they are not run twice (the table says so).
"""

from __future__ import annotations

import argparse
import math
import sys
import time

from measured import marker

DISTANCE = 0.9
STEP_X = 0.3
ROUGH_L = 0.01
"""Default correlation length of --rough-rms ground (m): the rough kind's (docs/terrain.md)."""


def sd(v) -> float:
    import numpy as np

    return float(np.std(v, ddof=1)) if len(v) > 1 else math.nan


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:   # one line, not the usage and the message
        sys.exit(f"plan_course.py: {message}")


def _check(args: argparse.Namespace) -> None:
    """One-line errors for bad options, before any work."""
    def bad(name: str, v: object, allowed: str) -> None:
        sys.exit(f"plan_course.py: {name} = {v!r} is out of range: must be {allowed}")

    if args.seeds < 1:
        bad("--seeds", args.seeds, ">= 1")
    if args.first_seed < 0:
        bad("--first-seed", args.first_seed, ">= 0")
    for H in args.heights:
        if not (math.isfinite(H) and 0.0 < abs(H) <= 0.5):
            bad("--heights", H, "nonzero, -0.5 to 0.5 (m)")
    if not (math.isfinite(args.rough_rms) and 0.0 <= args.rough_rms <= 0.02):
        bad("--rough-rms", args.rough_rms, "0 (flat ground) to 0.02 (m)")
    L = args.rough_correlation_length
    if L is not None:
        if not (math.isfinite(L) and 2.0e-4 <= L <= 1.0):
            bad("--rough-correlation-length", L, "2e-4 to 1 (m)")
        if args.rough_rms == 0.0:
            sys.exit("plan_course.py: --rough-correlation-length = "
                     f"{L!r} needs --rough-rms > 0 (the course is on flat ground without it)")


def main() -> None:
    ap = _Parser()
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--first-seed", type=int, default=0,
                    help="the seeds run are first-seed .. first-seed + seeds - 1")
    ap.add_argument("--heights", type=float, nargs="+", default=[0.03, 0.01],
                    help="step heights (m), space-separated")
    ap.add_argument("--workers", type=int, default=1, help="processes building the map")
    ap.add_argument("--max-wall", type=float, default=0.0,
                    help="start no new seed after this many s (0: no limit); the marker"
                         " then names the seeds run")
    ap.add_argument("--no-landing-control", action="store_true",
                    help="the planner's hops without the landing controller")
    ap.add_argument("--rough-rms", type=float, default=0.0,
                    help="RMS height (m) of rough ground under the course, terrain seed ="
                         " the trip's seed (0: flat ground)")
    ap.add_argument("--rough-correlation-length", type=float, default=None,
                    help=f"its correlation length (m; default {ROUGH_L:g}, the rough kind's)")
    ap.add_argument("--hop-landing", default="auto",
                    choices=("auto", "tangent", "body-width"),
                    help="where the planner's controlled hops land upright (auto: on the"
                         " body-width line on rough ground, the tangent elsewhere)")
    ap.add_argument("--no-stall-hops", action="store_true",
                    help="the planner's crawls do not hop out of a stall (a stalled trip ends)")
    ap.add_argument("--no-reprobe", action="store_true",
                    help="the planner takes the obstacle's flat-step probed hop from wherever it"
                         " is (not probed again from the state reached)")
    ap.add_argument("--no-class-prior", action="store_true",
                    help="on rough ground the stall hops' spread is not pooled with their probes"
                         " from rest on the crawl map's class grounds")
    ap.add_argument("--no-micro-hops", action="store_true",
                    help="after a stall no stall hop fits, the planner's crawls keep to the"
                         " map's crawling drives (not its micro-hopping ones)")
    from bimodal.planning.hop_choice import HOP_CHOICES

    ap.add_argument("--hop-choice", choices=HOP_CHOICES, default=None,
                    help="how the stall hops and the re-probed obstacle hop are chosen"
                         " (planning/hop_choice.py; default its DEFAULT_HOP_CHOICE)")
    args = ap.parse_args()
    _check(args)

    import tempfile
    from pathlib import Path

    from bimodal import hopping_preset
    from bimodal.model.params import Terrain
    from bimodal.model.terrain import rough_with_step, write_profile_csv
    from bimodal.planning import load_or_build
    from bimodal.planning.hop_choice import DEFAULT_HOP_CHOICE
    from bimodal.planning.surrogate import class_map_inputs, tipped_over
    from bimodal.planning.terrain_plan import MODES, analyse_course, ground_class, run_course

    landing = not args.no_landing_control
    choice = DEFAULT_HOP_CHOICE if args.hop_choice is None else args.hop_choice
    stall_hops = not args.no_stall_hops
    heights = list(args.heights)
    rms = args.rough_rms
    ell = ROUGH_L if args.rough_correlation_length is None else args.rough_correlation_length
    t_start = time.perf_counter()
    tmp = tempfile.TemporaryDirectory(prefix="plan-course-")
    base = hopping_preset()

    def course_config(H: float, seed: int):
        if rms == 0.0:
            return base.replace(**{"terrain.kind": "step", "terrain.step_height": H,
                                   "terrain.step_x": STEP_X})
        t = Terrain(kind="rough", rms=rms, correlation_length=ell, seed=seed)
        x, y = rough_with_step(t, H, STEP_X)
        path = Path(tmp.name) / f"course-{H:g}-{seed}.csv"
        write_profile_csv(path, x, y)
        return base.replace(**{"terrain.kind": "profile", "terrain.file": str(path)})

    if rms == 0.0:
        def crawl_map(cfg):
            return load_or_build(ground_class(cfg), max_workers=args.workers)
    else:
        rough = base.replace(**{"terrain.kind": "rough", "terrain.rms": rms,
                                "terrain.correlation_length": ell})
        s_rough = load_or_build(*class_map_inputs(rough), max_workers=args.workers)
        print(f"class map {s_rough.source} ({time.perf_counter() - t_start:.0f} s)",
              file=sys.stderr, flush=True)

        def crawl_map(cfg):
            return s_rough

    notes: list[str] = []
    analyses: dict[float, list] = {H: [] for H in heights}

    def analyse(H: float, seed: int):
        """The course of height H for a trip seed, and whether the planner's trips are
        crawl-only's (every obstacle passable with every force of the map)."""
        cfg = course_config(H, seed)
        s = crawl_map(cfg)
        course = analyse_course(cfg, DISTANCE, s, "time", landing=landing,
                                hop_landing=args.hop_landing)
        same = not stall_hops and all(o.passable and len(o.crawl_forces) == len(s.grid.forces)
                                      for o in course.obstacles)
        analyses[H].append((seed, course, same))
        return course, same

    def describe(H: float, o, same: bool) -> str:
        if o.passable:
            return (f"{H * 1e3:g} mm: crawling clears the step with every force of"
                    " the map in every probe; the planner crawls across (its trips"
                    " are crawl-only's)" if same else
                    f"{H * 1e3:g} mm: crawling clears the step with"
                    f" {', '.join(f'{f:g}' for f in o.crawl_forces)} N")
        if o.hop is not None:
            h = o.hop
            return (f"{H * 1e3:g} mm: no force of the map crawls over it; the planner"
                    f" hops {h.F_Md:g} N, {h.T_Md * 1e3:g} mN m from a"
                    f" {h.gap * 1e3:g} mm gap"
                    f"{' with the landing controller' if landing else ''}, which"
                    f" cleared it upright in {h.p_success:.0%} of the probe's phases")
        return f"{H * 1e3:g} mm: no force crawls over it and no probed hop clears it"

    courses = {}
    if rms == 0.0:
        for H in heights:
            course, same = analyse(H, 0)
            courses[H] = (course, same)
            notes += [describe(H, o, same) for o in course.obstacles]
            print(f"{H * 1e3:g} mm analysed ({time.perf_counter() - t_start:.0f} s)",
                  file=sys.stderr, flush=True)
    done: dict = {(H, m): [] for H in heights for m in MODES}
    seeds = 0
    for seed in range(args.first_seed, args.first_seed + args.seeds):
        if args.max_wall and time.perf_counter() - t_start > args.max_wall:
            break
        for H in heights:
            if rms == 0.0:
                course, same = courses[H]
            else:
                course, same = analyse(H, seed)
                print(f"{H * 1e3:g} mm seed {seed} analysed: " + "; ".join(
                    f"face {o.x:.4f} m, rise {o.rise * 1e3:.2f} mm, probed as"
                    f" {o.height * 1e3:g} mm: " + describe(H, o, same).split(": ", 1)[1]
                    for o in course.obstacles) + f" [{time.perf_counter() - t_start:.0f} s]",
                    file=sys.stderr, flush=True)
            for mode in MODES:
                if mode == "planned" and same:
                    continue
                r = run_course(course, mode=mode, minimize="time", tolerance=2e-3, seed=seed,
                               stall_hops=stall_hops, reprobe=not args.no_reprobe,
                               micro_hops=not args.no_micro_hops,
                               class_prior=not args.no_class_prior, hop_choice=choice)
                tipped = r.status == "tipped" or tipped_over(r.result.data["theta"].values[-1])
                ok = (not tipped) and abs(r.reached_m - DISTANCE) <= 0.05 * DISTANCE
                done[(H, mode)].append((ok, tipped, r))
                hops = [g for g in r.segments if g.kind == "hop"]
                face = next((o.x for o in course.obstacles), math.nan)
                x0 = course.x0 + DISTANCE
                print(f"{H * 1e3:g} mm {mode} seed {seed}: reached {r.reached_m:.4f} m,"
                      f" {r.status}{' (tipped)' if tipped else ''}, {r.time_s:.0f} s,"
                      f" {r.energy_J:.3f} J, {len(r.segments)} segments"
                      + "".join(f"; hop {g.F_Md:g} N {g.T_Md * 1e3:g} mN m from CoM"
                                f" {(x0 - g.remaining_m - g.advanced_m - face) * 1e3:+.0f} mm"
                                f" of the face, {g.advanced_m * 1e3:.0f} mm" for g in hops)
                      + (f"; {len(r.stalls)} stalls, {sum(st['taken'] for st in r.stalls)}"
                         " hopped out" if r.stalls else "")
                      + (f"; obstacle hop probed again {len(r.reprobes)}x" if r.reprobes
                         else "")
                      + f" [{time.perf_counter() - t_start:.0f} s]", file=sys.stderr, flush=True)
            if same:
                done[(H, "planned")] = done[(H, "crawl-only")]
        seeds += 1
    rows = [(H, m, done[(H, m)]) for H in heights for m in MODES]
    hs = " ".join(f"{h:g}" for h in heights)
    flag = "" if landing else " --no-landing-control"
    if args.hop_landing != "auto":
        flag += f" --hop-landing {args.hop_landing}"
    if not stall_hops:
        flag += " --no-stall-hops"
    if args.no_reprobe:
        flag += " --no-reprobe"
    if args.no_micro_hops:
        flag += " --no-micro-hops"
    if args.no_class_prior:
        flag += " --no-class-prior"
    if choice != DEFAULT_HOP_CHOICE:
        flag += f" --hop-choice {choice}"
    if rms:
        flag += f" --rough-rms {rms:g}"
        if args.rough_correlation_length is not None:
            flag += f" --rough-correlation-length {ell:g}"
    first = f" --first-seed {args.first_seed}" if args.first_seed else ""
    print(marker(f"plan_course.py --seeds {seeds}{first} --heights {hs}{flag}"))
    print("| step | policy | success | tipped | error (mm), median [min, max] | time (s),"
          " mean ± sd | energy (J), mean ± sd | hops per trip |")
    print("|---|---|---|---|---|---|---|---|")
    import numpy as np

    ground = f" on {rms * 1e3:g} mm RMS" if rms else ""
    for H, mode, res in rows:
        n = len(res)
        err = np.array([(r.reached_m - DISTANCE) * 1e3 for _, _, r in res])
        t = np.array([r.time_s for _, _, r in res])
        e = np.array([r.energy_J for _, _, r in res])
        hops = np.mean([sum(s.kind == "hop" for s in r.segments) for _, _, r in res])
        print(f"| {H * 1e3:g} mm{ground} | {mode} | {sum(o for o, _, _ in res)}/{n} |"
              f" {sum(tp for _, tp, _ in res)}/{n} | {np.median(err):+.0f} [{err.min():+.0f},"
              f" {err.max():+.0f}] | {t.mean():.0f} ± {sd(t):.0f} | {e.mean():.2f} ± {sd(e):.2f} |"
              f" {hops:.1f} |")
    print()
    if rms:
        for H in heights:
            runs = analyses[H][:seeds]
            obs = [o for _, c, _ in runs for o in c.obstacles]
            counts = {}
            for _, c, same in runs:
                for o in c.obstacles:
                    d = describe(H, o, same).split(": ", 1)[1]
                    counts[d] = counts.get(d, 0) + 1
            n_obs = sorted({len(c.obstacles) for _, c, _ in runs})
            if obs:
                notes.append(f"{H * 1e3:g} mm: obstacles found per seed {n_obs}; faces at"
                             f" {min(o.x for o in obs):.4f}-{max(o.x for o in obs):.4f} m,"
                             f" rise {min(o.rise for o in obs) * 1e3:.2f}-"
                             f"{max(o.rise for o in obs) * 1e3:.2f} mm, probed as"
                             f" {', '.join(sorted({f'{o.height * 1e3:g}' for o in obs}))} mm")
            notes += [f"{H * 1e3:g} mm, {k} of {len(runs)} seeds: {d}" for d, k in counts.items()]
    for H, mode, res in rows:
        st = {}
        for _, tp, r in res:
            k = r.status + (" (tipped)" if tp and r.status != "tipped" else "")
            st[k] = st.get(k, 0) + 1
        notes.append(f"{H * 1e3:g} mm {mode}: " + ", ".join(f"{k} {v}" for k, v in
                                                          sorted(st.items())))
    for n in notes:
        print(f"- {n}")
    tmp.cleanup()
    print(f"\nwall time {time.perf_counter() - t_start:.0f} s")


if __name__ == "__main__":
    main()
