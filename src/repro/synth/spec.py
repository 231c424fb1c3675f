"""What defines a synthetic dataset besides the gesture vocabulary and the seed: the split plan,
person variability, sensor model and chunking. No pandas: the config schema embeds these
(``data.synth``) without loading the generator."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

from repro.bounds import bounded, check_values
from repro.errors import ConfigError
from repro.synth.gestures import GESTURE_PROGRAMS
from repro.synth.persons import PersonDistribution, check_ranges
from repro.synth.sensor import SensorConfig

__all__ = ["SplitPlan", "GeneratorConfig"]


@dataclass
class SplitPlan:
    """How many persons and videos each split has (defaults follow the paper).

    ``train``: ``train_videos_per_gesture`` videos of every gesture, spread evenly over
    ``train_persons`` persons (paper: 20 per gesture, 80 in all). ``test``: ``test_videos_per_gesture``
    per gesture from ``test_persons`` other persons (paper: 2 per gesture). ``people``:
    ``people_persons`` further persons, each performing ``people_gestures_per_person`` gestures
    once. The default, 1, is the paper's real-time protocol: 50 people tested once each, the
    gestures cycling through the vocabulary (48 of 50 correct is a count over 50 independent
    persons). ``people_gestures_per_person = 4`` tests every person on every gesture (200
    tests, 4 per person: clustered, not the paper's protocol).
    """

    train_persons: int = bounded(5, ge=1)
    train_videos_per_gesture: int = bounded(20, ge=1)
    test_persons: int = bounded(2, ge=0)
    test_videos_per_gesture: int = bounded(2, ge=0)
    people_persons: int = bounded(50, ge=0)
    people_gestures_per_person: int = 1


@dataclass
class GeneratorConfig:
    """Everything that defines a synthetic dataset besides the gesture vocabulary and seed."""

    n_frames: int = bounded(150, ge=2)
    fps: float = bounded(30.0, gt=0)
    difficulty: float = bounded(1.0, ge=0)
    """Common scale of all sensor noise levels and dropout/outlier probabilities."""
    splits: SplitPlan = field(default_factory=SplitPlan)
    persons: PersonDistribution = field(default_factory=PersonDistribution)
    sensor: SensorConfig = field(default_factory=SensorConfig)
    chunk_size: int = bounded(256, ge=1)
    """Videos per random stream and per vectorised batch; part of the dataset's identity."""

    def validate(self, gestures: Sequence[str], prefix: str = "synth") -> None:
        """Every field's bounds (declared beside the field; :func:`repro.bounds.check_values`, for
        direct callers: a composed config was checked already) and what they cannot say: the
        gestures, the splits against them, the person ranges (:func:`repro.synth.persons.check_ranges`)."""
        unknown = [g for g in gestures if g not in GESTURE_PROGRAMS]
        if unknown:
            raise ConfigError(
                f"no motion program for gesture(s) {unknown}; the generator knows "
                f"{sorted(GESTURE_PROGRAMS)} (use data=landmarks to import other gestures)"
            )
        if len(set(gestures)) != len(gestures) or not gestures:
            raise ConfigError(f"gestures must be a non-empty list without repeats, got {list(gestures)}")
        check_values(self, f"{prefix}.")
        s = self.splits
        if s.test_videos_per_gesture and not s.test_persons:
            raise ConfigError(f"{prefix}.splits.test_persons must be >= 1 when test videos are requested")
        if s.people_persons and not 1 <= s.people_gestures_per_person <= len(gestures):
            raise ConfigError(
                f"{prefix}.splits.people_gestures_per_person must be in 1..{len(gestures)}, "
                f"got {s.people_gestures_per_person}"
            )
        check_ranges(self.persons, f"{prefix}.persons")
