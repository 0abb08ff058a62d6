"""The Ryugu example of docs/design.md: a design search and the paper's robot beside it.

Run: python benchmarks/design_ryugu.py [--out DIR] [--budget 12] [--seed 0]
         [--objectives a,b,c] [--maps N] [--margin M]
``bimodal.design(body="ryugu", budget=12, seed=0)`` with the default design file (7
variables, vibration_speed and hop_distance, population 6, 2 phases), trials one after
another on one core; then the paper's robot scored the same way (the presets' rods, the 2 Hz
vibration command, the vibration and the hopping presets' eccentric weights). Prints the
wall time, the feasible count, the front table and the paper's robot table, each table under
the marker docs carry above it (tests/test_doc_tables.py). ``--objectives`` chooses others
(their values join the front table); ``--maps N`` builds the first N front designs' maps at
Ryugu (``bimodal design --maps``) and prints each map's modes; ``--margin M`` adds the
both-modes band constraint (``[constraints] margin``) and a column of the band's modes.
No asserts: figures.
"""

import argparse
import math
import tempfile
import time
from pathlib import Path

from measured import marker


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--budget", type=int, default=12)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--objectives", default=None)
    ap.add_argument("--maps", type=int, default=0)
    ap.add_argument("--margin", type=float, default=None)
    a = ap.parse_args()
    import bimodal
    from bimodal.design.objectives import evaluate

    argv = "" if (a.budget, a.seed) == (12, 0) else f" --budget {a.budget} --seed {a.seed}"
    if a.objectives:
        argv += f" --objectives {a.objectives}"
    if a.maps:
        argv += f" --maps {a.maps}"
    if a.margin is not None:
        argv += f" --margin {a.margin:g}"
    with tempfile.TemporaryDirectory() as tmp:
        out = a.out if a.out is not None else Path(tmp) / "ryugu-design"
        t0 = time.perf_counter()
        res = bimodal.design(body="ryugu", budget=a.budget, seed=a.seed, out=out,
                             progress=True, executor="serial",   # as documented: one core
                             objectives=a.objectives, maps=a.maps, margin=a.margin)
        maps = {}
        for path in sorted((out / "designs").glob("design_*_map.nc")):
            from bimodal.sweep import decode, load_map

            m = load_map(path)
            names = decode(m["mode"]).transpose("torque", "force").values.astype(str)
            maps[path.name] = (m["force"].values.copy(), m["torque"].values.copy(), names)
        wall = time.perf_counter() - t0
        times = [float(x.split(",")[1]) for x in
                 (out / "timing.csv").read_text().splitlines()[1:]]
    feas = [r for r in res.trials if r["feasible"]]
    extra = [o for o in res.spec.objectives if o not in ("vibration_speed", "hop_distance")]
    band = ["margin_modes"] if res.spec.margin > 0 else []
    print(f"{len(res.trials)} designs in {wall:.0f} s ({sum(times) / len(times):.1f} s per"
          f" design, {min(times):.1f} to {max(times):.1f} s); {len(feas)} feasible, vibration"
          " F_Md " + ", ".join(f"{r['F_Md_vibration'] * 1e3:.3g}" for r in feas) + " mN")
    for r in res.trials:
        if not r["feasible"]:
            print(f"  design {r['design']}: vibration {r['vibration_modes']}, hop"
                  f" {r['hop_mode']}, F_Md {r['F_Md_vibration'] * 1e3:.3g} mN"
                  + (f", band {r.get('margin_modes')}" if band else ""))
    print()
    print(marker(f"design_ryugu.py{argv}"))
    print("| design | m_e (kg) | r_e (mm) | k1 (N m/rad) | k2 (N m/rad) | h0 (mm) | phi0 (deg) |"
          " omega_vib (Hz) | F_Md vib (mN) | vibration | speed (mm/s) | hop | hop distance"
          " (m) |" + "".join(f" {o} |" for o in extra)
          + (f" band x (1 -+ {res.spec.margin:g}) |" if band else ""))
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|"
          + "---|" * (len(extra) + len(band)))
    for r in res.pareto:
        print(f"| {r['design']} | {r['m_e']:.3f} | {r['r_e'] * 1e3:.3g} | {r['k1']:.3g} |"
              f" {r['k2']:.3g} | {r['h0'] * 1e3:.1f} | {math.degrees(r['phi0']):.1f} |"
              f" {r['omega_vib'] / (2 * math.pi):.2f} | {r['F_Md_vibration'] * 1e3:.3g} |"
              f" {r['vibration_mode']} | {r['vibration_speed'] * 1e3:.3g} |"
              f" {r['hop_velocity'] * 1e3:.1f} mm/s at {r['hop_angle_deg']:.1f} deg, lands at"
              f" {r['hop_landing_time']:.0f} s | {r['hop_distance']:.2f} |"
              + "".join(f" {r[o]:.4g} |" for o in extra)
              + "".join(f" {r[b].replace(';', '; ')} |" for b in band))
    print()
    v, h = bimodal.vibration_preset(), bimodal.hopping_preset()
    rods = {"k1": v.elastic.k1, "k2": v.elastic.k2, "h0": v.elastic.h0,
            "phi0": v.elastic.phi0, "omega_vib": v.command.omega_Md}
    print(marker(f"design_ryugu.py{argv}"))
    print("| weight | m_e r_e (kg m) | F_Md vib | vibration run | hop | hop distance |"
          + (" band |" if band else ""))
    print("|---|---|---|---|---|---|" + "---|" * len(band))
    for name, cfg in (("the vibration preset's", v), ("the hopping preset's", h)):
        ev = evaluate(res.spec, {**rods, "m_e": cfg.motor.m_e, "r_e": cfg.motor.r_e})
        d = ev.details
        n = res.spec.phases
        modes = ", ".join(f"`{m}` ({round(float(f) * n)} of {n})" for m, f in
                          (x.split(":") for x in d["vibration_modes"].split(";")))
        print(f"| {name} ({cfg.motor.m_e:.3g} kg, {cfg.motor.r_e * 1e3:.3g} mm) |"
              f" {d['unbalance']:.3g} | {d['F_Md_vibration']:.3g} N | {modes} |"
              f" {d['hop_velocity'] * 1e3:.1f} mm/s at {d['hop_angle_deg']:.1f} deg, lands at"
              f" {d['hop_landing_time']:.0f} s | {ev.values['hop_distance']:.2f} m |"
              + (f" {d.get('margin_modes', '-').replace(';', '; ')} |" if band else ""))

    for name, (force, torque, names) in maps.items():
        print(f"\n{name}: mode of 1 phase per cell (rows T_Md mN m, columns F_Md mN "
              + " ".join(f"{f * 1e3:.3g}" for f in force) + ")")
        for t, row in zip(torque[::-1], names[::-1], strict=True):
            print(f"{t * 1e3:7.2f} | " + " ".join(f"{x:>18}" for x in row))


if __name__ == "__main__":
    main()
