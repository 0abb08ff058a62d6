"""Video tracking of the rod tip (KCF) on a video rendered from a known simulation."""

import cv2
import imageio.v2 as imageio
import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from bimodal.cli.app import app
from bimodal.lab.tracking import TrackingError, TrackLost, track_video
from bimodal.model.params import vibration_preset
from bimodal.simulation import simulate

runner = CliRunner()
W, H = 320, 192            # divisible by 16 (the H.264 macro-block)
SCALE = 1e-4               # m/px: the 12 mm of tip travel become 120 px
FPS = 60.0
BLOB = 9.0                 # px


def _background(seed=0):
    rng = np.random.default_rng(seed)
    bg = cv2.GaussianBlur(rng.random((H, W, 3)).astype(np.float32), (0, 0), 3)
    return (bg - bg.mean()) / bg.std() * 0.03 + 0.35


_Y, _X = np.mgrid[0:H, 0:W].astype(np.float32)


def _frame(bg, cx, cy):
    """A textured blob centred (sub-pixel) on the tip, its texture moving with it."""
    if not np.isfinite(cx):
        return (np.clip(bg, 0, 1) * 255).astype(np.uint8)
    u, v = _X - cx, _Y - cy
    mask = np.exp(-(np.hypot(u, v) / BLOB) ** 6)[..., None]
    # a marker texture coarser than a frame's motion (a 7 px period aliased at 2.5 px a frame)
    pat = 0.5 + 0.5 * np.sin(0.35 * u + 0.3) * np.cos(0.27 * v)
    col = np.stack([pat, 1 - pat, 0.5 + 0.5 * np.cos(0.5 * (u + v))], -1) * 0.8 + 0.1
    return (np.clip(bg * (1 - mask) + col * mask, 0, 1) * 255).astype(np.uint8)


def _write(path, px, py):
    bg = _background()
    with imageio.get_writer(path, fps=FPS, codec="libx264", quality=9,
                            macro_block_size=16) as w:
        for a, b in zip(px, py, strict=True):
            w.append_data(_frame(bg, a, b))


@pytest.fixture(scope="module")
def video(tmp_path_factory):
    """Rod-0 tip of a 3 s vibration run, 60 fps, as a pixel trajectory and an .mp4."""
    r = simulate(vibration_preset().replace(**{"sim.duration": 3.0}))
    t = np.arange(int(3.0 * FPS) + 1) / FPS
    tx = np.interp(t, r.time, r["tip_x"].values[:, 0])
    ty = np.interp(t, r.time, r["tip_y"].values[:, 0])
    origin = (float(60.0 - tx[0] / SCALE), 150.0)    # the ground line at image row 150
    px = origin[0] + tx / SCALE
    py = origin[1] - ty / SCALE
    path = tmp_path_factory.mktemp("video") / "tip.mp4"
    _write(path, px, py)
    roi = (round(px[0]) - 12, round(py[0]) - 12, 24, 24)
    return {"path": path, "px": px, "py": py, "tx": tx, "ty": ty, "origin": origin, "roi": roi}


def test_tracked_tip_matches_the_simulated_tip_within_2px(video):
    tr = track_video(video["path"], video["roi"], scale=SCALE, origin=video["origin"],
                     progress=False)
    assert len(tr.frame) == len(video["px"]) and not tr.lost_frames
    err_px = np.hypot(tr.px - video["px"], tr.py - video["py"])
    assert err_px.max() < 2.0
    # and in metres, through the calibration
    err_m = np.hypot(tr.x - video["tx"], tr.y - video["ty"])
    assert err_m.max() < 2.0 * SCALE
    assert np.ptp(tr.x) > 0.01          # it did follow the 12 mm of travel


def test_lost_track_is_reported_with_its_frame(tmp_path):
    n, gone = 40, 25
    px = np.full(n, 100.0)
    py = np.full(n, 90.0)
    px[gone:] = np.nan                   # the tip leaves the picture
    path = tmp_path / "lost.mp4"
    _write(path, px, py)
    with pytest.raises(TrackLost) as e:
        track_video(path, (88, 78, 24, 24), scale=SCALE, progress=False)
    assert gone <= e.value.frame <= gone + 2
    assert f"frame {e.value.frame}" in str(e.value) and "lost.mp4" in str(e.value)
    assert len(e.value.track.frame) == e.value.frame       # what came before, not filled in
    tr = track_video(path, (88, 78, 24, 24), on_lost="nan", progress=False)
    assert tr.lost_frames[0] == e.value.frame and np.isnan(tr.px[tr.lost_frames]).all()


def test_unreadable_video_and_roi_outside_frame(tmp_path, video):
    bad = tmp_path / "notavideo.mp4"
    bad.write_text("hello")
    with pytest.raises(TrackingError, match=r"notavideo\.mp4.*cannot be opened"):
        track_video(bad, (0, 0, 10, 10), progress=False)
    with pytest.raises(TrackingError, match="does not exist"):
        track_video(tmp_path / "missing.mp4", (0, 0, 10, 10), progress=False)
    with pytest.raises(TrackingError, match=r"not inside the 320 x 192 px frame.*tip.mp4"):
        track_video(video["path"], (310, 10, 24, 24), progress=False)


def test_track_cli_writes_metres(video, tmp_path):
    out = tmp_path / "tip.csv"
    x, y, w, h = video["roi"]
    ox, oy = video["origin"]
    r = runner.invoke(app, ["track", str(video["path"]), "--roi", f"{x},{y},{w},{h}",
                            "--scale", str(SCALE), "--origin", f"{ox!r},{oy!r}", "--out",
                            str(out), "--no-progress"])
    assert r.exit_code == 0, r.output
    df = pd.read_csv(out, comment="#")
    assert list(df.columns) == ["frame", "time", "px", "py", "tip_x_0", "tip_y_0"]
    assert np.abs(df["tip_x_0"] - video["tx"]).max() < 2.0 * SCALE
    r = runner.invoke(app, ["track", str(video["path"]), "--roi", "1,2,3", "--out", str(out)])
    assert r.exit_code == 2 and "--roi" in r.output
    r = runner.invoke(app, ["track", str(tmp_path / "none.mp4"), "--roi", "0,0,8,8", "--out",
                            str(out)])
    assert r.exit_code == 2 and "none.mp4" in r.output
