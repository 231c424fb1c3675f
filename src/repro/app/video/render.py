"""Render synthetic RGB-D clips from generated landmarks (``repro render``).

Each video of a :class:`~repro.data.table.LandmarkSet` becomes one clip in the format of
:mod:`repro.app.video.clip`: an OpenCV-drawn hand on a cluttered background, seen by a pinhole
camera (:class:`~repro.config.video.CameraConfig`), plus a registered uint16 depth image in
millimetres carrying the generator's depth noise (``depth_noise_coeff * z**2``) and holes.

What is drawn, far to near (painter's algorithm, so nearer parts hide farther ones in colour
and depth alike):

* the background: a wall and ``clutter_shapes`` objects at their own depths, in colours outside
  the skin model and below marker saturation; some are inside the hand's depth band (so depth
  alone cannot segment the hand) and one is skin-coloured but behind the band (so colour alone
  cannot either);
* the hand: a sleeved forearm, the palm (convex hull of wrist and knuckles) and one capsule per
  bone, each at the mean depth of its landmarks, in the person's skin tone shaded by depth;
* optionally the joint markers: one disc per visible landmark, drawn last and nearest-last, in
  a colour unique to the landmark, with the landmark's exact depth in the depth image. The
  marker backend (:mod:`repro.app.video.markers`) finds them.

A frame whose landmarks are all NaN (a generator dropout) shows no hand. Landmarks outside the
image or behind the camera draw nothing. Output depends on the landmarks, the config and the
seed only; files are byte-identical across runs.
"""
from __future__ import annotations

import logging
import time
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from repro.data.schema import BONES, LANDMARK_NAMES, N_LANDMARKS
from repro.data.table import LandmarkSet, write_table
from repro.errors import ConfigError, DataError
from repro.app.video.clip import DepthWriter, Intrinsics, write_sidecar
from repro.config.video import ColorCodec, RenderConfig

log = logging.getLogger(__name__)

__all__ = ["marker_colors", "render_clip", "render_dataset", "CODECS", "GROUND_TRUTH"]

GROUND_TRUTH = "ground_truth.csv.gz"
CODECS = {ColorCodec.ffv1: ("FFV1", ".avi"), ColorCodec.mjpg: ("MJPG", ".avi"), ColorCodec.mp4v: ("mp4v", ".mp4")}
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


def _rng(seed: int, *key: int) -> np.random.Generator:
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
    rng = _rng(seed, 0x5C1, zlib.crc32(person_id.encode()))
    return np.array([rng.uniform(95, 190), rng.uniform(143, 163), rng.uniform(92, 118)])


def _ycc_to_bgr(ycc: np.ndarray) -> tuple[int, int, int]:
    import cv2

    px = np.clip(np.round(ycc), 0, 255).astype(np.uint8).reshape(1, 1, 3)
    return tuple(int(c) for c in cv2.cvtColor(px, cv2.COLOR_YCrCb2BGR)[0, 0])


@dataclass
class _Scene:
    color: np.ndarray  # (h, w, 3) uint8
    depth_m: np.ndarray  # (h, w) float32, 0 = nothing


def _background(cfg: RenderConfig, rng: np.random.Generator, skin: np.ndarray) -> _Scene:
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
    return _Scene(color, depth)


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
    scene: _Scene, points: np.ndarray, *, cfg: RenderConfig, intr: Intrinsics, skin: np.ndarray,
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


def _open_writer(path: Path, codec: ColorCodec, fps: float, size: tuple[int, int]):
    import cv2

    fourcc, _ = CODECS[codec]
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*fourcc), fps, size)
    if not writer.isOpened():
        raise ConfigError(f"OpenCV cannot write {fourcc} video to {path}; try video.render.codec=mjpg")
    return writer


def render_clip(
    landmarks: np.ndarray, meta: dict, out_dir: Path, *, cfg: RenderConfig, fps: float, seed: int, index: int,
    depth_noise_coeff: float, ground_truth: str | None = GROUND_TRUTH,
) -> dict:
    """Render one clip and write its colour video, depth archive and sidecar (sidecar last).

    Parameters
    ----------
    landmarks : ndarray of shape (n_frames, 21, 3)
        Camera-frame metres, NaN = not drawn.
    meta : dict with ``video_id, person_id, gesture, split``.
    index : int
        Position of the video in its dataset; with ``seed`` it seeds the scene and the noise.
    depth_noise_coeff : float
        The generator's ``sensor.depth_noise_coeff``; multiplied by ``cfg.depth_noise``.

    Returns
    -------
    dict
        Per-clip statistics: frames, bytes, seconds, landmarks out of view.
    """
    import cv2

    cam = cfg.camera
    intr = Intrinsics(cam.fx, cam.fy, cam.cx, cam.cy)
    vid = str(meta["video_id"])
    rng = _rng(seed, 0x7E, index)
    skin = skin_tone(str(meta["person_id"]), seed)
    scene = _background(cfg, rng, skin)
    markers = marker_colors() if cfg.markers else None
    _, ext = CODECS[cfg.codec]
    color_path = out_dir / f"{vid}.color{ext}"
    depth_path = out_dir / f"{vid}.depth.npz"
    color_tmp = color_path.with_name(f".tmp-{color_path.name}")  # keeps the extension OpenCV needs
    writer = _open_writer(color_tmp, cfg.codec, fps, (cam.width, cam.height))
    depth_writer = DepthWriter(depth_path, level=cfg.depth_zip_level)
    t0 = time.perf_counter()
    try:
        for t in range(landmarks.shape[0]):
            color, depth = draw_frame(scene, landmarks[t], cfg=cfg, intr=intr, skin=skin, markers=markers)
            if cfg.color_noise_std > 0:
                noisy = color.astype(np.float32) + rng.normal(0.0, cfg.color_noise_std, color.shape).astype(np.float32)
                color = np.clip(np.round(noisy), 0, 255).astype(np.uint8)
            writer.write(color)
            depth_writer.write(
                sense_depth(depth, coeff=cfg.depth_noise * depth_noise_coeff, hole_fraction=cfg.depth_hole_fraction,
                            clip_m=cfg.depth_clip_m, rng=rng)
            )
        writer.release()
        depth_writer.close()
        color_tmp.replace(color_path)
    except BaseException:
        writer.release()
        depth_writer.abort()
        color_tmp.unlink(missing_ok=True)
        raise
    seconds = time.perf_counter() - t0
    uv = intr.project(landmarks)
    finite = np.isfinite(landmarks).all(axis=2)
    inside = finite & (uv[..., 0] >= 0) & (uv[..., 0] < cam.width) & (uv[..., 1] >= 0) & (uv[..., 1] < cam.height)
    inside &= np.nan_to_num(landmarks[..., 2], nan=0.0) > 0.05
    sidecar = {
        "video_id": vid, "person_id": str(meta["person_id"]), "gesture": str(meta["gesture"]),
        "split": str(meta["split"]), "color": color_path.name, "depth": depth_path.name,
        "n_frames": int(landmarks.shape[0]), "fps": float(fps), "width": cam.width, "height": cam.height,
        "intrinsics": {"fx": cam.fx, "fy": cam.fy, "cx": cam.cx, "cy": cam.cy},
        "depth_scale_m": 0.001, "depth_aligned_to_color": True,
        "markers": None if markers is None else {
            "radius_px": cfg.marker_radius_px, "colors_bgr": markers.tolist(), "landmarks": list(LANDMARK_NAMES),
        },
        "ground_truth": None if ground_truth is None else {"table": ground_truth, "video_id": vid},
        "renderer": {"codec": cfg.codec.value, "depth_noise_coeff": cfg.depth_noise * depth_noise_coeff,
                     "depth_hole_fraction": cfg.depth_hole_fraction,
                     "depth_clip_m": cfg.depth_clip_m, "seed": seed, "index": index},
    }
    write_sidecar(sidecar, out_dir / f"{vid}.clip.json")
    return {
        "frames": int(landmarks.shape[0]),
        "seconds": seconds,
        "color_bytes": color_path.stat().st_size,
        "depth_bytes": depth_path.stat().st_size,
        "landmarks": int(finite.sum()),
        "landmarks_in_view": int(inside.sum()),
    }


def render_dataset(
    data: LandmarkSet, out_dir: Path, *, cfg: RenderConfig, seed: int, depth_noise_coeff: float,
    progress: bool = True,
) -> dict:
    """Render every video of ``data`` into ``out_dir``; write ``ground_truth.csv.gz`` and, last,
    return the manifest fields (the caller writes ``manifest.json``).

    Raises
    ------
    DataError
        ``out_dir`` already holds clips (rendering never mixes two datasets).
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    if any(out_dir.glob("*.clip.json")):
        raise DataError("already holds rendered clips; render into an empty directory", source=str(out_dir))
    if cfg.max_videos is not None:
        data = data.select(np.arange(data.n_videos) < cfg.max_videos)
    from tqdm import tqdm

    stats = []
    t0 = time.perf_counter()
    with tqdm(total=data.n_videos * data.n_frames, unit="frame", desc="render", disable=not progress,
              mininterval=1.0, leave=False) as bar:
        for i in range(data.n_videos):
            meta = data.meta.iloc[i].to_dict()
            stats.append(render_clip(
                data.landmarks[i], meta, out_dir, cfg=cfg, fps=data.fps, seed=seed, index=i,
                depth_noise_coeff=depth_noise_coeff,
            ))
            bar.update(data.n_frames)
    write_table(data, out_dir / GROUND_TRUTH)
    frames = sum(s["frames"] for s in stats)
    return {
        "n_clips": data.n_videos,
        "n_frames": data.n_frames,
        "fps": data.fps,
        "clips": list(data.meta["video_id"]),
        "ground_truth": GROUND_TRUTH,
        "ground_truth_sha256": data.sha256(),
        "render_seconds": time.perf_counter() - t0,
        "render_ms_per_frame": 1000.0 * sum(s["seconds"] for s in stats) / max(frames, 1),
        "color_bytes": sum(s["color_bytes"] for s in stats),
        "depth_bytes": sum(s["depth_bytes"] for s in stats),
        "landmarks_in_view_fraction": sum(s["landmarks_in_view"] for s in stats) / max(sum(s["landmarks"] for s in stats), 1),
    }
