"""Startup hook: Ctrl-C while the ``bimodal`` command line starts prints "interrupted" and
ends with status 130, never a traceback.

Run by ``bimodal_gymnasium.pth`` at every interpreter start, before the console script or
``python -m bimodal`` run a line of their own (the earliest point a package can reach: only
the interpreter's own start and the .pth files sorted before this one come first). In any
other process it does nothing but look at ``sys.argv``. In the command line it makes SIGINT
write "interrupted" and end the process at once (``os._exit``: nothing is written yet, so
nothing needs cleaning up), unless SIGINT is ignored (``nohup``, a background job), which
stays so. ``bimodal.cli.main`` replaces it with the command's own handler
(``bimodal.util.stopping``) as its first step. Stdlib only, outside the ``bimodal`` package
on purpose (importing the package at every start would cost tens of milliseconds).
"""

import os
import sys


def is_cli() -> bool:
    """True when this process is the ``bimodal`` command (the console script or
    ``python -m bimodal``); the same test as ``bimodal.util.startup.is_cli``."""
    argv = list(getattr(sys, "orig_argv", []) or [])
    if "-m" in argv[:-1] and argv[argv.index("-m") + 1] in ("bimodal", "bimodal.cli"):
        return True
    return bool(sys.argv) and os.path.basename(sys.argv[0] or "") in ("bimodal",
                                                                        "bimodal.exe")


def interrupted(signum, frame) -> None:
    """SIGINT before the command's own handler: "interrupted", status 130."""
    try:
        os.write(2, b"interrupted\n")
    finally:
        os._exit(130)


def guard() -> None:
    """Install :func:`interrupted` for SIGINT when this is the command line."""
    if not is_cli():
        return
    import _signal  # built in: no import of enum (signal's) in the window it guards

    if _signal.getsignal(_signal.SIGINT) is _signal.default_int_handler:
        _signal.signal(_signal.SIGINT, interrupted)


try:  # noqa: SIM105 - contextlib is not loaded this early: one import less at every start
    guard()
except Exception:  # a startup hook never breaks the interpreter's start
    pass
