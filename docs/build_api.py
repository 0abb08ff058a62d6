"""Build the API reference (HTML, from the docstrings) with pdoc.

Run: python docs/build_api.py [OUT_DIR]      (default: api-docs/; open OUT_DIR/index.html)

pdoc is in the test extras (pip install ".[test]"); tests/test_api_docs.py builds it.
"""

import sys
from pathlib import Path

MODULES = [
    "bimodal.errors", "bimodal.model", "bimodal.analysis.metrics", "bimodal.analysis.hop",
    "bimodal.analysis.paper", "bimodal.analysis.energy", "bimodal.views",
    "bimodal.simulation.engine", "bimodal.simulation.result", "bimodal.simulation.ensemble",
    "bimodal.simulation.simulator", "bimodal.sweep", "bimodal.lab", "bimodal.planning",
    "bimodal.envs", "bimodal.apps.viewer", "bimodal.apps.example_data", "bimodal.apps.reproduce",
]
"""The public layers (pdoc documents each package's modules). The package itself loads
``simulate`` and friends lazily (so that ``import bimodal`` stays fast), which pdoc can neither follow nor resolve."""


def build(out: Path) -> Path:
    import pdoc
    import pdoc.render

    pdoc.render.configure(docformat="numpy", footer_text="bimodal API reference")
    pdoc.pdoc(*MODULES, output_directory=out)
    return out / "index.html"


if __name__ == "__main__":
    out = Path(sys.argv[1] if len(sys.argv) > 1 else "api-docs")
    print(f"wrote {build(out)}")
