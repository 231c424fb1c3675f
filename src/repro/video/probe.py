"""The paper's detection-time claim, measured: MediaPipe Hands timed on a probe video.

The paper reports 0.33 s per frame for hand segmentation + landmark detection on a GeForce
GT-710. The landmark pipeline of a `repro run` on synthetic data has no detector in it, so a run
can name a *probe*: a real colour video (``make pianist`` fetches ``pianist.avi``, 640x480, from
the PyPI package musicalgestures) on which the MediaPipe backend's ``Hands.process`` time per
frame is measured on this machine. It is another detector on other hardware than the paper's,
so a pass says only that a CPU detector meets the paper's per-frame budget.
"""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from repro.errors import DataError, OptionalDependencyError
from repro.paths import in_project
from repro.video.mediapipe_backend import INSTALL_HINT, run_mediapipe
from repro.config.video import VideoConfig

__all__ = ["measure_detection"]


def probe_path(path: str) -> Path:
    """The probe video (relative paths: against the project root)."""
    return in_project(path)


def measure_detection(cfg: VideoConfig) -> tuple[dict[str, float], str | None]:
    """Time MediaPipe on ``cfg.detection_probe`` for ``cfg.detection_probe_frames`` frames.

    Returns
    -------
    metrics : dict
        ``detection_time_s_per_frame`` (mean ``Hands.process`` time), its median,
        ``detection_probe_frames`` and ``detection_probe_hand_fraction``; empty if not measured.
    reason : str or None
        Why nothing was measured (no probe file, no MediaPipe environment), else None.
    """
    video = probe_path(cfg.detection_probe)
    if not video.is_file():
        return {}, f"detection probe {video} not found (run `make pianist`)"
    mp_cfg = replace(cfg.mediapipe, max_frames=cfg.detection_probe_frames)
    try:
        result = run_mediapipe(video, mp_cfg)
    except OptionalDependencyError as exc:
        return {}, f"MediaPipe not available for the detection probe: {exc}".split("\n")[0] + f" ({INSTALL_HINT})"
    except DataError as exc:
        return {}, f"detection probe unreadable: {exc}"
    seconds = np.asarray(result.process_s, dtype=float)
    return {
        "detection_time_s_per_frame": float(seconds.mean()),
        "detection_time_s_per_frame_median": float(np.median(seconds)),
        "detection_probe_frames": int(len(seconds)),
        "detection_probe_hand_fraction": float(result.found.mean()),
    }, None
