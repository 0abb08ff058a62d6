"""Is the inextensible rod's axial penalty stiff enough? Every reported ensemble statistic at
k_a and at 10 k_a (docs/model.md, "The elastic rod").

The vibration preset's 8-phase ensemble at F_Md = 0.219 N, 1.25e-3 G (the Fig. 9 claims'
condition, the claims' 20 s runs) and the hopping preset's 8-phase ensembles at the four
Fig. 15 torques (1.5 s runs, as the claims), for each axial stiffness given, under the friction
law given. Prints one row per statistic with the relative change from each k_a to the next.

    python benchmarks/rod_stiffness_convergence.py --friction apparent-capped 1e6 1e7 1e8

Ctrl-C stops it; the rows of the stiffnesses that finished are printed.
"""

from __future__ import annotations

import argparse
import itertools
import math
import sys
import time

from bimodal.model.params import hopping_preset, vibration_preset
from bimodal.simulation.ensemble import simulate_ensemble

TORQUES = (0.0526, 0.0789, 0.105, 0.132)


def statistics(k_a: float, friction: str, phases: int, vib_duration: float,
               rod: str | None, settle: float | None = None,
               hopping: bool = True) -> dict[str, tuple[float, float]]:
    """name -> (ensemble mean, sd) of every reported statistic at axial stiffness k_a."""
    extra = {"elastic.friction": friction}
    if rod is not None:
        extra["elastic.rod"] = rod
    if rod in (None, "extensible"):
        extra["elastic.k_a"] = k_a
    else:
        extra["elastic.k_a_rigid"] = k_a
    vib = vibration_preset().replace(**extra, **{"sim.duration": vib_duration})
    if settle is not None:
        vib = vib.replace(**{"sim.settle_time": settle})
    ens = simulate_ensemble(vib, phases)
    ms = ens.metric_stats()
    out: dict[str, tuple[float, float]] = {}
    out["velocity_x (mm/s)"] = (ms["velocity_x"]["mean"] * 1e3, ms["velocity_x"]["sd"] * 1e3)
    for r, name in enumerate(("front", "rear")):
        cf = ms["contact_fraction"]
        out[f"contact_fraction {name}"] = (cf["mean"][r], cf["sd"][r])
        ss = ms["stick_slip_hz"]
        out[f"stick_slip_hz {name}"] = (ss["mean"][r], ss["sd"][r])
    out["max_tip_height (mm)"] = (ms["max_tip_height"]["mean"] * 1e3,
                                  ms["max_tip_height"]["sd"] * 1e3)
    out["micro-hopping fraction"] = (ens.mode_fraction().get("micro-hopping", 0.0), 0.0)
    for T in TORQUES if hopping else ():
        hop = hopping_preset().replace(**extra, **{"command.T_Md": T, "sim.duration": 1.5})
        hs = simulate_ensemble(hop, phases).hop_stats() or {}
        for key, label, scale in (("velocity", "hop velocity (mm/s)", 1e3),
                                  ("angle_deg", "hop angle (deg)", 1.0),
                                  ("contact_angle_deg", "contact angle (deg)", 1.0),
                                  ("contact_time", "contact time (s)", 1.0)):
            st = hs.get(key, {"mean": math.nan, "sd": math.nan})
            out[f"{label} T={T}"] = (st["mean"] * scale, st["sd"] * scale)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("k_a", nargs="+", type=float, help="axial stiffnesses (N/m)")
    ap.add_argument("--friction", default="apparent-capped")
    ap.add_argument("--rod", default=None, help="elastic.rod (omit on code without it)")
    ap.add_argument("--phases", type=int, default=8)
    ap.add_argument("--vib-duration", type=float, default=20.0)
    ap.add_argument("--settle", type=float, default=None,
                    help="sim.settle_time of the vibration runs (default: the preset's)")
    ap.add_argument("--no-hopping", action="store_true", help="vibration statistics only")
    a = ap.parse_args(argv)
    rows: dict[float, dict[str, tuple[float, float]]] = {}
    try:
        for k in a.k_a:
            t0 = time.perf_counter()
            rows[k] = statistics(k, a.friction, a.phases, a.vib_duration, a.rod, a.settle,
                                 not a.no_hopping)
            print(f"# k_a = {k:g} N/m done in {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    except KeyboardInterrupt:
        print("# interrupted: printing what finished", file=sys.stderr)
    if not rows:
        return 1
    ks = list(rows)
    head = " | ".join(f"k_a = {k:g}" for k in ks)
    changes = " | ".join(f"{p:g} -> {q:g}" for p, q in itertools.pairwise(ks))
    print(f"| statistic ({a.friction}, {a.phases} phases) | {head} | {changes} |")
    print("|---" * (1 + 2 * len(ks) - 1) + "|")
    for name in rows[ks[0]]:
        cells = [f"{rows[k][name][0]:.4g} +- {rows[k][name][1]:.2g}" for k in ks]
        rel = []
        for p, q in itertools.pairwise(ks):
            m0, m1 = rows[p][name][0], rows[q][name][0]
            rel.append(f"{100 * (m1 - m0) / abs(m0):+.2f} %" if m0 else f"{m1 - m0:+.3g}")
        print(f"| {name} | " + " | ".join(cells + rel) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
