"""Hops with and without the landing controller (docs/planning.md, "Landing upright").

Run: python benchmarks/landing_control.py [--ground flat|step] [--height 0.03] [--gap 0.05]
     [--phases 8] [--commands 14.31:0.132 10:0.132 ...]

The hopping preset's robot at 1.25e-3 G. Each hop command (F_Md N : T_Md N m, a full ramp)
from rest, from ``--phases`` initial eccentric phases 2 pi k / n, run three ways:

- ``planner's hop``: the terrain planner's hop segment as on main (the ramp, then braking
  at T_Md from the ramp's end, then settling; planning/executor.py ``_segment``);
- ``brake at lift-off``: the speed held until lift-off, then braked to rest at T_Md (all
  the rotor's angular momentum handed to the body; no feedback);
- ``controlled``: planning/landing.py ``controlled_hop`` (the speed held until lift-off,
  the attitude controller in flight, the gentle brake on the ground).

On ``--ground step`` the step's face is ``--gap`` ahead of the front face (a step of
``--height``). Upright: |theta| <= 0.6 rad modulo a turn at the end (at rest); on the step
also both rod tips past the face ("over"). Prints a markdown table whose first line is the
measured marker of tests/test_doc_tables.py, per-run lines on stderr (for the controlled
hops also the first touch-down: attitude modulo a turn, rate, rotor speed, flight time and
the CoM's x travel from the start to it).
"""

from __future__ import annotations

import argparse
import math
import sys
import time

from measured import marker


def _x_at(sim, t: float) -> float:
    import numpy as np

    res = sim.result()
    return float(np.interp(t, res.time, res.data["x"].values))


def main() -> None:
    import numpy as np

    from bimodal import hopping_preset
    from bimodal.planning.executor import _segment, _settle
    from bimodal.planning.landing import controlled_hop, wrap
    from bimodal.planning.surrogate import planning_config, stop_time, tipped_over
    from bimodal.planning.terrain_plan import _cleared, _front, _probe_step, full_ramp
    from bimodal.simulation.simulator import MotorCommand, Simulator

    ap = argparse.ArgumentParser()
    ap.add_argument("--ground", choices=("flat", "step"), default="flat")
    ap.add_argument("--height", type=float, default=0.03)
    ap.add_argument("--gap", type=float, default=0.05)
    ap.add_argument("--phases", type=int, default=8)
    ap.add_argument("--settle", type=float, default=3.0)
    ap.add_argument("--commands", nargs="+",
                    default=["6:0.08", "6:0.132", "10:0.08", "10:0.132", "14.31:0.08",
                             "14.31:0.132"])
    args = ap.parse_args()
    t_start = time.perf_counter()
    base = hopping_preset()
    if args.ground == "step":
        face = _front(base) + args.gap
        cfg = _probe_step(base, args.height, face)
    else:
        face = None
        cfg = planning_config(base)

    def lift_brake(sim: Simulator, F: float, T: float, tb: float) -> None:
        st = sim.step(tb, MotorCommand(F_Md=F, T_Md=T))
        t0 = sim.t
        while ((st.rod_contact != 0).any() or (st.corner_contact != 0).any()) and \
                sim.t < t0 + 2.0:
            st = sim.step(0.02)
        sim.step(stop_time(cfg, F, T, tb) + args.settle, MotorCommand(brake=True, T_Md=T))
        _settle(sim)

    modes = ("planner's hop", "brake at lift-off", "controlled")
    rows = []
    for spec in args.commands:
        F, T = (float(v) for v in spec.split(":"))
        tb = full_ramp(cfg, F, T)
        for mode in modes:
            up, over, adv, dur, en = [], [], [], [], []
            for k in range(args.phases):
                sim = Simulator(cfg.replace(**{"motor.theta_M0": 2 * math.pi * k / args.phases}))
                sim.reset()
                x0 = sim.state.x
                if mode == "planner's hop":
                    _segment(sim, F, T, tb, args.settle)
                    td = ""
                elif mode == "brake at lift-off":
                    lift_brake(sim, F, T, tb)
                    td = ""
                    td = ""
                else:
                    rec = controlled_hop(sim, F, T, tb, args.settle)
                    td = (f"; touch-down theta {wrap(rec.theta_touchdown):+.4f} rad, rate"
                          f" {rec.rate_touchdown:+.3f} rad/s, rotor {rec.omega_M_touchdown:.0f}"
                          f" rad/s, after {rec.t_touchdown - rec.t_liftoff:.1f} s of flight,"
                          f" {_x_at(sim, rec.t_touchdown) - x0:.3f} m from the start,"
                          f" {rec.flights} flights")
                st = sim.state
                up.append(not tipped_over(st.theta))
                over.append(face is None or _cleared(sim, face, cfg.terrain.step_width))
                adv.append(st.x - x0)
                dur.append(sim.t)
                e = sim.result()["energy_drawn"].values
                en.append(float(e[-1] - e[0]))
                print(f"{F:g} N {T * 1e3:g} mN m {mode} phase {k}: theta {st.theta:+.2f},"
                      f" {'upright' if up[-1] else 'tipped'}, {'over' if over[-1] else 'short'},"
                      f" advance {adv[-1]:.3f} m, {sim.t:.1f} s, {en[-1]:.2f} J{td}"
                      f" [{time.perf_counter() - t_start:.0f} s]", file=sys.stderr, flush=True)
            ok = [u and o for u, o in zip(up, over, strict=True)]
            rows.append((F, T, mode, up, ok, adv, dur, en))
    where = ("flat ground" if face is None else
             f"{args.height * 1e3:g} mm step, {args.gap * 1e3:g} mm gap")
    cmds = " ".join(args.commands)
    extra = "" if face is None else f" --height {args.height:g} --gap {args.gap:g}"
    print(marker(f"landing_control.py --ground {args.ground}{extra} --phases {args.phases}"
                 f" --commands {cmds}"))
    print("| ground | F_Md (N) | T_Md (mN m) | hop | upright | upright and over | advance (m),"
          " mean ± sd | duration (s), mean | energy drawn (J), mean |")
    print("|---|---|---|---|---|---|---|---|---|")
    n = args.phases
    for F, T, mode, up, ok, adv, dur, en in rows:
        okn = f"{sum(ok)}/{n}" if face else "-"
        print(f"| {where} | {F:g} | {T * 1e3:g} | {mode} | {sum(up)}/{n} | {okn} |"
              f" {np.mean(adv):.3f} ± {np.std(adv, ddof=1):.3f} | {np.mean(dur):.0f} |"
              f" {np.mean(en):.2f} |")
    print(f"\nwall time {time.perf_counter() - t_start:.0f} s")


if __name__ == "__main__":
    main()
