"""Animations of a run: the body, its rods in their deformed shape, the eccentric weight's
phase, ground contacts and a time stamp, written as MP4 or GIF with imageio.

Frames are drawn with OpenCV (fast, no display). The rods bend by tenths of a
millimetre, so a magnified inset follows the front rod (``inset_zoom``).
Frame sizes are multiples of 16 (what the H.264 encoder wants).
"""

from __future__ import annotations

import contextlib
import math
import os
from collections.abc import Callable
from pathlib import Path

import numpy as np

from .result import SimulationResult

BG = (250, 250, 250)
GROUND = (120, 120, 120)
BODY = (60, 90, 160)
ROD = (30, 30, 30)
STICK = (40, 170, 40)
SLIP = (240, 140, 30)
CORNER_HIT = (220, 40, 40)
WEIGHT = (200, 120, 20)

MAX_FRAMES = 100_000
"""Most frames an animation may have (about 55 min of video at 30 fps); more is almost
surely a too small ``speed`` and would run for hours."""


def frame_count(t0: float, t1: float, speed: float, fps: int = 30) -> int:
    """Frames of an animation of the span [t0, t1] (s) at ``speed`` and ``fps``."""
    return max(1, int(math.floor((t1 - t0) * fps / speed)) + 1)


def check_frames(t0: float, t1: float, speed: float, fps: int = 30) -> int:
    """:func:`frame_count`, or ValueError naming ``speed`` when above :data:`MAX_FRAMES`."""
    if not (speed > 0 and math.isfinite(speed)):
        raise ValueError(f"--speed = {speed!r} is out of range: must be a finite number > 0")
    span = max(0.0, t1 - t0)
    if span * fps / speed + 1 > MAX_FRAMES:
        lo = span * fps / (MAX_FRAMES - 1)
        unit = 10.0 ** (math.floor(math.log10(lo)) - 1)
        raise ValueError(f"--speed = {speed:g} is out of range: {span:g} s of simulated time"
                         f" would take {span * fps / speed:.3g} frames (at most {MAX_FRAMES});"
                         f" use --speed {math.ceil(lo / unit) * unit:.3g} or more")
    return frame_count(t0, t1, speed, fps)


def _rod_points(root, psi1, tip, l):
    """Root, knee and tip of the two-link rod (m); the knee from the root along link 1."""
    knee = (root[0] - l * math.cos(psi1), root[1] - l * math.sin(psi1))
    return root, knee, tip


class FrameRenderer:
    """Draws frame k of a run at a fixed scale, the camera following the CoM in x.

    ``draw(k, t)`` returns an RGB image; used by :func:`animate` and for still snapshots.
    """

    def __init__(self, result: SimulationResult, width: int, height: int, inset_zoom: float):
        import cv2

        self.cv2 = cv2
        self.r = result
        self.w, self.h = width, height
        d = result.data
        self.x, self.y, self.th = d["x"].values, d["y"].values, d["theta"].values
        cfg = result.config
        span_y = float(np.nanmax(self.y)) + 0.12
        self.scale = min(1800.0, 0.8 * height / span_y)  # px per m
        self.ground_px = int(height * 0.88)
        self.zoom = inset_zoom
        self.corners = np.array(cfg.body.corners)
        self.axis = cfg.motor_axis
        self.h0 = cfg.elastic.h0
        self.phi0 = cfg.elastic.phi0

    def to_px(self, px, py, cx):
        return (int(round(self.w / 2 + (px - cx) * self.scale)),
                int(round(self.ground_px - py * self.scale)))

    def draw(self, k: int, t_label: float) -> np.ndarray:
        cv2 = self.cv2
        d = self.r.data
        img = np.full((self.h, self.w, 3), BG, np.uint8)
        cx = self.x[k]
        cv2.line(img, (0, self.ground_px), (self.w, self.ground_px), GROUND, 2)
        cv2.rectangle(img, (0, self.ground_px + 1), (self.w, self.h), (228, 224, 216), -1)
        c, s = math.cos(self.th[k]), math.sin(self.th[k])
        pts = [(self.x[k] + ox * c - oy * s, self.y[k] + ox * s + oy * c)
               for ox, oy in self.corners]
        poly = np.array([self.to_px(px, py, cx) for px, py in pts], np.int32)
        cv2.fillPoly(img, [poly], (225, 232, 242))
        cv2.polylines(img, [poly], True, BODY, 2)
        for px, py in pts:
            if py <= 0.0:
                cv2.circle(img, self.to_px(px, 0.0, cx), 6, CORNER_HIT, -1)
        # eccentric weight: a line from the axis along theta_M + theta
        ax_w = (self.x[k] + self.axis[0] * c - self.axis[1] * s,
                self.y[k] + self.axis[0] * s + self.axis[1] * c)
        ang = float(d["theta_M"].values[k]) + self.th[k]
        arm = 0.03
        a0 = self.to_px(*ax_w, cx)
        a1 = self.to_px(ax_w[0] + arm * math.cos(ang), ax_w[1] + arm * math.sin(ang), cx)
        cv2.line(img, a0, a1, WEIGHT, 3)
        cv2.circle(img, a1, 8, WEIGHT, -1)
        cv2.circle(img, self.to_px(self.x[k], self.y[k], cx), 3, (0, 0, 0), -1)
        rods = self._rods(k)
        for (root, knee, tip), mode in rods:
            p = [self.to_px(*q, cx) for q in (root, knee, tip)]
            cv2.polylines(img, [np.array(p, np.int32)], False, ROD, 2)
            if mode > 0:
                cv2.circle(img, p[2], 4, STICK if mode == 1 else SLIP, -1)
        if rods and self.zoom > 1:
            self._inset(img, rods[0], cx)
        cv2.putText(img, f"t = {t_label:7.3f} s", (12, 28), cv2.FONT_HERSHEY_SIMPLEX, 0.7,
                    (0, 0, 0), 2, cv2.LINE_AA)
        if self.w < 480:
            return img
        cv2.putText(img, "stick", (12, 52), cv2.FONT_HERSHEY_SIMPLEX, 0.5, STICK, 1, cv2.LINE_AA)
        cv2.putText(img, "slip", (70, 52), cv2.FONT_HERSHEY_SIMPLEX, 0.5, SLIP, 1, cv2.LINE_AA)
        cv2.putText(img, "edge contact", (120, 52), cv2.FONT_HERSHEY_SIMPLEX, 0.5, CORNER_HIT, 1,
                    cv2.LINE_AA)
        return img

    def _rods(self, k):
        d = self.r.data
        out = []
        for i in range(d.sizes["rod"]):
            root = (float(d["root_x"].values[k, i]), float(d["root_y"].values[k, i]))
            tip = (float(d["tip_x"].values[k, i]), float(d["tip_y"].values[k, i]))
            phi1 = self.phi0 - float(d["dphi1"].values[k, i])
            psi1 = phi1 + self.th[k]
            h = math.hypot(root[0] - tip[0], root[1] - tip[1])
            b = 0.5 * float(d["dphi2"].values[k, i])
            l = h / (2.0 * max(math.cos(b), 1e-6))
            out.append((_rod_points(root, psi1, tip, l), int(d["contact"].values[k, i])))
        return out

    def _inset(self, img, rod, cx):
        """Magnified view around the front rod, top-right corner."""
        cv2 = self.cv2
        (root, knee, tip), mode = rod
        size = (self.w // 3) // 16 * 16
        z = self.scale * self.zoom
        ox, oy = tip[0], 0.0
        inset = np.full((size, size, 3), (255, 255, 255), np.uint8)

        def ip(q):
            return (int(round(size * 0.5 + (q[0] - ox) * z)),
                    int(round(size * 0.85 - (q[1] - oy) * z)))

        cv2.line(inset, (0, ip((0, 0))[1]), (size, ip((0, 0))[1]), GROUND, 1)
        cv2.polylines(inset, [np.array([ip(root), ip(knee), ip(tip)], np.int32)], False, ROD, 2)
        if mode > 0:
            cv2.circle(inset, ip(tip), 4, STICK if mode == 1 else SLIP, -1)
        cv2.putText(inset, f"front rod x{self.zoom:g}", (6, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.45,
                    (0, 0, 0), 1, cv2.LINE_AA)
        cv2.rectangle(inset, (0, 0), (size - 1, size - 1), (0, 0, 0), 1)
        img[8:8 + size, self.w - size - 8:self.w - 8] = inset


def animate(result: SimulationResult, out: str | Path, speed: float = 1.0, fps: int = 30,
            width: int = 640, height: int = 480, inset_zoom: float = 6.0,
            t_range: tuple[float, float] | None = None,
            progress: Callable[[int, int], None] | None = None) -> Path:
    """Write an animation of ``result`` to ``out`` (.mp4 or .gif).

    Parameters
    ----------
    speed : float
        Simulated seconds per second of video (1 = real time).
    fps : int
        Frames per second of the video.
    width, height : int
        Frame size in px; rounded down to multiples of 16.
    inset_zoom : float
        Magnification of the front-rod inset (<= 1: no inset).
    t_range : (float, float), optional
        Simulated time span to show (s); default the whole run.
    """
    import imageio.v2 as imageio

    out = Path(out)
    if out.suffix not in (".mp4", ".gif"):
        raise ValueError(f"animation file {str(out)!r}: the suffix must be .mp4 or .gif")
    from .outputs import OutputError, atomic_path

    width, height = max(16, width // 16 * 16), max(16, height // 16 * 16)
    t = result.time
    t0, t1 = (float(t[0]), float(t[-1])) if t_range is None else t_range
    n_frames = check_frames(t0, t1, speed, fps)
    frames = FrameRenderer(result, width, height, inset_zoom)
    times = t0 + np.arange(n_frames) * speed / fps
    idx = np.clip(np.searchsorted(t, times), 0, len(t) - 1)
    kwargs = {"fps": fps}
    if out.suffix == ".mp4":
        kwargs.update({"codec": "libx264", "quality": 7, "macro_block_size": 16})
    else:
        kwargs = {"duration": 1.0 / fps, "loop": 0}
    # through a temporary file: an interrupted or failed encode leaves no broken video
    with atomic_path(out) as tmp:
        writer = imageio.get_writer(tmp, **kwargs)
        try:
            for j, (k, tt) in enumerate(zip(idx, times, strict=True)):
                img = frames.draw(int(k), float(tt))
                writer.append_data(img)  # colours above are RGB; OpenCV does not care
                if progress is not None:
                    progress(j + 1, n_frames)
        finally:
            _close_writer(writer)
        if out.suffix == ".mp4" and not _mp4_complete(tmp):
            # ffmpeg may stop at a full disk and still exit 0: never keep a truncated video
            full = os.statvfs(tmp.parent).f_bavail == 0
            raise OutputError(f"cannot write {str(out)!r}: "
                              + ("No space left on device" if full else
                                 "the video encoder stopped before the file was complete"))
    return out


def _mp4_complete(path: Path) -> bool:
    """True when the MP4's top-level boxes fill the file exactly and include ``moov``
    (the index ffmpeg writes last)."""
    size = path.stat().st_size
    pos, seen = 0, set()
    with open(path, "rb") as fh:
        while pos < size:
            fh.seek(pos)
            head = fh.read(8)
            if len(head) < 8:
                return False
            n = int.from_bytes(head[:4], "big")
            if n == 1:  # 64-bit size follows
                ext = fh.read(8)
                if len(ext) < 8:
                    return False
                n = int.from_bytes(ext, "big")
            elif n == 0:  # to the end of the file
                n = size - pos
            if n < 8:
                return False
            seen.add(head[4:8])
            pos += n
    return pos == size and b"moov" in seen


def _close_writer(writer) -> None:
    """Close an imageio writer; if that fails (a full disk), leave nothing for its
    ``__del__`` to retry, which would print tracebacks long after the error was reported."""
    try:
        writer.close()
    finally:
        with contextlib.suppress(AttributeError):  # a read-only property on some writers
            writer.closed = True
        inner = getattr(writer, "instance", None)
        pending = getattr(inner, "images_to_write", None)
        if isinstance(pending, list):
            pending.clear()
        request = getattr(inner, "_request", None)
        if request is not None:
            with contextlib.suppress(Exception):
                request.finish()
