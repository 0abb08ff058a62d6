"""The compiled core's numba cache: one per machine, numba version and core version.

The cache folder is named by the core's source digest and holds no trace of the checkout's
path, so a second clone (or an installed wheel) loads what the first compiled; and
``reproduce`` says it compiles only when that cache is cold (issue 23).
"""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
BIMODAL = SRC / "bimodal"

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


def _env(**extra: str) -> dict[str, str]:
    # the user's setting: no NUMBA_CACHE_DIR, so the core's cache locator picks the folder
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR",
                                                             "NUMBA_DEBUG_CACHE")}
    env.update(extra)
    return env


def test_cache_dir_follows_numba_cache_dir(tmp_path, monkeypatch):
    from bimodal.apps.reproduce import core_cache_dir

    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    assert core_cache_dir() == tmp_path


def _reproduce(src: Path, cache: Path, root: Path) -> subprocess.CompletedProcess:
    """``reproduce`` of one map cell per force and torque, from the package copy ``src``,
    with ``cache`` as the user's cache folder (XDG_CACHE_HOME)."""
    return subprocess.run(
        [sys.executable, "-m", "bimodal", "reproduce", "--quick", "--only", "fig17",
         "--phases", "1", "--out", str(root / "out")],
        capture_output=True, text=True, timeout=600, cwd=root,
        env=_env(PYTHONPATH=str(src), XDG_CACHE_HOME=str(cache)))


def _assert_compiled_then_mapped(cold: subprocess.CompletedProcess) -> None:
    assert cold.returncode == 0, cold.stderr[-2000:]
    err = cold.stderr.replace("\r", "\n")
    assert "compiling the simulator core with numba" in err and "compiled in" in err
    assert err.index("compiling") < err.index("reproduce:")
    # the map step has its own bar, cell by cell (the quick map is 6 x 9 cells, 1 phase each)
    assert "sweep: 100%" in err and "54/54" in err


def _seed_all_but_the_entry_point(cache: Path) -> None:
    """Put the user's compiled core into ``cache`` without the integrator's entry point
    (``integrator.run``, whose index is what ``compile_core`` looks for): reproduce then
    finds the cache cold, says so and compiles what is missing (about 3 s), where a cache
    empty of every kernel costs a full compilation (about 45 CPU-s, a tenth of the suite;
    the slow test below). The user's cache is the one the rest of the suite loads, filled
    by the first kernel call on a fresh machine."""
    # the user's setting (no NUMBA_CACHE_DIR), whatever this process was started with
    found = subprocess.run(
        [sys.executable, "-c", "from bimodal.apps.reproduce import compile_core, core_cache_dir;"
         " compile_core(); print(core_cache_dir())"],
        capture_output=True, text=True, timeout=600, env=_env(PYTHONPATH=str(SRC)))
    assert found.returncode == 0, found.stderr[-2000:]
    user = Path(found.stdout.strip()) / "core"
    assert any(user.glob("integrator.run-*.nbi")), user
    shutil.copytree(user, cache / "bimodal" / user.parent.name / "core",
                    ignore=shutil.ignore_patterns("integrator.run-*"))


@pytest.fixture(scope="module")
def two_checkouts(tmp_path_factory):
    """A cache made cold by its missing entry point, filled by ``reproduce`` from one copy
    of the package, then used from a second copy at another path (as a fresh clone would):
    every kernel of the cache was compiled at a third path (the suite's checkout), so the
    second copy loading them all is the property a second clone relies on."""
    root = tmp_path_factory.mktemp("checkouts")
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc")
    a, b = root / "first" / "src", root / "second-clone" / "deeper" / "src"
    for dst in (a, b):
        shutil.copytree(BIMODAL, dst / "bimodal", ignore=ignore)
    cache = root / "xdg-cache"
    _seed_all_but_the_entry_point(cache)
    cold = _reproduce(a, cache, root)
    # the same first run a reproduce does, from the other copy, with numba's cache log on
    warm = subprocess.run(
        [sys.executable, "-c", "from bimodal.apps.reproduce import compile_core;"
         " from bimodal.model.params import vibration_preset;"
         " from bimodal.simulation.engine import simulate;"
         " print('took', compile_core(announce=True));"
         " simulate(vibration_preset().replace(**{'sim.duration': 0.01}))"],
        capture_output=True, text=True, timeout=600, cwd=root,
        env=_env(PYTHONPATH=str(b), XDG_CACHE_HOME=str(cache), NUMBA_DEBUG_CACHE="1"))
    return cold, warm, cache


@pytest.mark.slow
def test_reproduce_compiles_the_whole_core_into_an_empty_cache(tmp_path):
    # the first run on a fresh machine: no folder, no kernel (a full compilation)
    src = tmp_path / "src"
    shutil.copytree(BIMODAL, src / "bimodal",
                    ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    cache = tmp_path / "xdg-cache"
    cold = _reproduce(src, cache, tmp_path)
    _assert_compiled_then_mapped(cold)
    (folder,) = (cache / "bimodal").iterdir()
    assert any((folder / "core").glob("integrator._run-*.nbi"))


def test_reproduce_says_when_it_compiles_and_counts_the_map_cells(two_checkouts):
    cold, warm, _ = two_checkouts
    _assert_compiled_then_mapped(cold)
    assert warm.returncode == 0, warm.stderr[-2000:]
    assert "compiling" not in warm.stderr  # cached now: nothing to say
    assert "took 0.0" in warm.stdout


def test_a_second_checkout_loads_the_compiled_core_and_compiles_nothing(two_checkouts):
    _, warm, cache = two_checkouts
    assert warm.returncode == 0, warm.stderr[-2000:]
    log = warm.stdout
    assert "[cache] data loaded" in log, log[-2000:]
    assert "data saved" not in log and "index saved" not in log, log[-2000:]
    # one folder for this core, named by its digest; no checkout path hashed into it
    (folder,) = (cache / "bimodal").iterdir()
    assert folder.name.endswith(__import__("bimodal.core").core.source_digest()[:16])
    assert [p.name for p in folder.iterdir()] == ["core"]


# a kernel of its own (not inlined: core/jit.py), so the map's run cached it
CALL_KERNEL = ("import warnings; warnings.simplefilter('always');"
               " from bimodal.core.motor import centrifugal_force;"
               " print('force', centrifugal_force(0.0, 0.0, 0.0, 0.0))")


@pytest.mark.parametrize("damage", ["truncated data", "junk index"])
def test_a_damaged_cache_file_is_rebuilt_with_one_warning(two_checkouts, damage):
    # issue 22, class 1: a truncated .nbc or a junk .nbi made every command fail
    _, _, cache = two_checkouts
    (folder,) = (cache / "bimodal").iterdir()
    core = folder / "core"
    (nbi,) = core.glob("motor.centrifugal_force-*.nbi")
    if damage == "junk index":
        nbi.write_bytes(b"junk\n")
    else:
        for nbc in core.glob("motor.centrifugal_force-*.nbc"):
            nbc.write_bytes(nbc.read_bytes()[:20])
    env = _env(PYTHONPATH=str(SRC), XDG_CACHE_HOME=str(cache))
    first = subprocess.run([sys.executable, "-c", CALL_KERNEL], capture_output=True,
                           text=True, timeout=600, env=env)
    assert first.returncode == 0, first.stderr[-2000:]
    assert "force (0.0, 0.0)" in first.stdout
    assert first.stderr.count("had a damaged file: it is rebuilt") == 1, first.stderr[-2000:]
    again = subprocess.run([sys.executable, "-c", CALL_KERNEL], capture_output=True,
                           text=True, timeout=600, env=env)
    assert again.returncode == 0 and "damaged" not in again.stderr, again.stderr[-2000:]


# last in the file: on a machine whose cache is cold, the other worker fills the user's cache
# while this file compiles into its own (tests/conftest.py, LONGEST_FIRST)
def test_warm_core_cache_is_found_without_numba_cache_dir(tmp_path):
    # run from an empty folder, so a check that walks "." finds nothing there
    proc = subprocess.run([sys.executable, "-c", SCRIPT], cwd=tmp_path, capture_output=True,
                          text=True, env=_env(PYTHONPATH=str(SRC)), timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.strip() == "0.0"
    assert "compiling" not in proc.stderr, proc.stderr
