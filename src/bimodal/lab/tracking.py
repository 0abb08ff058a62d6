"""Video tracking of a rod tip with OpenCV's KCF tracker (as in Sec. 3.1.1).

The user draws a box (the ROI) around the tip in the first frame; the tracker
follows that patch and the tip is taken to keep its offset from the box centre
(zero offset: the tip at the centre). Pixel positions become metres with a
scale (m/px) and an origin pixel, image y pointing down and world y up, so the
origin is put on the ground line to get heights above the ground.

A lost track (the tracker reports failure) raises :class:`TrackLost` with the
frame number and the frames tracked so far; it is never filled in. With
``on_lost="nan"`` the frame is recorded as NaN instead and listed in
:attr:`Track.lost_frames`.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from bimodal.errors import TrackingError
from bimodal.util.outputs import check_input

FPS_RANGE = (1e-3, 1e6)
"""Frame rates a video may have (frames per second): a frame every 1000 s to a million a
second; outside it is a typo, not a camera."""


class TrackLost(TrackingError):
    """The tracker lost the tip; ``frame`` is the first lost frame, ``track`` what came before."""

    def __init__(self, message: str, frame: int, track: Track):
        super().__init__(message)
        self.frame = frame
        self.track = track


@dataclass(frozen=True)
class Track:
    """Tracked tip positions, one row per frame."""

    frame: np.ndarray
    """Frame index (0 = first frame)."""
    time: np.ndarray
    """Frame time, frame / fps (s)."""
    px: np.ndarray
    """Tip x in the image (px, from the left edge)."""
    py: np.ndarray
    """Tip y in the image (px, from the top edge, pointing down)."""
    scale: float | None
    """Metres per pixel, or None when the video is not calibrated."""
    origin: tuple[float, float]
    """Pixel of the world origin (px, py)."""
    fps: float
    """Frame rate (1/s)."""
    lost_frames: list[int] = field(default_factory=list)
    """Frames where the tracker failed (recorded as NaN) with ``on_lost="nan"``."""

    @property
    def x(self) -> np.ndarray:
        """Tip x in the world (m); NaN without a scale."""
        s = self.scale if self.scale is not None else math.nan
        return (self.px - self.origin[0]) * s

    @property
    def y(self) -> np.ndarray:
        """Tip height above the origin (m), world y up; NaN without a scale."""
        s = self.scale if self.scale is not None else math.nan
        return (self.origin[1] - self.py) * s

    def to_dataframe(self, rod: int = 0) -> pd.DataFrame:
        """Columns frame, time (s), px, py (px) and, with a scale, ``tip_x_<rod>``,
        ``tip_y_<rod>`` (m), the names :func:`bimodal.lab.mocap.load_mocap` takes."""
        d = {"frame": self.frame, "time": self.time, "px": self.px, "py": self.py}
        if self.scale is not None:
            d[f"tip_x_{rod}"] = self.x
            d[f"tip_y_{rod}"] = self.y
        return pd.DataFrame(d)

    def save(self, path: str | Path, rod: int = 0) -> Path:
        """Write :meth:`to_dataframe` as CSV, with the calibration in ``#`` header lines."""
        p = Path(path)
        head = [f"# scale_m_per_px: {self.scale if self.scale is not None else 'none'}",
                f"# origin_px: {self.origin[0]:g},{self.origin[1]:g}",
                f"# fps: {self.fps:g}"]
        if self.lost_frames:
            head.append(f"# lost_frames: {','.join(map(str, self.lost_frames))}")
        from bimodal.util.outputs import write_text

        write_text(p, "\n".join(head) + "\n"
                   + self.to_dataframe(rod).to_csv(index=False, float_format="%.9g"))
        return p


def _parse_pair(text: str, n: int, what: str) -> tuple[float, ...]:
    parts = [p.strip() for p in str(text).split(",")]
    try:
        vals = tuple(float(p) for p in parts)
    except ValueError:
        vals = ()
    if len(vals) != n or not all(math.isfinite(v) for v in vals):
        raise TrackingError(f"{what} {text!r} must be {n} numbers separated by commas")
    return vals


def parse_roi(text: str) -> tuple[int, int, int, int]:
    """``"x,y,w,h"`` (px) -> ints; the CLI form of an ROI."""
    vals = _parse_pair(text, 4, "--roi")
    if any(v != round(v) for v in vals):
        raise TrackingError(f"--roi {text!r} must be whole pixels")
    x, y, w, h = (int(v) for v in vals)
    return x, y, w, h


def parse_origin(text: str) -> tuple[float, float]:
    """``"PX,PY"`` (px) -> floats; the CLI form of an origin."""
    a, b = _parse_pair(text, 2, "--origin")
    return a, b


def _open(path: Path):
    import cv2

    check_input(path, "video", error=TrackingError, hint="give a video file")
    if path.is_dir():
        raise TrackingError(f"video {str(path)!r} is a folder: give the video file in it")
    if not path.is_file():
        raise TrackingError(f"video {str(path)!r} does not exist")
    cap = cv2.VideoCapture(str(path))
    if not cap.isOpened():
        raise TrackingError(f"video {str(path)!r} cannot be opened (not a video OpenCV can"
                            " read)")
    ok, frame = cap.read()
    if not ok or frame is None:
        cap.release()
        raise TrackingError(f"video {str(path)!r} cannot be opened: no frame could be read")
    return cap, frame


def track_video(path: str | Path, roi: tuple[int, int, int, int], scale: float | None = None,
                origin: tuple[float, float] | None = None, fps: float | None = None,
                tip_offset: tuple[float, float] = (0.0, 0.0), on_lost: str = "raise",
                progress: bool = True, max_frames: int | None = None) -> Track:
    """Follow the rod tip through a video with the KCF tracker.

    Parameters
    ----------
    path : str or Path
        Video file (anything OpenCV's FFmpeg backend reads, e.g. .mp4).
    roi : (int, int, int, int)
        Box around the tip in the first frame: left x, top y, width, height (px).
    scale : float, optional
        Metres per pixel; without it only pixel positions are returned.
    origin : (float, float), optional
        Pixel (px, py) of the world origin; default the bottom-left corner of
        the frame, so y is the height above the frame's bottom edge.
    fps : float, optional
        Frame rate (1/s); default the one stored in the video.
    tip_offset : (float, float)
        Tip position relative to the box centre (px).
    on_lost : {"raise", "nan"}
        On tracker failure raise :class:`TrackLost`, or record NaN and go on.
    progress : bool
        Show a tqdm progress bar.
    max_frames : int, optional
        Stop after this many frames.

    Returns
    -------
    Track
    """
    import cv2
    from tqdm import tqdm

    p = Path(path)
    if on_lost not in ("raise", "nan"):
        raise TrackingError(f"on_lost = {on_lost!r}: choose raise or nan")
    if scale is not None and not (math.isfinite(scale) and scale > 0):
        raise TrackingError(f"scale = {scale!r} must be > 0 (m/px)")
    if fps is not None and (isinstance(fps, bool) or not isinstance(fps, numbers.Real)
                            or not FPS_RANGE[0] <= fps <= FPS_RANGE[1]):
        # the frame rate given, not the video's: "has no frame rate" would mislead
        raise TrackingError(f"--fps = {fps!r} is out of range: must be a number from"
                          f" {FPS_RANGE[0]:g} to {FPS_RANGE[1]:g} (frames per second)")
    cap, frame = _open(p)
    try:
        h_img, w_img = frame.shape[:2]
        x, y, w, h = (int(v) for v in roi)
        if w <= 0 or h <= 0 or x < 0 or y < 0 or x + w > w_img or y + h > h_img:
            raise TrackingError(f"ROI {x},{y},{w},{h} (x,y,w,h in px) is not inside the"
                                f" {w_img} x {h_img} px frame of video {str(p)!r}")
        rate = fps if fps is not None else float(cap.get(cv2.CAP_PROP_FPS) or 0.0)
        if not (math.isfinite(rate) and FPS_RANGE[0] <= rate <= FPS_RANGE[1]):
            raise TrackingError(f"video {str(p)!r} has no usable frame rate ({rate:g}): give"
                                " --fps")
        org = origin if origin is not None else (0.0, float(h_img))
        total = int(cap.get(cv2.CAP_PROP_FRAME_COUNT) or 0) or None
        if max_frames is not None and total is not None:
            total = min(total, max_frames)
        tracker = cv2.TrackerKCF_create()
        tracker.init(frame, (x, y, w, h))
        frames: list[int] = []
        pxs: list[float] = []
        pys: list[float] = []
        lost: list[int] = []
        i = 0
        bar = tqdm(total=total, unit="frame", disable=not progress, desc=f"tracking {p.name}")
        with bar:
            while frame is not None:
                # the first update runs on the init frame: otherwise every box lags one frame
                ok, box = tracker.update(frame)
                if ok:
                    bx, by, bw, bh = box
                    pxs.append(bx + 0.5 * bw + tip_offset[0])
                    pys.append(by + 0.5 * bh + tip_offset[1])
                else:
                    if on_lost == "raise":
                        part = _make(frames, pxs, pys, scale, org, rate, lost)
                        raise TrackLost(f"track lost at frame {i} (t = {i / rate:.4g} s) of"
                                        f" video {str(p)!r}; {i} frame(s) tracked before it",
                                        i, part)
                    lost.append(i)
                    pxs.append(math.nan)
                    pys.append(math.nan)
                frames.append(i)
                bar.update(1)
                i += 1
                if max_frames is not None and i >= max_frames:
                    break
                ok_read, frame = cap.read()
                if not ok_read:
                    frame = None
    finally:
        cap.release()
    return _make(frames, pxs, pys, scale, org, rate, lost)


def _make(frames, pxs, pys, scale, origin, fps, lost) -> Track:
    f = np.asarray(frames, dtype=int)
    return Track(frame=f, time=f / fps, px=np.asarray(pxs, dtype=float),
                 py=np.asarray(pys, dtype=float), scale=scale,
                 origin=(float(origin[0]), float(origin[1])), fps=fps, lost_frames=list(lost))
