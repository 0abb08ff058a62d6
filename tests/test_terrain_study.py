"""The terrain study's entry point (``python -m bimodal.apps.terrain_study``): bad arguments
refused in one line before any work, the sweep's executors (serial and pool give the same
members), and Ctrl-C stopping it at once with the finished members kept."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from bimodal.apps import terrain_study as ts

SRC = str(Path(__file__).resolve().parents[1] / "src")


@pytest.mark.parametrize("args, words", [
    (["--phases", "0"], ["--phases = 0", "1 to 1024"]),
    (["--workers", "-1"], ["--workers = -1", "1 to 256"]),
    (["--only", "slope,cliff"], ["--only = 'slope,cliff'", "slope, rough, step"]),
    (["--only", ","], ["--only = ''", "slope, rough, step"]),
    (["--correlation-length", "0"], ["--correlation-length", "0.0002"]),
    (["--correlation-length", "nan"], ["--correlation-length", "nan"]),
])
def test_bad_arguments_are_one_line_and_exit_2_before_any_work(tmp_path, capsys, args, words):
    out = tmp_path / "study"
    with pytest.raises(SystemExit) as exc:
        ts.main([str(out), *args])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("terrain_study: "), err
    assert all(w in err for w in words), err
    assert not out.exists()   # refused before anything was made


def test_an_output_folder_that_is_a_file_is_refused_as_a_subprocess(tmp_path):
    f = tmp_path / "taken"
    f.write_text("x")
    p = subprocess.run([sys.executable, "-m", "bimodal.apps.terrain_study", str(f)],
                       capture_output=True, text=True, timeout=120,
                       env={**os.environ, "PYTHONPATH": SRC})
    assert p.returncode == 2
    assert p.stderr.strip().splitlines() == [
        f"terrain_study: OUT_DIR {str(f)!r} is a file, not a folder: give a folder"]


def test_serial_and_pool_give_the_same_members(tmp_path):
    a = ts.run_study(tmp_path / "a", phases=1, workers=1, quick=True, only=("step",))
    b = ts.run_study(tmp_path / "b", phases=1, workers=2, quick=True, only=("step",))

    def same(s):   # as text: a member without a hop has hop_distance NaN
        return json.dumps([{k: v for k, v in r.items() if k != "wall"} for r in s["records"]])

    assert len(a["records"]) == 4 and same(a) == same(b)
    assert json.dumps(a["rows"]) == json.dumps(b["rows"])
    on_disk = json.loads((tmp_path / "b" / "terrain_study.json").read_text())
    assert [r["value"] for r in on_disk["records"]] == [r["value"] for r in b["records"]]


def test_ctrl_c_stops_the_study_at_once_and_keeps_the_finished_members(tmp_path):
    out = tmp_path / "study"
    err = open(tmp_path / "stderr.txt", "wb")  # noqa: SIM115 - closed below
    # 192 members (a few minutes): interrupted after the first have finished
    p = subprocess.Popen([sys.executable, "-m", "bimodal.apps.terrain_study", str(out),
                          "--only", "slope", "--phases", "8", "--workers", "2"],
                         stdout=subprocess.DEVNULL, stderr=err, start_new_session=True,
                         env={**os.environ, "PYTHONPATH": SRC},
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.monotonic() + 300   # a limit for a hung run only
        text = ""
        while time.monotonic() < deadline and p.poll() is None:
            text = (tmp_path / "stderr.txt").read_bytes().decode(errors="replace")
            if " 2/192 " in text or " 3/192 " in text:
                break
            time.sleep(0.05)
        assert p.poll() is None, f"the study ended before it could be interrupted: {text}"
        os.killpg(p.pid, signal.SIGINT)   # as a terminal's Ctrl-C: the whole group
        t0 = time.monotonic()
        code = p.wait(timeout=60)
        took = time.monotonic() - t0
    finally:
        err.close()
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
    text = (tmp_path / "stderr.txt").read_text()
    assert code == 130, text
    assert "Traceback" not in text and "interrupted; the finished members are in" in text
    # stopped, not finished: a member takes well under a second; allow for a loaded machine
    assert took < 20, took
    kept = json.loads((out / "terrain_study.json").read_text())
    assert kept["interrupted"] is True and kept["members"] == 192
    assert 2 <= kept["finished"] < 192 and len(kept["records"]) == kept["finished"]
    assert all(r["status"] == "ok" and r["study"] == "slope" for r in kept["records"])
    assert not list(out.glob("*.png"))
