"""How many members of the Fig. 17 map fall in each locomotion mode (issue 26's count).

Run:  nice python benchmarks/map_mode_counts.py                  # quick 5 x 5 map, 4 phases
      nice python benchmarks/map_mode_counts.py --map full --phases 8
      python benchmarks/map_mode_counts.py --from OUT/fig17_map.nc  # a map reproduce saved

Runs the map grid (``--map quick``: F_Md 0-10 N by 2.5, T_Md 0-30 mN m by 7.5; ``full``:
the 21 x 21 grid of Fig. 17) from ``--phases`` initial phases with the hopping preset and
prints the members per mode over the whole map and in the high-torque corner of issue 26
(T_Md >= 19.5 mN m, F_Md >= 4.5 N), and the majority map. It uses only the public sweep
API, so the same script run against another checkout (``PYTHONPATH=<other>/src``) counts
that checkout's classification of the same physics: that is how the before/after numbers
of docs/model.md ("Locomotion modes") were taken.
"""

from __future__ import annotations

import argparse
import collections
import json
import time

import numpy as np
from measured import marker

from bimodal.model.params import hopping_preset
from bimodal.sweep import decode, load_map, sweep

MAPS = {"full": {"force": "0:10:0.5", "torque": "0:0.03:0.0015"},
        "quick": {"force": "0:10:2.5", "torque": "0:0.03:0.0075"}}
HIGH_TORQUE = 0.0195
HIGH_FORCE = 4.5


def counts(ds) -> dict[str, dict[str, int]]:
    """Members per mode: over the map and in the high-torque corner."""
    modes = decode(ds["mode"]).transpose("force", "torque", "member")
    names = modes.values.astype(str)
    f = ds["force"].values[:, None, None]
    t = ds["torque"].values[None, :, None]
    corner = np.broadcast_to((t >= HIGH_TORQUE - 1e-12) & (f >= HIGH_FORCE - 1e-12), names.shape)
    return {"map": dict(collections.Counter(names.ravel().tolist())),
            "high-torque corner": dict(collections.Counter(names[corner].tolist()))}


def velocities(ds) -> list[str]:
    """The map's velocities (along X, member means) that docs/model.md quotes: the low-torque
    rows from the smallest to the largest force, and the range of the hopping cells'."""
    from bimodal.sweep import majority_view

    v = majority_view(ds)
    vx = v["velocity_x_mean"].transpose("force", "torque").values * 1e3
    major = decode(v["mode_majority"]).transpose("force", "torque").values.astype(str)
    f, t = ds["force"].values, ds["torque"].values
    out = []
    for tq in (0.0, 0.0015, 0.003):
        j = int(np.argmin(np.abs(t - tq)))
        cols = f > 0
        out.append(f"T_Md {t[j] * 1e3:g} mN m: velocity_x {vx[cols, j][0]:.1f} mm/s at"
                   f" {f[cols][0]:g} N to {vx[cols, j][-1]:.1f} mm/s at {f[cols][-1]:g} N")
    band = (t >= 0.006 - 1e-12) & (t <= 0.015 + 1e-12)
    hop = (major == "rotational-hopping") & band[None, :]
    if hop.any():
        out.append(f"rotational-hopping cells at 6-15 mN m: {int(hop.sum())}, velocity_x"
                   f" {vx[hop].min():.1f}-{vx[hop].max():.1f} mm/s")
    return out


def table(c: dict[str, dict[str, int]], how: str) -> list[str]:
    """The counts as a markdown table under its measured marker (tests/test_doc_tables.py)."""
    from bimodal.model.vocabulary import Mode

    names = [m.value for m in Mode if any(m.value in n for n in c.values())]
    out = [marker(f"map_mode_counts.py {how}"),
           "| members | " + " | ".join(names) + " |",
           "|---|" + "---|" * len(names)]
    label = {"map": "whole map",
             "high-torque corner": f"T_Md >= {HIGH_TORQUE * 1e3:g} mN m, F_Md >= {HIGH_FORCE:g} N"}
    for region, n in c.items():
        out.append(f"| {label[region]} ({sum(n.values()):,}) | "
                   + " | ".join(f"{n.get(k, 0):,}" for k in names) + " |")
    return out


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--map", default="quick", choices=tuple(MAPS))
    ap.add_argument("--phases", type=int, default=4)
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--json", default=None, help="also write the counts to this file")
    ap.add_argument("--from", dest="source", default=None,
                    help="count a saved ensemble map (e.g. reproduce's fig17_map.nc) instead")
    a = ap.parse_args(argv)
    t0 = time.perf_counter()
    if a.source:
        ds = load_map(a.source)
    else:
        ds = sweep(hopping_preset(), MAPS[a.map], phases=a.phases, progress=False,
                   executor="process" if a.workers > 1 else "serial", max_workers=a.workers)
    wall = time.perf_counter() - t0
    c = counts(ds)
    for line in table(c, "--from " + a.source if a.source else
                      f"--map {a.map} --phases {a.phases}"):
        print(line)
    print()
    for region, n in c.items():
        print(f"{region}: " + ", ".join(f"{k} {v}" for k, v in sorted(n.items())))
    major = decode(ds["mode_majority"]).transpose("torque", "force")
    print("\nmajority map (rows T_Md mN m, columns F_Md N "
          + " ".join(f"{f:g}" for f in ds["force"].values) + ")")
    for t, row in zip(ds["torque"].values[::-1], major.values[::-1], strict=True):
        print(f"{t * 1e3:5.1f} | " + " ".join(f"{m!s:>18}" for m in row))
    print()
    for line in velocities(ds):
        print(line)
    print(f"\n{ds.sizes['member'] * ds.sizes['force'] * ds.sizes['torque']} members,"
          f" {wall:.1f} s wall")
    if a.json:
        with open(a.json, "w") as fh:
            json.dump({"counts": c, "majority": major.values.astype(str).tolist(),
                       "wall_s": wall}, fh, indent=1)


if __name__ == "__main__":
    main()
