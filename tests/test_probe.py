"""The detection probe: the paper's detection-time claim measured on real footage."""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest

from repro.run.pipeline import run_pipeline
from repro.app.extensions import EXTENSIONS
from repro.video.mediapipe_backend import mediapipe_available
from repro.video.probe import measure_detection
from repro.config.video import VideoConfig

PIANIST = Path(__file__).resolve().parents[1] / ".cache" / "pianist" / "pianist.avi"


def test_missing_probe_makes_the_claim_not_applicable_with_the_reason(small_run_config, tmp_path):
    cfg = small_run_config(f"video.detection_probe={tmp_path / 'absent.avi'}", "tracking=none")
    results = run_pipeline(cfg, tmp_path / "run", extensions=EXTENSIONS)
    claim = next(c for c in results["claims"] if c["id"] == "detection_time_per_frame")
    assert claim["verdict"] == "not applicable"
    assert "absent.avi" in claim["reason"] and "make pianist" in claim["reason"]
    assert "detection_time_s_per_frame" not in results["metrics"]


def test_missing_environment_is_a_reason_not_a_crash(tmp_path):
    video = tmp_path / "clip.avi"
    video.write_bytes(b"x")
    cfg = VideoConfig(detection_probe=str(video))
    cfg = replace(cfg, mediapipe=replace(cfg.mediapipe, python=str(tmp_path / "no-python")))
    metrics, reason = measure_detection(cfg)
    assert metrics == {} and "make mediapipe-env" in reason


@pytest.mark.slow
def test_probe_times_mediapipe_on_real_footage():
    if not (mediapipe_available() and PIANIST.is_file()):
        pytest.skip("needs `make mediapipe-env` and `make pianist`")
    metrics, reason = measure_detection(VideoConfig(detection_probe=str(PIANIST), detection_probe_frames=60))
    assert reason is None
    assert metrics["detection_probe_frames"] == 60
    assert 0.0 < metrics["detection_time_s_per_frame"] < 1.0
    assert metrics["detection_probe_hand_fraction"] >= 0.5
