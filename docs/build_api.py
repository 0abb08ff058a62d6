"""Build the API reference (HTML, from the docstrings) with pdoc.

Run: python docs/build_api.py [OUT_DIR]      (default: api-docs/; open OUT_DIR/index.html)

pdoc is in the test extras (pip install ".[test]"); tests/test_api_docs.py builds it.
"""

import sys
from pathlib import Path

MODULES = [
    "bimodal.params", "bimodal.config_io", "bimodal.config_doc", "bimodal.gravity",
    "bimodal.simulation", "bimodal.result", "bimodal.analysis", "bimodal.hop", "bimodal.sweep",
    "bimodal.plotting", "bimodal.plotting_map", "bimodal.animation", "bimodal.viewer",
    "bimodal.mocap", "bimodal.tracking", "bimodal.identify", "bimodal.testbed",
    "bimodal.example_data", "bimodal.reproduce", "bimodal.simulator", "bimodal.energy",
    "bimodal.planning", "bimodal.envs",
]
"""The public modules, listed one by one: the package itself loads ``simulate`` and friends
lazily (so that ``import bimodal`` stays fast), which pdoc can neither follow nor resolve."""


def build(out: Path) -> Path:
    import pdoc
    import pdoc.render

    pdoc.render.configure(docformat="numpy", footer_text="bimodal API reference")
    pdoc.pdoc(*MODULES, output_directory=out)
    return out / "index.html"


if __name__ == "__main__":
    out = Path(sys.argv[1] if len(sys.argv) > 1 else "api-docs")
    print(f"wrote {build(out)}")
