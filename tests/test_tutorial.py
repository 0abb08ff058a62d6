"""The tutorial notebook in examples/ runs from top to bottom (nbclient, a fresh kernel)."""

import shutil
from pathlib import Path

import nbformat
from nbclient import NotebookClient

NOTEBOOK = Path(__file__).resolve().parents[1] / "examples" / "tutorial.ipynb"


def test_tutorial_notebook_runs_and_writes_into_its_folder(tmp_path, monkeypatch):
    import bimodal

    # the kernel runs in tmp_path: point it at the bimodal under test (a relative
    # PYTHONPATH would no longer find it there)
    monkeypatch.setenv("PYTHONPATH", str(Path(bimodal.__file__).resolve().parents[1]))
    shutil.copy(NOTEBOOK, tmp_path / NOTEBOOK.name)
    nb = nbformat.read(tmp_path / NOTEBOOK.name, as_version=4)
    NotebookClient(nb, timeout=600, kernel_name="python3",
                   resources={"metadata": {"path": str(tmp_path)}}).execute()
    text = "\n".join(o.get("text", "") for c in nb.cells if c.cell_type == "code"
                     for o in c.get("outputs", []))
    errors = [o for c in nb.cells for o in c.get("outputs", []) if o.output_type == "error"]
    assert not errors
    # the notebook's numbers are those of the same run made here
    m = bimodal.simulate(bimodal.vibration_preset(0.219).replace(**{"sim.duration": 8.0})).metrics()
    assert f"mode {m.mode}, velocity {m.velocity_x * 1e3:.2f} mm/s" in text
    out = tmp_path / "tutorial-out"
    for name in ("run.nc", "run.png", "map.nc", "map.png", "run.html", "map.html"):
        assert (out / name).stat().st_size > 1000, name
    # nothing written beside the notebook except its folder
    assert {p.name for p in tmp_path.iterdir()} == {NOTEBOOK.name, "tutorial-out"}
