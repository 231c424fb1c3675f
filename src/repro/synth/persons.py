"""Person-to-person and repetition-to-repetition variability.

A person is sampled once (hand size, bone proportions, typical amplitude and tempo, start
position, handedness, tremor, wave frequency, grasp style) and then performs several gestures; each repetition
jitters the person's values a little. All distributions are configurable dataclasses.
"""
from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np

from repro.bounds import bounded, probability
from repro.errors import ConfigError

__all__ = ["Uniform", "PersonDistribution", "POSITIVE_TRAITS", "check_ranges", "sample_persons", "sample_repetitions"]


@dataclass
class Uniform:
    """Uniform distribution on ``[low, high]``."""

    low: float
    high: float

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        return rng.uniform(self.low, self.high, size=n)


@dataclass
class PersonDistribution:
    """Distributions of a person's traits and of repetition jitter.

    Lengths in metres, times in seconds, angles in degrees.
    """

    hand_scale: Uniform = field(default_factory=lambda: Uniform(0.85, 1.15))
    amplitude: Uniform = field(default_factory=lambda: Uniform(0.75, 1.25))
    tempo: Uniform = field(default_factory=lambda: Uniform(0.8, 1.2))
    """Duration factor of the active part of a gesture (larger = slower)."""
    onset_s: Uniform = field(default_factory=lambda: Uniform(0.3, 1.0))
    start_x: Uniform = field(default_factory=lambda: Uniform(-0.08, 0.08))
    start_y: Uniform = field(default_factory=lambda: Uniform(-0.06, 0.06))
    start_z: Uniform = field(default_factory=lambda: Uniform(0.45, 0.70))
    left_handed_prob: float = probability(0.1)
    tremor_m: Uniform = field(default_factory=lambda: Uniform(0.0001, 0.0006))
    tremor_hz: Uniform = field(default_factory=lambda: Uniform(8.0, 12.0))
    sway_m: Uniform = field(default_factory=lambda: Uniform(0.002, 0.006))
    wave_hz: Uniform = field(default_factory=lambda: Uniform(1.2, 2.2))
    rest_curl: Uniform = field(default_factory=lambda: Uniform(0.05, 0.25))
    grasp_curl: Uniform = field(default_factory=lambda: Uniform(0.65, 0.95))
    style_deg: float = bounded(8.0, ge=0)
    """Spread of a person's personal tilt of the motion direction (normal s.d.)."""
    tilt_deg: float = bounded(8.0, ge=0)
    """Spread of the hand's resting orientation around the gesture's base pose."""
    finger_bone_spread: float = bounded(0.0, ge=0, le=1)
    """Person-to-person anatomy of the fingers: s.d. of the log of each phalanx's length relative
    to the reference hand (drawn once per person and bone; 0 = every person has the reference
    proportions, scaled by ``hand_scale``; a log-normal factor, so at 1 a bone already varies by a
    factor of e)."""
    palm_bone_spread: float = bounded(0.0, ge=0, le=1)
    """The same for the five wrist-to-knuckle (palm) bones."""
    repeat_jitter: float = bounded(0.08, ge=0, le=1)
    """Relative s.d. of amplitude and tempo between repetitions of one person (the s.d. of a
    log-normal factor: at 1 a repetition already differs by a factor of e)."""
    repeat_onset_s: float = bounded(0.15, ge=0)
    repeat_position_m: float = bounded(0.01, ge=0)


POSITIVE_TRAITS = ("hand_scale", "amplitude", "tempo", "tremor_hz", "wave_hz")
"""Traits whose range must lie above 0 (a scale, a rate): their ``low`` is > 0."""


def check_ranges(dist: PersonDistribution, prefix: str = "persons") -> None:
    """What the fields' bounds cannot say (those are declared beside each field and checked by
    :func:`repro.bounds.check_values`): every range's ``low <= high``, and :data:`POSITIVE_TRAITS`
    above 0."""
    for f in fields(dist):
        value = getattr(dist, f.name)
        if isinstance(value, Uniform) and not value.low <= value.high:
            raise ConfigError(f"{prefix}.{f.name}: low ({value.low}) must not exceed high ({value.high})")
    for name in POSITIVE_TRAITS:
        if getattr(dist, name).low <= 0:
            raise ConfigError(f"{prefix}.{name}.low must be > 0, got {getattr(dist, name).low}")


_PERSON_TRAITS = (
    "hand_scale", "amplitude", "tempo", "onset_s", "start_x", "start_y", "start_z",
    "tremor_m", "tremor_hz", "sway_m", "wave_hz", "rest_curl", "grasp_curl",
)


def sample_persons(dist: PersonDistribution, n: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """Traits of ``n`` persons, each an array of shape ``(n,)`` (``style`` is ``(n, 3)``)."""
    traits = {name: getattr(dist, name).sample(rng, n) for name in _PERSON_TRAITS}
    traits["handedness"] = np.where(rng.random(n) < dist.left_handed_prob, -1.0, 1.0)
    traits["style"] = rng.normal(0.0, dist.style_deg * np.pi / 180.0, size=(n, 3))
    # Anatomy is drawn after every other trait, and only when asked for, so that datasets
    # without it keep their random streams (and bytes).
    if dist.finger_bone_spread > 0:
        traits["finger_bones"] = np.exp(rng.normal(0.0, dist.finger_bone_spread, size=(n, 5, 3)))
    if dist.palm_bone_spread > 0:
        traits["palm_bones"] = np.exp(rng.normal(0.0, dist.palm_bone_spread, size=(n, 5)))
    return traits


def sample_repetitions(
    dist: PersonDistribution, persons: dict[str, np.ndarray], person_index: np.ndarray,
    rng: np.random.Generator,
) -> dict[str, np.ndarray]:
    """Per-video parameters for videos performed by ``persons[person_index]``.

    The draws are made for all videos at once, in a fixed order, so they do not depend on
    which gestures the videos show.
    """
    n = len(person_index)
    pick = {k: v[person_index] for k, v in persons.items()}
    jitter = dist.repeat_jitter
    out = {
        "hand_scale": pick["hand_scale"],
        "handedness": pick["handedness"],
        "amplitude": pick["amplitude"] * np.exp(rng.normal(0.0, jitter, n)),
        "tempo": pick["tempo"] * np.exp(rng.normal(0.0, jitter, n)),
        "onset_s": np.maximum(0.0, pick["onset_s"] + rng.normal(0.0, dist.repeat_onset_s, n)),
        "start": np.stack([pick["start_x"], pick["start_y"], pick["start_z"]], axis=1)
        + rng.normal(0.0, dist.repeat_position_m, (n, 3)),
        "tremor_m": pick["tremor_m"],
        "tremor_hz": pick["tremor_hz"],
        "tremor_phase": rng.uniform(0.0, 2.0 * np.pi, (n, 3)),
        "sway_m": pick["sway_m"],
        "sway_hz": rng.uniform(0.15, 0.6, (n, 2)),
        "sway_phase": rng.uniform(0.0, 2.0 * np.pi, (n, 2, 3)),
        "wave_hz": pick["wave_hz"] * np.exp(rng.normal(0.0, jitter, n)),
        "rest_curl": pick["rest_curl"],
        "grasp_curl": np.clip(pick["grasp_curl"] + rng.normal(0.0, 0.03, n), 0.0, 1.0),
        "style": pick["style"] + rng.normal(0.0, 0.25 * dist.style_deg * np.pi / 180.0, (n, 3)),
        "tilt": rng.normal(0.0, dist.tilt_deg * np.pi / 180.0, (n, 3)),
    }
    for name in ("finger_bones", "palm_bones"):  # anatomy: the person's, unchanged between repetitions
        if name in pick:
            out[name] = pick[name]
    return out
