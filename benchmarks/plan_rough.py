"""The rough-ground trip of docs/planning.md (issue 24): 1 m, time-minimal, several grounds.

Run: python benchmarks/plan_rough.py [--terrain-seeds 0 1 2] [--rms 0.002]
     [--correlation-length 0.01] [--distance 1.0] [--workers 1] [--no-stall-hops]
     [--hop-choice band|band-escape|two-sd]

The hopping preset at 1.25e-3 G on rough ground (``terrain.kind = "rough"``, the RMS
and correlation length given), one trip per terrain seed (``terrain.seed``; the
executed run's initial eccentric phase is seed 0), planned with the map of the terrain
class (surrogate.class_map_inputs: built once on the realizations CLASS_SEEDS, which no
trip here runs on) and executed in closed loop (planning/executor.py), tolerance 2 mm,
hopping out of stalls (planning/stall.py; on by default, as in ``run_closed_loop``;
``--no-stall-hops`` the trip without, the marker names either), the hop chosen by
``--hop-choice`` (planning/hop_choice.py; default its DEFAULT_HOP_CHOICE, the marker
names another).
Success: within 5 % of the distance and not tipped over.
This is ``bimodal plan --distance 1.0 --minimize time --set terrain.kind=rough --set
terrain.rms=0.002 --set terrain.correlation_length=0.01 --set terrain.seed=K``.
Prints one line per trip (and its segments) on stderr, then a markdown table whose first
line is the measured marker of tests/test_doc_tables.py.
"""

from __future__ import annotations

import argparse
import sys
import time

from measured import marker


def main() -> None:
    from bimodal import hopping_preset
    from bimodal.planning import Policy, load_or_build, run_closed_loop
    from bimodal.planning.hop_choice import DEFAULT_HOP_CHOICE, HOP_CHOICES
    from bimodal.planning.surrogate import class_map_inputs

    ap = argparse.ArgumentParser()
    ap.add_argument("--terrain-seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--rms", type=float, default=0.002)
    ap.add_argument("--correlation-length", type=float, default=0.01)
    ap.add_argument("--distance", type=float, default=1.0)
    ap.add_argument("--workers", type=int, default=1, help="processes building the map")
    ap.add_argument("--stall-hops", action=argparse.BooleanOptionalAction, default=True,
                    help="hop out of a stall (planning/stall.py; on by default, as in"
                         " run_closed_loop)")
    ap.add_argument("--hop-choice", choices=HOP_CHOICES, default=DEFAULT_HOP_CHOICE,
                    help="how a stall hop is chosen (planning/hop_choice.py)")
    args = ap.parse_args()
    t0 = time.perf_counter()
    base = hopping_preset().replace(**{"terrain.kind": "rough", "terrain.rms": args.rms,
                                       "terrain.correlation_length": args.correlation_length})
    s = load_or_build(*class_map_inputs(base), max_workers=args.workers)
    print(f"class map: {s.source} ({time.perf_counter() - t0:.0f} s to load or build)",
          file=sys.stderr, flush=True)
    rows = []
    for k in args.terrain_seeds:
        cfg = base.replace(**{"terrain.seed": k})
        t = time.perf_counter()
        res = run_closed_loop(Policy(s, args.distance, "time", 2e-3), args.distance, seed=0,
                              config=cfg, stall_hops=args.stall_hops,
                              hop_choice=args.hop_choice)
        fc = res.forecast
        print(f"terrain seed {k}: error {res.error_m * 1e3:+.1f} mm, {res.status},"
              f" {res.time_s:.0f} s, {res.energy_J:.3f} J, {len(res.segments)} segments"
              f" [{time.perf_counter() - t:.0f} s wall]", file=sys.stderr, flush=True)
        stalls = {st["segment"]: st for st in res.stalls}
        for g in res.segments:
            print(f"    {g.kind} F {g.F_Md:g} N, T {g.T_Md * 1e3:g} mN m, drive {g.t_brake:.2f}"
                  f" s: predicted {g.predicted_m * 1e3:.1f} +- {g.predicted_sd_m * 1e3:.1f} mm,"
                  f" moved {g.advanced_m * 1e3:.1f} mm, {g.duration:.0f} s, {g.energy_J:.3f} J",
                  file=sys.stderr, flush=True)
            st = stalls.get(g.index)
            if st is not None:
                h = st["hop"]
                print(f"    stall at {st['x_m'] * 1e3:.0f} mm ({st['room_m'] * 1e3:.0f} mm left):"
                      + " ".join(f" [{p['F_Md']:g} N {p['T_Md'] * 1e3:g} mN m"
                                 f" {'ctl' if p['landing'] else 'unc'}: {p['p_success']:.2f},"
                                 f" {p['advance_m'] * 1e3:.0f} +- {p['advance_sd_m'] * 1e3:.0f}"
                                 " mm]" for p in st["probes"])
                      + ("" if st["probes"] else " (inside the band: not probed)")
                      + (" stuck:" if st.get("escape") else "")
                      + (" -> none fits" if h is None else
                         f" -> {h['F_Md']:g} N {h['T_Md'] * 1e3:g} mN m"
                         f" {'ctl' if h['landing'] else 'unc'}"),
                      file=sys.stderr, flush=True)
        worst = max((abs(g.advanced_m - g.predicted_m) / max(g.predicted_sd_m, 1e-9), g)
                    for g in res.segments) if res.segments else (0.0, None)
        rows.append((k, res, fc, worst))
    seeds = " ".join(str(k) for k in args.terrain_seeds)
    extra = "".join(f" --{n} {v:g}" for n, v, d in (("rms", args.rms, 0.002),
                                                    ("correlation-length",
                                                     args.correlation_length, 0.01),
                                                    ("distance", args.distance, 1.0))
                    if v != d) + (" --stall-hops" if args.stall_hops else " --no-stall-hops") + (
        f" --hop-choice {args.hop_choice}" if args.hop_choice != DEFAULT_HOP_CHOICE else "")
    print(marker(f"plan_rough.py --terrain-seeds {seeds}{extra}"))
    print("| terrain seed | status | error (mm) | error (%) | within 5 % | time (s) | energy (J)"
          " | segments | hops | stalls | largest miss of a segment (mm, in its spreads)"
          " | forecast P(within 2 mm) | forecast 90 % interval (mm) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for k, res, fc, (z, g) in rows:
        miss = (f"{(g.advanced_m - g.predicted_m) * 1e3:+.1f} ({z:.1f})" if g is not None
                else "-")
        lo, hi = fc.interval()
        ok = abs(res.error_m) <= 0.05 * args.distance and res.status != "tipped"
        hops = sum(st["taken"] for st in res.stalls)
        print(f"| {k} | {res.status} | {res.error_m * 1e3:+.1f} |"
              f" {100 * res.error_m / args.distance:+.2f} | {'yes' if ok else 'no'} |"
              f" {res.time_s:.0f} | {res.energy_J:.3f} | {len(res.segments)} | {hops} |"
              f" {len(res.stalls)} | {miss} | {fc.p_reached:.2f} |"
              f" [{lo * 1e3:+.1f}, {hi * 1e3:+.1f}] |")
    print(f"\nwall time {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
