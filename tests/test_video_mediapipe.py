"""The MediaPipe backend: conversion maths (fast), a missing environment (fast), and MediaPipe
itself on real hand footage (slow; needs `make mediapipe-env` and `make pianist`)."""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from repro.errors import OptionalDependencyError
from repro.synth.generate import GeneratorConfig, SplitPlan, generate
from repro.video.clip import Intrinsics
from repro.video.mediapipe_backend import colour_only, mediapipe_available, run_mediapipe, with_depth
from repro.config.video import MediaPipeConfig, VideoBackend, VideoConfig

ROOT = Path(__file__).resolve().parents[1]
PIANIST = ROOT / ".cache" / "pianist" / "pianist.avi"
INTR = Intrinsics(385.0, 385.0, 320.0, 240.0)


def _hands(n_frames=10):
    cfg = GeneratorConfig(n_frames=n_frames, difficulty=0.0, splits=SplitPlan(
        train_persons=1, train_videos_per_gesture=1, test_videos_per_gesture=0, people_persons=0))
    return generate(cfg, seed=0).landmarks[0]  # (t, 21, 3)


def _as_mediapipe(points, w=640, h=480):
    """What MediaPipe would report for true landmarks: normalised image coordinates, and world
    landmarks (metres) relative to the hand's centre."""
    uv = INTR.project(points)
    image = np.concatenate([uv / np.array([w, h]), (points[..., 2:] - points[..., :1, 2:]) / w], axis=-1)
    world = points - points.mean(axis=-2, keepdims=True)
    return image, world


def test_colour_only_recovers_the_camera_frame():
    truth = _hands()
    image, world = _as_mediapipe(truth)
    est = colour_only(image, world, intr=INTR, width=640, height=480)
    assert np.nanmax(np.abs(est - truth)) < 1e-6


def test_with_depth_deprojects_and_fills_background_samples():
    truth = _hands(2)[0]
    image, world = _as_mediapipe(truth)
    depth = np.full((480, 640), 2000, np.uint16)  # background at 2 m
    uv = np.round(INTR.project(truth)).astype(int)
    for i, (u, v) in enumerate(uv):
        if i != 8:  # the index tip has only background under it (e.g. past the silhouette)
            depth[v - 3:v + 4, u - 3:u + 4] = round(truth[i, 2] * 1000)
    est, fallback = with_depth(image, world, depth, intr=INTR, depth_scale_m=0.001, window_px=2, band_m=0.12)
    assert fallback == 1
    err = np.linalg.norm(est - truth, axis=1) * 1000
    assert np.median(err) < 1.5 and err[8] < 10, err  # pixel rounding + 1 mm depth steps


def test_missing_environment_names_the_install_command(tmp_path):
    cfg = MediaPipeConfig(python=str(tmp_path / "no-such-python"))
    with pytest.raises(OptionalDependencyError, match="make mediapipe-env"):
        run_mediapipe(tmp_path / "x.avi", cfg)


needs_mediapipe = pytest.mark.skipif(
    not mediapipe_available(), reason="optional MediaPipe environment absent: run `make mediapipe-env`"
)
needs_pianist = pytest.mark.skipif(
    not PIANIST.is_file(), reason=f"real footage {PIANIST} absent: run `make pianist`"
)


@pytest.fixture(scope="module")
def pianist_result():
    return run_mediapipe(PIANIST, MediaPipeConfig())


@pytest.mark.slow
@needs_mediapipe
@needs_pianist
def test_pianist_hand_found_bones_consistent_and_timed(pianist_result):
    r = pianist_result
    found = r.found
    print(f"\npianist.avi: {len(found)} frames, hand in {found.mean():.3f}, "
          f"MediaPipe {1000 * np.median(r.process_s):.1f} ms/frame median, {1000 * r.process_s.mean():.1f} mean")
    assert len(found) == 2925
    assert found.mean() >= 0.80
    # Bone lengths in pixels (3-D, MediaPipe's z in the scale of x) are stable within the clip:
    # the median bone's interquartile range is below 40 % of its median (measured: ~0.27).
    from repro.video.mediapipe_backend import bone_length_stats

    stats = bone_length_stats(r.image, 640, 480)
    ratio = np.array(stats["iqr_over_median"])
    assert np.median(ratio) < 0.4, ratio
    med = np.array(stats["median_px"])
    assert np.all((med > 2) & (med < 200)), med
    # Metric plausibility from MediaPipe's world landmarks: wrist to middle knuckle of an adult
    # hand is 80-90 mm; accept 60-120 mm.
    wrist_mcp = np.median(np.linalg.norm(r.world[found][:, 0] - r.world[found][:, 9], axis=1)) * 1000
    assert 60 < wrist_mcp < 120, wrist_mcp
    assert 0 < np.median(r.process_s) < 0.33  # the paper's 0.33 s per frame


@pytest.mark.slow
@needs_mediapipe
@needs_pianist
def test_colour_only_clip_through_extract(tmp_path):
    from repro.video.extract import extract_landmarks

    cfg = VideoConfig(backend=VideoBackend.mediapipe, progress=False)
    cfg.mediapipe = replace(cfg.mediapipe, max_frames=300)
    ex = extract_landmarks(PIANIST, cfg)
    m = ex.metrics
    assert m["depth_measured_fraction"] == 0.0
    assert any("without depth" in w for w in ex.warnings) and any("no intrinsics" in w for w in ex.warnings)
    assert m["hand_found_fraction"] >= 0.8 and 0 < m["detection_time_s_per_frame"] < 0.33
    z = ex.data.landmarks[0, :, :, 2]
    assert np.all(z[np.isfinite(z)] > 0)  # in front of the camera


@pytest.mark.slow
@needs_mediapipe
def test_worker_reports_an_unreadable_video(tmp_path):
    from repro.errors import DataError

    bad = tmp_path / "bad.avi"
    bad.write_bytes(b"not a video" * 100)
    with pytest.raises(DataError, match="bad.avi"):
        run_mediapipe(bad, MediaPipeConfig())
