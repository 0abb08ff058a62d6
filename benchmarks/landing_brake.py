"""The controlled hop's landing against the brake on the ground (docs/planning.md, "Landing
upright", "The brake after the landing").

Run: python benchmarks/landing_brake.py [--ground flat|rough] [--rms 0.002]
     [--terrain-seeds 0 1] [--phases 4] [--brakes 1.5 3 5 8] [--no-respin]
     [--window 0.15] [--aim-landing] [--ground-stats]
     [--commands 10:0.132 14.31:0.132 ...]

The hopping preset's robot at 1.25e-3 G, each hop command (F_Md N : T_Md N m, a full ramp)
from rest with the landing controller (planning/landing.py ``controlled_hop``), from
``--phases`` initial eccentric phases 2 pi k / n, on flat ground or on rough ground
(``terrain.kind = "rough"``, ``--rms``, correlation length 0.01 m, one ground per
``--terrain-seeds``), for each after-landing brake torque of ``--brakes`` (mN m,
``LandingControl.ground_T``); ``--no-respin`` caps the rotor's command in a bounce at its
present speed (``LandingControl.respin = False``); ``--window`` and ``--aim-landing`` the
ground the controller aims at (``LandingControl.ground_window``, ``aim_landing``).
Upright: |theta| <= 0.6 rad modulo a turn at the end, at rest. Columns: upright, the
CoM's advance (mean ± sd over phases and grounds), the time from the first touch-down
until the rotor stopped on the ground, the hop's duration and energy drawn (means), the
flights per hop (first flight and bounces).
``--ground-stats`` prints only the RMS and the largest angle of the ground's tangent and of
its line over the window (the body's width when none is given), over x = 0-1.5 m.
Prints a markdown table whose first line is the measured marker of tests/test_doc_tables.py,
per-run lines on stderr.
"""

from __future__ import annotations

import argparse
import math
import sys
import time

from measured import marker


def main() -> None:
    import numpy as np

    from bimodal import hopping_preset
    from bimodal.planning.landing import LandingControl, controlled_hop
    from bimodal.planning.stall import full_ramp_time
    from bimodal.planning.surrogate import planning_config, tipped_over
    from bimodal.simulation.simulator import Simulator

    ap = argparse.ArgumentParser()
    ap.add_argument("--ground", choices=("flat", "rough"), default="flat")
    ap.add_argument("--rms", type=float, default=0.002)
    ap.add_argument("--terrain-seeds", type=int, nargs="+", default=[0, 1])
    ap.add_argument("--phases", type=int, default=4)
    ap.add_argument("--settle", type=float, default=3.0)
    ap.add_argument("--brakes", type=float, nargs="+", default=[1.5, 3.0, 5.0, 8.0])
    ap.add_argument("--no-respin", action="store_true")
    ap.add_argument("--window", type=float, default=0.0,
                    help="LandingControl.ground_window (m; 0: the tangent at a point)")
    ap.add_argument("--aim-landing", action="store_true",
                    help="LandingControl.aim_landing: the ground under the touch-down point")
    ap.add_argument("--ground-stats", action="store_true",
                    help="only print the RMS and largest angle of the ground's tangent and of"
                         " its line over --window (or the body width), 0-1.5 m, per seed")
    ap.add_argument("--commands", nargs="+",
                    default=["4:0.132", "6:0.132", "10:0.08", "10:0.132", "14.31:0.08",
                             "14.31:0.132"])
    args = ap.parse_args()
    for name in ("phases",):
        if getattr(args, name) < 1:
            sys.exit(f"--{name} = {getattr(args, name)} is not allowed: expected >= 1")
    for b in args.brakes:
        if not (math.isfinite(b) and b > 0):
            sys.exit(f"--brakes value {b} is not allowed: expected a positive torque (mN m)")
    if not (math.isfinite(args.window) and 0 <= args.window <= 1):
        sys.exit(f"--window = {args.window} is not allowed: expected 0 <= window <= 1 m")
    if not (math.isfinite(args.rms) and 0 < args.rms <= 0.02):
        sys.exit(f"--rms = {args.rms} is not allowed: expected 0 < rms <= 0.02 m")
    commands = []
    for spec in args.commands:
        try:
            F, T = (float(v) for v in spec.split(":"))
        except ValueError:
            sys.exit(f"--commands value {spec!r} is not allowed: expected F_Md:T_Md, e.g."
                     " 10:0.132")
        commands.append((F, T))
    t_start = time.perf_counter()
    base = hopping_preset()
    if args.ground == "flat":
        grounds = [("flat ground", planning_config(base))]
    else:
        grounds = [(f"{args.rms * 1e3:g} mm RMS, seed {k}",
                    planning_config(base.replace(**{
                        "terrain.kind": "rough", "terrain.rms": args.rms,
                        "terrain.correlation_length": 0.01, "terrain.seed": k})))
                   for k in args.terrain_seeds]
    respin = not args.no_respin
    if args.ground_stats:
        from bimodal.planning.landing import _ground, _ground_line

        xs = np.linspace(0.0, 1.5, 601)
        for gname, cfg in grounds:
            w = args.window or cfg.body.width
            tan = np.array([_ground(cfg, x)[1] for x in xs])
            line = np.array([_ground_line(cfg, x, w)[1] for x in xs])
            print(f"{gname}: ground angle over x = 0-1.5 m (601 points): tangent RMS"
                  f" {np.sqrt(np.mean(tan ** 2)):.3f} rad, largest {np.abs(tan).max():.3f};"
                  f" line over {w:g} m RMS {np.sqrt(np.mean(line ** 2)):.3f} rad, largest"
                  f" {np.abs(line).max():.3f}")
        return
    rows = []
    for F, T in commands:
        for b in args.brakes:
            ctl = LandingControl(ground_T=b * 1e-3, respin=respin, ground_window=args.window,
                                 aim_landing=args.aim_landing)
            up, adv, rest, dur, en, fl = [], [], [], [], [], []
            for gname, cfg in grounds:
                tb = full_ramp_time(cfg, F, T)
                for k in range(args.phases):
                    sim = Simulator(cfg.replace(**{"motor.theta_M0":
                                                   2 * math.pi * k / args.phases}))
                    sim.reset()
                    x0 = sim.state.x
                    rec = controlled_hop(sim, F, T, tb, args.settle, ctl)
                    st = sim.state
                    up.append(not tipped_over(st.theta))
                    adv.append(st.x - x0)
                    rest.append(rec.t_stopped - rec.t_touchdown)
                    dur.append(sim.t)
                    e = sim.result()["energy_drawn"].values
                    en.append(float(e[-1] - e[0]))
                    fl.append(rec.flights)
                    print(f"{gname}: {F:g} N {T * 1e3:g} mN m brake {b:g} mN m phase {k}:"
                          f" {'upright' if up[-1] else 'tipped'} (theta {st.theta:+.2f}),"
                          f" advance {adv[-1]:.3f} m, touch-down {rec.t_touchdown:.1f} s"
                          f" rotor {rec.omega_M_touchdown:.0f} rad/s, rest after"
                          f" {rest[-1]:.1f} s, {rec.flights} flights, {sim.t:.1f} s,"
                          f" {en[-1]:.2f} J [{time.perf_counter() - t_start:.0f} s]",
                          file=sys.stderr, flush=True)
            rows.append((F, T, b, up, adv, rest, dur, en, fl))
    where = ("flat ground" if args.ground == "flat" else
             f"{args.rms * 1e3:g} mm RMS x {len(grounds)}")
    extra = ("" if args.ground == "flat" else
             f" --rms {args.rms:g} --terrain-seeds {' '.join(map(str, args.terrain_seeds))}")
    print(marker(f"landing_brake.py --ground {args.ground}{extra}"
                 f" --phases {args.phases} --brakes {' '.join(f'{b:g}' for b in args.brakes)}"
                 f"{' --no-respin' if not respin else ''}"
                 f"{f' --window {args.window:g}' if args.window else ''}"
                 f"{' --aim-landing' if args.aim_landing else ''}"
                 f" --commands {' '.join(args.commands)}"))
    print("| ground | F_Md (N) | T_Md (mN m) | brake (mN m) | upright | advance (m), mean ± sd"
          " | touch-down to rotor stopped (s), mean [max] | duration (s), mean"
          " | energy drawn (J), mean | flights, mean |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for F, T, b, up, adv, rest, dur, en, fl in rows:
        n = len(up)
        sd = np.std(adv, ddof=1) if n > 1 else 0.0
        print(f"| {where} | {F:g} | {T * 1e3:g} | {b:g} | {sum(up)}/{n} |"
              f" {np.mean(adv):.3f} ± {sd:.3f} | {np.nanmean(rest):.1f} [{np.nanmax(rest):.1f}]"
              f" | {np.mean(dur):.0f} | {np.mean(en):.2f} | {np.mean(fl):.1f} |")
    print(f"\nwall time {time.perf_counter() - t_start:.0f} s")


if __name__ == "__main__":
    main()
