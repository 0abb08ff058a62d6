"""The energy balance tables of docs/energy.md: one line per row, measured now.

Run: python benchmarks/energy_table.py [--only flat|terrain|step]
Simulates the presets serially (one core) and prints, for each row of "The balance,
measured", the drive work, the losses and the residual of ``energy_budget``; then the
rows of the terrain table (input = ``energy_J``), then the step study of the residual
(dt = 1e-4 s against 5e-5 s) and the PID motor's unmodelled load. No asserts: figures.
"""

import argparse
import time


def _row(name, b, mode=""):
    loss, res = b.total_loss_J, b.residual_J
    print(f"{name:58s} drive {b.drive_work_J * 1e3:9.3f} mJ  losses {loss * 1e3:8.3f} mJ  "
          f"residual {res * 1e6:+8.1f} uJ  /drive {100 * res / b.drive_work_J:+.3f} %"
          f"  /losses {100 * res / loss:+.2f} %  input {b.energy_J:.4f} J  {mode}")


def _pid(b, what):
    # Eq. 5 with the load: electrical - copper should be the drive work
    gap = b.electrical_J - b.copper_loss_J - b.drive_work_J
    print(f"    PID {what}: electrical {b.electrical_J * 1e3:.3f} mJ, copper"
          f" {b.copper_loss_J * 1e3:.3f} mJ, drive {b.drive_work_J * 1e3:.3f} mJ;"
          f" electrical - copper - drive {gap * 1e3:+.4f} mJ ({100 * gap / b.drive_work_J:+.3f} %"
          f" of the drive)")


def main() -> None:
    from bimodal import hopping_preset, simulate, vibration_preset
    from bimodal.analysis.energy import energy_budget

    ap = argparse.ArgumentParser()
    ap.add_argument("--only", choices=("flat", "terrain", "step"), default=None)
    args = ap.parse_args()
    t0 = time.perf_counter()

    def run(cfg):
        r = simulate(cfg)
        return r, r.metrics().mode

    vib20 = vibration_preset().replace(**{"sim.duration": 20.0})
    hop4 = hopping_preset().with_force(4.0).replace(**{"command.T_Md": 0.01,
                                                        "sim.duration": 10.0})
    if args.only in (None, "flat"):
        print("--- The balance, measured (flat ground, dt = 1e-4 s)")
        r, mode = run(vib20)
        _row("vibration preset, 20 s, whole run", energy_budget(r), mode)
        _row("  same, steady part t >= 12 s", energy_budget(r, start=12.0), mode)
        b = energy_budget(r, start=12.0)
        r, mode = run(vib20.replace(**{"motor.model": "pid"}))
        bp = energy_budget(r)
        _row("  same, PID motor, whole run", bp, mode)
        _pid(bp, "whole run")
        _pid(energy_budget(r, start=12.0), f"steady t >= 12 s (ideal steady drive"
             f" {b.drive_work_J * 1e3:.3f} mJ)")
        r, mode = run(vib20.replace(**{"motor.model": "pid", "motor.rotor_load": "none"}))
        _pid(energy_budget(r), "rotor_load = none (T_r = 0 as printed), whole run")
        r, mode = run(hop4)
        _row("hopping preset F_Md 4 N, T_Md 0.01 N m, 10 s", energy_budget(r), mode)
        r, mode = run(hop4.replace(**{"motor.model": "pid"}))
        bp = energy_budget(r)
        _row("  same, PID motor", bp, mode)
        _pid(bp, "whole run")
        r, mode = run(hop4.replace(**{"motor.model": "pid", "motor.rotor_load": "none"}))
        _pid(energy_budget(r), "rotor_load = none (T_r = 0 as printed)")
        r, mode = run(hopping_preset().replace(**{"sim.duration": 8.0}))
        _row("hopping preset (T_Md 0.132 N m), 8 s", energy_budget(r), mode)

    if args.only in (None, "terrain"):
        print("--- Ground profiles (dt = 1e-4 s)")
        slope = {"terrain.kind": "slope", "terrain.slope_deg": 5.0}
        rough = {"terrain.kind": "rough", "terrain.rms": 5e-4}
        vib10 = vibration_preset().replace(**{"sim.duration": 10.0})
        hop = hopping_preset().replace(**{"sim.duration": 4.0})
        for name, cfg in (("vibration preset, 10 s, 5 deg slope", vib10.replace(**slope)),
                          ("vibration preset, 10 s, rough 0.5 mm RMS", vib10.replace(**rough)),
                          ("hopping preset, 4 s, flat", hop),
                          ("hopping preset, 4 s, 5 deg slope", hop.replace(**slope)),
                          ("hopping preset, 4 s, rough 0.5 mm RMS", hop.replace(**rough))):
            r, mode = run(cfg)
            _row(name, energy_budget(r), mode)

    if args.only in (None, "step"):
        print("--- The residual at dt = 5e-5 s (the rows above are at 1e-4 s)")
        for dt in (5e-5,):
            r, mode = run(hop4.replace(**{"sim.dt": dt}))
            _row(f"hop F_Md 4 N, T_Md 0.01 N m, 10 s, dt {dt:g} s", energy_budget(r), mode)
            r, mode = run(vib20.replace(**{"sim.dt": dt}))
            _row(f"vibration 20 s, steady t >= 12 s, dt {dt:g} s",
                 energy_budget(r, start=12.0), mode)
    print(f"({time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
