"""`reproduce` says it compiles the core only when the core's own cache is cold (issue 23)."""

import os
import subprocess
import sys
from pathlib import Path

SRC = str(Path(__file__).resolve().parents[1] / "src")

SCRIPT = """
import sys
from bimodal import core
from bimodal.apps.reproduce import compile_core, core_cache_dir
from bimodal.model.params import vibration_preset
from bimodal.simulation.engine import simulate

simulate(vibration_preset().replace(**{"sim.duration": 0.01}))  # warms the cache
assert core_cache_dir() == core._cache_dir(), core_cache_dir()
print(compile_core(announce=True))
"""


def test_warm_core_cache_is_found_without_numba_cache_dir(tmp_path):
    # the user's setting: no NUMBA_CACHE_DIR, so the core's cache locator picks the folder;
    # run from an empty folder, so a check that walks "." finds nothing there
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["PYTHONPATH"] = SRC
    proc = subprocess.run([sys.executable, "-c", SCRIPT], cwd=tmp_path, capture_output=True,
                          text=True, env=env, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.strip() == "0.0"
    assert "compiling" not in proc.stderr, proc.stderr


def test_cache_dir_follows_numba_cache_dir(tmp_path, monkeypatch):
    from bimodal.apps.reproduce import core_cache_dir

    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    assert core_cache_dir() == tmp_path
