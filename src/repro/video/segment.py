"""Hand segmentation: skin colour AND a depth band, cleaned up, largest connected component.

The paper segments the hand before its landmark detector runs. Here a pixel is a hand
candidate when its colour falls in a skin box (YCrCb after Chai & Ngan 1999, or HSV) and its
depth lies in the working volume ``[depth_min_m, depth_max_m]``. Each cue alone fails on a
cluttered scene (skin-coloured objects behind the hand; non-skin objects beside it), the
conjunction rarely does. A morphological opening removes specks, a closing fills the holes that
joint markers and depth dropouts leave, and the largest 8-connected component is the hand.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from repro.config.video import SegmentConfig, SkinModel

__all__ = ["HandRegion", "segment_hand"]


@dataclass(frozen=True)
class HandRegion:
    """The segmented hand of one frame.

    Attributes
    ----------
    labels : ndarray of shape (h / downscale, w / downscale), int32
        Connected-component labels at the segmentation's resolution.
    label : int
        The hand's label (:attr:`mask` is ``labels == label``, built only on demand).
    bbox : tuple of int
        ``(x0, y0, x1, y1)`` in full-resolution pixels, half-open, widened by ``roi_margin_px``
        and clipped to the image.
    area_px : int
        Component area in full-resolution pixels.
    downscale : int
    """

    labels: np.ndarray
    label: int
    bbox: tuple[int, int, int, int]
    area_px: int
    downscale: int

    @property
    def mask(self) -> np.ndarray:
        """uint8 mask, 255 on the hand, at the segmentation's resolution."""
        return np.where(self.labels == self.label, 255, 0).astype(np.uint8)


@lru_cache(maxsize=16)
def _kernel(size: int):
    import cv2

    return cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (size, size)) if size > 1 else None


def segment_hand(
    color: np.ndarray, depth: np.ndarray | None, *, cfg: SegmentConfig, depth_scale_m: float = 0.001
) -> HandRegion | None:
    """Find the hand in one frame.

    Parameters
    ----------
    color : ndarray of shape (h, w, 3), uint8 BGR
    depth : ndarray of shape (h, w), uint16, or None
        Registered depth in units of ``depth_scale_m`` (0 = no measurement). None, or
        ``cfg.use_depth=False``, segments by colour alone.
    cfg : SegmentConfig
    depth_scale_m : float

    Returns
    -------
    HandRegion or None
        None when no component reaches ``cfg.min_area_px``.
    """
    import cv2

    s = cfg.downscale
    h, w = color.shape[:2]
    if s > 1:
        # Strided subsampling: no filtering needed for a mask, and ~s^2 less work downstream.
        color = np.ascontiguousarray(color[::s, ::s])
        depth = None if depth is None else np.ascontiguousarray(depth[::s, ::s])
    if cfg.skin_model == SkinModel.ycrcb:
        conv, low, high = cv2.COLOR_BGR2YCrCb, cfg.ycrcb_low, cfg.ycrcb_high
    else:
        conv, low, high = cv2.COLOR_BGR2HSV, cfg.hsv_low, cfg.hsv_high
    mask = cv2.inRange(cv2.cvtColor(color, conv), np.array(low, np.uint8), np.array(high, np.uint8))
    close = _kernel(max(1, cfg.close_px // s) | 1)
    if depth is not None and cfg.use_depth:
        lo = max(1, int(np.ceil(cfg.depth_min_m / depth_scale_m)))
        hi = min(65535, int(cfg.depth_max_m / depth_scale_m))
        band = cv2.inRange(depth, lo, hi)
        if close is not None:  # fill isolated depth holes before they cut the hand
            band = cv2.morphologyEx(band, cv2.MORPH_CLOSE, close)
        mask = cv2.bitwise_and(mask, band)
    opening = _kernel(max(1, cfg.open_px // s) | 1) if cfg.open_px > 1 else None
    if opening is not None:
        mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, opening)
    if close is not None:
        mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, close)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    if n <= 1:
        return None
    best = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    area = int(stats[best, cv2.CC_STAT_AREA]) * s * s
    if area < cfg.min_area_px:
        return None
    x, y, bw, bh = (int(v) for v in stats[best, :4])
    m = cfg.roi_margin_px
    bbox = (max(0, x * s - m), max(0, y * s - m), min(w, (x + bw) * s + m), min(h, (y + bh) * s + m))
    return HandRegion(labels, best, bbox, area, s)
