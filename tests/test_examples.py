"""Each script in examples/ runs as a newcomer would run it (``python SCRIPT FOLDER``, in a
process forked from a warm interpreter, tests/zygote.py; the last test starts a fresh one)."""

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).parent.parent / "examples").glob("*.py"))


def test_there_are_examples():
    assert {p.stem for p in EXAMPLES} >= {"vibration_propulsion", "rotational_hopping", "sweep_map"}


@pytest.mark.parametrize("script", EXAMPLES, ids=lambda p: p.stem)
def test_example_runs(script, tmp_path, zygote):
    out, cwd = tmp_path / "out", tmp_path / "cwd"
    out.mkdir()
    cwd.mkdir()
    proc = zygote.run([str(script), str(out)], cwd, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert proc.stdout.strip()
    written = [p for p in out.iterdir() if p.stat().st_size > 0]
    assert written
    assert not list(cwd.iterdir())   # into the folder it was given only


def test_examples_write_into_a_folder_they_name_not_the_current_one(tmp_path):
    import os

    import bimodal

    script = next(p for p in EXAMPLES if p.stem == "rotational_hopping")
    # run from tmp_path: a relative PYTHONPATH would not find the bimodal under test there
    env = {**os.environ, "PYTHONPATH": str(Path(bimodal.__file__).resolve().parents[1])}
    proc = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                          timeout=600, cwd=tmp_path, env=env)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert [p.name for p in tmp_path.iterdir()] == ["examples-out"]
    written = list((tmp_path / "examples-out" / "rotational_hopping").iterdir())
    assert written and f"wrote {Path('examples-out/rotational_hopping')}/" in proc.stdout
