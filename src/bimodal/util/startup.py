"""Ctrl-C while ``bimodal`` (the command line) imports: one word, status 130, no traceback.

The earliest handler is the startup hook ``_bimodal_startup`` (run by the package's .pth
file); this module is the package's own net, for a checkout run without installing."""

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


def forget_keyboard_interrupt() -> None:
    """Clear CPython's note of a KeyboardInterrupt that left code run by ``exec`` or ``eval``
    of a string (dataclasses, namedtuples and numba build their functions so), even one
    caught later: under ``python -m`` the interpreter ends by SIGINT (status -2 in place of
    the 130 asked for) when it is set. Each ``exec`` of a string clears it first."""
    exec("")  # the clearing is CPython's (run_eval_code_obj); nothing is run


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
    forget_keyboard_interrupt()
    raise SystemExit(130) from None
