"""Issue 22, class 6: every writer checks its output before the work and writes atomically.

A missing folder, a --dpi that cannot be drawn, a name too long for its temporary twin
(ENAMETOOLONG after the whole run) fail in one line before the work; a full disk during
a checkpoint append gives the sweep's own one-line error, not the close's.
"""

import errno
import time

import pytest
from typer.testing import CliRunner

from bimodal.cli.app import app
from bimodal.model.params import hopping_preset
from bimodal.simulation import simulate
from loaded import load_slack

runner = CliRunner()


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    d = tmp_path_factory.mktemp("w")
    simulate(hopping_preset().replace(**{"sim.duration": 0.02})).save(d / "run.nc")
    return d / "run.nc"


def _one_error(res, *words):
    err = [line for line in res.output.splitlines() if line.startswith("error:")]
    assert len(err) == 1, res.output
    assert "internal error" not in res.output and "Traceback" not in res.output
    for w in words:
        assert w in err[0], res.output
    return err[0]


@pytest.mark.parametrize("n", [242, 245, 251, 256, 300])
@pytest.mark.parametrize("command", ["plot", "view", "simulate", "config", "animate",
                                     "sweep"])
def test_too_long_names_fail_before_the_work(run, tmp_path, monkeypatch, n, command):
    monkeypatch.chdir(tmp_path)
    suffix = {"plot": ".png", "view": ".html", "simulate": ".nc", "config": ".toml",
              "animate": ".gif", "sweep": ".nc"}[command]
    name = "a" * (n - len(suffix)) + suffix
    args = {"plot": ["plot", "run", str(run), "--out", name],
            "view": ["view", str(run), "--out", name],
            "simulate": ["simulate", "--duration", "5", "--out", name],
            "config": ["config", "show", "--out", name],
            "animate": ["animate", str(run), "--out", name],
            "sweep": ["sweep", "--grid", "force=2,3", "--cap", "5", "--executor", "serial",
                      "--no-progress", "--out", name]}[command]
    t0 = time.perf_counter()
    res = runner.invoke(app, args)
    took = time.perf_counter() - t0
    assert res.exit_code == 2, res.output
    _one_error(res, "too long", "choose a shorter name")
    assert took < 3.0 * load_slack(), took  # refused up front: a 5 s run would take longer
    assert list(tmp_path.iterdir()) == []


def test_a_name_that_fits_is_written(run, tmp_path):
    from bimodal.util.outputs import TEMP_EXTRA, name_max

    name = "a" * (name_max(tmp_path) - TEMP_EXTRA - 5) + ".html"
    res = runner.invoke(app, ["view", str(run), "--out", str(tmp_path / name)])
    assert res.exit_code == 0, res.output
    assert [p.name for p in tmp_path.iterdir()] == [name]


@pytest.mark.parametrize("args,words", [
    (["plot", "run", "{run}", "--out", "{d}/nodir/p.png"], ["nodir", "does not exist"]),
    (["plot", "run", "{run}", "--out", "{d}/p.txt"], ["suffix"]),
    (["plot", "run", "{run}", "--out", "{d}/p.png", "--dpi", "100000"], ["--dpi = 100000"]),
    (["plot", "run", "{run}", "--out", "{d}/p.png", "--dpi", "0"], ["--dpi = 0"]),
    (["plot", "run", "{run}", "--out", "{d}/p.png", "--dpi", "-3"], ["--dpi = -3"]),
    (["plot", "run", "{run}", "--out", "{d}/p.png", "--dpi", "2400"], ["pixels", "--dpi"]),
    (["view", "{run}", "--out", "{d}/nodir/v.html"], ["nodir", "does not exist"]),
    (["view", "{run}", "--out", "{d}"], ["suffix must be .html"]),
])
def test_bad_outputs_fail_in_one_line(run, tmp_path, args, words):
    args = [a.replace("{run}", str(run)).replace("{d}", str(tmp_path)) for a in args]
    res = runner.invoke(app, args)
    assert res.exit_code == 2, res.output
    _one_error(res, *words)
    assert list(tmp_path.iterdir()) == []


def test_view_write_is_atomic_on_a_full_disk(run, tmp_path, monkeypatch):
    import bimodal.util.outputs as outputs

    real = outputs.os.fsync

    def full(fd):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(outputs.os, "fsync", full)
    res = runner.invoke(app, ["view", str(run), "--out", str(tmp_path / "v.html")])
    monkeypatch.setattr(outputs.os, "fsync", real)
    assert res.exit_code == 1, res.output
    _one_error(res, "cannot write", "v.html", "No space left on device")
    assert "cannot read" not in res.output  # the input is not to blame
    assert list(tmp_path.iterdir()) == []


class _FullDisk:
    """A checkpoint file on a disk that fills up after ``room`` writes: later writes stay
    in the buffer and every flush (close's too) fails with ENOSPC."""

    def __init__(self, fh, room):
        self._fh, self._room, self._buffered = fh, room, False

    def write(self, data):
        if self._room > 0:
            self._room -= 1
            return self._fh.write(data)
        self._buffered = True
        return len(data)

    def flush(self):
        if self._buffered:
            raise OSError(errno.ENOSPC, "No space left on device")
        return self._fh.flush()

    def close(self):
        try:
            self.flush()
        finally:
            self._fh.close()

    def __getattr__(self, name):
        return getattr(self._fh, name)


@pytest.mark.parametrize("room", [1, 2])
def test_a_full_disk_during_a_checkpoint_append_is_the_sweeps_one_line(tmp_path, monkeypatch,
                                                                       room):
    import builtins

    import bimodal.sweep.checkpoint as ckmod
    from bimodal.sweep import checkpoint_path

    def opener(path, mode="r", *a, **k):
        fh = builtins.open(path, mode, *a, **k)  # noqa: SIM115 - the checkpoint keeps it
        return _FullDisk(fh, room) if str(path).endswith(".checkpoint.jsonl") else fh

    monkeypatch.setattr(ckmod, "open", opener, raising=False)
    out = tmp_path / "m.nc"
    res = runner.invoke(app, ["sweep", "--grid", "force=2,3,4", "--set", "sim.dt=2e-4",
                              "--cap", "0.2", "--executor", "serial", "--no-progress",
                              "--out", str(out)])
    assert res.exit_code != 0, res.output
    line = _one_error(res, "cannot write checkpoint", "No space left on device",
                      f"{room - 1} cells finished before are kept", "--resume")
    assert "m.nc.checkpoint.jsonl" in line
    assert not out.exists()
    monkeypatch.undo()
    if room == 2:  # the kept cell resumes
        assert checkpoint_path(out).exists()
        res = runner.invoke(app, ["sweep", "--grid", "force=2,3,4", "--set", "sim.dt=2e-4",
                                  "--cap", "0.2", "--executor", "serial", "--no-progress",
                                  "--out", str(out), "--resume"])
        assert res.exit_code == 0 and "3 ok" in res.output, res.output


# --- a real full disk (a 64 KiB tmpfs, root only), every writer (issue 22, rel4) ----------
FULL_DISK = {
    "plot run": (["plot", "run", "{run}", "--out", "{d}/p.png"], False),
    "plot map": (["plot", "map", "{map}", "--out", "{d}/m.png"], False),
    "view run": (["view", "{run}", "--out", "{d}/v.html"], False),
    "view map": (["view", "{map}", "--out", "{d}/vm.html"], False),
    "animate": (["animate", "{run}", "--out", "{d}/a.gif"], False),
    "example-data": (["example-data", "{d}/ex"], False),
    "simulate --out": (["simulate", "--duration", "0.3", "--out", "{d}/r.nc"], False),
    "reproduce": (["reproduce", "--quick", "--only", "eq25", "--out", "{d}/rep"],
                  True),
    "compare": (["compare", "{ex}/mocap_run.csv", "--config", "{ex}/mocap_run.toml",
                 "--duration", "0.3", "--out", "{d}/c.png"], True),
    # the JSON fits, the figure does not: neither is left (all_or_none)
    "plan": (["plan", "--distance", "0.01", "--map-grid",
              '{"forces": [0.25, 1], "torques": [0.003], "brake_times": [0.5], "phases": 2}',
              "--out", "{d}/plan.json"], True),
}


@pytest.fixture(scope="module")
def small_map(tmp_path_factory):
    d = tmp_path_factory.mktemp("m")
    res = runner.invoke(app, ["sweep", "--grid", "force=2,3", "--cap", "0.2", "--executor",
                              "serial", "--no-progress", "--out", str(d / "m.nc")])
    assert res.exit_code == 0, res.output
    return d / "m.nc"


@pytest.mark.parametrize("name", [pytest.param(k, marks=pytest.mark.slow) if slow else k
                                  for k, (_, slow) in FULL_DISK.items()])
def test_a_real_full_disk_leaves_nothing_under_any_writers_names(run, small_map, tmp_path,
                                                                 name):
    from test_faults import tmpfs

    args, _ = FULL_DISK[name]
    ex = tmp_path / "ex-in"
    if "{ex}" in " ".join(args):
        assert runner.invoke(app, ["example-data", str(ex)]).exit_code == 0
    with tmpfs(tmp_path / "full") as d:
        (d / "filler").write_bytes(b"\0" * (52 * 1024))   # 12 KiB left: not enough
        args = [a.replace("{run}", str(run)).replace("{map}", str(small_map))
                .replace("{ex}", str(ex)).replace("{d}", str(d)) for a in args]
        res = runner.invoke(app, args)
        left = sorted(p.name for p in d.iterdir())
    assert res.exit_code == 1, res.output
    from bimodal.errors import OutputError

    if isinstance(res.exception, OutputError):   # reported by main(), which the runner skips
        res.output_bytes += f"error: {res.exception}\n".encode()
    _one_error(res, "cannot write", "No space left on device")
    assert left == ["filler"], left      # no partial file, temporary or empty folder


@pytest.mark.parametrize("command", ["example-data", "reproduce"])
def test_a_folder_name_too_long_is_refused_up_front(tmp_path, command):
    name = str(tmp_path / ("d" * 300))
    args = (["example-data", name] if command == "example-data" else
            ["reproduce", "--quick", "--only", "eq25", "--out", name])
    res = runner.invoke(app, args)
    assert res.exit_code == 2, res.output
    _one_error(res, "too long")
    assert list(tmp_path.iterdir()) == []


def test_outputs_that_belong_together_are_written_both_or_neither(tmp_path):
    from bimodal.util.outputs import OutputError, all_or_none, write_text

    old = tmp_path / "old.png"
    old.write_text("an earlier figure")
    new, keep = tmp_path / "plan.json", tmp_path / "other.txt"
    keep.write_text("not part of it")
    with pytest.raises(OutputError), all_or_none(new, old):
        write_text(new, "{}")
        raise OutputError("cannot write 'old.png': No space left on device")
    assert not new.exists() and old.read_text() == "an earlier figure"   # untouched: kept
    with pytest.raises(OutputError), all_or_none(new, old):
        write_text(old, "replaced")
        raise OutputError("the second one failed")
    assert not old.exists() and keep.exists()   # the half written is not left as the whole
    with all_or_none(new, old):
        write_text(new, "{}")
    assert new.read_text() == "{}"
