"""The claims table of two `bimodal reproduce` runs side by side (docs/model.md, "The printed
model as the default").

    bimodal reproduce --out reproduce-printed                # the defaults
    bimodal reproduce --out reproduce-before --set elastic.friction=coulomb \
        --set elastic.rod=extensible                         # coulomb, k_a 1.5e4
    python benchmarks/claims_table.py reproduce-before reproduce-printed
    python benchmarks/claims_table.py A B --labels "label of A" "label of B"

Prints a markdown table, one row per claim (statement shortened), each run's value and
pass/fail, then the counts; the first line is the marker a doc carries above the table.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from measured import marker


def _short(text: str, n: int) -> str:
    return text if len(text) <= n else text[: n - 3].rsplit(" ", 1)[0] + " ..."


def main(argv: list[str]) -> int:

    labels = ["coulomb, extensible (k_a 1.5e4)", "apparent-capped, inextensible (default)"]
    if "--labels" in argv:
        i = argv.index("--labels")
        labels, argv = argv[i + 1:i + 3], argv[:i] + argv[i + 3:]
    if len(argv) != 2 or len(labels) != 2:
        print(__doc__)
        return 2
    runs = [json.loads((Path(a) / "claims.json").read_text()) for a in argv]

    print(marker("claims_table.py BEFORE AFTER"))
    print(f"| claim | paper | {labels[0]} | {labels[1]} |")
    print("|---|---|---|---|")
    for a, b in zip(*runs, strict=True):
        cells = [("pass " if c["passed"] else "**FAIL** ") + _short(c["ours"], 70)
                 for c in (a, b)]
        print(f"| {a['figure']}: {_short(a['statement'], 90)} | {a['paper']} | {cells[0]} |"
              f" {cells[1]} |")
    print()
    print(" against ".join(f"{sum(c['passed'] for c in r)} of {len(r)}" for r in runs) + ".")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
