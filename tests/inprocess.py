"""The console script's ``main()`` run in this process (issue 21: a subprocess costs about a
second of interpreter start, imports and numba cache load).

For tests about a command's answer (its status, stdout and stderr), not about the process:
each file that uses it keeps at least one real subprocess of the same command. ``main()``
installs the stop-signal handlers and, when done, ignores the stop signals
(:mod:`bimodal.util.stopping`); they are put back here, so later tests (and the processes
they start, which inherit an ignored signal) see this process's own handlers.
"""

from __future__ import annotations

import contextlib
import io
import signal
import sys

_STOP = tuple(s for s in (getattr(signal, n, None) for n in ("SIGINT", "SIGTERM", "SIGHUP"))
              if s is not None)


def run_main(args: list[str]) -> tuple[int, str, str]:
    """``bimodal ARGS`` through the console script's ``main()``: (status, stdout, stderr)."""
    from bimodal.cli import main

    out, err = io.StringIO(), io.StringIO()
    argv, handlers = sys.argv, {s: signal.getsignal(s) for s in _STOP}
    sys.argv = ["bimodal", *args]
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            main()
        code = 0
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    finally:
        sys.argv = argv
        for s, h in handlers.items():
            signal.signal(s, h)
    return code, out.getvalue(), err.getvalue()
