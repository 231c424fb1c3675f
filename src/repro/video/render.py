"""Render synthetic RGB-D clips from generated landmarks (``repro render``).

Each video of a :class:`~repro.data.table.LandmarkSet` becomes one clip in the format of
:mod:`repro.video.clip`: an OpenCV-drawn hand on a cluttered background, seen by a pinhole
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
  marker backend (:mod:`repro.video.markers`) finds them.

The drawing of one frame is :mod:`repro.video.scene`; this module writes the clips (colour
video, depth archive, sidecar) and the dataset's ground truth. A frame whose landmarks are all NaN (a generator dropout) shows no hand. Landmarks outside the
image or behind the camera draw nothing. Output depends on the landmarks, the config and the
seed only; files are byte-identical across runs.
"""
from __future__ import annotations

import logging
import time
from pathlib import Path

import numpy as np

from repro.data.schema import LANDMARK_NAMES
from repro.data.table import LandmarkSet, write_table
from repro.errors import ConfigError, DataError
from repro.video.clip import Intrinsics, write_sidecar
from repro.video.clip_stream import DepthWriter
from repro.video.scene import draw_background, draw_frame, marker_colors, seeded_rng, sense_depth, skin_tone
from repro.config.video import ColorCodec, RenderConfig

log = logging.getLogger(__name__)

__all__ = ["render_clip", "render_dataset", "CODECS", "GROUND_TRUTH"]

GROUND_TRUTH = "ground_truth.csv.gz"
CODECS = {ColorCodec.ffv1: ("FFV1", ".avi"), ColorCodec.mjpg: ("MJPG", ".avi"), ColorCodec.mp4v: ("mp4v", ".mp4")}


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
    rng = seeded_rng(seed, 0x7E, index)
    skin = skin_tone(str(meta["person_id"]), seed)
    scene = draw_background(cfg, rng, skin)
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
