"""Numbers that cannot go stale (issue 20): a model-dependent table in the docs carries, on
the line above it, the benchmark script that printed it and the core's source digest it was
measured with::

    <!-- measured: benchmarks/SCRIPT.py [ARGS], core sha256 0123456789ab, presets sha256 ... -->

A table whose digests differ from the current core's or the current presets' (the defaults
and the identified geometry: a change of a default changes the numbers too) fails here:
re-run its script and paste what it prints. Tables without the marker are not checked (the
closing notes list which are still to be moved under a script).
"""

import re
from pathlib import Path

import pytest

from bimodal.core import source_digest

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
MARKER = re.compile(r"<!-- measured: (benchmarks/\S+\.py)([^,]*), core sha256 ([0-9a-f]+)"
                    r"(?:, presets sha256 ([0-9a-f]+))? -->")


def markers() -> list[tuple[str, int, str, str, str]]:
    out = []
    for doc in DOCS:
        for i, line in enumerate(doc.read_text().splitlines(), 1):
            for m in MARKER.finditer(line):
                out.append((doc.name, i, m.group(1), m.group(2).strip(), m.group(3),
                            m.group(4)))
    return out


def test_there_are_measured_tables():
    assert markers(), "no table carries a measured marker"


@pytest.mark.parametrize("doc,line,script,args,digest,presets",
                         [pytest.param(*m, id=f"{m[0]}:{m[1]}") for m in markers()])
def test_a_measured_table_is_of_the_current_core(doc, line, script, args, digest, presets):
    from bimodal.model.params import presets_digest

    assert (ROOT / script).is_file(), f"{doc}:{line}: {script} does not exist"
    now = source_digest()[:12]
    assert digest == now, (f"{doc}:{line}: the table was measured with core {digest}, the core"
                           f" is {now} now: run python {script} {args} and paste its output")
    assert presets is not None, f"{doc}:{line}: the marker names no presets digest"
    assert presets == presets_digest()[:12], (
        f"{doc}:{line}: the table was measured on presets {presets}, they are"
        f" {presets_digest()[:12]} now (a default or the geometry changed): run python"
        f" {script} {args} and paste its output")


def test_the_marker_is_followed_by_a_table():
    for doc, line, *_rest in markers():
        lines = (ROOT / ("README.md" if doc == "README.md" else f"docs/{doc}")).read_text()
        following = lines.splitlines()[line:line + 3]
        assert any(x.lstrip().startswith("|") for x in following), (
            f"{doc}:{line}: the marker is not right above a table")


def test_the_benchmarks_build_their_markers_in_one_place():
    # benchmarks/measured.py writes the marker this file reads; a script that spelled it
    # out itself would drift from it unseen
    import importlib.util

    spec = importlib.util.spec_from_file_location("measured", ROOT / "benchmarks/measured.py")
    measured = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(measured)
    m = MARKER.fullmatch(measured.marker("plan_rough.py --terrain-seeds 0 1"))
    assert m and m.group(1, 2) == ("benchmarks/plan_rough.py", " --terrain-seeds 0 1")
    from bimodal.model.params import presets_digest

    assert m.group(3, 4) == (source_digest()[:12], presets_digest()[:12])
    spelled = [p.name for p in sorted((ROOT / "benchmarks").glob("*.py"))
               if p.name != "measured.py" and "source_digest()[:12]" in p.read_text()]
    assert not spelled, f"these build their own marker: {spelled}"
