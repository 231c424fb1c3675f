"""The marker backend: the renderer's joint markers -> 21 camera-frame landmarks per frame.

Every landmark has its own marker colour (:func:`repro.video.scene.marker_colors`, listed in
the clip's sidecar). Within the segmented hand's bounding box, each pixel's colour is looked up
in a 2^24-entry table (colour -> landmark), so one pass labels every marker pixel; a
landmark's pixel position is the centroid of its pixels and its depth the median of their valid
depth samples, de-projected with the clip's intrinsics. On lossless video this recovers the
rendered landmarks to a fraction of a pixel (see docs/video.md for the measured error).

A marker partly hidden behind a nearer one keeps its visible pixels; below
``min_area_fraction`` of a full disc it counts as not found (NaN), as does every landmark of a
frame without a segmented hand.
"""
from __future__ import annotations

import numpy as np

from repro.data.schema import N_LANDMARKS
from repro.video.clip import Intrinsics
from repro.config.video import MarkerConfig

__all__ = ["MarkerFinder", "disc_area"]


def disc_area(radius_px: float) -> float:
    """Mean pixel count of a disc drawn by ``cv2.circle`` at sub-pixel centres (16 samples)."""
    import cv2

    r = int(round(radius_px * 16))
    size = int(2 * radius_px + 8)
    areas = []
    for k in range(16):
        img = np.zeros((size, size), np.uint8)
        c = (int(round((size / 2 + (k % 4) / 4) * 16)), int(round((size / 2 + (k // 4) / 4) * 16)))
        cv2.circle(img, c, r, 255, -1, cv2.LINE_8, shift=4)
        areas.append(np.count_nonzero(img))
    return float(np.mean(areas))


class MarkerFinder:
    """Locate the 21 joint markers of one frame.

    Parameters
    ----------
    colors_bgr : array-like of shape (21, 3)
        Marker colour of each landmark (sidecar ``markers.colors_bgr``).
    radius_px : float
        Marker radius the renderer used (sidecar ``markers.radius_px``).
    cfg : MarkerConfig
    """

    def __init__(self, colors_bgr, radius_px: float, *, cfg: MarkerConfig):
        self.colors = np.asarray(colors_bgr, dtype=np.int64).reshape(N_LANDMARKS, 3)
        self.cfg = cfg
        self.min_pixels = max(1, int(np.ceil(cfg.min_area_fraction * disc_area(radius_px))))
        tol = cfg.color_tolerance
        # One uint8 label (landmark + 1, 0 = none) per 24-bit colour: 16 MiB, built once per clip.
        self.lut = np.zeros(1 << 24, np.uint8)
        offsets = np.arange(-tol, tol + 1)
        for k, (b, g, r) in enumerate(self.colors):
            bb, gg, rr = (np.clip(c + offsets, 0, 255) for c in (b, g, r))
            codes = (bb[:, None, None] << 16) | (gg[None, :, None] << 8) | rr[None, None, :]
            self.lut[codes.ravel()] = k + 1

    def find(
        self, color: np.ndarray, depth: np.ndarray, bbox: tuple[int, int, int, int], *,
        intr: Intrinsics, depth_scale_m: float,
    ) -> np.ndarray:
        """Landmarks of one frame.

        Parameters
        ----------
        color : ndarray of shape (h, w, 3), uint8 BGR
        depth : ndarray of shape (h, w), uint16 (0 = no measurement)
        bbox : (x0, y0, x1, y1)
            Region to search (the segmented hand, widened).

        Returns
        -------
        ndarray of shape (21, 3)
            Camera-frame metres; NaN for a landmark whose marker is missing, too small or
            without depth.
        """
        x0, y0, x1, y1 = bbox
        roi = color[y0:y1, x0:x1]
        code = roi[..., 0].astype(np.uint32) << 16
        code |= roi[..., 1].astype(np.uint32) << 8
        code |= roi[..., 2]
        label = self.lut[code]
        ys, xs = np.nonzero(label)
        out = np.full((N_LANDMARKS, 3), np.nan)
        if ys.size == 0:
            return out
        lab = label[ys, xs].astype(np.intp) - 1
        count = np.bincount(lab, minlength=N_LANDMARKS)
        with np.errstate(invalid="ignore", divide="ignore"):
            u = np.bincount(lab, weights=xs, minlength=N_LANDMARKS) / count + x0
            v = np.bincount(lab, weights=ys, minlength=N_LANDMARKS) / count + y0
        k = self.cfg.depth_window_px
        if k == 0:
            d = depth[ys + y0, xs + x0].astype(np.float64)
            z = _median_by_label(lab, d)
        else:
            z = np.full(N_LANDMARKS, np.nan)
            for i in np.flatnonzero(count):
                ci, cj = int(round(v[i])), int(round(u[i]))
                win = depth[max(0, ci - k): ci + k + 1, max(0, cj - k): cj + k + 1]
                vals = win[win > 0]
                if vals.size:
                    z[i] = np.median(vals)
        z = z * depth_scale_m
        ok = (count >= self.min_pixels) & np.isfinite(z)
        uv = np.stack([u, v], axis=1)
        out[ok] = intr.deproject(uv[ok], z[ok])
        return out


def _median_by_label(lab: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Median of the positive ``values`` of each label 0..20 (NaN where none); vectorised."""
    keep = values > 0
    lab, values = lab[keep], values[keep]
    out = np.full(N_LANDMARKS, np.nan)
    if lab.size == 0:
        return out
    order = np.lexsort((values, lab))
    lab, values = lab[order], values[order]
    count = np.bincount(lab, minlength=N_LANDMARKS)
    start = np.concatenate([[0], np.cumsum(count)[:-1]])
    has = count > 0
    lo = start[has] + (count[has] - 1) // 2
    hi = start[has] + count[has] // 2
    out[has] = 0.5 * (values[lo] + values[hi])
    return out
