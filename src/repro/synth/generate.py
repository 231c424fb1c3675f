"""Seeded, vectorised, chunked generation of synthetic landmark clips.

The video plan (who performs which gesture in which split) is fixed by the config. Persons'
traits come from one random stream; every chunk of ``chunk_size`` videos has its own stream
``SeedSequence(seed, spawn_key=(1, chunk))``. Output therefore depends on the config and the
seed only -- not on how many workers generate the chunks, nor in which order they finish.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Iterator, Sequence

import numpy as np
import pandas as pd

from repro.data.schema import DEFAULT_GESTURES
from repro.data.table import META_COLUMNS, LandmarkSet
from repro.errors import ConfigError
from repro.synth.gestures import BASE_DURATION_S, BASE_ORIENTATIONS, GESTURE_PROGRAMS
from repro.synth.hand import forward_kinematics, rotation_matrices, to_frames
from repro.synth.persons import sample_persons, sample_repetitions
from repro.synth.sensor import apply_sensor
from repro.synth.spec import GeneratorConfig, SplitPlan

__all__ = [
    "SplitPlan", "GeneratorConfig", "plan_videos", "iter_chunks", "generate", "generate_features",
    "generate_variance_features",
]


def plan_videos(cfg: GeneratorConfig, gestures: Sequence[str] = DEFAULT_GESTURES) -> pd.DataFrame:
    """The video plan: one row per video with ``video_id, person_id, gesture, split`` and
    ``person_index`` (row into the persons' traits)."""
    s = cfg.splits
    rows: list[tuple[str, int, str, str]] = []
    person = 0

    def spread(split: str, n_persons: int, per_gesture: int) -> None:
        nonlocal person
        for g in gestures:
            for k in range(per_gesture):
                p = person + k % n_persons
                rows.append((split, p, g, f"r{k // n_persons:02d}"))
        person += n_persons

    spread("train", s.train_persons, s.train_videos_per_gesture)
    if s.test_videos_per_gesture:
        spread("test", s.test_persons, s.test_videos_per_gesture)
    for i in range(s.people_persons):
        for j in range(s.people_gestures_per_person):
            g = gestures[(i * s.people_gestures_per_person + j) % len(gestures)]
            rows.append(("people", person, g, "r00"))
        person += 1
    plan = pd.DataFrame(rows, columns=["split", "person_index", "gesture", "rep"])
    plan["person_id"] = [f"P{p:04d}" for p in plan["person_index"]]
    plan["video_id"] = plan["split"] + "-" + plan["person_id"] + "-" + plan["gesture"] + "-" + plan["rep"]
    return plan[[*META_COLUMNS, "person_index"]]


@dataclass
class _Kinematics:
    """The true hand of a chunk, time-last: ``wrist (n, 3, t)``; the wrist rotation as the
    motion's rotation vectors ``rotvec (n, 3, t)`` applied to the resting pose ``rest (n, 3, 3)``;
    ``curl (n, 5, t)``, ``scale (n,)``, ``handedness (n,)``; the persons' anatomy
    ``finger_bones (n, 5, 3)`` and ``palm_bones (n, 5)`` (None: reference proportions)."""

    wrist: np.ndarray
    rotvec: np.ndarray
    rest: np.ndarray
    curl: np.ndarray
    scale: np.ndarray
    handedness: np.ndarray
    finger_bones: np.ndarray | None = None
    palm_bones: np.ndarray | None = None

    @property
    def rotation(self) -> np.ndarray:
        """Local-to-camera rotation ``(n, 3, 3, t)``: the motion's rotation (from the rotation
        vectors ``rotvec (n, 3, t)``) applied to the resting pose."""
        dynamic = rotation_matrices(self.rotvec, axis=1)  # (n, 3, 3, t)
        return np.einsum("nikt,nkj->nijt", dynamic, self.rest, optimize=True)


def _chunk_landmarks(
    plan: pd.DataFrame, persons: dict, cfg: GeneratorConfig, rng: np.random.Generator
) -> np.ndarray:
    """Noisy landmarks ``(len(plan), n_frames, 21, 3)`` for one chunk of the plan."""
    k = _chunk_kinematics(plan, persons, cfg, rng)
    points = forward_kinematics(k.wrist, k.rotation, k.curl, scale=k.scale, handedness=k.handedness,
                                finger_bones=k.finger_bones, palm_bones=k.palm_bones)
    return to_frames(apply_sensor(points, cfg.sensor, cfg.difficulty, rng))


def _chunk_kinematics(
    plan: pd.DataFrame, persons: dict, cfg: GeneratorConfig, rng: np.random.Generator
) -> _Kinematics:
    """Motion programs, person traits and orientation of one chunk (every draw before the sensor's)."""
    n, t = len(plan), cfg.n_frames
    p = sample_repetitions(cfg.persons, persons, plan["person_index"].to_numpy(), rng)
    gesture = plan["gesture"].to_numpy()
    time = np.arange(t) / cfg.fps
    clip_s = t / cfg.fps
    base_duration = np.array([BASE_DURATION_S[g] for g in gesture])
    # The hand rests for at least `margin` at both ends of the clip; a gesture too long for
    # the clip is performed faster rather than cut off.
    margin = min(0.25, 0.1 * clip_s)
    duration = np.minimum(base_duration * p["tempo"], clip_s - 2 * margin)
    onset = np.clip(p["onset_s"], margin, clip_s - margin - duration)
    phase = np.clip((time[None, :] - onset[:, None]) / duration[:, None], 0.0, 1.0)
    p["side"] = p["handedness"]
    p["wave_cycles"] = np.round(p["wave_hz"] * duration * 2.0) / 2.0  # whole half-swings

    offset = np.empty((n, t, 3))
    rotvec = np.empty((n, t, 3))
    curl = np.empty((n, t, 5))
    base = np.empty((n, 3, 3))
    for g in dict.fromkeys(gesture):
        rows = gesture == g
        sub = {k: v[rows] for k, v in p.items()}
        motion = GESTURE_PROGRAMS[g](phase[rows], sub)
        offset[rows], rotvec[rows], curl[rows] = motion.offset, motion.rotvec, motion.curl
        base[rows] = BASE_ORIENTATIONS[g]

    # A person's style tilts the whole motion; the resting hand is tilted per video.
    # From here on arrays are time-last, (n, ..., t): numpy's inner loops then run over frames.
    style = rotation_matrices(p["style"])  # (n, 3, 3)
    offset = np.einsum("nij,ntj->nit", style, offset, optimize=True)
    rest = rotation_matrices(p["tilt"]) @ base  # (n, 3, 3)

    wrist = p["start"][:, :, None] + offset
    omega = 2.0 * np.pi * p["tremor_hz"][:, None, None] * time[None, None, :]
    wrist += p["tremor_m"][:, None, None] * np.sin(omega + p["tremor_phase"][:, :, None])
    for k in range(2):
        sway = 2.0 * np.pi * p["sway_hz"][:, k, None, None] * time[None, None, :]
        wrist += 0.5 * p["sway_m"][:, None, None] * np.sin(sway + p["sway_phase"][:, k][:, :, None])

    return _Kinematics(
        wrist, rotvec.transpose(0, 2, 1), rest, np.clip(curl.transpose(0, 2, 1), 0.0, 1.0), p["hand_scale"],
        p["handedness"], p.get("finger_bones"), p.get("palm_bones"),
    )


def _persons_rng(seed: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(0,)))


def _chunk_rng(seed: int, chunk: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(1, chunk)))


def iter_chunks(
    cfg: GeneratorConfig, *, seed: int, gestures: Sequence[str] = DEFAULT_GESTURES,
    chunks: Sequence[int] | None = None,
) -> Iterator[tuple[pd.DataFrame, np.ndarray]]:
    """Yield ``(meta, landmarks)`` per chunk, in plan order (or for the given chunk indices)."""
    gestures = list(gestures)
    cfg.validate(gestures)
    plan = plan_videos(cfg, gestures)
    persons = sample_persons(cfg.persons, int(plan["person_index"].max()) + 1, _persons_rng(seed))
    total = -(-len(plan) // cfg.chunk_size)
    for c in range(total) if chunks is None else chunks:
        part = plan.iloc[c * cfg.chunk_size : (c + 1) * cfg.chunk_size]
        yield part[list(META_COLUMNS)].reset_index(drop=True), _chunk_landmarks(
            part, persons, cfg, _chunk_rng(seed, c)
        )


def _chunk_job(args) -> tuple[pd.DataFrame, np.ndarray]:
    cfg, seed, gestures, chunk = args
    return next(iter_chunks(cfg, seed=seed, gestures=gestures, chunks=[chunk]))


def n_chunks(cfg: GeneratorConfig, gestures: Sequence[str] = DEFAULT_GESTURES) -> int:
    """Number of random streams / batches the dataset of ``cfg`` is generated in."""
    return -(-len(plan_videos(cfg, list(gestures))) // cfg.chunk_size)


def generate(cfg: GeneratorConfig, *, seed: int, gestures: Sequence[str] = DEFAULT_GESTURES, workers: int = 1,
             progress: Callable[[int], None] | None = None) -> LandmarkSet:
    """Generate the whole dataset in memory.

    Parameters
    ----------
    cfg : GeneratorConfig
    seed : int
    gestures : sequence of str
        Gesture vocabulary, in plan order.
    workers : int
        Processes generating chunks in parallel; the output does not depend on it.
    progress : callable, optional
        Called with the number of videos finished after every chunk.

    Returns
    -------
    LandmarkSet
        ``landmarks`` of shape ``(n_videos, cfg.n_frames, 21, 3)`` in metres (camera frame:
        x right, y down, z away from the camera), NaN for dropouts.
    """
    gestures = list(gestures)
    if workers < 1:
        raise ConfigError(f"workers must be >= 1, got {workers}")
    if workers == 1:
        chunks = iter_chunks(cfg, seed=seed, gestures=gestures)
        pool = None
    else:
        from concurrent.futures import ProcessPoolExecutor

        cfg.validate(gestures)
        jobs = [(cfg, seed, gestures, c) for c in range(n_chunks(cfg, gestures))]
        pool = ProcessPoolExecutor(max_workers=workers)
        chunks = pool.map(_chunk_job, jobs)  # map keeps chunk order
    parts = []
    try:
        for part in chunks:
            parts.append(part)
            if progress is not None:
                progress(len(part[0]))
    finally:
        if pool is not None:
            pool.shutdown()
    metas, arrays = zip(*parts)
    return LandmarkSet(
        np.concatenate(arrays), pd.concat(metas, ignore_index=True), fps=cfg.fps, source="synthetic"
    )


def generate_features(
    cfg: GeneratorConfig,
    featurize: Callable[[np.ndarray], np.ndarray],
    *,
    seed: int,
    gestures: Sequence[str] = DEFAULT_GESTURES,
    progress: Callable[[int], None] | None = None,
) -> tuple[np.ndarray, pd.DataFrame]:
    """Generate chunk by chunk and keep only ``featurize(landmarks)`` of each chunk.

    Memory stays bounded by one chunk of frames however many videos are generated.
    ``progress`` is called with the number of videos finished after every chunk.
    """
    feats, metas = [], []
    for meta, landmarks in iter_chunks(cfg, seed=seed, gestures=gestures):
        feats.append(featurize(landmarks))
        metas.append(meta)
        if progress is not None:
            progress(len(meta))
    return np.concatenate(feats), pd.concat(metas, ignore_index=True)


def generate_variance_features(cfg: GeneratorConfig, *, seed: int, gestures: Sequence[str] = DEFAULT_GESTURES,
                               min_valid_frames: int = 2, progress: Callable[[int], None] | None = None,
                               ) -> tuple[np.ndarray, pd.DataFrame]:
    """The paper's variance features ``(n_videos, 21, 3)`` of the dataset of ``cfg``, streamed.

    The features of ``landmark_features(generate(cfg, seed=seed).landmarks)`` (the same random
    draws; equal to 1e-9 relative, rounding and summation order aside), computed by a compiled
    kernel that never materialises the frames (:mod:`repro.synth.fused`): about 2x faster and
    flat in memory. Configurations with outlier frames take the numpy path.

    Raises
    ------
    DataError
        If a landmark of a video was seen in fewer than ``min_valid_frames`` frames.
    """
    from repro.errors import DataError
    from repro.synth.fused import chunk_variance_features

    if cfg.difficulty * cfg.sensor.outlier_prob > 0:
        from repro.features import landmark_features

        return generate_features(
            cfg, lambda x: landmark_features(x, min_valid_frames=min_valid_frames), seed=seed,
            gestures=gestures, progress=progress,
        )
    gestures = list(gestures)
    cfg.validate(gestures)
    plan = plan_videos(cfg, gestures)
    persons = sample_persons(cfg.persons, int(plan["person_index"].max()) + 1, _persons_rng(seed))
    # Filled in place: the working memory is one chunk, whatever the number of videos.
    features = np.empty((len(plan), 21, 3))
    for c in range(-(-len(plan) // cfg.chunk_size)):
        lo, hi = c * cfg.chunk_size, min((c + 1) * cfg.chunk_size, len(plan))
        part = plan.iloc[lo:hi]
        rng = _chunk_rng(seed, c)
        kin = _chunk_kinematics(part, persons, cfg, rng)
        features[lo:hi], counts = chunk_variance_features(kin, cfg.sensor, cfg.difficulty, rng)
        short = np.argwhere(counts < min_valid_frames)
        if short.size:
            v, l = short[0]
            raise DataError(
                f"video '{part['video_id'].iloc[v]}': landmark {l} has {int(counts[v, l])} valid frame(s), "
                f"fewer than {min_valid_frames}; lower the dropout probabilities or difficulty"
            )
        if progress is not None:
            progress(hi - lo)
    return features, plan[list(META_COLUMNS)].reset_index(drop=True)
