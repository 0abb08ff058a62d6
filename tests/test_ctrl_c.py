"""Issue 22, class 2: Ctrl-C wherever the core runs in-process.

The core runs in chunks of about 0.1 s (:mod:`bimodal.simulation.chunked`), the same bit
for bit; between chunks Python handles a signal, so ``simulate --phases``, ``identify fit``
and ``sweep --executor serial`` stop within about a chunk and keep what finished. Two
SIGINTs 50 ms apart and SIGHUP do the same (:mod:`bimodal.util.stopping`), and Ctrl-C while
the command line imports prints "interrupted". The subprocess tests measure and print the
stop time; they assert a generous bound only (a loaded machine).
"""

import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from bimodal.model.params import hopping_preset, vibration_preset

CHILD = [sys.executable, "-m", "bimodal"]
BOUND = 10.0
"""Seconds a stop may take on a loaded machine (it takes about 0.1-0.5 s)."""


def _same(a, b):
    assert a.data.sizes == b.data.sizes
    for name in a.data.variables:
        assert np.array_equal(a.data[name].values, b.data[name].values, equal_nan=True), name


@pytest.mark.parametrize("first,most", [(1, 1), (37, 37), (2000, 50_000_000)])
def test_the_chunked_core_is_the_same_bit_for_bit(monkeypatch, first, most):
    import bimodal.simulation.chunked as chunked
    from bimodal.simulation import engine

    cfgs = [vibration_preset().replace(**{"sim.duration": 0.3}),
            hopping_preset().replace(**{"sim.duration": 0.4, "sim.stop_after_hop": 0.05})]
    whole = []
    monkeypatch.setattr(engine, "run", chunked.core_run)  # one call of the kernel
    for cfg in cfgs:
        whole.append(engine.simulate(cfg))
    monkeypatch.undo()
    monkeypatch.setattr(chunked, "FIRST_CHUNK", first)
    monkeypatch.setattr(chunked, "MAX_CHUNK", most)
    if most == first:
        monkeypatch.setattr(chunked, "CHUNK_SECONDS", 0.0)
    for cfg, a in zip(cfgs, whole, strict=True):
        _same(a, engine.simulate(cfg))


def test_ctrl_c_stops_an_in_process_run_between_chunks(tmp_path):
    from bimodal.simulation import simulate

    if threading.current_thread() is not threading.main_thread():
        pytest.skip("signals reach the main thread only")
    cfg = vibration_preset().replace(**{"sim.duration": 5000.0, "sim.output_dt": 0.05})
    stamp = tmp_path / "sent"
    # another process sends it (a thread of this one would wait for the core to let it run)
    killer = subprocess.Popen(["sh", "-c", f"sleep 1.5; date +%s.%N > {stamp};"
                               f" kill -INT {os.getpid()}"])
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            simulate(cfg)  # in-process, not interruptible=True: about 50 s of work
        stopped = time.time()
    finally:
        signal.signal(signal.SIGINT, old)
        killer.wait()
    took = stopped - float(stamp.read_text())
    print(f"in-process run stopped {took:.3f} s after SIGINT")
    assert took < BOUND


def test_a_second_stop_signal_is_only_noted():
    from bimodal.util import stopping

    stopping.reset()
    try:
        with pytest.raises(KeyboardInterrupt):
            stopping.handler(signal.SIGINT, None)
        stopping.handler(signal.SIGINT, None)  # 50 ms later: the first is being handled
        stopping.handler(signal.SIGHUP, None)
        assert stopping.stopping()
        stopping.reset()
        with stopping.holding() as came:
            stopping.handler(signal.SIGHUP, None)  # held: a file is being written
        assert came == [signal.SIGHUP] and not stopping.stopping()
        with pytest.raises(KeyboardInterrupt), stopping.deferred():
            stopping.handler(signal.SIGINT, None)
    finally:
        stopping.reset()


def test_importing_the_package_is_not_the_command_line():
    from bimodal.util.startup import is_cli

    assert not is_cli()  # pytest imports it: a KeyboardInterrupt stays one


def _python(args, tmp_path, **kw):
    src = str(Path(__file__).resolve().parents[1] / "src")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), src])}
    return subprocess.run([sys.executable, *args], cwd=tmp_path, env=env, capture_output=True,
                          text=True, timeout=60, **kw)


def test_the_startup_hook_ends_a_starting_command_line_with_130(tmp_path):
    # what the .pth installs for SIGINT in the command line, before any import of its own
    code = ("import os, signal, time, _bimodal_startup as s\n"
            "assert not s.is_cli()\n"
            "signal.signal(signal.SIGINT, s.interrupted)\n"
            "os.kill(os.getpid(), signal.SIGINT)\n"
            "time.sleep(10)\n")
    res = _python(["-c", code], tmp_path)
    assert res.returncode == 130 and res.stderr == "interrupted\n", res.stderr


def test_a_caught_keyboard_interrupt_from_exec_code_does_not_end_python_m_by_sigint(tmp_path):
    # issue 22: 'python -m bimodal' printed "interrupted" and ended by SIGINT (-2) when the
    # KeyboardInterrupt had passed through code run by exec (CPython notes it there)
    pkg = tmp_path / "startpkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text(
        "try:\n"
        "    exec('raise KeyboardInterrupt')\n"
        "except KeyboardInterrupt:\n"
        "    from bimodal.util.startup import forget_keyboard_interrupt\n"
        "    forget_keyboard_interrupt()\n"
        "    raise SystemExit(130) from None\n")
    (pkg / "__main__.py").write_text("")
    assert _python(["-m", "startpkg"], tmp_path).returncode == 130


# --- the command line, as a subprocess (slow: imports and the core's start each time) -----

def _sigint_as_in_a_terminal():
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _cpu_seconds(pid):
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _start(args, tmp_path):
    err = open(tmp_path / "stderr.txt", "wb")  # noqa: SIM115 - closed in _stop
    proc = subprocess.Popen([*CHILD, *args], stdout=subprocess.PIPE, stderr=err,
                            preexec_fn=_sigint_as_in_a_terminal, cwd=tmp_path)
    return proc, err


def _in_the_core(proc, cpu=4.0, timeout=120.0, until=None):
    """Wait until the child has used ``cpu`` seconds of processor time (imports and the core's
    load take under 2 s: it is then integrating), or ``until()`` holds."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        assert proc.poll() is None, "the command ended before it was signalled"
        if (until() if until is not None else _cpu_seconds(proc.pid) >= cpu):
            return
        time.sleep(0.05)
    raise AssertionError("the command did not reach the core in time")


def _stop(proc, err, tmp_path, signals, what):
    t0 = time.monotonic()
    for k, s in enumerate(signals):
        if k:
            time.sleep(0.05)
        proc.send_signal(s)
    try:
        rc = proc.wait(timeout=60)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
        rc = None
    took = time.monotonic() - t0
    err.close()
    text = (tmp_path / "stderr.txt").read_text(errors="replace")
    names = "+".join(signal.Signals(s).name for s in signals)
    print(f"{what}: {names} -> exit {rc} in {took:.2f} s")
    assert rc == 130, text[-2000:]
    assert took < BOUND, text[-2000:]
    assert "Traceback" not in text and "internal error" not in text, text[-2000:]
    return text


LONG = ["--set", "sim.output_dt=0.01"]


@pytest.mark.slow
@pytest.mark.parametrize("signals", [[signal.SIGINT], [signal.SIGINT, signal.SIGINT],
                                     [signal.SIGHUP], [signal.SIGTERM]])
def test_simulate_phases_stops(tmp_path, signals):
    proc, err = _start(["simulate", "--phases", "4", "--duration", "20000", *LONG], tmp_path)
    _in_the_core(proc)
    text = _stop(proc, err, tmp_path, signals, "simulate --phases 4")
    assert text.strip().splitlines()[-1] == "interrupted"


@pytest.mark.slow
@pytest.mark.parametrize("signals", [[signal.SIGINT], [signal.SIGHUP]])
def test_identify_fit_stops(tmp_path, signals):
    proc, err = _start(["identify", "fit", "--key", "elastic.mu_d", "--lo", "0.1", "--hi", "0.3",
                        "--target", "0.01", "--set", "sim.duration=20000", *LONG], tmp_path)
    _in_the_core(proc)
    text = _stop(proc, err, tmp_path, signals, "identify fit")
    assert text.strip().splitlines()[-1] == "interrupted"


SWEEP = ["sweep", "--preset", "vibration", "--grid", "torque=0.002,0.0021,0.0022",
         "--duration", "150", "--no-steady-stop", "--executor", "serial", "--no-progress",
         "--out", "m.nc", *LONG]


@pytest.mark.slow
@pytest.mark.parametrize("signals", [[signal.SIGINT], [signal.SIGINT, signal.SIGINT],
                                     [signal.SIGHUP]])
def test_a_serial_sweep_stops_and_keeps_its_finished_cells(tmp_path, signals):
    from bimodal.sweep import read_checkpoint

    ck = tmp_path / "m.nc.checkpoint.jsonl"
    proc, err = _start(SWEEP, tmp_path)
    # one cell finished (the checkpoint holds its record): the next is in the core (the
    # cells differ in their torque, so each runs alone: cells that differ only in the force
    # share their ramp and finish together)
    _in_the_core(proc, until=lambda: ck.exists() and ck.read_bytes().count(b"\n") >= 2)
    time.sleep(0.3)
    text = _stop(proc, err, tmp_path, signals, "sweep --executor serial")
    m = re.search(r"sweep interrupted: (\d) of 3 cells finished and saved", text)
    assert m and int(m.group(1)) >= 1, text
    _, recs = read_checkpoint(ck)
    assert len(recs) == int(m.group(1))
    res = subprocess.run([*CHILD, *SWEEP, "--resume"], cwd=tmp_path, capture_output=True,
                         text=True, timeout=300)
    assert res.returncode == 0 and "3 ok" in res.stdout, res.stderr[-2000:]


@pytest.mark.slow
@pytest.mark.parametrize("signals", [[signal.SIGINT, signal.SIGINT], [signal.SIGHUP]])
def test_a_single_run_saves_its_part_on_two_sigints_or_sighup(tmp_path, signals):
    from bimodal.simulation.result import load_result

    proc, err = _start(["simulate", "--duration", "5000", *LONG, "--out", "long.nc"], tmp_path)
    _in_the_core(proc, until=lambda: re.search(
        rb"[1-9][0-9]*(\.[0-9])?/5000 s simulated", (tmp_path / "stderr.txt").read_bytes()))
    text = _stop(proc, err, tmp_path, signals, "simulate --out")
    assert "marked interrupted" in text
    r = load_result(tmp_path / "long.nc")
    assert r.data.attrs["interrupted"] == 1 and 0 < r.time[-1] < 5000


EARLY = (0.01, 0.02, 0.03, 0.05, 0.08, 0.12, 0.2)
"""Processor time (s) of the command line at which it is interrupted while it starts: from
the interpreter's site (0.01 s) through the package's imports (0.2 s)."""


def _entry_points():
    import shutil

    script = shutil.which("bimodal", path=str(Path(sys.executable).parent))
    return [CHILD] + ([[script]] if script else [])


@pytest.mark.slow
def test_ctrl_c_while_the_command_line_starts_prints_interrupted_and_exits_130(tmp_path):
    # issue 22: a Ctrl-C during the imports gave a traceback, and now and then status -2
    # after "interrupted" (CPython's note of a KeyboardInterrupt that passed through exec'd
    # code, e.g. a dataclass being built, ended 'python -m' by SIGINT). The signal comes when
    # the child has used so much processor time: a wall-clock delay lands anywhere on a
    # loaded machine (50 ms can be before the interpreter has a handler at all)
    hook = "_bimodal_startup" in sys.modules  # the installed .pth runs the startup hook
    bad, seen, early = [], 0, 0
    for entry in _entry_points():
        for cpu in EARLY:
            for _ in range(2):
                proc = subprocess.Popen([*entry, "simulate", "--duration", "0.2"],
                                        cwd=tmp_path, stdout=subprocess.PIPE,
                                        stderr=subprocess.PIPE,
                                        preexec_fn=_sigint_as_in_a_terminal)
                while proc.poll() is None:
                    try:
                        if _cpu_seconds(proc.pid) >= cpu:
                            break
                    except (FileNotFoundError, ProcessLookupError):
                        break
                    time.sleep(0.0005)
                proc.send_signal(signal.SIGINT)
                _, err = proc.communicate(timeout=60)
                text = err.decode(errors="replace")
                if proc.returncode == 0:
                    continue  # it finished before the signal
                if _before_the_hook(proc.returncode, text, hook):
                    early += 1
                    continue
                seen += 1
                last = (text.strip().splitlines() or [""])[-1]
                if proc.returncode != 130 or "Traceback" in text or last != "interrupted":
                    bad.append(f"{Path(entry[-1]).name} at {cpu} s: exit {proc.returncode},"
                               f" {text[-600:]!r}")
    print(f"interrupted while starting: {seen} runs checked, {len(bad)} bad, {early} in the"
          f" interpreter's own start (startup hook {'installed' if hook else 'not installed'})")
    assert not bad, "\n".join(bad)
    assert seen > early, "too few runs were interrupted after the interpreter's start"


def _before_the_hook(rc, text, hook):
    """The signal came while the interpreter itself started, where no code of the package
    runs yet: before it has a SIGINT handler (killed by the signal, no output), in its site
    (the .pth files, up to the startup hook's own import), or, without the hook, in runpy
    or the console script's first lines."""
    if rc == -signal.SIGINT and not text.strip():
        return True
    if "<frozen site>" in text:
        return True
    return not hook and "/bimodal/" not in text and "Traceback" in text
