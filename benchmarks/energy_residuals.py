"""The residual table of docs/energy.md ("Tip slips"): how well the energy balance closes.

Run: python benchmarks/energy_residuals.py [--only drops|runs] [--dt 1e-4 ...] [--before FILE]
Prints a markdown table of ``energy_budget(result).residual_J`` (E(end) - E(start) +
losses - drive work) as a percentage of the losses (of the drive work for the steady
crawl), measured now, serially on one core:

- motor-off drops of the vibration preset (F_Md 0.219 N, omega_Md 0) from 1, 10 and 100 mm
  at 1.25e-3 G for 60 s, at dt 1e-4, 5e-5 and 2.5e-5 s (issue 20, defect 2);
- the 20 s crawl of the vibration preset (whole run and steady part t >= 12 s, % of drive);
- the hop of tests/test_energy.py (hopping preset, F_Md 4 N, T_Md 0.01 N m, 10 s) with its
  landing, and the hopping preset for 4 s on a 5 deg slope and on rough 0.5 mm RMS ground;
- the 30 s landing: the hopping preset at T_Md 0.0526 N m for 30 s (not stopped 2 s after
  its landing: it rolls to the end).

The first line is the marker docs carry above the table (tests/test_doc_tables.py). The
last column is the tip friction work booked, with, between brackets, the sum of the steps
whose friction part came out negative (the booking flags them rather than hiding them).
``--before FILE`` adds a column: the residual of each row in FILE, an earlier output of
this script (e.g. run on main's core before a change), with its core digest in the header.
No asserts: figures.
"""

import argparse
import re
import time
from pathlib import Path

from measured import marker

DROPS = (1e-3, 1e-2, 1e-1)
DTS = (1e-4, 5e-5, 2.5e-5)



def _negative(r):
    """Sum of the negative friction parts (J), if the core records them (else None)."""
    if "tip_friction_negative" in r.data:
        v = r["tip_friction_negative"].values
        return float(v[-1] - v[0]) if v[0] == v[0] else None
    return None


BEFORE: dict = {}


def _read_before(path):
    """(run, dt) -> residual cell, and the core digest, of an earlier output of this script."""
    digest = "?"
    for line in Path(path).read_text().splitlines():
        m = re.search(r"core sha256 ([0-9a-f]+)", line)
        if m:
            digest = m.group(1)
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if line.startswith("| ") and len(cells) >= 5 and cells[1] not in ("dt (s)", "---"):
            BEFORE[(cells[0], cells[1])] = cells[4]
    return digest


def _row(name, dt, r, start=None, of="losses"):
    from bimodal.analysis.energy import energy_budget

    b = energy_budget(r, start=start)
    ref = b.total_loss_J if of == "losses" else b.drive_work_J
    neg = _negative(r) if start is None else None
    fric = b.losses["tip_friction"]
    fr = f"{fric * 1e6:.4g} uJ" + (f" ({neg * 1e6:+.3g} uJ)" if neg else "")
    before = f" {BEFORE.get((name.strip(), f'{dt:g}'), '-')} |" if BEFORE else ""
    print(f"| {name} | {dt:g} | {b.total_loss_J * 1e6:.5g} uJ | {b.drive_work_J * 1e6:.5g} uJ |"
          f"{before} {100 * b.residual_J / ref:+.2f} % of {of} | {fr} |", flush=True)


def main() -> None:
    from bimodal import hopping_preset, simulate, vibration_preset

    ap = argparse.ArgumentParser()
    ap.add_argument("--only", choices=("drops", "runs"), default=None)
    ap.add_argument("--dt", type=float, nargs="*", default=None, help="drop steps (s)")
    ap.add_argument("--before", default=None, help="an earlier output of this script")
    args = ap.parse_args()
    t0 = time.perf_counter()
    argv = (f" --only {args.only}" if args.only else "") + (
        " --dt " + " ".join(f"{d:g}" for d in args.dt) if args.dt else "") + (
        " --before FILE" if args.before else "")
    print(marker(f"energy_residuals.py{argv}"))
    if args.before:
        old = _read_before(args.before)
        print(f"| run | dt (s) | losses | drive work | residual before (core {old}) | residual |"
              " tip friction (negative parts) |")
        print("|---|---|---|---|---|---|---|")
    else:
        print("| run | dt (s) | losses | drive work | residual | tip friction (negative parts) |")
        print("|---|---|---|---|---|---|")
    if args.only in (None, "drops"):
        base = vibration_preset(0.219).replace(**{"command.omega_Md": 0.0, "sim.duration": 60.0,
                                                  "sim.output_dt": 1e-2})
        for h in DROPS:
            for dt in args.dt or DTS:
                r = simulate(base.replace(**{"sim.drop_height": h, "sim.dt": dt}))
                _row(f"drop {h * 1e3:g} mm, motor off, 60 s", dt, r)
    if args.only in (None, "runs"):
        r = simulate(vibration_preset().replace(**{"sim.duration": 20.0}))
        _row("vibration preset, 20 s crawl", 1e-4, r, of="drive")
        _row("  same, steady part t >= 12 s", 1e-4, r, start=12.0, of="drive")
        hop = hopping_preset().with_force(4.0).replace(**{"command.T_Md": 0.01,
                                                           "sim.duration": 10.0})
        _row("hop F_Md 4 N, T_Md 0.01 N m, 10 s (lands)", 1e-4, simulate(hop))
        for name, ground in (("5 deg slope", {"terrain.kind": "slope",
                                              "terrain.slope_deg": 5.0}),
                             ("rough 0.5 mm RMS", {"terrain.kind": "rough",
                                                   "terrain.rms": 5e-4})):
            r = simulate(hopping_preset().replace(**{"sim.duration": 4.0, **ground}))
            _row(f"hopping preset, 4 s, {name}", 1e-4, r)
        r = simulate(hopping_preset().replace(**{"command.T_Md": 0.0526, "sim.duration": 30.0,
                                                 "sim.output_dt": 1e-2,
                                                 "sim.stop_after_landing": "none"}))
        _row("hopping preset, T_Md 0.0526 N m, 30 s (landing)", 1e-4, r)
    print(f"<!-- ({time.perf_counter() - t0:.0f} s) -->")


if __name__ == "__main__":
    main()
