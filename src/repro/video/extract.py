"""Clips in, landmarks out: run a backend over every clip of a directory (``repro extract``,
``repro run data=video``).

Per clip the reader (:class:`~repro.video.clip_stream.ClipReader`) streams colour + depth; the marker
backend segments the hand and finds its markers frame by frame, the MediaPipe backend runs
MediaPipe over the colour file and then converts with the depth frames. The result is a
:class:`~repro.data.table.LandmarkSet` (the landmark table format, camera-frame metres, NaN =
not found) and load-time metrics:

``hand_found_fraction``           frames with at least one landmark / frames
``landmark_found_fraction``       landmarks found / (frames with a hand x 21)
``segmentation_time_s_per_frame`` marker backend: skin + depth band + largest component
``landmark_time_s_per_frame``     marker backend: marker search + de-projection
``video_time_s_per_frame``        marker backend: the two above (decoding excluded)
``detection_time_s_per_frame``    MediaPipe backend: ``Hands.process`` per frame (the paper's
                                  "detection time"; the marker backend does not report it,
                                  because finding painted markers is not hand detection)
``decode_time_s_per_frame``       reading + decoding colour and depth
``landmark_error_mm``             mean 3-D distance to the ground truth (rendered clips), over
                                  landmarks present in both; also ``_median``, ``_p95``
``landmark_recall``               ground-truth landmarks that were found / ground-truth landmarks

Nothing is written here; :func:`write_extraction` writes the table and, last, the manifest.
"""
from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np
import pandas as pd

from repro.data.schema import DEFAULT_GESTURES, N_LANDMARKS, SPLITS
from repro.data.table import META_COLUMNS, LandmarkSet, write_table
from repro.data.validate import check_gestures
from repro.errors import DataError
from repro.store.table_files import unescape_frame
from repro.video.clip import ClipInfo, Intrinsics, find_clips
from repro.video.clip_stream import ClipReader
from repro.config.video import VideoBackend, VideoConfig

log = logging.getLogger(__name__)

__all__ = ["Extraction", "extract_landmarks", "write_extraction"]


@dataclass
class Extraction:
    data: LandmarkSet
    metrics: dict[str, float] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)
    clips: list[dict] = field(default_factory=list)


def _intrinsics(clip: ClipInfo, cfg: VideoConfig, warnings: list[str]) -> Intrinsics:
    if clip.intrinsics is not None:
        return clip.intrinsics
    cam = cfg.render.camera
    sx, sy = clip.width / cam.width, clip.height / cam.height
    warnings.append(
        f"{clip.name}: no intrinsics; assumed video.render.camera (fx={cam.fx * sx:g}, fy={cam.fy * sy:g}) "
        "scaled to the frame size, so x, y (and z without depth) are only as right as that guess"
    )
    return Intrinsics(cam.fx * sx, cam.fy * sy, cam.cx * sx, cam.cy * sy)


def _marker_clip(clip: ClipInfo, cfg: VideoConfig, intr: Intrinsics, bar) -> tuple[np.ndarray, dict]:
    from repro.video.markers import MarkerFinder
    from repro.video.segment import segment_hand

    if clip.markers is None:
        raise DataError(
            "video.backend=marker needs clips rendered with joint markers (sidecar 'markers'); "
            "use video.backend=mediapipe for real footage",
            source=clip.name,
        )
    if clip.depth is None:
        raise DataError("video.backend=marker needs a depth file (sidecar 'depth')", source=clip.name)
    finder = MarkerFinder(clip.markers["colors_bgr"], float(clip.markers["radius_px"]), cfg=cfg.marker)
    frames = []
    seg_s = lm_s = dec_s = 0.0
    reader = ClipReader(clip)
    t_dec = time.perf_counter()
    for _, color, depth in reader:
        t0 = time.perf_counter()
        dec_s += t0 - t_dec
        region = segment_hand(color, depth, cfg=cfg.segment, depth_scale_m=clip.depth_scale_m)
        t1 = time.perf_counter()
        if region is None:
            points = np.full((N_LANDMARKS, 3), np.nan)
        else:
            points = finder.find(color, depth, region.bbox, intr=intr, depth_scale_m=clip.depth_scale_m)
        t2 = time.perf_counter()
        seg_s += t1 - t0
        lm_s += t2 - t1
        frames.append(points)
        bar.update(1)
        t_dec = time.perf_counter()
    n = len(frames)
    return np.stack(frames), {"frames": n, "segmentation_s": seg_s, "landmark_s": lm_s, "decode_s": dec_s}


def _mediapipe_clip(clip: ClipInfo, cfg: VideoConfig, intr: Intrinsics, bar) -> tuple[np.ndarray, dict]:
    from repro.video.mediapipe_backend import bone_length_stats, colour_only, run_mediapipe, with_depth

    result = run_mediapipe(clip.color, cfg.mediapipe, progress=bar.update)
    n = len(result.image)
    stats = {
        "frames": n, "detection_s": float(result.process_s.sum()), "decode_s": float(result.decode_s.sum()),
        "worker_wall_s": result.wall_s, "mediapipe": result.info,
        "bones": bone_length_stats(result.image, clip.width, clip.height),
        "z_source": "depth" if clip.depth is not None else "mediapipe_world_landmarks",
    }
    if clip.depth is None:
        return colour_only(result.image, result.world, intr=intr, width=clip.width, height=clip.height), stats
    out = np.full((n, N_LANDMARKS, 3), np.nan)
    fallback = 0
    t0 = time.perf_counter()
    reader = ClipReader(clip)
    m = cfg.mediapipe
    for i, _, depth in reader:
        if i >= n:
            if m.max_frames:
                break  # only the first max_frames were detected
            raise DataError(f"MediaPipe read {n} frames but the clip has more", source=str(clip.color))
        out[i], k = with_depth(
            result.image[i], result.world[i], depth, intr=intr, depth_scale_m=clip.depth_scale_m,
            window_px=m.depth_window_px, band_m=m.depth_band_m,
        )
        fallback += k
    if not m.max_frames and reader.frames_read != n:
        raise DataError(
            f"MediaPipe decoded {n} frames, OpenCV {reader.frames_read}", source=str(clip.color)
        )
    stats["depth_convert_s"] = time.perf_counter() - t0
    stats["depth_fallback_landmarks"] = fallback
    return out, stats


def _read_truth(path: Path) -> dict[str, np.ndarray]:
    """A ground-truth landmark table as video_id -> (n_frames, 21, 3), without the dataset
    rules of :func:`~repro.data.table.read_table` (a rendered subset need not satisfy them)."""
    try:
        df = pd.read_csv(path, usecols=["video_id", "frame", "landmark", "x", "y", "z"], dtype={"video_id": "string"})
        unescape_frame(df, ["video_id"])  # written by write_table: ids escaped against spreadsheet formulas
    except (OSError, ValueError, pd.errors.ParserError, EOFError) as exc:
        raise DataError(f"not a readable ground-truth table ({exc})", source=str(path)) from exc
    out = {}
    for vid, g in df.groupby("video_id", sort=False):
        arr = np.full((int(g["frame"].max()) + 1, N_LANDMARKS, 3), np.nan)
        arr[g["frame"].to_numpy(int), g["landmark"].to_numpy(int)] = g[["x", "y", "z"]].to_numpy(float)
        out[str(vid)] = arr
    return out


def _ground_truth(clips: Sequence[ClipInfo], warnings: list[str]) -> dict:
    """video_id -> (n_frames, 21, 3) ground truth, from the tables the sidecars name."""
    tables: dict[Path, dict | None] = {}
    out = {}
    for c in clips:
        gt = c.ground_truth
        if not gt or c.sidecar is None:
            continue
        path = c.sidecar.parent / gt["table"]
        if path not in tables:
            try:
                tables[path] = _read_truth(path)
            except DataError as exc:
                warnings.append(f"ground truth not used: {exc}")
                tables[path] = None
        table = tables[path]
        key = gt.get("video_id", c.video_id)
        if table is not None and key in table:
            out[c.video_id] = table[key]
    return out


def _errors(found: dict[str, np.ndarray], truth: dict[str, np.ndarray]) -> dict[str, float]:
    errs, n_truth, n_hit = [], 0, 0
    for vid, gt in truth.items():
        est = found[vid]
        t = min(len(est), len(gt))
        g, e = gt[:t], est[:t]
        has_gt = np.isfinite(g).all(axis=2)
        both = has_gt & np.isfinite(e).all(axis=2)
        n_truth += int(has_gt.sum())
        n_hit += int(both.sum())
        errs.append(np.linalg.norm(e[both] - g[both], axis=1) * 1000.0)
    if not errs:
        return {}
    err = np.concatenate(errs)
    if err.size == 0:
        return {"landmark_recall": 0.0}
    return {
        "landmark_error_mm": float(err.mean()),
        "landmark_error_mm_median": float(np.median(err)),
        "landmark_error_mm_p95": float(np.percentile(err, 95)),
        "landmark_recall": n_hit / max(n_truth, 1),
    }


def extract_landmarks(
    path: str | Path, cfg: VideoConfig, *, gestures: Sequence[str] = DEFAULT_GESTURES,
    test_person_fraction: float = 0.25, seed: int = 0,
) -> Extraction:
    """Run ``cfg.backend`` over the clips at ``path``.

    Parameters
    ----------
    path : a clip directory, one ``.clip.json`` sidecar, or one video file (colour only).
    cfg : VideoConfig
    gestures : the gesture vocabulary. A sidecar naming another gesture is an error naming the
        sidecar, raised before any frame is decoded (bare video files carry no label).
    test_person_fraction, seed :
        Clips without a ``split`` get a seeded person-disjoint train/test split (as
        :func:`repro.data.table.read_table` does for tables without one); with a single person
        they are all ``test``.

    Returns
    -------
    Extraction
        ``data.landmarks`` has shape ``(n_clips, max_frames, 21, 3)``; shorter clips are padded
        with NaN (a warning says so).
    """
    import cv2
    from tqdm import tqdm

    cfg.validate()
    clips = find_clips(path, max_clips=cfg.max_clips)
    vocabulary = tuple(gestures)
    for clip in clips:
        if clip.sidecar is not None:
            check_gestures([clip.gesture], vocabulary, source=str(clip.sidecar))
    warnings: list[str] = []
    announced = [ClipReader(c).announced_frames() or 0 for c in clips]
    results, stats = [], []
    threads = cv2.getNumThreads()
    # One OpenCV thread: the per-frame operations are too small to gain from threads (measured:
    # segmentation 7.4 ms/frame with the default pool on 2 cores, 4.4 ms with one thread).
    cv2.setNumThreads(1)
    try:
        with tqdm(total=sum(announced) or None, unit="frame", desc=f"extract[{cfg.backend.value}]",
                  disable=not cfg.progress, mininterval=1.0, leave=False) as bar:
            for clip in clips:
                intr = _intrinsics(clip, cfg, warnings)
                if cfg.backend == VideoBackend.marker:
                    points, s = _marker_clip(clip, cfg, intr, bar)
                else:
                    points, s = _mediapipe_clip(clip, cfg, intr, bar)
                s["video_id"] = clip.video_id
                s["hand_frames"] = int(np.isfinite(points).all(axis=2).any(axis=1).sum())
                results.append(points)
                stats.append(s)
    finally:
        cv2.setNumThreads(threads)

    n_frames = max(len(p) for p in results)
    if any(len(p) != n_frames for p in results):
        warnings.append(
            f"clips have {sorted({len(p) for p in results})} frames; shorter ones are padded with NaN to {n_frames}"
        )
    landmarks = np.full((len(results), n_frames, N_LANDMARKS, 3), np.nan)
    for i, p in enumerate(results):
        landmarks[i, : len(p)] = p
    meta = pd.DataFrame(
        [(c.video_id, c.person_id, c.gesture, c.split) for c in clips], columns=list(META_COLUMNS)
    ).astype(object)
    bad = sorted({s for s in meta["split"] if s is not None and s not in SPLITS})
    if bad:
        raise DataError(f"unknown split name(s) {bad} in clip sidecars; expected {list(SPLITS)}", source=str(path))
    if meta["split"].isna().any():
        persons = np.array(sorted(meta["person_id"].unique()), dtype=object)
        if len(persons) < 2:
            meta["split"] = meta["split"].fillna("test")
            warnings.append(f"{path}: clips without a split and one person: all marked 'test'")
        else:
            rng = np.random.default_rng(seed)
            n_test = min(len(persons) - 1, max(1, int(round(test_person_fraction * len(persons)))))
            test = set(rng.permutation(persons)[:n_test])
            fill = np.where(meta["person_id"].isin(test), "test", "train")
            meta["split"] = np.where(meta["split"].isna(), fill, meta["split"]).astype(object)
    fps = {c.fps for c in clips}
    if len(fps) > 1:
        warnings.append(f"clips have different frame rates {sorted(fps)}; using {clips[0].fps}")
    data = LandmarkSet(landmarks, meta, fps=float(clips[0].fps), source=str(path))

    frames = sum(s["frames"] for s in stats)
    hand = sum(s["hand_frames"] for s in stats)
    found_lm = int(np.isfinite(landmarks).all(axis=3).sum())
    metrics: dict[str, float] = {
        "video_clips": len(clips),
        "video_frames": frames,
        "hand_found_fraction": hand / max(frames, 1),
        "landmark_found_fraction": found_lm / max(hand * N_LANDMARKS, 1),
        "decode_time_s_per_frame": sum(s["decode_s"] for s in stats) / max(frames, 1),
    }
    if cfg.backend == VideoBackend.marker:
        seg = sum(s["segmentation_s"] for s in stats) / max(frames, 1)
        lm = sum(s["landmark_s"] for s in stats) / max(frames, 1)
        metrics.update(segmentation_time_s_per_frame=seg, landmark_time_s_per_frame=lm, video_time_s_per_frame=seg + lm)
    else:
        metrics["detection_time_s_per_frame"] = sum(s["detection_s"] for s in stats) / max(frames, 1)
        colour_only = [s["video_id"] for s in stats if s["z_source"] != "depth"]
        if colour_only:
            warnings.append(
                f"{len(colour_only)} clip(s) without depth (e.g. {colour_only[0]}): z is MediaPipe's world-landmark "
                "estimate placed by reprojection, not a measurement"
            )
        metrics["depth_measured_fraction"] = 1.0 - len(colour_only) / len(clips)
        with_depth = [s for s in stats if "depth_fallback_landmarks" in s]
        if with_depth:
            found_d = sum(s["hand_frames"] for s in with_depth) * N_LANDMARKS
            metrics["depth_fallback_fraction"] = sum(s["depth_fallback_landmarks"] for s in with_depth) / max(found_d, 1)
    truth = _ground_truth(clips, warnings)
    if truth:
        metrics.update(_errors(dict(zip(meta["video_id"], results)), truth))
    log.info(
        "[video] %d clips, %d frames via %s: hand in %.1f %% of frames%s",
        len(clips), frames, cfg.backend.value, 100 * metrics["hand_found_fraction"],
        f", landmark error {metrics['landmark_error_mm']:.3f} mm" if "landmark_error_mm" in metrics else "",
    )
    return Extraction(data, metrics, warnings, stats)


def write_extraction(ex: Extraction, out_dir: Path, *, table_format: str = "csv.gz", config: dict | None = None) -> dict:
    """Write ``landmarks.<fmt>`` and then ``manifest.json`` (metrics, warnings, per-clip stats)."""
    from repro import __version__
    from repro.store.atomic import write_json_atomic

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    table = write_table(ex.data, out_dir / f"landmarks.{table_format}")
    manifest = {
        "repro_version": __version__,
        "source": ex.data.source,
        "table": table.name,
        "n_videos": ex.data.n_videos,
        "n_frames": ex.data.n_frames,
        "fps": ex.data.fps,
        "dataset_sha256": ex.data.sha256(),
        "metrics": ex.metrics,
        "warnings": ex.warnings,
        "clips": ex.clips,
        "config": config or {},
        "coordinates": "camera frame, metres: x right, y down, z away from the camera",
    }
    write_json_atomic(_jsonable(manifest), out_dir / "manifest.json")
    return manifest


def _jsonable(obj):
    if isinstance(obj, dict):
        return {k: _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, (np.floating, float)):
        return float(obj) if np.isfinite(obj) else None
    if isinstance(obj, np.integer):
        return int(obj)
    return obj
