"""The package's documented names: every name in `bimodal.__all__` resolves in a fresh
interpreter, `dir(bimodal)` lists them, and `import bimodal` stays light (issue 23)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

SRC = str(Path(__file__).resolve().parents[1] / "src")

PROBE = """
import json, sys
import bimodal
heavy = sorted(m for m in ("numba", "xarray", "matplotlib", "pandas", "dask", "scipy")
               if m in sys.modules)
listed = dir(bimodal)
missing_dir = [n for n in bimodal.__all__ if n not in listed]
kinds = {n: type(getattr(bimodal, n)).__name__ for n in bimodal.__all__}
print(json.dumps({"heavy": heavy, "missing_dir": missing_dir, "kinds": kinds}))
"""


def _fresh(code: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": SRC}
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=env, timeout=300)


def test_every_name_in_all_resolves_in_a_fresh_interpreter():
    proc = _fresh(PROBE)
    assert proc.returncode == 0, proc.stderr[-3000:]
    out = json.loads(proc.stdout.splitlines()[-1])
    assert out["heavy"] == [], "import bimodal pulled in " + ", ".join(out["heavy"])
    assert out["missing_dir"] == []
    kinds = out["kinds"]
    for name in ("simulate", "simulate_ensemble", "load_result", "write_view", "plot_map",
                 "plan", "reproduce", "hopping_preset"):
        assert kinds[name] == "function", (name, kinds[name])
    for name in ("SimulationResult", "Simulator", "Config", "Metrics"):
        assert kinds[name] == "type", (name, kinds[name])
    assert kinds["sweep"] == "_CallableModule"  # bimodal.sweep(...) and bimodal.sweep.save_map


def test_star_import_and_unknown_names():
    proc = _fresh("from bimodal import *; print(simulate.__name__, SimulationResult.__name__)")
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.split() == ["simulate", "SimulationResult"]
    import bimodal

    with pytest.raises(AttributeError, match="no attribute 'simulat'"):
        bimodal.simulat  # noqa: B018


def test_import_time_has_no_numba():
    env = {**os.environ, "PYTHONPATH": SRC}
    proc = subprocess.run([sys.executable, "-X", "importtime", "-c", "import bimodal"],
                          capture_output=True, text=True, env=env, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    modules = [line.rsplit("|", 1)[-1].strip() for line in proc.stderr.splitlines()
               if line.startswith("import time:")]
    assert "bimodal" in modules
    assert not [m for m in modules if m.split(".")[0] == "numba"]


def test_all_lists_every_lazy_name():
    import bimodal

    assert set(bimodal._LAZY) <= set(bimodal.__all__)
    assert len(set(bimodal.__all__)) == len(bimodal.__all__)
