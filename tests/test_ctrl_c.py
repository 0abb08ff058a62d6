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


@pytest.mark.slow
@pytest.mark.parametrize("delay", [0.05, 0.1, 0.15, 0.25, 0.4])
def test_ctrl_c_while_the_command_line_imports_prints_interrupted(tmp_path, delay):
    proc = subprocess.Popen([*CHILD, "simulate", "--duration", "0.2"], cwd=tmp_path,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            preexec_fn=_sigint_as_in_a_terminal)
    time.sleep(delay)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    text = err.decode(errors="replace")
    if proc.returncode == 0:
        pytest.skip("the command finished before the signal")
    # the interpreter's own start (before the package loads) is outside our reach
    if "frozen runpy" in text:
        pytest.skip("the signal came while Python itself started")
    # 130; now and then Python itself ends by SIGINT (-2) after "interrupted": the shell's
    # two ways of saying Ctrl-C
    assert proc.returncode in (130, -signal.SIGINT) and "Traceback" not in text, text
    assert text.strip().splitlines()[-1] == "interrupted", text
