"""What one rendered frame shows: the colours, the static background scene, the hand, the depth.

Drawn far to near (painter's algorithm, so nearer parts hide farther ones in colour and depth
alike): the background (:func:`draw_background`), then the hand and its optional joint markers
(:func:`draw_frame`); :func:`sense_depth` turns the drawn depth into the sensor's uint16
millimetres with noise and holes. :mod:`repro.video.render` writes the frames into clips.
Every random colour and shape comes from :func:`seeded_rng` (the seed and a key per part).
"""
from __future__ import annotations

import zlib
from dataclasses import dataclass

import numpy as np

from repro.video.clip import Intrinsics
from repro.config.video import RenderConfig
from repro.data.schema import BONES, N_LANDMARKS

__all__ = ["Scene", "marker_colors", "seeded_rng", "skin_tone", "draw_background", "draw_frame", "sense_depth"]

_PALM = (0, 1, 5, 9, 13, 17)


def marker_colors() -> np.ndarray:
    """The 21 marker colours, BGR uint8 ``(21, 3)``: fully saturated, bright, hues spread evenly.

    Background and skin colours are kept below saturation 160 (of 255) by the renderer, so no
    other pixel can take a marker's colour.
    """
    import cv2

    hsv = np.zeros((N_LANDMARKS, 1, 3), np.uint8)
    # Interleave the hues so neighbouring landmarks (often adjacent in the image) differ most.
    order = np.argsort((np.arange(N_LANDMARKS) * 8) % N_LANDMARKS)
    hsv[:, 0, 0] = np.round(order * 180.0 / N_LANDMARKS).astype(np.uint8)
    hsv[:, 0, 1] = 255
    hsv[:, 0, 2] = 255
    return cv2.cvtColor(hsv, cv2.COLOR_HSV2BGR)[:, 0]


def seeded_rng(seed: int, *key: int) -> np.random.Generator:
    """A generator for one part of the rendering (``key``), independent of every other part."""
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=tuple(key)))


def _is_skin(bgr: np.ndarray, margin: int = 6) -> np.ndarray:
    import cv2

    ycc = cv2.cvtColor(bgr.reshape(-1, 1, 3).astype(np.uint8), cv2.COLOR_BGR2YCrCb)[:, 0].astype(int)
    return (ycc[:, 1] >= 133 - margin) & (ycc[:, 1] <= 173 + margin) & (ycc[:, 2] >= 77 - margin) & (ycc[:, 2] <= 127 + margin)


def _saturation(bgr: np.ndarray) -> np.ndarray:
    import cv2

    return cv2.cvtColor(bgr.reshape(-1, 1, 3).astype(np.uint8), cv2.COLOR_BGR2HSV)[:, 0, 1].astype(int)


def _scene_colors(rng: np.random.Generator, n: int) -> np.ndarray:
    """``n`` BGR colours outside the skin box and below marker saturation (rejection sampling)."""
    out = np.empty((0, 3), np.uint8)
    while len(out) < n:
        cand = rng.integers(20, 236, size=(4 * n + 8, 3)).astype(np.uint8)
        keep = ~_is_skin(cand) & (_saturation(cand) < 150)
        out = np.concatenate([out, cand[keep]])
    return out[:n]


def skin_tone(person_id: str, seed: int) -> np.ndarray:
    """A person's skin tone as (Y, Cr, Cb), inside the YCrCb skin box with margin."""
    rng = seeded_rng(seed, 0x5C1, zlib.crc32(person_id.encode()))
    return np.array([rng.uniform(95, 190), rng.uniform(143, 163), rng.uniform(92, 118)])


def _ycc_to_bgr(ycc: np.ndarray) -> tuple[int, int, int]:
    import cv2

    px = np.clip(np.round(ycc), 0, 255).astype(np.uint8).reshape(1, 1, 3)
    return tuple(int(c) for c in cv2.cvtColor(px, cv2.COLOR_YCrCb2BGR)[0, 0])


@dataclass
class Scene:
    color: np.ndarray  # (h, w, 3) uint8
    depth_m: np.ndarray  # (h, w) float32, 0 = nothing


def draw_background(cfg: RenderConfig, rng: np.random.Generator, skin: np.ndarray) -> Scene:
    """A static cluttered scene: wall, objects at various depths, one skin-coloured distractor."""
    import cv2

    cam = cfg.camera
    h, w = cam.height, cam.width
    colors = _scene_colors(rng, cfg.clutter_shapes + 1)
    wall_z = rng.uniform(1.4, 2.2)
    color = np.empty((h, w, 3), np.uint8)
    color[:] = colors[0]
    depth = np.full((h, w), wall_z, np.float32)
    # A floor in the lower part, nearer towards the bottom (but behind the hand's working volume).
    top = int(rng.uniform(0.55, 0.75) * h)
    rows = np.arange(top, h)
    depth[top:] = np.linspace(wall_z, 1.35, len(rows), dtype=np.float32)[:, None]
    color[top:] = np.clip(colors[0].astype(int) // 2 + 40, 0, 255).astype(np.uint8)
    shapes = []
    for k in range(cfg.clutter_shapes):
        # A fifth of the objects stand inside the hand's depth band: depth alone cannot segment.
        z = rng.uniform(0.55, 0.95) if rng.random() < 0.2 else rng.uniform(1.05, wall_z)
        shapes.append((z, "shape", colors[k + 1]))
    shapes.append((rng.uniform(1.2, 1.8), "skin", None))
    for z, kind, col in sorted(shapes, key=lambda s: -s[0]):
        layer = np.zeros((h, w), np.uint8)
        cx, cy = int(rng.integers(0, w)), int(rng.integers(0, h))
        size = rng.uniform(12, 90) / z  # nearer objects look bigger
        if kind == "skin":
            cv2.ellipse(layer, (cx, cy), (int(size * 1.2), int(size * 1.6)), 0, 0, 360, 255, -1)
            bgr = _ycc_to_bgr(skin + np.array([rng.uniform(-20, 20), 0, 0]))
        else:
            choice = rng.integers(0, 3)
            if choice == 0:
                cv2.rectangle(layer, (cx, cy), (int(cx + size * 2), int(cy + size * 1.4)), 255, -1)
            elif choice == 1:
                cv2.ellipse(layer, (cx, cy), (int(size), int(size * 0.7)), float(rng.uniform(0, 180)), 0, 360, 255, -1)
            else:
                angle = rng.uniform(0, np.pi)
                d = np.array([np.cos(angle), np.sin(angle)]) * size * 3
                cv2.line(layer, (int(cx - d[0]), int(cy - d[1])), (int(cx + d[0]), int(cy + d[1])), 255, max(2, int(size / 4)))
            bgr = tuple(int(c) for c in col)
        mask = layer > 0
        color[mask] = bgr
        depth[mask] = z
    return Scene(color, depth)


def _parts(points: np.ndarray, cfg: RenderConfig) -> list[tuple[float, str, np.ndarray, float]]:
    """Drawable parts of one frame's hand: ``(mean depth, kind, 3-D points, width_m)``."""
    finite = np.isfinite(points).all(axis=1) & (np.nan_to_num(points[:, 2], nan=0.0) > 0.05)
    parts = []
    if cfg.forearm and finite[0] and finite[9]:
        # The arm comes from below and behind the hand (a person facing the camera), bent at
        # the wrist: half the hand's own direction, half down-and-away. It is drawn first,
        # behind the hand, whatever its depth: a forearm between camera and palm would hide
        # the gesture, which no one recording gestures does.
        back = points[0] - points[9]
        back /= max(np.linalg.norm(back), 1e-9)
        arm = 0.5 * back + np.array([0.0, 0.8, 0.6])
        arm /= np.linalg.norm(arm)
        ends = points[0] + arm[None, :] * np.array([[0.0], [0.1], [0.2], [0.3]])
        for a, b in zip(ends[:-1], ends[1:]):
            if a[2] > 0.05 and b[2] > 0.05:
                parts.append((np.inf, "forearm", np.stack([a, b]), 0.06))
    palm = [i for i in _PALM if finite[i]]
    if len(palm) >= 3:
        parts.append((float(points[palm, 2].mean()), "palm", points[palm], 0.0))
    for a, b in BONES:
        if finite[a] and finite[b]:
            width = cfg.palm_width_m if a == 0 else cfg.finger_width_m
            parts.append((float((points[a, 2] + points[b, 2]) / 2), "bone", points[[a, b]], width))
    return sorted(parts, key=lambda p: -p[0])


def draw_frame(
    scene: Scene, points: np.ndarray, *, cfg: RenderConfig, intr: Intrinsics, skin: np.ndarray,
    markers: np.ndarray | None,
) -> tuple[np.ndarray, np.ndarray]:
    """One clean frame: colour ``(h, w, 3)`` uint8 and depth ``(h, w)`` float32 metres.

    Parameters
    ----------
    scene : the static background (copied, not modified).
    points : ndarray of shape (21, 3)
        Camera-frame landmarks in metres (NaN = not drawn).
    markers : ndarray of shape (21, 3) uint8, optional
        Marker colours (BGR); None draws no markers.
    """
    import cv2

    color = scene.color.copy()
    depth = scene.depth_m.copy()
    S = 16  # cv2 drawing with shift=4: coordinates in 1/16 pixel
    for z, kind, pts, width in _parts(points, cfg):
        uv = np.round(intr.project(pts) * S).astype(np.int64)
        if np.abs(uv).max() > 2**28:  # far outside the image (point near the camera plane)
            continue
        if kind == "forearm":
            z = float(pts[:, 2].mean())
        shade = skin + np.array([-60.0 * (z - 0.6), 0.0, 0.0])
        bgr = _ycc_to_bgr(shade) if kind != "forearm" else (70, 60, 55)
        if kind == "palm":
            hull = cv2.convexHull(uv.astype(np.int32))
            cv2.fillPoly(color, [hull], bgr, cv2.LINE_AA, shift=4)
            cv2.fillPoly(depth, [hull], float(z), cv2.LINE_8, shift=4)
        else:
            thick = max(1, int(round(width * intr.fx / z)))
            p, q = (int(uv[0, 0]), int(uv[0, 1])), (int(uv[1, 0]), int(uv[1, 1]))
            cv2.line(color, p, q, bgr, thick, cv2.LINE_AA, shift=4)
            cv2.line(depth, p, q, float(z), thick, cv2.LINE_8, shift=4)
    if markers is not None:
        finite = np.isfinite(points).all(axis=1) & (np.nan_to_num(points[:, 2], nan=0.0) > 0.05)
        idx = np.flatnonzero(finite)
        idx = idx[np.argsort(-points[idx, 2], kind="stable")]  # nearest drawn last, on top
        uv = intr.project(points[idx])
        r = int(round(cfg.marker_radius_px * S))
        for i, (u, v) in zip(idx, uv):
            if not (-50 <= u <= color.shape[1] + 50 and -50 <= v <= color.shape[0] + 50):
                continue
            c = (int(round(u * S)), int(round(v * S)))
            cv2.circle(color, c, r, tuple(int(x) for x in markers[i]), -1, cv2.LINE_8, shift=4)
            cv2.circle(depth, c, r, float(points[i, 2]), -1, cv2.LINE_8, shift=4)
    return color, depth


def sense_depth(
    depth_m: np.ndarray, *, coeff: float, hole_fraction: float, clip_m: float, rng: np.random.Generator
) -> np.ndarray:
    """The sensor's view of a clean depth image: uint16 millimetres with noise and holes.

    Noise is Gaussian with standard deviation ``coeff * z**2`` metres (stereo depth error grows
    with the square of the distance; the generator's ``depth_noise_coeff``), independent per pixel
    and frame. Pixels without a surface, beyond ``clip_m`` (if > 0) and a random
    ``hole_fraction`` read 0.
    """
    # Noise only where a measurement survives (surface within clip_m): the far wall is most of
    # the image and would otherwise cost most of the time.
    valid = depth_m > 0
    if clip_m > 0:
        valid &= depth_m <= clip_m + 0.1
    idx = np.flatnonzero(valid)
    z = depth_m.ravel()[idx]
    mm = z * np.float32(1000.0)
    if coeff > 0:
        mm += rng.standard_normal(idx.size, dtype=np.float32) * (z * z * np.float32(coeff * 1000.0))
    out = np.zeros(depth_m.shape, np.uint16)
    out.ravel()[idx] = np.clip(np.round(mm), 0, 65535).astype(np.uint16)
    if clip_m > 0:
        out[out > clip_m * 1000.0] = 0
    if hole_fraction > 0:
        # Positions of the holes directly (binomial count), not one uniform draw per pixel.
        k = rng.binomial(out.size, hole_fraction)
        out.ravel()[rng.integers(0, out.size, size=k)] = 0
    return out
