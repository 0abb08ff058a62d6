"""Regenerate the README's viewer screenshots from the current code, in headless Chromium.

Run: python docs/make_screenshots.py [OUT_DIR]       (default: docs/img/)

Writes ``viewer_run.png`` (the Quick tour's hop, ``bimodal simulate --preset hopping
--torque 0.132 --duration 3``, opened at ``#t=1.2``: in flight, 0.67 s after lift-off) and
``viewer_map.png`` (the Quick tour's Fig. 17 sweep, 21 x 21 cells, one cell clicked with
``#cell=``). The sweep takes about 15 s on 2 cores. ``--quick`` uses a 5 x 5 map (the test
``tests/test_viewer.py`` runs it so). Needs a ``chromium`` or ``chromium-browser`` on PATH.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

RUN_TIME = 1.2
"""The run screenshot's time (s): the hop lifts off at 0.529 s (README.md says so; a test
holds the caption to the run)."""

MAP_GRID = {"force": "0:10:0.5", "torque": "0:0.03:0.0015"}
QUICK_GRID = {"force": "0:10:2.5", "torque": "0:0.03:0.0075"}
MAP_CELL = (12, 8)
"""The clicked cell of the full map (indices in grid order): F_Md = 6 N, T_Md = 12 mN m."""

FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--hide-scrollbars", "--virtual-time-budget=10000"]


def _chromium() -> str:
    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    if browser is None:
        sys.exit("make_screenshots: chromium is not installed (apt-get install chromium)")
    return browser


def shoot(page: Path, fragment: str, out: Path, size: str = "1280,800") -> Path:
    """Screenshot of a viewer page at ``fragment`` (``#t=...`` or ``#cell=...``)."""
    with tempfile.TemporaryDirectory() as profile:
        subprocess.run([_chromium(), *FLAGS, f"--user-data-dir={profile}",
                        f"--window-size={size}", f"--screenshot={out}",
                        page.resolve().as_uri() + fragment],
                       capture_output=True, timeout=180, check=True)
    return out


def make(out_dir: Path, quick: bool = False) -> list[Path]:
    """Simulate the run, sweep the map, write both pages and take both screenshots."""
    from bimodal.apps.viewer import write_view
    from bimodal.model.params import hopping_preset
    from bimodal.simulation import simulate
    from bimodal.sweep import save_map, sweep

    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        run = work / "hop.nc"
        simulate(hopping_preset(0.132).replace(**{"sim.duration": 3.0})).save(run)
        shots = [shoot(write_view(run), f"#t={RUN_TIME}", out_dir / "viewer_run.png")]
        grid = QUICK_GRID if quick else MAP_GRID
        cell = (2, 1) if quick else MAP_CELL
        save_map(sweep(hopping_preset(), grid, "serial" if quick else "process"), work / "map.nc")
        shots.append(shoot(write_view(work / "map.nc"), f"#cell={cell[0]},{cell[1]}",
                           out_dir / "viewer_map.png", size="1280,900"))
    return shots


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a != "--quick"]
    target = Path(args[0]) if args else Path(__file__).with_name("img")
    for p in make(target, quick="--quick" in sys.argv[1:]):
        print(f"saved {p}")
