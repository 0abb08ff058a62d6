"""Frames of the environment's run: ``render_mode="rgb_array"`` and ``"human"``.

A frame is the run viewer's picture of the current instant (:class:`~bimodal.views.
animation.FrameRenderer`: body, rods in their deformed shape, the eccentric weight,
contacts, the CoM trace of the last :data:`TRAIL` seconds, a scale bar and a readout),
drawn from the simulator's recent samples only, so a frame of a long episode costs what a
frame of a short one does. ``"human"`` shows the frames in a matplotlib window; it is
offered only where a display exists (:func:`has_display`).
"""

from __future__ import annotations

import os
import sys

import numpy as np

from bimodal.simulation.simulator import Simulator
from bimodal.views.animation import FrameRenderer

TRAIL = 5.0
"""Seconds of CoM trace a frame shows (and of samples it is drawn from)."""
WIDTH, HEIGHT = 480, 320
"""Frame size (px): multiples of 16, what video encoders (``RecordVideo``) want."""


def has_display() -> bool:
    """Whether a window can be shown: always on macOS and Windows, on other systems when
    ``DISPLAY`` or ``WAYLAND_DISPLAY`` is set."""
    if sys.platform in ("darwin", "win32"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def frame(sim: Simulator, width: int = WIDTH, height: int = HEIGHT) -> np.ndarray:
    """The current instant of ``sim`` as an RGB image, shape (height, width, 3), uint8."""
    res = sim.result(since=sim.t - TRAIL)
    k = len(res.time) - 1
    # inset zoom 6: the rods bend by tenths of a millimetre (as in `bimodal animate`)
    return FrameRenderer(res, width, height, 6.0).draw(k, float(res.time[k]))


class Window:
    """A matplotlib window that shows frames at ``fps`` (real time: 1 / decision interval)."""

    def __init__(self, fps: float):
        import matplotlib.pyplot as plt

        self.plt = plt
        self.fps = fps
        self.fig = None
        self.image = None

    def show(self, img: np.ndarray) -> None:
        plt = self.plt
        if self.fig is None or not plt.fignum_exists(self.fig.number):
            self.fig, ax = plt.subplots(figsize=(img.shape[1] / 100, img.shape[0] / 100),
                                        num="bimodal/Bimodal-v0")
            ax.set_axis_off()
            self.fig.subplots_adjust(0, 0, 1, 1)
            self.image = ax.imshow(img)
            plt.show(block=False)
        else:
            self.image.set_data(img)
        plt.pause(1.0 / self.fps)

    def close(self) -> None:
        if self.fig is not None:
            self.plt.close(self.fig)
            self.fig = None
