"""Animation frames a reader can measure: scale bar, CoM trace, readout, rod insets off the
body that say when their rod is in the air, an unbroken body outline."""

import cv2
import numpy as np
import pytest

from bimodal.model.params import hopping_preset
from bimodal.simulation import simulate
from bimodal.views.animation import BG, TRACE, FrameRenderer


@pytest.fixture(scope="module")
def crawl(vib):
    return simulate(vib.replace(**{"sim.duration": 3.0}))


@pytest.fixture(scope="module")
def hop():
    return simulate(hopping_preset(0.132).replace(**{"sim.duration": 1.3}))


def _k(r, t):
    return int(np.searchsorted(r.time, t))


def test_scale_bar_has_the_length_it_says(crawl):
    fr = FrameRenderer(crawl, 640, 480, 6.0)
    img = fr.draw(_k(crawl, 2.0), 2.0)
    row = img[fr.h - 10]
    dark = np.flatnonzero(row.max(axis=1) < 60)
    n = dark.max() - dark.min()
    assert n == pytest.approx(fr.bar_m * fr.scale, abs=2)
    assert fr.bar_m in (0.01, 0.02, 0.05, 0.1, 0.2, 0.5)


def test_com_trace_and_readout(crawl):
    fr = FrameRenderer(crawl, 640, 480, 6.0)
    k = _k(crawl, 2.5)
    img = fr.draw(k, 2.5)
    trace = np.all(np.abs(img.astype(int) - TRACE) <= 40, axis=-1)
    assert trace.sum() > 10
    text = fr.readout(k)
    assert f"{crawl['vx'].values[k] * 1e3:.2f} mm/s" in text
    assert f"{crawl['y'].values[k] * 1e3:.1f} mm" in text


def test_insets_stay_off_the_body(crawl, hop):
    for r, t in ((crawl, 2.0), (hop, 0.3), (hop, 1.0)):
        fr = FrameRenderer(r, 640, 480, 6.0)
        k = _k(r, t)
        body = fr.body_outline(k)
        x0, y0 = body.min(axis=0)
        x1, y1 = body.max(axis=0)
        for bx, by, size in fr.inset_boxes(2, body):
            assert bx + size <= x0 or bx >= x1 or by + size <= y0 or by >= y1, (t, bx, by)


def test_insets_say_in_the_air(hop):
    fr = FrameRenderer(hop, 640, 480, 6.0)
    k = _k(hop, 1.0)
    contact = hop["contact"].values[k]
    assert (contact == 0).all()  # the hop is in flight at 1 s
    labels = fr.inset_labels(k)
    for i, lab in enumerate(labels):
        assert lab == f"in the air, {hop['tip_y'].values[k, i] * 1e3:.1f} mm up"
    k0 = 0
    assert all(lab in ("stick", "slip forward", "slip backward")
               for lab, c in zip(fr.inset_labels(k0), hop["contact"].values[k0], strict=True)
               if c > 0)


def test_body_outline_is_closed(crawl, hop):
    for r, t in ((crawl, 1.0), (hop, 0.6)):
        fr = FrameRenderer(r, 640, 480, 6.0)
        k = _k(r, t)
        img = np.ascontiguousarray(fr.draw(k, t))
        body = fr.body_outline(k)
        centre = tuple(int(v) for v in body.mean(axis=0))
        # flood the background from a top corner: through a break it would reach the body's
        # inside; the outline (dark blue) stops it
        mask = np.zeros((img.shape[0] + 2, img.shape[1] + 2), np.uint8)
        outline = (np.abs(img.astype(int) - (60, 90, 160)).sum(axis=-1) < 150).astype(np.uint8)
        fill = np.where(outline[..., None] == 1, 0, 255).astype(np.uint8).repeat(3, axis=-1)
        corner = (fr.w // 2, 2) if tuple(img[2, fr.w // 2]) == BG else (2, fr.h // 2)
        cv2.floodFill(fill, mask, corner, (128, 128, 128))
        assert tuple(fill[centre[1], centre[0]]) != (128, 128, 128)
        assert (fill == 128).all(axis=-1).sum() > 0.2 * fr.w * fr.h
