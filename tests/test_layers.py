"""Imports point down: each layer imports only the layers below it (docs/architecture.md).

An import inside ``if TYPE_CHECKING:`` does not count (it never runs). Imports inside
functions count: a lazy import is still a dependency.
"""

import ast
from pathlib import Path

import bimodal

SRC = Path(bimodal.__file__).parent

LAYERS = [
    ("errors", "util"),
    ("core",),
    ("model",),
    ("analysis",),
    ("views",),
    ("simulation",),
    ("sweep",),
    ("lab", "planning", "envs", "design"),
    ("apps",),
    ("cli", "__main__", "__init__"),
]
"""Bottom to top; a module may import its own layer and those listed before it."""

RANK = {name: i for i, names in enumerate(LAYERS) for name in names}


def _layer(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def _type_checking_lines(tree: ast.AST) -> set[int]:
    lines: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            for sub in node.body:
                for n in ast.walk(sub):
                    if hasattr(n, "lineno"):
                        lines.add(n.lineno)
    return lines


def imports(path: Path) -> list[tuple[int, str]]:
    """(line, imported bimodal module) of every import in ``path`` that can run."""
    mod = ".".join(path.relative_to(SRC.parent).with_suffix("").parts)
    pkg = mod.rsplit(".", 1)[0] if path.name != "__init__.py" else mod.removesuffix(".__init__")
    tree = ast.parse(path.read_text(encoding="utf-8"))
    skip = _type_checking_lines(tree)
    out = []
    for node in ast.walk(tree):
        if getattr(node, "lineno", None) in skip:
            continue
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg.split(".")[: len(pkg.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target == "bimodal":  # from bimodal import x: x is the module
                out += [(node.lineno, f"bimodal.{a.name}") for a in node.names]
            elif target.startswith("bimodal"):
                out.append((node.lineno, target))
        elif isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names if a.name.startswith("bimodal")]
    return out


def test_every_module_has_a_layer():
    for path in SRC.rglob("*.py"):
        mod = ".".join(path.relative_to(SRC.parent).with_suffix("").parts)
        assert _layer(mod) in RANK, f"{mod}: add its folder to LAYERS"


def test_imports_point_down():
    up = []
    for path in sorted(SRC.rglob("*.py")):
        mod = ".".join(path.relative_to(SRC.parent).with_suffix("").parts)
        own = RANK[_layer(mod)]
        for line, target in imports(path):
            if target == "bimodal.__version__" or target == "bimodal":
                continue
            if RANK.get(_layer(target), -1) > own:
                up.append(f"{path.relative_to(SRC)}:{line} imports {target}")
    assert not up, "imports that point up:\n" + "\n".join(up)


def test_the_core_knows_nothing_of_the_package():
    for path in (SRC / "core").glob("*.py"):
        for line, target in imports(path):
            assert target.startswith("bimodal.core"), f"core/{path.name}:{line} imports {target}"


def test_the_library_leaves_the_process_alone():
    """Importing and running the library changes neither numba's settings nor matplotlib's
    backend (the CLI picks Agg for itself)."""
    import subprocess
    import sys

    code = (
        "import matplotlib, numba\n"
        "before = (matplotlib.get_backend(), numba.config.CACHE_DIR)\n"
        "import bimodal\n"
        "from bimodal.simulation import simulate\n"
        "from bimodal.views.plotting import plot_result\n"
        "r = simulate(bimodal.vibration_preset().replace(**{'sim.duration': 0.05}))\n"
        "plot_result(r)\n"
        "import bimodal.lab.mocap, bimodal.cli.app\n"
        "after = (matplotlib.get_backend(), numba.config.CACHE_DIR)\n"
        "assert before == after, (before, after)\n"
    )
    env = {"MPLBACKEND": "svg", "PATH": "/usr/bin:/bin"}
    import os

    keep = ("HOME", "PYTHONPATH", "XDG_CACHE_HOME")
    env.update({k: v for k, v in os.environ.items() if k in keep})
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
