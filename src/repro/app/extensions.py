"""The sources and optional stages the ``repro`` command adds to the core (:mod:`repro.run.extensions`):
clips through a hand detector (``data.source=video``), the detection probe
(``video.detection_probe``) and the robot tasks (``robot.enabled``). Their heavy libraries
(OpenCV, MediaPipe, robosuite) load only when a config asks for them.
"""
from __future__ import annotations

from typing import Any, Mapping

from repro.run.extensions import Extensions, OptionalStage, Source

__all__ = ["EXTENSIONS"]


def _load_video(cfg: Any, seed: int, sections: Mapping[str, Any]):
    if not cfg.path:
        from repro.errors import ConfigError

        raise ConfigError("data=video needs data.path=DIR (a directory of clips, see docs/video.md)")
    from repro.video.extract import extract_landmarks
    from repro.config.video import VideoConfig
    from repro.data.load import LoadedData

    ex = extract_landmarks(cfg.path, sections.get("video") or VideoConfig(), gestures=cfg.gestures,
                           test_person_fraction=cfg.test_person_fraction, seed=seed)
    return LoadedData(ex.data, list(ex.warnings), ex.metrics)


def _detection_probe(video: Any):
    from repro.video.probe import measure_detection

    return measure_detection(video)


def _robot(exp: Any, cfg: Any, cache: Any):
    from repro.app.robot_stage import robot_stage

    return robot_stage(exp, cfg, cache=cache)


EXTENSIONS = Extensions(
    # a video backend's detection timings are measured each run: never served from the cache
    sources={"video": Source(_load_video, sections=("video",), cacheable=False)},
    stages=(
        OptionalStage("detection_probe", section="video", enabled_by="video.detection_probe", run=_detection_probe),
        OptionalStage("robot", section="robot", enabled_by="robot.enabled", run=_robot),
    ),
)
"""What ``repro run`` (and every shell caller of the pipeline) hands to the core."""
