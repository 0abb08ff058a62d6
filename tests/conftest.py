import pytest

from bimodal.model.params import vibration_preset


@pytest.fixture(scope="session")
def vib():
    """Vibration preset, F_Md = 0.219 N (Sec. 3.1.1)."""
    return vibration_preset(0.219)


CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update",
                  "--disable-sync"]
CHROMIUM_HINT = ("headless Chromium is needed: on Debian or Ubuntu 'apt-get install chromium'"
                 " (.ci/run does this), or put a chromium or chromium-browser on PATH")


@pytest.fixture(scope="session")
def chromium():
    """Path of a Chromium; skips the test without one, except under CI=1 (then it fails)."""
    import os
    import shutil

    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    if browser is None:
        if os.environ.get("CI"):
            pytest.fail(f"chromium is not installed; {CHROMIUM_HINT}")
        pytest.skip(f"chromium is not installed; {CHROMIUM_HINT}")
    return browser


@pytest.fixture(scope="session")
def zygote():
    """A warm interpreter that forks one process per command (tests/zygote.py): the docs'
    snippets and the examples without 1.6 CPU-s of imports and core loading each."""
    import os
    from pathlib import Path

    from zygote import Zygote

    src = str(Path(__file__).resolve().parents[1] / "src")
    z = Zygote({**os.environ, "PYTHONPATH": src, "MPLBACKEND": "Agg"})
    yield z
    z.close()


# --- how `pytest -n 2` shares the suite between the two workers -----------------------------
# pyproject.toml runs pytest-xdist with --dist loadgroup --no-loadscope-reorder: a group goes
# to one worker whole, and the groups are handed out in the order of the collection. Each
# test file is one group, so its module fixtures are computed once, on one worker (a file
# split over both paid them twice); the signal, timing and process-pool files are one group
# ("processes"), so no two of them run at the same time (a pool of 2 beside another pool, or
# a stop timed while the other worker runs one); the files that take longest go first, so
# the short ones fill in at the end and neither core waits idle for a long test started
# last. SPLIT are long tests that share nothing with their file: each is its own group.

PROCESSES = ("test_ctrl_c", "test_faults", "test_pool_work", "test_sweep_cli",
             "test_sweep_run", "test_terrain_study")
"""Files of signals, timed stops and process pools: one group, one worker at a time."""

SPLIT = {
    "tests/test_vibration.py::test_micro_hopping_velocity_converges_over_16_phases[0.00075]":
        "vibration-16-phases-7.5e-4",
    "tests/test_vibration.py::test_micro_hopping_velocity_converges_over_16_phases[0.001]":
        "vibration-16-phases-1e-3",
}
"""Long independent tests, each its own group (no module fixture to share)."""

LONGEST_FIRST = ("vibration-16-phases-7.5e-4", "test_identify_geometry",
                 "vibration-16-phases-1e-3", "test_paper_claims", "processes",
                 "test_docs_snippets", "test_design", "test_cli", "test_core_cache",
                 "test_viewer", "test_cli_errors", "test_examples", "test_plan_terrain")
"""Groups that take longest (CPU seconds of a measured run, most first); the others follow
in the order of the collection. The first two start together, one on each worker; on a
machine whose numba cache is cold both compile the core into the user's cache at once (the
same files; numba writes each atomically), and every later test loads it. test_core_cache
no longer compiles a copy of its own in the default run: it seeds its cache from the
user's without the integrator's entry point (45 CPU-s less; the full compilation into an
empty cache is its slow test)."""


def _group(item) -> str:
    explicit = [m for m in item.iter_markers("xdist_group")]
    if explicit:
        return "_".join(sorted(str(m.args[0] if m.args else m.kwargs.get("name", "default"))
                               for m in explicit))
    if item.nodeid in SPLIT:
        return SPLIT[item.nodeid]
    stem = item.path.stem
    return "processes" if stem in PROCESSES else stem


def pytest_collection_modifyitems(config, items):
    groups = {}
    for item in items:
        name = _group(item)
        if not any(item.iter_markers("xdist_group")):
            item.add_marker(pytest.mark.xdist_group(name))
        groups.setdefault(name, len(groups))
    rank = {g: (LONGEST_FIRST.index(g) if g in LONGEST_FIRST else len(LONGEST_FIRST) + k)
            for g, k in groups.items()}
    # a stable sort: a file keeps its own order (and pytest's grouping by fixture)
    items.sort(key=lambda item: rank[_group(item)])
