"""The API reference builds from the docstrings (pdoc), with precise return types."""

import html
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _signature(page: Path, name: str) -> str:
    """The rendered signature of ``name`` as text, up to and including its return type."""
    text = page.read_text()
    i = text.index(f'<span class="name">{name}</span>')
    plain = " ".join(html.unescape(re.sub(r"<[^>]+>", "", text[i:i + 8000])).split())
    return plain[:plain.index(": View Source")]


def test_api_reference_builds_with_return_types(tmp_path):
    proc = subprocess.run([sys.executable, str(ROOT / "docs" / "build_api.py"), str(tmp_path)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "Warn" not in proc.stderr, proc.stderr[-3000:]
    api = tmp_path / "bimodal"
    for mod in ("simulation/engine", "simulation/result", "analysis/metrics", "sweep",
                "apps/viewer", "model/config_doc", "errors"):
        assert (api / f"{mod}.html").stat().st_size > 5000, mod
    assert "-> bimodal.simulation.result.SimulationResult" in _signature(
        api / "simulation" / "engine.html", "simulate")
    assert "-> bimodal.analysis.metrics.Metrics" in _signature(api / "simulation" / "result.html",
                                                               "metrics")
    assert "-> xarray.core.dataset.Dataset" in _signature(api / "sweep.html", "sweep")
    assert "-> matplotlib.figure.Figure" in _signature(api / "views" / "plotting_map.html",
                                                       "plot_map")
    # the docstrings are there, not only the names
    assert "Run one simulation of" in (api / "simulation" / "engine.html").read_text()


def test_package_is_typed():
    assert (ROOT / "src" / "bimodal" / "py.typed").exists()
