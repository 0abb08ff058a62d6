"""Does the identification's cheap map give the full map's verdicts? (docs/identification.md,
"The map proxy").

    python benchmarks/map_proxy_validation.py [GEOMETRY.toml]

On the presets' robot (or GEOMETRY.toml over the hopping preset), every map claim is measured
twice by the same functions (:mod:`bimodal.analysis.map_claims`): on the proxy
``bimodal identify geometry`` scores (the ``reproduce --quick`` grid, 6 x 9 cells, and the
experiment's 25 conditions, 4 initial phases each) and on what ``bimodal reproduce`` runs
(the 21 x 21 Fig. 17(b) grid and the 25 conditions, 8 phases each). Prints a markdown table
(value and pass of each, whether they agree) whose first line is the marker a doc carries.
"""

from __future__ import annotations

import sys
import time

from measured import marker


def main(argv: list[str]) -> int:
    from bimodal.analysis import map_claims as mc
    from bimodal.analysis.paper import CLAIMS
    from bimodal.lab import geometry_claims as gc
    from bimodal.model.config_io import load_config
    from bimodal.model.params import hopping_preset
    from bimodal.sweep import majority_view, sweep

    hop = hopping_preset()
    if argv:
        hop = load_config(argv[0], hop)
    s = gc.Settings()
    t0 = time.perf_counter()
    proxy = gc.claims_from_maps(*gc.run_maps(hop, s))
    t_proxy = time.perf_counter() - t0
    t0 = time.perf_counter()
    full = sweep(hop, {"force": "0:10:0.5", "torque": "0:0.03:0.0015"}, phases=8,
                 progress=False)
    exp = sweep(hop, {"force": list(mc.EXPERIMENT_FORCES), "torque": list(mc.EXPERIMENT_TORQUES)},
                phases=8, progress=False)
    measures = mc.measure_map(full, majority_view(full))
    measures.update(mc.measure_experiment(exp))
    t_full = time.perf_counter() - t0
    src = f" {argv[0]}" if argv else ""
    print(marker(f"map_proxy_validation.py{src}"))
    print("| claim | proxy (6 x 9 cells, 4 phases; 25 conditions, 4 phases) | full (21 x 21,"
          " 8 phases; 25 conditions, 8 phases) | same verdict |")
    print("|---|---|---|---|")
    agree = 0
    for key, c in proxy.items():
        m = measures.get(key)
        fv = float("nan") if m is None else m.value
        fh = CLAIMS[key].holds(fv)
        same = fh == c["holds"]
        agree += same
        print(f"| {key} | {c['value']:.4g} {'pass' if c['holds'] else 'FAIL'} |"
              f" {fv:.4g} {'pass' if fh else 'FAIL'} | {'yes' if same else '**no**'} |")
    print(f"\n{agree} of {len(proxy)} verdicts agree; proxy {t_proxy:.0f} s wall in one process,"
          f" full {t_full:.0f} s wall on the process pool.")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
