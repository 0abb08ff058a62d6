"""The Fig. 17 map's region claims (issue 26), as a markdown table for docs/model.md.

Run:  nice python benchmarks/map_region_claims.py                      # quick map, 8 phases
      nice python benchmarks/map_region_claims.py --map full --phases 8
      nice python benchmarks/map_region_claims.py --from OUT            # maps bimodal
                                                                        # reproduce wrote

Runs what ``bimodal reproduce --only fig17`` runs (``--map quick``: the map of ``--quick``
and the experiment's 25 conditions from half the phases; ``full``: the 21 x 21 map and the 25
conditions from ``--phases``), or reads the maps a reproduction saved in ``OUT``
(``fig17_map.nc``, ``fig17a_grid.nc``), and prints each claim of
:mod:`bimodal.analysis.map_claims` with its value, its band and whether it holds, then the
majority modes of the 25 conditions. Nothing is tuned: the table is what the functions give.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from measured import marker

from bimodal.analysis import map_claims as mc
from bimodal.analysis.paper import CLAIMS
from bimodal.model.params import hopping_preset
from bimodal.sweep import decode, load_map, sweep

CLAIM_FUNCS = {
    "map_regions_connected": ("map", mc.regions_connected),
    "map_interior_agreement": ("map", mc.interior_agreement),
    "map_hopping_above_vibration": ("map", mc.hopping_above_vibration),
    "exp_crawling_not_rising": ("grid", mc.crawling_not_rising),
    "exp_crawling_at_0.37N": ("grid", mc.crawling_at),
    "exp_micro_hopping_at_5.86_9.16N": ("grid", mc.micro_hopping_at),
}


def maps(kind: str, phases: int, workers: int):
    from bimodal.apps.reproduce.steps import MAP_GRID, QUICK_MAP_GRID

    ex = {"executor": "process" if workers > 1 else "serial", "max_workers": workers,
          "progress": False}
    grid = QUICK_MAP_GRID if kind == "quick" else MAP_GRID
    n_exp = max(1, phases // 2) if kind == "quick" else phases
    m = sweep(hopping_preset(), grid, phases=phases, **ex)
    g = sweep(hopping_preset(), {"force": list(mc.EXPERIMENT_FORCES),
                                 "torque": list(mc.EXPERIMENT_TORQUES)}, phases=n_exp, **ex)
    return m, g


def table(m, g) -> list[str]:
    lines = ["| claim | source | basis | value | band | holds | ours |",
             "|---|---|---|---|---|---|---|"]
    for key, (which, fn) in CLAIM_FUNCS.items():
        r = fn(m if which == "map" else g)
        c = CLAIMS[key]
        lines.append(f"| {key} | {c.source} | {c.basis} | {r.value:.3g} | {c.band} |"
                     f" {'pass' if c.holds(r.value) else 'FAIL'} | {r.text} |")
    return lines


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--map", default="quick", choices=("quick", "full"))
    ap.add_argument("--phases", type=int, default=8)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--from", dest="src", default=None,
                    help="read fig17_map.nc and fig17a_grid.nc from this folder")
    a = ap.parse_args(argv)
    t0 = time.perf_counter()
    if a.src:
        m, g = load_map(Path(a.src) / "fig17_map.nc"), load_map(Path(a.src) / "fig17a_grid.nc")
        how = f"--from {a.src}"
    else:
        m, g = maps(a.map, a.phases, a.workers)
        how = f"--map {a.map} --phases {a.phases}"
    wall = time.perf_counter() - t0

    print(marker(f"map_region_claims.py {how}"))
    print("\n".join(table(m, g)))
    major = decode(g["mode_majority"]).transpose("torque", "force")
    prob = g["mode_probability"].transpose("torque", "force").values
    print(f"\nthe 25 conditions, majority over {g.sizes['member']} phases (rows T_Md mN m,"
          " columns F_Md " + " ".join(f"{f:g}" for f in g["force"].values) + " N)")
    for t, row, p in zip(g["torque"].values[::-1], major.values[::-1], prob[::-1], strict=True):
        print(f"{t * 1e3:5.2f} | " + " ".join(f"{x!s:>18} {q:.2f}" for x, q in
                                               zip(row, p, strict=True)))
    print(f"\nmap {dict(m.sizes)}, grid {dict(g.sizes)}; {wall:.1f} s wall")


if __name__ == "__main__":
    main()
