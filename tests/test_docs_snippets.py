"""Every ```python block and every ``bimodal ...`` line of a shell block in README.md and
docs/*.md runs as written, so a documented line cannot rot (issue 23).

- A ```python block runs unchanged as a script in an empty temporary folder.
- In a ```bash, ```sh or ```console block, each line that starts with ``bimodal `` (after
  an optional ``$ `` prompt; ``\\`` continues a line, ``#`` starts a comment) runs as
  ``python -m bimodal ...``, one after another in one empty folder, so a line may use a file
  an earlier line of the same block wrote. Only these changes are made, to keep the runtime
  modest: ``simulate`` and ``sweep`` lines without ``--duration`` get ``--duration 0.1``
  (the commands' own option: each run or cell simulates 0.1 s instead of its default). The
  lines :func:`heavy` names (minutes of work) run as written in the slow test only, with
  the rest of their block; in the quick test, a later line that reads a file such a line writes (its
  ``--out``) is left out too.
- A block preceded by ``<!-- snippet: skip (reason) -->`` is not run.
- Each script and command runs in a process of its own forked from a warm interpreter
  (tests/zygote.py: the package, numba and the core already loaded), with PYTHONPATH at
  this checkout's src and MPLBACKEND=Agg, as a fresh ``python`` with that environment runs
  it.
"""

from __future__ import annotations

import re
import shlex
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
SHELL = ("bash", "sh", "console")
SHORT = "0.1"

# commands that take minutes whatever their duration: why each is slow
HEAVY = {
    "plan": "builds the planning map (a sweep, about 2 min on 2 cores) on first use",
    "reproduce": "every figure of the paper, several minutes",
}


def heavy(args: list[str]) -> str | None:
    """Why a command line runs in the slow test only (None: it runs in the quick one)."""
    if args[1] == "sweep" and "--phases" in args:
        return "a sweep with several phases per cell: phases x cells runs"
    return HEAVY.get(args[1])


# python blocks that take minutes as written, by file and first line: why
SLOW_PYTHON = {
    ("ensembles.md", "import bimodal"): "an 8-phase ensemble and a 12-cell 8-phase sweep",
    ("planning.md", "import bimodal"): "builds the planning map (a sweep, about 2 min)",
    ("sweeps.md", "import bimodal.sweep"): "the 441-cell map of Fig. 17 (12 s idle, more loaded)",
}


@dataclass(frozen=True)
class Block:
    file: Path
    line: int
    lang: str
    text: str

    @property
    def id(self) -> str:
        return f"{self.file.name}:{self.line}"


def blocks() -> list[Block]:
    out = []
    fence = re.compile(r"^```(\w*)[^\n]*\n(.*?)^```", re.S | re.M)
    for path in DOCS:
        text = path.read_text()
        for m in fence.finditer(text):
            before = text[:m.start()].rstrip().splitlines()
            if before and before[-1].strip().startswith("<!-- snippet: skip"):
                continue
            out.append(Block(path, text[:m.start()].count("\n") + 1, m.group(1), m.group(2)))
    return out


def commands(block: Block) -> list[list[str]]:
    """The ``bimodal`` command lines of a shell block, as argument lists."""
    lines, cur = [], ""
    for raw in block.text.splitlines():
        cur += raw.rstrip()
        if cur.endswith("\\"):
            cur = cur[:-1] + " "
            continue
        lines.append(cur.strip())
        cur = ""
    out = []
    for line in lines:
        if block.lang == "console":
            if not line.startswith("$ "):
                continue  # the output shown
            line = line[2:]
        if line.startswith("bimodal "):
            out.append(shlex.split(line, comments=True))
    return out


def quick(args: list[str]) -> list[str]:
    if args[1] in ("simulate", "sweep") and "--duration" not in args:
        return [*args, "--duration", SHORT]
    return args


def run(zygote, args: list[str], cwd: Path, timeout: float = 600) -> None:
    proc = zygote.run(args, cwd, module="bimodal", timeout=timeout)
    assert proc.returncode == 0, f"{shlex.join(args)}: {proc.stderr[-3000:]}"


PYTHON = [b for b in blocks() if b.lang == "python"]
SHELLS = [b for b in blocks() if b.lang in SHELL and commands(b)]


def _python_param(b: Block):
    reason = SLOW_PYTHON.get((b.file.name, b.text.splitlines()[0]))
    marks = [pytest.mark.slow] if reason else []
    return pytest.param(b, id=b.id, marks=marks)


def test_the_docs_have_snippets():
    # the collection itself works: a broken fence pattern would test nothing
    assert len(PYTHON) >= 6 and len(SHELLS) >= 5
    assert any(b.file.name == "README.md" for b in PYTHON)


@pytest.mark.parametrize("block", [_python_param(b) for b in PYTHON])
def test_python_snippet_runs(block: Block, tmp_path: Path, zygote):
    script = tmp_path / "snippet.py"
    script.write_text(block.text)
    proc = zygote.run([str(script)], tmp_path, timeout=900)
    assert proc.returncode == 0, f"{block.id}:\n{block.text}\n{proc.stderr[-3000:]}"


@pytest.mark.parametrize("block", [pytest.param(b, id=b.id) for b in SHELLS
                                   if any(not heavy(a) for a in commands(b))])
def test_shell_snippet_runs(block: Block, tmp_path: Path, zygote):
    left_out: set[str] = set()  # files the heavy lines would have written
    for args in commands(block):
        if heavy(args) or left_out & set(args):
            if "--out" in args:
                left_out.add(args[args.index("--out") + 1])
            continue  # test_shell_snippet_with_heavy_commands_runs
        run(zygote, ["bimodal", *quick(args)[1:]], tmp_path)


@pytest.mark.slow  # heavy() gives each command's reason
@pytest.mark.parametrize("block", [pytest.param(b, id=b.id) for b in SHELLS
                                   if any(heavy(a) for a in commands(b))])
def test_shell_snippet_with_heavy_commands_runs(block: Block, tmp_path: Path, zygote):
    # the whole block, the heavy lines as written
    for args in commands(block):
        run(zygote, ["bimodal", *(args if heavy(args) else quick(args))[1:]], tmp_path,
            timeout=1800)
