"""Every claim's ensemble statistic at dt, dt/2, dt/4 and with the window opened later.

Run:  nice python benchmarks/steady_claims.py                    # vibration and hop claims
      nice python benchmarks/steady_claims.py --parts vib --dt 5e-5
      nice python benchmarks/steady_claims.py --parts map --map quick   # the map's claims

The vibration claims (Figs. 3, 8, 9, 10) come from one ensemble: F_Md = 0.092, 0.164,
0.219 N x g = 7.5e-4 ... 1.5e-3 G x ``--phases`` initial phases, ``--duration`` s runs
(the window opens when the run is steady, :mod:`bimodal.analysis.steady_state`). The hop
claims (Fig. 15) from T_Md = 0.0526 ... 0.132 N m x the same phases, 1.5 s runs. The map
claims from the Fig. 17 grid (``--map full``: 21 x 21, ``quick``: 5 x 5) x the phases.

For each claim the script prints its statistic (the ensemble means the claim is made of,
and the claim's measure) at dt, dt/2 and dt/4, and "later": the same runs ``--later`` s
longer with the window's floor ``--later`` s later (``sim.settle_time`` + later), so the
window has the same length and opens later. The change columns are relative to the
smallest step. Kernel steps are the sum over members of the simulated time / dt.
Nothing is asserted: the numbers go into docs/model.md ("Steady-state window").
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import sys
import time

import numpy as np

from bimodal.analysis.claims import r_squared
from bimodal.model.params import hopping_preset, vibration_preset
from bimodal.sweep import decode, sweep

GRAVITIES = (7.5e-4, 1.0e-3, 1.25e-3, 1.5e-3)
FORCES = (0.092, 0.164, 0.219)
TORQUES = (0.0526, 0.0789, 0.105, 0.132)
MAPS = {"full": {"force": "0:10:0.5", "torque": "0:0.03:0.0015"},
        "quick": {"force": "0:10:2.5", "torque": "0:0.03:0.0075"}}


def _steps(ds, dt: float) -> float:
    return float(np.nansum(ds["end_time"].values) / dt)


def vib_stats(dt: float, duration: float, phases: int, workers: int, later: float = 0.0
              ) -> tuple[dict[str, float], float, float]:
    """Claim statistics of the vibration ensemble, kernel steps and wall time."""
    base = vibration_preset().replace(**{"sim.dt": dt,
                                         "sim.settle_time": 2.0 + later})
    t0 = time.perf_counter()
    ds = sweep(base, {"force": list(FORCES), "gravity": list(GRAVITIES)},
               executor="process" if workers > 1 else "serial", max_workers=workers,
               phases=phases, duration=duration + later, progress=False)
    wall = time.perf_counter() - t0
    out: dict[str, float] = {}
    v = ds["velocity_x"].mean("member")
    for F, g in itertools.product(FORCES, GRAVITIES):
        out[f"v[{F} N, {g:g} G] (mm/s)"] = float(v.sel(force=F, gravity=g)) * 1e3
    v219 = [float(v.sel(force=0.219, gravity=g)) * 1e3 for g in GRAVITIES]
    out["velocity_positive: min v (mm/s)"] = min(v219)
    for F in FORCES:
        vf = [float(v.sel(force=F, gravity=g)) * 1e3 for g in GRAVITIES]
        out[f"decreasing_in_g_{F}: largest rise (mm/s)"] = max(
            b - a for a, b in itertools.pairwise(vf))
    out["linear_in_g: R^2"] = r_squared(GRAVITIES, v219)
    at1 = [float(v.sel(force=F, gravity=1e-3)) * 1e3 for F in FORCES]
    out["increasing_in_force: smallest step (mm/s)"] = min(
        b - a for a, b in itertools.pairwise(at1))
    c = ds.sel(force=0.219, gravity=1.25e-3)
    out["crawling_contact: min contact"] = float(c["contact_fraction"].min("rod").mean("member"))
    out["stick_slip_hz: front (Hz)"] = float(c["stick_slip_hz"].isel(rod=0).mean("member"))
    m = ds.sel(force=0.219, gravity=7.5e-4)
    modes = decode(m["mode"]).values.astype(str)
    out["micro_hopping: fraction"] = float(np.mean(modes == "micro-hopping"))
    out["micro_hop_height (mm)"] = float(m["max_tip_height"].mean("member")) * 1e3
    out["micro_hop_height sd (mm)"] = float(m["max_tip_height"].std("member", ddof=1)) * 1e3
    out["window start, mean over members (s)"] = float(ds["window_start"].mean())
    return out, _steps(ds, dt), wall


def hop_stats(dt: float, phases: int, workers: int) -> tuple[dict[str, float], float, float]:
    base = hopping_preset().replace(**{"sim.dt": dt})
    t0 = time.perf_counter()
    ds = sweep(base, {"torque": list(TORQUES)}, executor="process" if workers > 1 else "serial",
               max_workers=workers, phases=phases, duration=1.5, progress=False)
    wall = time.perf_counter() - t0
    out: dict[str, float] = {}
    mean = {k: ds[k].mean("member", skipna=True).values
            for k in ("hop_velocity", "hop_angle_deg", "hop_contact_angle_deg",
                      "hop_contact_time")}
    for i, T in enumerate(TORQUES):
        out[f"hop velocity [{T} N m] (m/s)"] = float(mean["hop_velocity"][i])
        out[f"hop angle [{T} N m] (deg)"] = float(mean["hop_angle_deg"][i])
        out[f"contact angle [{T} N m] (deg)"] = float(mean["hop_contact_angle_deg"][i])
    out["hop_velocity_linear: R^2"] = r_squared(TORQUES, mean["hop_velocity"])
    out["contact_time [0.132] (s)"] = float(mean["hop_contact_time"][-1])
    return out, _steps(ds, dt), wall


def map_stats(dt: float, grid: dict, phases: int, workers: int
              ) -> tuple[dict[str, float], float, float]:
    """The map claims' values (as ``bimodal reproduce`` computes them, on the majority map)
    and the members per mode."""
    from bimodal.apps.reproduce import steps
    from bimodal.sweep import majority_view

    base = hopping_preset().replace(**{"sim.dt": dt})
    t0 = time.perf_counter()
    ds = sweep(base, grid, executor="process" if workers > 1 else "serial",
               max_workers=workers, phases=phases, progress=False)
    wall = time.perf_counter() - t0
    values: dict[str, float] = {}
    check = steps.check

    def capture(key: str, value: float, ours: str):   # the claim's value, not only pass/fail
        values[key] = float(value)
        return check(key, value, ours)

    ctx = steps.Context(out=None)  # type: ignore[arg-type]
    steps.check = capture
    try:
        steps._map_claims(ctx, majority_view(ds))
    finally:
        steps.check = check
    out = {f"{k}: value": v for k, v in values.items()}
    out.update({f"{k}: holds": float(c.passed) for k, c in zip(values, ctx.claims, strict=True)})
    modes = decode(ds["mode"]).values.astype(str).ravel()
    for m in sorted(set(modes)):
        out[f"members {m}"] = float(np.sum(modes == m))
    return out, _steps(ds, dt), wall


def _table(name: str, cols: dict[str, dict[str, float]]) -> None:
    keys = list(next(iter(cols.values())))
    heads = list(cols)
    print(f"\n## {name}\n")
    print("| statistic | " + " | ".join(heads) + " | dt -> dt/2 | dt/2 -> dt/4 | later |")
    print("|---|" + "---|" * (len(heads) + 3))
    for k in keys:
        vals = [cols[h].get(k, math.nan) for h in heads]

        def rel(a: float, b: float) -> str:
            if not (math.isfinite(a) and math.isfinite(b)):
                return "-"
            return f"{abs(a - b) / max(abs(b), 1e-12):.1%}"

        ch = [rel(vals[0], vals[1]) if len(vals) >= 2 else "-",
              rel(vals[1], vals[2]) if len(vals) >= 3 and not heads[2].startswith("later")
              else "-"]
        later = [h for h in heads if h.startswith("later")]
        if later:
            same = "dt " + later[-1].split("dt ")[-1]
            ch.append(rel(cols[later[-1]].get(k, math.nan), cols[same].get(k, math.nan)))
        else:
            ch.append("-")
        print(f"| {k} | " + " | ".join(f"{v:.4g}" for v in vals) + " | " + " | ".join(ch) + " |")


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--parts", default="vib,hop", help="comma list of vib, hop, map")
    ap.add_argument("--dt", type=float, default=1e-4, help="largest step (s)")
    ap.add_argument("--levels", type=int, default=3, help="dt, dt/2, ... (this many)")
    ap.add_argument("--duration", type=float, default=40.0, help="vibration runs (s)")
    ap.add_argument("--later", type=float, default=10.0, help="window opened this much later")
    ap.add_argument("--phases", type=int, default=8)
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--map", default="quick", choices=tuple(MAPS))
    ap.add_argument("--json", default=None, help="also write the numbers to this file")
    a = ap.parse_args(argv)
    dts = [a.dt / 2 ** k for k in range(a.levels)]
    parts = a.parts.split(",")
    record: dict[str, dict] = {}
    for part in parts:
        cols: dict[str, dict[str, float]] = {}
        cost: dict[str, tuple[float, float]] = {}
        for dt in dts:
            if part == "vib":
                s, n, w = vib_stats(dt, a.duration, a.phases, a.workers)
            elif part == "hop":
                s, n, w = hop_stats(dt, a.phases, a.workers)
            else:
                s, n, w = map_stats(dt, MAPS[a.map], a.phases, a.workers)
            cols[f"dt {dt:.3g}"] = s
            cost[f"dt {dt:.3g}"] = (n, w)
            print(f"[{part}] dt {dt:.3g}: {n:.4g} kernel steps, {w:.1f} s wall", file=sys.stderr,
                  flush=True)
        if part == "vib" and a.later > 0:
            for dt in dts[:2]:
                s, n, w = vib_stats(dt, a.duration, a.phases, a.workers, later=a.later)
                cols[f"later, dt {dt:.3g}"] = s
                cost[f"later, dt {dt:.3g}"] = (n, w)
        _table(part, cols)
        print("\n| run | kernel steps | wall (s) |\n|---|---|---|")
        for k, (n, w) in cost.items():
            print(f"| {k} | {n:.4g} | {w:.1f} |")
        record[part] = {"stats": cols, "cost": cost}
    if a.json:
        with open(a.json, "w") as f:
            json.dump(record, f, indent=1)


if __name__ == "__main__":
    main()
