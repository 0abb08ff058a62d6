"""Small sample inputs for the experimental commands, generated from simulations.

``bimodal example-data DIR`` writes files that let ``compare``, ``track`` and ``identify``
be tried at once, before any real measurement exists. Every file says in its first lines
that it is SIMULATED, not measured:

- ``mocap_run.csv`` (+ ``mocap_run.toml``): a motion-capture-like recording at 120 Hz of a
  vibration-propulsion run (CoM, attitude, motor angle, both tips; SI units);
- ``tip_video.mp4``: 3 s at 60 fps of a textured marker following rod 0's simulated tip,
  with the ``--roi``, ``--scale`` and ``--origin`` to track it in ``README.txt``;
- ``drop.csv``: the height of the lowest corner of a body dropped from 0.3 m, at 960 Hz, for
  ``identify restitution``;
- ``README.txt``: the commands to try.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bimodal.util.outputs import atomic_path, made_folder, write_text

MOCAP_RATE = 120.0
"""Sample rate of the motion-capture-like recording (Hz)."""

VIDEO_FPS = 60.0
VIDEO_SIZE = (320, 192)   # multiples of 16 (the H.264 macro-block)
VIDEO_SCALE = 1e-4        # m per px: 12 mm of tip travel become 120 px
VIDEO_GROUND_ROW = 150

LABEL = "SIMULATED sample data written by 'bimodal example-data' (not a measurement)"


def _mocap(out: Path) -> dict[str, Path]:
    import pandas as pd

    from bimodal.model.config_io import to_toml
    from bimodal.model.params import vibration_preset
    from bimodal.simulation.engine import simulate

    cfg = vibration_preset().replace(**{"sim.duration": 8.0})
    r = simulate(cfg)
    t = np.arange(0.0, 8.0 + 1e-9, 1.0 / MOCAP_RATE)
    cols = {"time": t}
    for name in ("x", "y", "theta", "theta_M"):
        cols[name] = np.interp(t, r.time, r[name].values)
    for i in range(r.n_rods):
        for name in ("tip_x", "tip_y"):
            cols[f"{name}_{i}"] = np.interp(t, r.time, r[name].values[:, i])
    csv = out / "mocap_run.csv"
    header = (f"# {LABEL}\n# vibration preset, F_Md = {cfg.F_Md:.3g} N, g ="
              f" {cfg.environment.gravity:g} G, sampled at {MOCAP_RATE:g} Hz; SI units (m, rad)\n")
    write_text(csv, header + pd.DataFrame(cols).to_csv(index=False, float_format="%.9g"))
    toml = out / "mocap_run.toml"
    write_text(toml, f"# {LABEL}: the configuration of mocap_run.csv\n" + to_toml(cfg))
    return {"mocap": csv, "config": toml}


def _video(out: Path) -> tuple[Path, str]:
    """A marker (a textured blob, so the tracker has features) on a textured background,
    centred sub-pixel on rod 0's tip."""
    import cv2
    import imageio.v2 as imageio

    from bimodal.model.params import vibration_preset
    from bimodal.simulation.engine import simulate

    r = simulate(vibration_preset().replace(**{"sim.duration": 3.0}))
    w, h = VIDEO_SIZE
    t = np.arange(int(3.0 * VIDEO_FPS) + 1) / VIDEO_FPS
    tx = np.interp(t, r.time, r["tip_x"].values[:, 0])
    ty = np.interp(t, r.time, r["tip_y"].values[:, 0])
    ox = 60.0 - tx[0] / VIDEO_SCALE
    px, py = ox + tx / VIDEO_SCALE, VIDEO_GROUND_ROW - ty / VIDEO_SCALE
    rng = np.random.default_rng(0)
    bg = cv2.GaussianBlur(rng.random((h, w, 3)).astype(np.float32), (0, 0), 3)
    bg = (bg - bg.mean()) / bg.std() * 0.03 + 0.35
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    path = out / "tip_video.mp4"
    with atomic_path(path) as tmp, imageio.get_writer(tmp, fps=VIDEO_FPS, codec="libx264",
                                                      quality=9, macro_block_size=16) as wr:
        for cx, cy in zip(px, py, strict=True):
            u, v = xx - cx, yy - cy
            mask = np.exp(-(np.hypot(u, v) / 9.0) ** 6)[..., None]
            # coarser than a frame's motion: a 7 px period aliased at 2.5 px a frame, and
            # KCF lost the marker
            pat = 0.5 + 0.5 * np.sin(0.35 * u + 0.3) * np.cos(0.27 * v)
            col = np.stack([pat, 1 - pat, 0.5 + 0.5 * np.cos(0.5 * (u + v))], -1) * 0.8 + 0.1
            frame = (np.clip(bg * (1 - mask) + col * mask, 0, 1) * 255).astype(np.uint8)
            cv2.putText(frame, "SIMULATED", (6, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.45,
                        (230, 230, 230), 1, cv2.LINE_AA)
            wr.append_data(frame)
    roi = f"{round(px[0]) - 12},{round(py[0]) - 12},24,24"
    # "--origin=": the origin's x is negative, which would read as an option otherwise
    args = f"--roi {roi} --scale {VIDEO_SCALE:g} --origin={ox:.2f},{VIDEO_GROUND_ROW}"
    return path, args


def drop_config():
    """A level square dropped 0.3 m onto its two lower corners; near-massless rods (they
    must reach the ground at rest) end 1.5 mm below the corners and barely push."""
    from bimodal.model.params import vibration_preset

    phi0, k = 1.55, 1e-5
    root_y = -0.075 + 0.02 * math.sin(phi0) - 1.5e-3
    return vibration_preset().replace(**{
        "command.omega_Md": 0.0, "body.com_x": 0.0, "body.com_y": 0.0, "body.height": 0.15,
        "elastic.roots": ((0.065, root_y), (-0.065, root_y)), "elastic.phi0": phi0,
        "elastic.k1": k, "elastic.k2": k / 6, "elastic.d1": k * 1e-4, "elastic.d2": k * 1e-5,
        "sim.drop_height": 0.3, "sim.duration": 9.0, "sim.output_dt": 1 / 960})


def _drop(out: Path) -> Path:
    import pandas as pd

    from bimodal.simulation.engine import simulate

    cfg = drop_config()
    r = simulate(cfg)
    th = r["theta"].values
    low = np.min([r["y"].values + cx * np.sin(th) + cy * np.cos(th)
                  for cx, cy in cfg.body.corners], axis=0)   # as a camera sees the body
    path = out / "drop.csv"
    write_text(path, f"# {LABEL}\n# lowest corner of a body dropped from 0.3 m at"
                    f" {cfg.environment.gravity:g} G, 960 Hz; y in m\n"
                    + pd.DataFrame({"time": r.time, "y": low}).to_csv(index=False,
                                                                      float_format="%.9g"))
    return path


@dataclass(frozen=True)
class ExampleData:
    """The files :func:`write_example_data` wrote, and the options that track the video."""

    mocap: Path
    config: Path
    video: Path
    drop: Path
    readme: Path
    track_args: str


def write_example_data(out: str | Path) -> ExampleData:
    """Write the sample files into ``out`` (created; files of the same names are replaced).

    Each file is written atomically (:mod:`bimodal.util.outputs`): a full disk leaves no
    partial file under its name, and raises :class:`~bimodal.util.outputs.OutputError`."""
    out = Path(out)
    with made_folder(out, parents=True):
        return _write_all(out)


def _write_all(out: Path) -> ExampleData:
    files = _mocap(out)
    video, track_args = _video(out)
    drop = _drop(out)
    d = out
    readme = f"""{LABEL}.

Try the experimental commands on them:

  bimodal compare {d / "mocap_run.csv"} --config {d / "mocap_run.toml"} --out {d / "compare.png"}
  bimodal track {d / "tip_video.mp4"} {track_args} --out {d / "tip.csv"}
  bimodal identify restitution {d / "drop.csv"} --contact-height 0
  bimodal identify fit --key elastic.mu_d --metric velocity_x --measured {d / "mocap_run.csv"} \\
      --config {d / "mocap_run.toml"} --lo 0.1 --hi 0.3

mocap_run.csv is a vibration run sampled at {MOCAP_RATE:g} Hz, so compare should find the two
sides identical; tip_video.mp4 follows rod 0's tip ({VIDEO_SCALE:g} m per px, the ground on
row {VIDEO_GROUND_ROW}); drop.csv should give a restitution near 0.29 (two corners at once).
"""
    write_text(out / "README.txt", readme)
    return ExampleData(files["mocap"], files["config"], video, drop, out / "README.txt",
                       track_args)
