"""The package's exceptions: one base class, one subclass per kind of failure.

Every error the package raises on purpose is a :class:`BimodalError`; its
``exit_code`` is the command-line status for it, mapped in one place
(:func:`bimodal.cli.app.exit_code`). Input problems exit 2, failures of a run or
a write exit 1. Where a subclass also derives from a built-in (``ValueError``,
``OSError``, ``RuntimeError``) it is so that ``except ValueError`` code written
before the hierarchy keeps working.
"""

from __future__ import annotations


class BimodalError(Exception):
    """Base class of the package's errors; ``exit_code`` is the CLI status."""

    exit_code = 1

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else type(self).__name__


class ConfigError(BimodalError, ValueError):
    """A configuration value or option is invalid (names the field, the value and the
    allowed range)."""

    exit_code = 2


class InputFileError(BimodalError, ValueError):
    """An input file is missing, unreadable or not what the command needs (names the file)."""

    exit_code = 2


class MissingFileError(BimodalError, FileNotFoundError):
    """An input file does not exist (names it); also a ``FileNotFoundError``."""

    exit_code = 2


class MeasurementError(InputFileError):
    """A measurement file or array is unusable; the message names the file and the problem."""


class TrackingError(InputFileError):
    """The video or the region of interest is unusable (the message names the file)."""


class IdentificationError(BimodalError, ValueError):
    """The data do not allow the identification asked for (the message says why)."""

    exit_code = 2


class ConvergenceError(BimodalError, RuntimeError):
    """A solve did not converge (the static equilibrium); the message says what to check."""

    exit_code = 2


class CheckpointError(BimodalError):
    """A checkpoint cannot be used (belongs to another run, is locked or corrupt)."""

    exit_code = 2


class MissingDependencyError(BimodalError, ImportError):
    """An optional package the request needs is not installed (names it and the extra)."""

    exit_code = 2


class OutputError(BimodalError, OSError):
    """An output file could not be written (names the file and the cause)."""

    exit_code = 1


class SimulationError(BimodalError, RuntimeError):
    """A run could not be completed (it diverged, or the process running it died)."""

    exit_code = 1
