"""The error hierarchy: one base class, and the CLI status of each kind in one place."""

import ast
from pathlib import Path

import pytest

from bimodal import errors
from bimodal.cli.app import exit_code

SRC = Path(errors.__file__).parent


def _classes():
    return [c for c in vars(errors).values()
            if isinstance(c, type) and issubclass(c, Exception) and c.__module__ == errors.__name__]


def test_every_error_derives_from_the_base_class():
    assert len(_classes()) >= 10
    for cls in _classes():
        assert issubclass(cls, errors.BimodalError), cls


@pytest.mark.parametrize(("cls", "code"), [
    (errors.ConfigError, 2), (errors.InputFileError, 2), (errors.MeasurementError, 2),
    (errors.TrackingError, 2), (errors.IdentificationError, 2), (errors.ConvergenceError, 2),
    (errors.CheckpointError, 2), (errors.MissingDependencyError, 2),
    (errors.OutputError, 1), (errors.SimulationError, 1),
])
def test_exit_codes(cls, code):
    assert exit_code(cls("x")) == code
    assert str(cls("one line")) == "one line"


def test_foreign_exceptions_exit_1():
    assert exit_code(ValueError("x")) == 1


def test_no_exception_class_outside_the_hierarchy():
    """An exception class anywhere in the package derives from a bimodal error (or is a
    control-flow signal such as KeyboardInterrupt)."""
    from importlib import import_module

    bad = []
    for path in SRC.rglob("*.py"):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.ClassDef) and node.name.endswith(("Error", "Failed",
                                                                      "Diverged", "Died")):
                mod = ".".join(path.relative_to(SRC.parent).with_suffix("").parts)
                cls = getattr(import_module(mod.removesuffix(".__init__")), node.name)
                if not issubclass(cls, errors.BimodalError):
                    bad.append(f"{mod}.{node.name}")
    assert not bad, bad
