"""What defines a synthetic dataset besides the gesture vocabulary and the seed: the split plan,
person variability, sensor model and chunking. No pandas: the config schema embeds these
(``data.synth``) without loading the generator."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

from repro.errors import ConfigError
from repro.synth.gestures import GESTURE_PROGRAMS
from repro.synth.persons import PersonDistribution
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

    train_persons: int = 5
    train_videos_per_gesture: int = 20
    test_persons: int = 2
    test_videos_per_gesture: int = 2
    people_persons: int = 50
    people_gestures_per_person: int = 1

    def validate(self, n_gestures: int, prefix: str = "splits") -> None:
        for name in ("train_persons", "train_videos_per_gesture"):
            if getattr(self, name) < 1:
                raise ConfigError(f"{prefix}.{name} must be >= 1, got {getattr(self, name)}")
        for name in ("test_persons", "test_videos_per_gesture", "people_persons"):
            if getattr(self, name) < 0:
                raise ConfigError(f"{prefix}.{name} must be >= 0, got {getattr(self, name)}")
        if self.test_videos_per_gesture and not self.test_persons:
            raise ConfigError(f"{prefix}.test_persons must be >= 1 when test videos are requested")
        if self.people_persons and not 1 <= self.people_gestures_per_person <= n_gestures:
            raise ConfigError(
                f"{prefix}.people_gestures_per_person must be in 1..{n_gestures}, "
                f"got {self.people_gestures_per_person}"
            )


@dataclass
class GeneratorConfig:
    """Everything that defines a synthetic dataset besides the gesture vocabulary and seed."""

    n_frames: int = 150
    fps: float = 30.0
    difficulty: float = 1.0
    """Common scale of all sensor noise levels and dropout/outlier probabilities."""
    splits: SplitPlan = field(default_factory=SplitPlan)
    persons: PersonDistribution = field(default_factory=PersonDistribution)
    sensor: SensorConfig = field(default_factory=SensorConfig)
    chunk_size: int = 256
    """Videos per random stream and per vectorised batch; part of the dataset's identity."""

    def validate(self, gestures: Sequence[str], prefix: str = "synth") -> None:
        unknown = [g for g in gestures if g not in GESTURE_PROGRAMS]
        if unknown:
            raise ConfigError(
                f"no motion program for gesture(s) {unknown}; the generator knows "
                f"{sorted(GESTURE_PROGRAMS)} (use data=landmarks to import other gestures)"
            )
        if len(set(gestures)) != len(gestures) or not gestures:
            raise ConfigError(f"gestures must be a non-empty list without repeats, got {list(gestures)}")
        if self.n_frames < 2:
            raise ConfigError(f"{prefix}.n_frames must be >= 2, got {self.n_frames}")
        if self.fps <= 0:
            raise ConfigError(f"{prefix}.fps must be > 0, got {self.fps}")
        if self.difficulty < 0:
            raise ConfigError(f"{prefix}.difficulty must be >= 0, got {self.difficulty}")
        if self.chunk_size < 1:
            raise ConfigError(f"{prefix}.chunk_size must be >= 1, got {self.chunk_size}")
        self.splits.validate(len(gestures), f"{prefix}.splits")
        self.persons.validate(f"{prefix}.persons")
        self.sensor.validate(f"{prefix}.sensor")
