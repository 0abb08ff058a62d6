"""A warm interpreter that forks one process per command (issue 21: a fresh ``python``
spends about 1.6 CPU-s importing the package, numba and the compiled core before a 10 ms
run, which in the docs' snippets and the examples was most of their time).

:class:`Zygote` starts one interpreter (``python -c``, the environment given) that imports
the command line, xarray and matplotlib and loads the compiled core
(:func:`bimodal.sweep.executors.warm_up`), then waits. Each :meth:`Zygote.run` forks it: the
child is a process of its own, with its own working folder, ``sys.argv``, stdin from
/dev/null and stdout and stderr in files; it runs ``python -m MODULE`` or ``python SCRIPT``
as :mod:`runpy` does for the interpreter, and ends through the interpreter's own exit (atexit
handlers, flushed streams, the status of its SystemExit), as the console script does
(:func:`bimodal.cli.console`).

What a fork does not test: the interpreter's start and the package's imports in a clean
process (an import-time side effect or a lazy import). The files that use this keep real
subprocesses for those (test_cli, test_run_arrays' import probe, test_public_api, the
signal tests); the console script itself is run by test_cli.
"""

from __future__ import annotations

import json
import os
import select
import signal
import subprocess
import sys
import tempfile
from pathlib import Path

PRELOAD = ("bimodal.cli", "bimodal.simulation.engine", "bimodal.analysis.metrics",
           "bimodal.sweep.executors", "xarray", "matplotlib.pyplot")
"""What the warm interpreter imports before it forks."""

_SERVER = f"""
import sys
sys.path.insert(0, {str(Path(__file__).parent)!r})
import zygote
zygote.serve(int(sys.argv[1]), int(sys.argv[2]))
"""


def serve(rfd: int, wfd: int) -> None:
    """The warm interpreter's loop: one request (a JSON line) in, a forked child per request,
    its pid and then its exit status out."""
    import importlib

    for name in PRELOAD:
        importlib.import_module(name)
    from bimodal.sweep.executors import warm_up

    warm_up()
    rf, wf = os.fdopen(rfd, "r"), os.fdopen(wfd, "w")
    for line in rf:
        req = json.loads(line)
        pid = os.fork()
        if pid == 0:
            rf.close()
            wf.close()
            _child(req)   # ends the child through SystemExit, never returns
        wf.write(json.dumps({"pid": pid}) + "\n")
        wf.flush()
        _, status = os.waitpid(pid, 0)
        wf.write(json.dumps({"code": os.waitstatus_to_exitcode(status)}) + "\n")
        wf.flush()


def _child(req: dict) -> None:
    import runpy

    os.chdir(req["cwd"])
    for fd, path, flags in ((0, os.devnull, os.O_RDONLY),
                            (1, req["out"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC),
                            (2, req["err"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC)):
        f = os.open(path, flags, 0o644)
        os.dup2(f, fd)
        os.close(f)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    sys.argv = list(req["argv"])
    code: object = 0
    try:
        if req["module"]:
            runpy.run_module(req["module"], run_name="__main__", alter_sys=True)
        else:
            sys.path.insert(0, str(Path(req["argv"][0]).resolve().parent))
            runpy.run_path(req["argv"][0], run_name="__main__")
    except SystemExit as exc:
        code = exc.code
    except BaseException:
        import traceback

        traceback.print_exc()
        code = 1
    # the interpreter's own exit, as the console script's (bimodal.cli.console: the
    # shutdown's collections of the warm interpreter's objects skipped)
    import gc

    gc.freeze()
    raise SystemExit(code)


class Zygote:
    """One warm interpreter (environment ``env``) and the commands forked from it."""

    def __init__(self, env: dict[str, str]) -> None:
        c_r, c_w = os.pipe()   # requests
        s_r, s_w = os.pipe()   # answers
        self._log = tempfile.NamedTemporaryFile(  # noqa: SIM115 (the server's life long)
            prefix="zygote-", suffix=".log", delete=False)
        self.proc = subprocess.Popen([sys.executable, "-c", _SERVER, str(c_r), str(s_w)],
                                     env=env, pass_fds=(c_r, s_w), stdin=subprocess.DEVNULL,
                                     stdout=self._log, stderr=self._log)
        os.close(c_r)
        os.close(s_w)
        self._w = os.fdopen(c_w, "w")
        self._r = os.fdopen(s_r, "r")

    def _answer(self, timeout: float | None) -> dict:
        if timeout is not None and not select.select([self._r], [], [], timeout)[0]:
            raise TimeoutError
        line = self._r.readline()
        if not line:
            raise RuntimeError(f"the warm interpreter ended: {Path(self._log.name).read_text()}")
        return json.loads(line)

    def run(self, argv: list[str], cwd: Path, *, module: str | None = None,
            timeout: float = 600) -> subprocess.CompletedProcess:
        """``python -m MODULE ARGV[1:]`` (``module``) or ``python ARGV[0] ARGV[1:]`` in
        ``cwd``, forked from the warm interpreter: status, stdout and stderr (text)."""
        with tempfile.TemporaryDirectory(prefix="zygote-") as d:
            out, err = Path(d) / "out", Path(d) / "err"
            self._w.write(json.dumps({"argv": list(argv), "cwd": str(cwd), "module": module,
                                      "out": str(out), "err": str(err)}) + "\n")
            self._w.flush()
            pid = self._answer(30)["pid"]
            try:
                code = self._answer(timeout)["code"]
            except TimeoutError:
                os.kill(pid, signal.SIGKILL)
                self._answer(30)
                raise subprocess.TimeoutExpired(argv, timeout) from None
            return subprocess.CompletedProcess(argv, code, out.read_text(), err.read_text())

    def close(self) -> None:
        self._w.close()
        self.proc.wait(timeout=30)
        self._r.close()
        self._log.close()
        os.unlink(self._log.name)
