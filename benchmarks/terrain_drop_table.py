"""The motor-off drop table of docs/terrain.md (Verification, "Energy"): one line per row.

Run: python benchmarks/terrain_drop_table.py [--previous-geometry] [--landing]
The vibration preset (F_Md = 0.219 N) with the motor off (omega_Md = 0), dropped from
sim.drop_height at 1.25e-3 G for 40 s, output every 10 ms, serially on one core. Columns,
in units of the drop energy M g h: the largest rise of the energy over any earlier value;
the largest excess of the energy plus the counted tip friction work over the start's
energy; the energy lost, (E(0) - E(end)) / M g h;
then the fraction of the time with a corner and with a ground peak (or edge) touching.
``--previous-geometry`` uses the geometry the presets had before commit 308bbde, to check
that the columns are computed as the table was.

``--landing`` prints instead the landing table of docs/model.md ("A rod under a landed
body"): flat-ground drops from 1, 10 and 100 mm for 60 s at dt 1e-4 and 2.5e-5 s, the final
CoM height against the rest height, whether a corner touches at the end, and the largest
energy rise. Each table's first line is the marker docs carry above it (the script and the
core's source digest, tests/test_doc_tables.py). No asserts: figures.
"""

import argparse
import time

import numpy as np
from measured import marker

PREVIOUS = {"body.com_x": 0.00185, "body.com_y": -0.01817, "motor.axis_x": -0.00232,
            "motor.axis_y": -0.04314, "motor.theta_M0": 2.098,
            "elastic.roots": ((0.05054, -0.075), (-0.05054, -0.075))}

ROWS = [("flat, 1 cm", {}, 0.01),
        ("rough 1 mm / 10 mm, 1 cm", {"terrain.kind": "rough", "terrain.rms": 1e-3,
                                       "terrain.correlation_length": 1e-2}, 0.01),
        ("rough 3 mm / 5 mm, 10 cm", {"terrain.kind": "rough", "terrain.rms": 3e-3,
                                       "terrain.correlation_length": 5e-3}, 0.1),
        ("rough 5 mm / 10 mm, 10 cm", {"terrain.kind": "rough", "terrain.rms": 5e-3,
                                        "terrain.correlation_length": 1e-2}, 0.1)]



def landing() -> None:
    from bimodal import simulate, vibration_preset
    from bimodal.simulation.engine import static_equilibrium

    base = vibration_preset(0.219).replace(**{"command.omega_Md": 0.0, "sim.duration": 60.0,
                                              "sim.output_dt": 1e-2})
    rest = static_equilibrium(base)["y"]
    print(marker("terrain_drop_table.py --landing"))
    print("| drop (mm) | dt (s) | final CoM height (mm) | rest (mm) | corner touching at the"
          " end | largest energy rise (M g h) |")
    print("|---|---|---|---|---|---|")
    for h in (1e-3, 1e-2, 1e-1):
        for dt in (1e-4, 2.5e-5):
            cfg = base.replace(**{"sim.drop_height": h, "sim.dt": dt})
            r = simulate(cfg)
            drop = cfg.body.M * cfg.environment.g * h
            corner = bool(r["corner_contacts"].values[-1] > 0)
            print(f"| {h * 1e3:g} | {dt:g} | {float(r['y'].values[-1]) * 1e3:.2f} |"
                  f" {rest * 1e3:.2f} | {'yes' if corner else 'no'} |"
                  f" {rise(r['energy'].values) / drop:.2g} |")


def rise(e: np.ndarray) -> float:
    return float((e - np.minimum.accumulate(e)).max())


def main() -> None:
    from bimodal import simulate, vibration_preset

    ap = argparse.ArgumentParser()
    ap.add_argument("--previous-geometry", action="store_true")
    ap.add_argument("--landing", action="store_true", help="the landing table of docs/model.md")
    args = ap.parse_args()
    if args.landing:
        landing()
        return
    base = vibration_preset(0.219)
    if args.previous_geometry:
        base = base.replace(**PREVIOUS)
    t0 = time.perf_counter()
    print("drop | dt (s) | largest rise | rise with losses | energy lost | time on corners |"
          " time on peaks")
    for name, changes, height in ROWS:
        for dt in (1e-4, 2.5e-5):
            cfg = base.replace(**{"command.omega_Md": 0.0, "sim.drop_height": height,
                                  "sim.duration": 40.0, "sim.output_dt": 1e-2, "sim.dt": dt,
                                  **changes})
            r = simulate(cfg)
            e = r["energy"].values
            drop = cfg.body.M * cfg.environment.g * height
            losses = r["friction_work"].values.sum(axis=1)
            gain = max(0.0, float((e + losses - e[0]).max()))
            print(f"{name} | {dt:g} | {rise(e) / drop:.2g} | {gain / drop:.2g} |"
                  f" {(e[0] - e[-1]) / drop:.2f} |"
                  f" {(r['corner_contacts'].values > 0).mean():.2f} |"
                  f" {(r['edge_contacts'].values > 0).mean():.2f}")
    print(f"({time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
