"""Faults: a full disk, a read-only folder, Ctrl-C in a long run, a killed sweep, memory.

What must hold whatever happens: no traceback, no lost result, no orphaned process,
no half-written file under a final name.
"""

import contextlib
import os
import re
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from bimodal.model.params import ConfigError, hopping_preset, vibration_preset
from bimodal.sweep import checkpoint_path
from bimodal.util.outputs import OutputError, atomic_path, check_output, write_text
from loaded import load_slack

CHILD = [sys.executable, "-m", "bimodal"]


def terminal_sigint() -> None:
    """In a child about to be signalled: Ctrl-C acts as in a terminal, even when this test
    run inherited an ignored SIGINT (a background job), which bimodal would keep ignoring."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@contextlib.contextmanager
def tmpfs(path: Path, size: str = "64k", *, read_only: bool = False):
    """A small tmpfs at ``path`` (needs root and a kernel that lets us mount), else skip."""
    path.mkdir(exist_ok=True)
    opts = f"size={size}" + (",ro" if read_only else "")
    if os.geteuid() != 0:
        pytest.skip("mounting a tmpfs needs root")
    p = subprocess.run(["mount", "-t", "tmpfs", "-o", opts, "tmpfs", str(path)],
                       capture_output=True, text=True)
    if p.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {p.stderr.strip()}")
    try:
        yield path
    finally:
        subprocess.run(["umount", "-l", str(path)], capture_output=True)


# --- output files --------------------------------------------------------------------------

def test_a_failed_write_leaves_neither_the_file_nor_a_temporary(tmp_path):
    target = tmp_path / "x.nc"
    target.write_text("old content")
    with pytest.raises(RuntimeError), atomic_path(target) as tmp:
        tmp.write_text("half")
        raise RuntimeError("the writer failed")
    assert target.read_text() == "old content"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.nc"]


def test_written_files_get_the_usual_permissions_not_the_temporary_files_0600(tmp_path):
    old = os.umask(0o022)
    try:
        write_text(tmp_path / "a.txt", "x")
    finally:
        os.umask(old)
    assert (tmp_path / "a.txt").stat().st_mode & 0o777 == 0o644


def test_full_disk_gives_one_line_removes_the_temporary_and_still_prints_metrics(tmp_path):
    with tmpfs(tmp_path / "full") as d:
        out = d / "s.nc"
        p = subprocess.run([*CHILD, "simulate", "--duration", "3", "--out", str(out)],
                           capture_output=True, text=True, timeout=300)
        assert p.returncode == 1, p.stderr
        assert "Traceback" not in p.stderr and "HDF5" not in p.stderr
        errors = [ln for ln in p.stderr.splitlines() if ln.startswith("error:")]
        assert len(errors) == 1 and str(out) in errors[0]
        assert "No space left on device" in errors[0]
        assert "mode " in p.stdout and "velocity_x" in p.stdout  # the metrics are kept
        assert list(d.iterdir()) == []  # no partial file, no temporary
        with pytest.raises(OutputError, match="No space left"):
            write_text(d / "big.txt", "x" * 200_000)
        assert list(d.iterdir()) == []


@pytest.fixture(scope="module")
def hop_8s():
    """An 8 s hop run, sampled every 10 ms: what both animations below encode (run once)."""
    from bimodal.simulation import simulate

    return simulate(hopping_preset().replace(**{"sim.duration": 8.0, "sim.output_dt": 0.01}))


@pytest.mark.parametrize("suffix", [".mp4", ".gif"])
def test_full_disk_while_animating_or_saving_a_map_leaves_nothing(tmp_path, suffix, hop_8s):
    from bimodal.sweep import DurationPolicy, Grid, build_dataset, save_map
    from bimodal.views.animation import animate

    r = hop_8s
    with tmpfs(tmp_path / "full") as d:
        # ffmpeg can stop at a full disk and exit 0: the truncated video must not stay
        with pytest.raises(OutputError, match="No space left on device"):
            animate(r, d / f"a{suffix}", width=320, height=240)
        assert list(d.iterdir()) == []
        g = Grid.from_mapping({"force": "0:10:0.1", "torque": "0:0.03:0.001"})
        with pytest.raises(OutputError, match="No space left on device"):
            save_map(build_dataset(g, {}, hopping_preset(), DurationPolicy()), d / "m.nc")
        assert list(d.iterdir()) == []


def test_read_only_folder_is_refused_up_front(tmp_path):
    with tmpfs(tmp_path / "ro", read_only=True) as d:
        with pytest.raises(ConfigError, match="cannot write in the folder"):
            check_output(d / "x.nc", "--out", (".nc",))
        p = subprocess.run([*CHILD, "sweep", "--grid", "force=1", "--out", str(d / "m.nc")],
                           capture_output=True, text=True, timeout=120)
        assert p.returncode == 2
        assert "cannot write in the folder" in p.stderr and "Read-only" in p.stderr
        assert "--resume" not in p.stderr
        # the identification writes its checkpoint from the first candidate on: refused first
        # (it was an internal error, FileNotFoundError, after the search had started)
        from inprocess import run_main

        code, _, err = run_main(["identify", "geometry", "--seed", "1", "--budget", "21",
                                 "--out", str(d / "g.toml")])
        assert code == 2 and "internal error" not in err, err
        assert err.count("error:") == 1 and "--out" in err and "cannot write" in err, err
        assert list(d.iterdir()) == []


# --- Ctrl-C in a long run ------------------------------------------------------------------

def test_interruptible_run_is_bit_identical_to_the_direct_run():
    from bimodal.simulation import simulate

    for cfg in (vibration_preset().replace(**{"sim.duration": 1.0}),
                hopping_preset().replace(**{"sim.duration": 0.6, "motor.model": "pid"})):
        a = simulate(cfg)
        seen = []
        b = simulate(cfg, interruptible=True, progress=seen.append)
        for name in a.data.variables:
            assert np.array_equal(a.data[name].values, b.data[name].values), name


def test_an_ignored_sigint_stays_ignored(tmp_path):
    from bimodal.simulation import simulate

    cfg = vibration_preset().replace(**{"sim.duration": 30.0})
    sent = []

    def progress(t):  # called while the core runs: send Ctrl-C to ourselves once
        if not sent:
            sent.append(t)
            os.kill(os.getpid(), signal.SIGINT)

    old = signal.signal(signal.SIGINT, signal.SIG_IGN)  # as under nohup or in a background job
    try:
        r = simulate(cfg, interruptible=True, progress=progress)
    finally:
        signal.signal(signal.SIGINT, old)
    assert sent and r.time[-1] == pytest.approx(30.0)


def wait_for(path: Path, text: str, proc, timeout: float = 120.0) -> None:
    """Wait until ``text`` (a regular expression) appears in the file ``path``."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if path.exists() and re.search(text, path.read_text(errors="replace")):
            return
        assert proc.poll() is None, path.read_text(errors="replace")
        time.sleep(0.05)
    raise AssertionError(f"{text!r} did not appear in time")


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_sigint_stops_a_long_simulate_keeps_and_marks_the_partial_run(tmp_path, sig):
    from bimodal.simulation.result import load_result

    out = tmp_path / "long.nc"
    err = tmp_path / "stderr.txt"
    with open(err, "wb") as fh:
        proc = subprocess.Popen([*CHILD, "simulate", "--duration", "5000", "--set",
                                         "sim.output_dt=0.01", "--out", str(out)],
                                stdout=subprocess.PIPE, stderr=fh, preexec_fn=terminal_sigint)
        # the progress bar past 0 s: the core is running and has recorded samples (on a
        # loaded machine the bar appears well before the first step)
        wait_for(err, r"[1-9][0-9]*/5000 s simulated", proc)
        t0 = time.monotonic()
        proc.send_signal(sig)
        try:
            rc = proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
            raise AssertionError("no exit 30 s after the signal; stderr:\n"
                                 + err.read_text(errors="replace")[-2000:]) from None
        stopped = time.monotonic() - t0
    assert rc == 130
    # about 0.1 s to stop, the rest is writing the file: 1.3-1.8 s at a load of 8-10, but
    # 5.9-6.8 s seen under a parallel test run (a bound that allows for a loaded machine)
    assert stopped < 20.0
    text = err.read_text()
    assert "Traceback" not in text and "interrupted at t =" in text
    assert "marked interrupted" in text
    r = load_result(out)
    assert r.data.attrs["interrupted"] == 1 and "interrupted" in r.data.attrs["message"]
    assert 0 < r.time[-1] < 5000
    assert np.all(np.diff(r.time) > 0) and np.isfinite(r["x"].values).all()


# --- memory ----------------------------------------------------------------------------------

def test_memory_estimate_refuses_a_run_and_names_the_options_that_help(monkeypatch):
    from bimodal.simulation.resources import check_run_memory, run_bytes

    cfg = vibration_preset().replace(**{"sim.duration": 3000.0})
    need = run_bytes(cfg)
    assert need > 2e9  # 3e6 samples of 42 values, copied a few times
    monkeypatch.setenv("BIMODAL_MEMORY_LIMIT", "1G")
    with pytest.raises(ConfigError, match=r"sim\.output_dt = .* or more.*sim\.duration"):
        check_run_memory(cfg)
    ok = cfg.replace(**{"sim.output_dt": 0.01})
    assert check_run_memory(ok) < 2**30
    monkeypatch.setenv("BIMODAL_MEMORY_LIMIT", "lots")
    with pytest.raises(ConfigError, match="BIMODAL_MEMORY_LIMIT"):
        check_run_memory(ok)


def test_grid_memory_is_checked_before_any_cell(monkeypatch):
    import bimodal.sweep

    monkeypatch.setenv("BIMODAL_MEMORY_LIMIT", "1M")
    t0 = time.monotonic()
    with pytest.raises(ConfigError, match="cells, which would need about"):
        bimodal.sweep(hopping_preset(), {"force": "1:1000:1"}, "serial")
    assert time.monotonic() - t0 < 5 * load_slack()   # 1000 cells would take minutes


# --- workers die with a killed sweep ----------------------------------------------------------

def session_processes(sid: int) -> list[str]:
    out = subprocess.run(["ps", "-e", "-o", "sid=,pid=,args="], capture_output=True,
                         text=True).stdout
    # zombies are dead (no memory, no pipes); an init that does not reap leaves them listed
    return [ln for ln in out.splitlines() if ln.split() and ln.split()[0] == str(sid)
            and "<defunct>" not in ln]


def kill_main_only(tmp_path, executor: str) -> list[str]:
    out = tmp_path / "map.nc"
    ck = checkpoint_path(out)
    proc = subprocess.Popen([*CHILD, "sweep", "--preset", "hopping", "--duration", "12",
                                     "--grid", "force=1:8:1", "--grid", "torque=0,0.03",
                                     "--workers", "2", "--no-progress", "--executor", executor,
                                     "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    try:
        t0 = time.monotonic()
        while not (ck.exists() and ck.read_bytes().count(b"\n") >= 2):
            assert proc.poll() is None and time.monotonic() - t0 < 120
            time.sleep(0.02)
        assert len(session_processes(proc.pid)) >= 3  # the sweep and its workers
        os.kill(proc.pid, signal.SIGKILL)  # the main process only, not the group
        proc.wait()
        t1 = time.monotonic()
        while session_processes(proc.pid) and time.monotonic() - t1 < 5.0:
            time.sleep(0.1)
        # nothing holds the sweep's stdout open any more: `bimodal sweep | cat` ends
        readable, _, _ = select.select([proc.stdout], [], [], 2.0)
        assert readable and proc.stdout.read() == b"", "a worker still holds stdout"
        return session_processes(proc.pid)
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)


def test_sigkill_of_the_sweep_leaves_no_worker_alive_after_5_s(tmp_path):
    assert kill_main_only(tmp_path, "process") == []


@pytest.mark.slow
def test_sigkill_of_a_dask_sweep_leaves_no_worker_alive_after_5_s(tmp_path):
    assert kill_main_only(tmp_path, "dask") == []


# --- Dask -----------------------------------------------------------------------------------

# that Dask's LocalCluster serves no dashboard is checked while it runs the cells of
# tests/test_sweep_run.py::test_executors_give_bit_identical_maps[dask]


@pytest.mark.slow
def test_ctrl_c_of_a_dask_sweep_is_quick_and_prints_no_worker_traceback(tmp_path):
    out = tmp_path / "map.nc"
    ck = checkpoint_path(out)
    err = tmp_path / "err.txt"
    with open(err, "wb") as fh:
        proc = subprocess.Popen([*CHILD, "sweep", "--preset", "hopping", "--duration", "12",
                                         "--grid", "force=1:8:1", "--grid", "torque=0,0.03",
                                         "--workers", "2", "--no-progress", "--executor",
                                         "dask", "--out", str(out)],
                                stdout=subprocess.DEVNULL, stderr=fh, start_new_session=True,
                                preexec_fn=terminal_sigint)
        t0 = time.monotonic()
        while not (ck.exists() and ck.read_bytes().count(b"\n") >= 2):
            assert proc.poll() is None and time.monotonic() - t0 < 120
            time.sleep(0.02)
        t1 = time.monotonic()
        os.killpg(proc.pid, signal.SIGINT)  # as a terminal's Ctrl-C: the whole group
        rc = proc.wait(timeout=60)
        took = time.monotonic() - t1
    text = err.read_text()
    assert rc == 130 and "--resume" in text, text
    assert "Traceback" not in text and "KeyboardInterrupt" not in text, text
    # 0.6-0.8 s measured; it took 4 s before the workers were killed (the bound allows for
    # a loaded machine: it grows with the load average per core)
    assert took < 3.0 * load_slack(), took
