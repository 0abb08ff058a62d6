"""`bimodal.sweep()` from a plain script (no `if __name__ == "__main__":`) works, and shows
progress by default only where a person is watching (issue 23, item 2)."""

import io
import os
import subprocess
import sys
import types
from pathlib import Path

import pytest

SRC = str(Path(__file__).resolve().parents[1] / "src")

PLAIN = """\
import bimodal

print("top level ran")
ds = bimodal.sweep(bimodal.hopping_preset(), {"force": "1,2", "torque": "0.003"},
                   duration=0.05, max_workers=2)
print("modes", ds["mode"].values.ravel().tolist())
"""


def test_sweep_from_a_script_without_a_main_guard(tmp_path):
    script = tmp_path / "first.py"
    script.write_text(PLAIN)
    env = {**os.environ, "PYTHONPATH": SRC}
    proc = subprocess.run([sys.executable, str(script)], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    # the workers did not run the script's top level again (their stdout is this one's)
    assert proc.stdout.count("top level ran") == 1, proc.stdout
    assert "modes [" in proc.stdout
    # nobody watches a captured stderr: no progress bar by default
    assert "sweep:" not in proc.stderr, proc.stderr


def test_the_main_module_keeps_its_spec():
    from bimodal.sweep.executors import _main_not_rerun

    main = sys.modules["__main__"]
    before = main.__spec__
    with _main_not_rerun():
        assert main.__spec__.name == "__main__"
    assert main.__spec__ is before


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_by_default_where_someone_watches(monkeypatch):
    from bimodal.sweep import someone_watching

    monkeypatch.delitem(sys.modules, "IPython", raising=False)
    monkeypatch.setattr(sys, "stderr", io.StringIO())
    assert not someone_watching()
    monkeypatch.setattr(sys, "stderr", _Tty())
    assert someone_watching()
    # a Jupyter kernel (a notebook): its stderr is no terminal
    monkeypatch.setattr(sys, "stderr", io.StringIO())
    kernel = types.SimpleNamespace(config={"IPKernelApp": {}})
    monkeypatch.setitem(sys.modules, "IPython",
                        types.SimpleNamespace(get_ipython=lambda: kernel))
    assert someone_watching()
    terminal_ipython = types.SimpleNamespace(config={"TerminalIPythonApp": {}})
    monkeypatch.setitem(sys.modules, "IPython",
                        types.SimpleNamespace(get_ipython=lambda: terminal_ipython))
    assert not someone_watching()


@pytest.mark.parametrize("value", [True, False])
def test_explicit_progress_wins(value, monkeypatch, capsys):
    import bimodal

    ds = bimodal.sweep(bimodal.hopping_preset(), {"force": "1"}, executor="serial",
                       duration=0.02, progress=value)
    assert ("sweep:" in capsys.readouterr().err) is value
    assert ds["mode"].size == 1
