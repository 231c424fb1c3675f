"""The RGB-D clip format: the sidecar, its checks, and finding clips (ingest).

A clip is three files sharing a stem, ``<video_id>``:

``<video_id>.clip.json``
    The sidecar (written last: a clip with a sidecar is complete). Keys: ``format``
    (``"repro-rgbd-clip/1"``), ``video_id``, ``person_id``, ``gesture``, ``split``, ``color``
    and ``depth`` (file names relative to the sidecar; ``depth`` may be null for colour-only
    footage), ``n_frames``, ``fps``, ``width``, ``height``, ``intrinsics`` (``fx, fy, cx, cy``
    in pixels, for the colour image; depth is registered to it), ``depth_scale_m`` (metres per
    depth unit, 0.001), and optionally ``markers`` (``radius_px``, ``colors_bgr``: 21 BGR
    triples in landmark order) and ``ground_truth`` (``table`` file and ``video_id`` in it).
``<video_id>.color.avi`` (or any container OpenCV reads: .mp4, .mkv, ..., animated .gif)
    8-bit BGR frames.
``<video_id>.depth.npz``
    One uint16 array of shape (height, width) per frame, members ``d00000``, ``d00001``, ...
    (zip-deflated). Units of ``depth_scale_m``; 0 = no measurement. One member per frame is
    what lets the reader decompress a frame at a time (bounded memory).

A sidecar that breaks a rule raises :class:`~repro.errors.DataError` naming the file and key;
the frames are streamed (and checked against the sidecar) by :mod:`repro.video.clip_stream`.
"""
from __future__ import annotations

import json
import os
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Optional

import numpy as np

from repro.store.atomic import write_json_atomic
from repro.errors import DataError

__all__ = ["FORMAT", "Intrinsics", "ClipInfo", "read_sidecar", "write_sidecar", "find_clips", "info_to_json"]

FORMAT = "repro-rgbd-clip/1"
SIDECAR_SUFFIX = ".clip.json"
VIDEO_SUFFIXES = (".avi", ".mp4", ".mkv", ".mov", ".webm", ".gif")
"""Colour files the ingest reads (OpenCV's FFmpeg backend decodes each of them, GIFs included)."""


def gif_fps(path: Path) -> float | None:
    """A GIF's own frame rate: 1 / its median frame duration (Pillow), or ``None`` without one.

    OpenCV's FFmpeg backend reports a nominal rate for GIFs; the durations stored per frame are
    the file's truth (fingerpose's fingers-lq.gif: 100 ms, 10 fps).
    """
    from PIL import Image, UnidentifiedImageError  # Pillow: only for GIF timing

    try:
        with Image.open(path) as im:
            durations = []
            for i in range(getattr(im, "n_frames", 1)):
                im.seek(i)
                durations.append(im.info.get("duration") or 0)
    except (OSError, UnidentifiedImageError, EOFError) as exc:
        raise DataError(f"not a readable GIF ({exc})", source=str(path)) from exc
    positive = [d for d in durations if d > 0]
    return 1000.0 / float(np.median(positive)) if positive else None


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole camera: pixel ``(u, v) = (fx x / z + cx, fy y / z + cy)`` for a camera-frame point."""

    fx: float
    fy: float
    cx: float
    cy: float

    def project(self, points: np.ndarray) -> np.ndarray:
        """Camera-frame points ``(..., 3)`` in metres -> pixel coordinates ``(..., 2)``."""
        z = points[..., 2]
        return np.stack([self.fx * points[..., 0] / z + self.cx, self.fy * points[..., 1] / z + self.cy], axis=-1)

    def deproject(self, uv: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Pixels ``(..., 2)`` and depth ``(...)`` in metres -> camera-frame points ``(..., 3)``."""
        return np.stack([(uv[..., 0] - self.cx) * z / self.fx, (uv[..., 1] - self.cy) * z / self.fy, z], axis=-1)


@dataclass
class ClipInfo:
    """A clip's sidecar, with paths resolved."""

    video_id: str
    person_id: str
    gesture: str
    split: Optional[str]
    color: Path
    depth: Optional[Path]
    n_frames: Optional[int]
    fps: float
    width: int
    height: int
    intrinsics: Optional[Intrinsics]
    depth_scale_m: float = 0.001
    markers: Optional[dict] = None
    ground_truth: Optional[dict] = None
    sidecar: Optional[Path] = None
    extra: dict = field(default_factory=dict)

    @property
    def name(self) -> str:
        return str(self.sidecar or self.color)


def _need(obj: dict, key: str, kind, path: Path):
    if key not in obj:
        raise DataError(f"sidecar lacks key '{key}'", source=str(path), field=key)
    value = obj[key]
    if kind is not None and not isinstance(value, kind) or isinstance(value, bool) and kind is not bool:
        raise DataError(f"expected {getattr(kind, '__name__', kind)}, got {value!r}", source=str(path), field=key)
    return value


def read_sidecar(path: str | os.PathLike) -> ClipInfo:
    """Read and check a ``.clip.json`` sidecar.

    Raises
    ------
    DataError
        Unreadable or invalid JSON, a wrong ``format``, missing keys, wrong types, a
        colour/depth file that does not exist, or a non-positive size, fps or focal length.
    """
    path = Path(path)
    try:
        obj = json.loads(path.read_text())
    except FileNotFoundError:
        raise DataError("no such file", source=str(path)) from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise DataError(f"not a readable JSON sidecar ({exc})", source=str(path)) from exc
    if not isinstance(obj, dict):
        raise DataError("sidecar must be a JSON object", source=str(path))
    if obj.get("format") != FORMAT:
        raise DataError(f"format is {obj.get('format')!r}; expected {FORMAT!r}", source=str(path), field="format")
    names = {k: _need(obj, k, str, path) for k in ("video_id", "person_id", "gesture")}
    for k, v in names.items():
        if not v.strip():
            raise DataError("expected a non-empty name", source=str(path), field=k)
    split = obj.get("split")
    if split is not None and not isinstance(split, str):
        raise DataError(f"expected a string or null, got {split!r}", source=str(path), field="split")
    color = path.parent / _need(obj, "color", str, path)
    if not color.is_file():
        raise DataError(f"colour file {color} does not exist", source=str(path), field="color")
    depth_name = obj.get("depth")
    depth = None
    if depth_name is not None:
        if not isinstance(depth_name, str):
            raise DataError(f"expected a file name or null, got {depth_name!r}", source=str(path), field="depth")
        depth = path.parent / depth_name
        if not depth.is_file():
            raise DataError(f"depth file {depth} does not exist", source=str(path), field="depth")
    n_frames = obj.get("n_frames")
    if n_frames is not None and (not isinstance(n_frames, int) or isinstance(n_frames, bool) or n_frames < 1):
        raise DataError(f"expected a positive integer or null, got {n_frames!r}", source=str(path), field="n_frames")
    fps = float(_need(obj, "fps", (int, float), path))
    width = _need(obj, "width", int, path)
    height = _need(obj, "height", int, path)
    if fps <= 0 or width < 1 or height < 1:
        raise DataError(f"fps, width and height must be positive, got {fps}, {width}, {height}", source=str(path))
    intr = obj.get("intrinsics")
    intrinsics = None
    if intr is not None:
        try:
            intrinsics = Intrinsics(*(float(intr[k]) for k in ("fx", "fy", "cx", "cy")))
        except (KeyError, TypeError, ValueError) as exc:
            raise DataError(
                f"expected an object with numbers fx, fy, cx, cy ({exc})", source=str(path), field="intrinsics"
            ) from exc
        if intrinsics.fx <= 0 or intrinsics.fy <= 0:
            raise DataError("focal lengths must be > 0", source=str(path), field="intrinsics")
    scale = float(obj.get("depth_scale_m", 0.001))
    if scale <= 0:
        raise DataError(f"must be > 0, got {scale}", source=str(path), field="depth_scale_m")
    markers = obj.get("markers")
    if markers is not None:
        colors = markers.get("colors_bgr") if isinstance(markers, dict) else None
        if not (isinstance(colors, list) and len(colors) == 21 and all(len(c) == 3 for c in colors)):
            raise DataError("markers.colors_bgr must list 21 BGR triples", source=str(path), field="markers")
    known = {
        "format", "video_id", "person_id", "gesture", "split", "color", "depth", "n_frames", "fps", "width",
        "height", "intrinsics", "depth_scale_m", "markers", "ground_truth",
    }
    return ClipInfo(
        video_id=names["video_id"].strip(), person_id=names["person_id"].strip(), gesture=names["gesture"].strip(),
        split=split, color=color, depth=depth, n_frames=n_frames, fps=fps, width=width, height=height,
        intrinsics=intrinsics, depth_scale_m=scale, markers=markers, ground_truth=obj.get("ground_truth"),
        sidecar=path, extra={k: v for k, v in obj.items() if k not in known},
    )


def write_sidecar(info: dict, path: Path) -> None:
    """Write a sidecar atomically (temporary name, then rename): it marks the clip complete."""
    write_json_atomic({"format": FORMAT, **info}, path)


def bare_video_info(path: Path, *, intrinsics: Intrinsics | None = None) -> ClipInfo:
    """A :class:`ClipInfo` for a video file without sidecar (colour only, unknown labels)."""
    import cv2

    cap = cv2.VideoCapture(str(path))
    try:
        if not cap.isOpened():
            raise DataError("cannot be opened as a video by OpenCV (corrupt, empty or unknown format)", source=str(path))
        width = int(cap.get(cv2.CAP_PROP_FRAME_WIDTH))
        height = int(cap.get(cv2.CAP_PROP_FRAME_HEIGHT))
        fps = float(cap.get(cv2.CAP_PROP_FPS)) or 30.0
    finally:
        cap.release()
    if path.suffix.lower() == ".gif":
        fps = gif_fps(path) or fps
    return ClipInfo(
        video_id=path.name.split(".")[0], person_id="unknown", gesture="unknown", split=None, color=path,
        depth=None, n_frames=None, fps=fps, width=width, height=height, intrinsics=intrinsics,
    )


def find_clips(path: str | os.PathLike, *, max_clips: int | None = None) -> list[ClipInfo]:
    """The clips at ``path``: a directory of ``*.clip.json`` sidecars, one sidecar, or one bare
    video file (colour only; labels unknown). Sorted by file name, so the order is stable.

    Raises
    ------
    DataError
        ``path`` does not exist, or a directory holds no sidecar, or two sidecars share a video id.
    """
    path = Path(path)
    if not path.exists():
        raise DataError("no such file or directory", source=str(path))
    if path.is_file():
        if path.name.endswith(SIDECAR_SUFFIX):
            return [read_sidecar(path)]
        if path.suffix.lower() in VIDEO_SUFFIXES:
            return [bare_video_info(path)]
        raise DataError(
            f"expected a clip directory, a '{SIDECAR_SUFFIX}' sidecar or a video file ({', '.join(VIDEO_SUFFIXES)})",
            source=str(path),
        )
    sidecars = sorted(path.glob(f"*{SIDECAR_SUFFIX}"))
    if not sidecars:
        raise DataError(
            f"no '*{SIDECAR_SUFFIX}' clip sidecars in this directory (render clips with `repro render`, "
            "or see docs/video.md for the format)",
            source=str(path),
        )
    if max_clips is not None:
        sidecars = sidecars[:max_clips]
    clips = [read_sidecar(p) for p in sidecars]
    seen: dict[str, Path] = {}
    for c in clips:
        if c.video_id in seen:
            raise DataError(f"video_id '{c.video_id}' also used by {seen[c.video_id]}", source=str(c.sidecar))
        seen[c.video_id] = c.sidecar
    return clips


def info_to_json(info: ClipInfo) -> dict:
    """A sidecar dict for ``info`` (paths relative to the sidecar's directory)."""
    out = {
        "video_id": info.video_id, "person_id": info.person_id, "gesture": info.gesture, "split": info.split,
        "color": info.color.name, "depth": info.depth.name if info.depth else None, "n_frames": info.n_frames,
        "fps": info.fps, "width": info.width, "height": info.height,
        "intrinsics": asdict(info.intrinsics) if info.intrinsics else None, "depth_scale_m": info.depth_scale_m,
        "markers": info.markers, "ground_truth": info.ground_truth,
    }
    out.update(info.extra)
    return out
