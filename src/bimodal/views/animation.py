"""Animations of a run: the body, its rods in their deformed shape, the eccentric weight's
phase, ground contacts, the CoM trace, a scale bar and a readout, written as MP4 or GIF.

Frames are drawn with OpenCV (fast, no display). The rods bend by tenths of a
millimetre, so a magnified inset follows each rod (``inset_zoom``), placed off the body.
A scale bar, the CoM trace and a time/velocity/height readout make frames measurable.
Frame sizes are multiples of 16 (what the H.264 encoder wants).
"""

from __future__ import annotations

import contextlib
import math
import os
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from bimodal.errors import ConfigError

if TYPE_CHECKING:
    from bimodal.simulation.result import SimulationResult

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
        raise ConfigError(f"--speed = {speed!r} is out of range: must be a finite number > 0")
    span = max(0.0, t1 - t0)
    if span * fps / speed + 1 > MAX_FRAMES:
        lo = span * fps / (MAX_FRAMES - 1)
        unit = 10.0 ** (math.floor(math.log10(lo)) - 1)
        raise ConfigError(f"--speed = {speed:g} is out of range: {span:g} s of simulated time"
                         f" would take {span * fps / speed:.3g} frames (at most {MAX_FRAMES});"
                         f" use --speed {math.ceil(lo / unit) * unit:.3g} or more")
    return frame_count(t0, t1, speed, fps)


DRAWN = ("x", "y", "theta", "root_x", "root_y", "tip_x", "tip_y")
"""The positions every frame draws."""


def check_drawable(ds: Any, what: str = "the run") -> None:
    """Refuse, in one line, to animate a run with NaN positions (a measurement's lost
    frames): every frame draws the body and its rods."""
    from bimodal.errors import InputFileError

    t = np.asarray(ds["time"].values, dtype=float)
    for name in DRAWN:
        if name in ds.variables:
            v = np.asarray(ds[name].values, dtype=float)
            bad = ~np.isfinite(v)
            if bad.any():
                k = np.unravel_index(int(np.argmax(bad)), v.shape)[0]
                raise InputFileError(f"cannot animate {what}: {name} is not known at"
                                     f" t = {t[k]:.9g} s (sample {k}; "
                                     f"{int(bad.any(axis=tuple(range(1, v.ndim))).sum())}"
                                     " samples in all): every frame draws the body and rods")


def _rod_points(root, psi1, tip, l):
    """Root, knee and tip of the two-link rod (m); the knee from the root along link 1."""
    knee = (root[0] - l * math.cos(psi1), root[1] - l * math.sin(psi1))
    return root, knee, tip


TRACE = (170, 70, 170)
ROD_COLOURS = ((31, 119, 180), (214, 39, 40), (44, 160, 44), (148, 103, 189))
CONTACT_TEXT = ("in the air", "stick", "slip forward", "slip backward")


def _nice_length(target: float) -> float:
    """A round length (1, 2 or 5 times a power of ten) at most ``target``."""
    p = 10.0 ** math.floor(math.log10(target))
    return max(m * p for m in (1.0, 2.0, 5.0) if m * p <= target)


class FrameRenderer:
    """Draws frame k of a run at a fixed scale, the camera following the CoM in x.

    ``draw(k, t)`` returns an RGB image; used by :func:`animate` and for still snapshots.
    A frame carries what a reader needs to measure it: a scale bar, the CoM trace so far,
    a readout of time, velocity and height, and one magnified inset per rod (up to two)
    placed where it does not cover the body, saying "in the air" when its rod is.
    """

    def __init__(self, result: SimulationResult, width: int, height: int, inset_zoom: float):
        import cv2

        self.cv2 = cv2
        self.r = result
        self.w, self.h = width, height
        d = result.data
        self.x, self.y, self.th = d["x"].values, d["y"].values, d["theta"].values
        self.vx = d["vx"].values
        cfg = result.config
        span_y = float(np.nanmax(self.y)) + 0.12
        self.scale = min(1800.0, 0.8 * height / span_y)  # px per m
        self.ground_px = int(height * 0.88)
        self.zoom = inset_zoom
        self.corners = np.array(cfg.body.corners)
        self.axis = cfg.motor_axis
        self.h0 = cfg.elastic.h0
        self.phi0 = cfg.elastic.phi0
        self.bar_m = _nice_length(0.22 * width / self.scale)
        self.font = cv2.FONT_HERSHEY_SIMPLEX
        self.small = width < 480

    def to_px(self, px, py, cx):
        return (int(round(self.w / 2 + (px - cx) * self.scale)),
                int(round(self.ground_px - py * self.scale)))

    def _text(self, img, text, org, scale, colour=(0, 0, 0), thick=1):
        self.cv2.putText(img, text, org, self.font, scale, colour, thick, self.cv2.LINE_AA)

    def draw(self, k: int, t_label: float) -> np.ndarray:
        cv2 = self.cv2
        d = self.r.data
        img = np.full((self.h, self.w, 3), BG, np.uint8)
        cx = self.x[k]
        if self.r.config.terrain.kind == "flat":
            cv2.rectangle(img, (0, self.ground_px + 1), (self.w, self.h), (228, 224, 216), -1)
            cv2.line(img, (0, self.ground_px), (self.w, self.ground_px), GROUND, 2)
        else:
            self._profile(img, cx)
        c, s = math.cos(self.th[k]), math.sin(self.th[k])
        pts = self._corners(k)
        poly = self.body_outline(k)
        cv2.fillPoly(img, [poly], (225, 232, 242), cv2.LINE_AA)
        self._trace(img, k, cx)
        for px, py in pts:
            gh = 0.0
            if self.r.config.terrain.kind != "flat":
                from bimodal.model.terrain import heights

                gh = float(heights(self.r.config.terrain, np.array([px]))[0])
            if py <= gh:
                cv2.circle(img, self.to_px(px, gh, cx), 6, CORNER_HIT, -1, cv2.LINE_AA)
        # eccentric weight: a line from the axis along theta_M + theta
        ax_w = (self.x[k] + self.axis[0] * c - self.axis[1] * s,
                self.y[k] + self.axis[0] * s + self.axis[1] * c)
        ang = float(d["theta_M"].values[k]) + self.th[k]
        arm = 0.03
        a0 = self.to_px(*ax_w, cx)
        a1 = self.to_px(ax_w[0] + arm * math.cos(ang), ax_w[1] + arm * math.sin(ang), cx)
        cv2.line(img, a0, a1, WEIGHT, 3, cv2.LINE_AA)
        cv2.circle(img, a1, 8, WEIGHT, -1, cv2.LINE_AA)
        cv2.circle(img, self.to_px(self.x[k], self.y[k], cx), 3, (0, 0, 0), -1, cv2.LINE_AA)
        rods = self._rods(k)
        for (root, knee, tip), mode in rods:
            q = [self.to_px(*p, cx) for p in (root, knee, tip)]
            cv2.polylines(img, [np.array(q, np.int32)], False, ROD, 2, cv2.LINE_AA)
            if mode > 0:
                cv2.circle(img, q[2], 4, STICK if mode == 1 else SLIP, -1, cv2.LINE_AA)
        # the outline last, one closed anti-aliased line: rods, trace and weight drawn over
        # it would cut it into pieces
        cv2.polylines(img, [poly], True, BODY, 2, cv2.LINE_AA)
        self._scale_bar(img)
        if self.small:
            self._text(img, f"t = {t_label:.3f} s", (8, 20), 0.5, thick=1)
            return img
        if rods and self.zoom > 1:
            self._insets(img, k, rods, poly)
        y0 = self.ground_px + 22
        self._text(img, f"t = {t_label:7.3f} s", (10, y0), 0.6, thick=2)
        self._text(img, self.readout(k), (150, y0), 0.45)
        y1 = y0 + 22
        self._text(img, "stick", (10, y1), 0.45, STICK)
        self._text(img, "slip", (58, y1), 0.45, SLIP)
        self._text(img, "edge contact", (98, y1), 0.45, CORNER_HIT)
        self._text(img, "CoM trace", (208, y1), 0.45, TRACE)
        return img

    def _profile(self, img, cx):
        """The ground profile across the frame (docs/terrain.md), filled below."""
        from bimodal.model.terrain import heights

        half = 0.5 * self.w / self.scale
        xs = np.linspace(cx - half, cx + half, 400)
        hs = heights(self.r.config.terrain, xs)
        line = np.array([self.to_px(x, h, cx) for x, h in zip(xs, hs, strict=True)], np.int32)
        fill = np.vstack([line, [[self.w, self.h], [0, self.h]]]).astype(np.int32)
        self.cv2.fillPoly(img, [fill], (228, 224, 216), self.cv2.LINE_AA)
        self.cv2.polylines(img, [line], False, GROUND, 2, self.cv2.LINE_AA)

    def _corners(self, k: int) -> list[tuple[float, float]]:
        c, s = math.cos(self.th[k]), math.sin(self.th[k])
        return [(self.x[k] + ox * c - oy * s, self.y[k] + ox * s + oy * c)
                for ox, oy in self.corners]

    def body_outline(self, k: int) -> np.ndarray:
        """The body's corners in frame k (px, int32), in drawing order."""
        return np.array([self.to_px(px, py, self.x[k]) for px, py in self._corners(k)],
                        np.int32)

    def readout(self, k: int) -> str:
        """The numbers printed under the ground: velocity, CoM height and x."""
        return (f"vx = {self.vx[k] * 1e3:7.2f} mm/s   height = {self.y[k] * 1e3:6.1f} mm"
                f"   x = {self.x[k] * 1e3:7.1f} mm")

    def inset_labels(self, k: int) -> list[str]:
        """The contact state each rod inset of frame k shows, in words."""
        out = []
        for (_root, _knee, tip), mode in self._rods(k):
            state = CONTACT_TEXT[mode] if 0 <= mode < 4 else "?"
            out.append(state + (f", {tip[1] * 1e3:.1f} mm up" if mode == 0 else ""))
        return out

    def _trace(self, img, k, cx):
        """CoM path up to frame k, thinned to at most ~600 points."""
        step = max(1, k // 600)
        idx = np.append(np.arange(0, k + 1, step), k)
        pts = np.array([self.to_px(self.x[j], self.y[j], cx) for j in idx], np.int32)
        if len(pts) > 1:
            self.cv2.polylines(img, [pts], False, TRACE, 1, self.cv2.LINE_AA)

    def _scale_bar(self, img):
        cv2 = self.cv2
        n = int(round(self.bar_m * self.scale))
        x1 = self.w - 12
        x0, y = x1 - n, self.h - 10
        cv2.line(img, (x0, y), (x1, y), (0, 0, 0), 2)
        for x in (x0, x1):
            cv2.line(img, (x, y), (x, y - 6), (0, 0, 0), 2)
        label = (f"{self.bar_m * 100:g} cm" if self.bar_m >= 0.01 else
                 f"{self.bar_m * 1000:g} mm")
        size = 0.4 if self.small else 0.45
        (tw, _), _ = cv2.getTextSize(label, self.font, size, 1)
        self._text(img, label, (x0 + (n - tw) // 2, y - 9), size)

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

    def inset_boxes(self, n: int, body: np.ndarray) -> list[tuple[int, int, int]]:
        """(x, y, size) of n insets: a row along the top or a column down a side, whichever
        the body's outline ``body`` (px) overlaps least (top right when none does)."""
        size = int(min(0.3 * self.h, 0.22 * self.w))
        gap = 8
        span = n * size + (n - 1) * gap
        bx0, by0 = body.min(axis=0)
        bx1, by1 = body.max(axis=0)

        def overlap(x, y, w, h):
            return (max(0, min(bx1, x + w) - max(bx0, x))
                    * max(0, min(by1, y + h) - max(by0, y)))

        right, left = self.w - span - gap, gap
        layouts = [(right, gap, True), (left, gap, True), (self.w - size - gap, gap, False),
                   (left, gap, False)]
        fits = [lay for lay in layouts if lay[2] or gap + span < self.ground_px]
        x, y, row = min(fits, key=lambda lay: overlap(lay[0], lay[1],
                                                      span if lay[2] else size,
                                                      size if lay[2] else span))
        step = size + gap
        return [(x + j * step, y, size) if row else (x, y + j * step, size) for j in range(n)]

    def _insets(self, img, k, rods, body):
        """Magnified view of each rod (up to two), centred on the rod, the ground drawn when
        it is in view; the contact state in words."""
        cv2 = self.cv2
        rods = rods[:2]
        labels = self.inset_labels(k)
        for i, ((x, y, size), ((root, knee, tip), mode)) in enumerate(
                zip(self.inset_boxes(len(rods), body), rods, strict=True)):
            # magnified, but never so much that the rod leaves its box
            z = min(self.scale * self.zoom, 0.75 * size / self.h0)
            ox, oy = 0.5 * (root[0] + tip[0]), 0.5 * (root[1] + tip[1])
            inset = np.full((size, size, 3), (255, 255, 255), np.uint8)

            def ip(q, ox=ox, oy=oy, size=size, z=z):
                return (int(round(size * 0.5 + (q[0] - ox) * z)),
                        int(round(size * 0.5 - (q[1] - oy) * z)))

            if self.r.config.terrain.kind == "flat":
                gy = ip((0.0, 0.0))[1]
                if 0 <= gy < size:
                    cv2.line(inset, (0, gy), (size, gy), GROUND, 1)
            else:
                from bimodal.model.terrain import heights

                xs = ox + np.linspace(-0.5, 0.5, 60) * size / z
                line = np.array([ip(q) for q in zip(xs, heights(self.r.config.terrain, xs),
                                                    strict=True)], np.int32)
                cv2.polylines(inset, [line], False, GROUND, 1, cv2.LINE_AA)
            colour = ROD_COLOURS[i % len(ROD_COLOURS)]
            cv2.polylines(inset, [np.array([ip(root), ip(knee), ip(tip)], np.int32)], False,
                          colour, 2, cv2.LINE_AA)
            if mode > 0:
                cv2.circle(inset, ip(tip), 4, STICK if mode == 1 else SLIP, -1, cv2.LINE_AA)
            state = labels[i]
            self.cv2.putText(inset, f"rod {i} x{z / self.scale:.2g}", (6, 16), self.font, 0.42,
                             (0, 0, 0), 1, cv2.LINE_AA)
            self.cv2.putText(inset, state, (6, size - 8), self.font, 0.42, (0, 0, 0), 1,
                             cv2.LINE_AA)
            cv2.rectangle(inset, (0, 0), (size - 1, size - 1), (0, 0, 0), 1)
            img[y:y + size, x:x + size] = inset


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
        raise ConfigError(f"animation file {str(out)!r}: the suffix must be .mp4 or .gif")
    from bimodal.util.outputs import OutputError, atomic_path

    check_drawable(result.data)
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
