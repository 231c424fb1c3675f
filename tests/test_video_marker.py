"""Rendered clips -> marker backend -> landmarks: accuracy against ground truth, recognition
parity with the landmark table the clips came from, determinism, segmentation cues."""
from __future__ import annotations

import hashlib

import numpy as np
import pytest

from conftest import compose
from video_helpers import rendered

from repro.errors import DataError
from repro.features import VarianceFeatures
from repro.video.extract import extract_landmarks
from repro.config.video import SegmentConfig, VideoConfig

QUIET = VideoConfig(progress=False)


def test_clean_round_trip_under_2mm():
    ex = extract_landmarks(rendered("clean"), QUIET)
    m = ex.metrics
    # Before sensor noise the only error left is sub-pixel marker centroids and 1 mm depth steps.
    assert m["landmark_error_mm"] < 2.0, m
    assert m["landmark_error_mm_p95"] < 2.0, m
    assert m["landmark_recall"] > 0.9, m  # out-of-view and marker-hidden landmarks are missed
    assert m["hand_found_fraction"] > 0.95, m
    assert 0 < m["video_time_s_per_frame"] < 0.05, m
    assert "detection_time_s_per_frame" not in m  # marker finding is not hand detection
    assert ex.data.landmarks.shape == (4, 20, 21, 3)


def test_error_metric_sees_a_wrong_calibration(tmp_path):
    """The error metric is not vacuous: a 5 % wrong focal length in the sidecar shows up."""
    import json
    import shutil

    src = rendered("clean")
    dst = tmp_path / "clips"
    shutil.copytree(src, dst)
    for sidecar in dst.glob("*.clip.json"):
        obj = json.loads(sidecar.read_text())
        obj["intrinsics"]["fx"] *= 1.05
        obj["intrinsics"]["fy"] *= 1.05
        sidecar.write_text(json.dumps(obj))
    err = extract_landmarks(dst, QUIET).metrics["landmark_error_mm"]
    assert err > 2.0, err


def test_recognition_matches_the_ground_truth_table():
    """Noisy clips: landmarks within 2 mm, and the same recognition accuracy (within 2 points)
    as the landmark table they were rendered from."""
    from repro.app.extensions import EXTENSIONS
    from repro.data.load import load_landmarks
    from repro.evaluation.protocol import evaluate
    from repro.run.experiment import fit_experiment

    clips = rendered("noisy")
    common = ["data.min_valid_frames=20", "metrics.timing_repeats=1", "video.progress=false"]
    cfg_video = compose("run", ["data=video", f"data.path={clips}", *common])
    cfg_table = compose("run", ["data=landmarks", f"data.path={clips / 'ground_truth.csv.gz'}", *common])
    video = load_landmarks(cfg_video.data, seed=0, sections={"video": cfg_video.video}, extensions=EXTENSIONS)
    table = load_landmarks(cfg_table.data, seed=0)
    assert video.metrics["landmark_error_mm"] < 2.0, video.metrics
    assert video.metrics["landmark_recall"] > 0.9, video.metrics

    # Clips come sorted by file name, the table in the generator's plan order; EM's k-means
    # start depends on the order of the points, so put both in one order and compare landmarks only.
    from repro.data.table import LandmarkSet

    order = [list(video.data.meta["video_id"]).index(v) for v in table.data.meta["video_id"]]
    d = video.data
    video.data = LandmarkSet(d.landmarks[order], d.meta.iloc[order].reset_index(drop=True), fps=d.fps, source=d.source)
    mv = evaluate(fit_experiment(cfg_video, video), cfg_video)["metrics"]
    mt = evaluate(fit_experiment(cfg_table, table), cfg_table)["metrics"]
    for key in ("accuracy_train", "accuracy_test"):
        assert abs(mv[key] - mt[key]) <= 0.02, (key, mv[key], mt[key])
    assert mv["video_time_s_per_frame"] > 0  # load-time metrics reach the results

    # The features themselves agree closely (variance of each landmark coordinate).
    fx = VarianceFeatures("variance").transform(video.data.landmarks)
    fg = VarianceFeatures("variance").transform(table.data.landmarks)
    rel = np.nanmedian(np.abs(fx - fg) / np.maximum(fg, 1e-9))
    assert rel < 0.05, rel


def _digest(directory):
    return {
        p.name: hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(directory.iterdir()) if p.name != "manifest.json"
    }


def test_render_is_deterministic(tmp_path):
    from repro.synth.generate import generate
    from repro.video.render import render_dataset
    from video_helpers import SETS

    gen, cfg = SETS["tiny"]
    data = generate(gen, seed=3)
    for name in ("a", "b"):
        render_dataset(data, tmp_path / name, cfg=cfg, seed=3, depth_noise_coeff=0.004, progress=False)
    a, b = _digest(tmp_path / "a"), _digest(tmp_path / "b")
    assert a == b and len(a) == 2 * 3 + 1
    render_dataset(data, tmp_path / "c", cfg=cfg, seed=4, depth_noise_coeff=0.004, progress=False)
    assert _digest(tmp_path / "c") != a  # the seed matters


def test_render_refuses_a_directory_with_clips():
    from repro.synth.generate import generate
    from repro.video.render import render_dataset
    from video_helpers import SETS

    gen, cfg = SETS["tiny"]
    with pytest.raises(DataError, match="already holds rendered clips"):
        render_dataset(generate(gen, seed=0), rendered("tiny"), cfg=cfg, seed=0, depth_noise_coeff=0.0, progress=False)


def _scene():
    """A near small skin blob (the hand, 0.6 m) and a larger skin blob far behind (1.5 m)."""
    import cv2

    color = np.full((240, 320, 3), (40, 120, 60), np.uint8)
    depth = np.full((240, 320), 1800, np.uint16)
    skin = (120, 150, 210)  # BGR inside the YCrCb skin box
    cv2.circle(color, (80, 120), 25, skin, -1)
    cv2.circle(depth, (80, 120), 25, 600, -1)
    cv2.rectangle(color, (170, 40), (300, 220), skin, -1)
    cv2.rectangle(depth, (170, 40), (300, 220), 1500, -1)
    # A non-skin object inside the depth band, next to the hand.
    cv2.rectangle(color, (20, 190), (140, 235), (200, 60, 30), -1)
    cv2.rectangle(depth, (20, 190), (140, 235), 700, -1)
    return color, depth


@pytest.mark.parametrize("downscale", [1, 2])
def test_segmentation_needs_colour_and_depth(downscale):
    from repro.video.segment import segment_hand

    color, depth = _scene()
    both = segment_hand(color, depth, cfg=SegmentConfig(downscale=downscale, roi_margin_px=0))
    assert both is not None
    x0, y0, x1, y1 = both.bbox
    assert abs(x0 - 55) <= 2 and abs(x1 - 106) <= 2 and abs(y0 - 95) <= 2 and abs(y1 - 146) <= 2, both.bbox
    colour_only = segment_hand(color, None, cfg=SegmentConfig(downscale=downscale, roi_margin_px=0))
    assert colour_only.bbox[0] >= 165  # the big far skin blob wins without depth
    depth_only = segment_hand(color, depth, cfg=SegmentConfig(
        downscale=downscale, ycrcb_low=[0, 0, 0], ycrcb_high=[255, 255, 255], roi_margin_px=0))
    assert depth_only.bbox[3] > 200  # without the skin cue the in-band object joins


def test_segmentation_reports_no_hand():
    from repro.video.segment import segment_hand

    color = np.full((120, 160, 3), (40, 120, 60), np.uint8)
    depth = np.full((120, 160), 600, np.uint16)
    assert segment_hand(color, depth, cfg=SegmentConfig()) is None


def test_marker_backend_needs_markers(tmp_path):
    import json
    import shutil

    dst = tmp_path / "clips"
    shutil.copytree(rendered("tiny"), dst)
    for sidecar in dst.glob("*.clip.json"):
        obj = json.loads(sidecar.read_text())
        obj["markers"] = None
        sidecar.write_text(json.dumps(obj))
    with pytest.raises(DataError, match="needs clips rendered with joint markers"):
        extract_landmarks(dst, QUIET)
