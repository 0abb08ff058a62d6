"""Ctrl-C while ``bimodal`` (the command line) imports: one word, status 130, no traceback."""

from __future__ import annotations

import os
import sys


def is_cli() -> bool:
    """True when this process is the ``bimodal`` command (the console script or
    ``python -m bimodal``), not a program that imports the package."""
    argv = list(getattr(sys, "orig_argv", []) or [])
    if "-m" in argv[:-1] and argv[argv.index("-m") + 1] in ("bimodal", "bimodal.cli"):
        return True
    return bool(sys.argv) and os.path.basename(sys.argv[0] or "") in ("bimodal",
                                                                        "bimodal.exe")


def interrupted() -> None:
    """Exit with "interrupted" and status 130 when this is the command line; re-raise the
    KeyboardInterrupt otherwise (an importing program decides). Call it in an
    ``except KeyboardInterrupt`` block."""
    if not is_cli():
        raise  # the KeyboardInterrupt being handled
    try:
        sys.stderr.write("interrupted\n")
        sys.stderr.flush()
    except (OSError, ValueError, AttributeError):
        pass
    raise SystemExit(130) from None
