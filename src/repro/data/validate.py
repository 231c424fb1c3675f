"""The rules every landmark set satisfies, whatever its source: gesture vocabulary, detected
frames, splits holding every gesture, person-disjoint splits."""
from __future__ import annotations

from typing import Iterable, Sequence

import numpy as np
import pandas as pd

from repro.data.landmark_set import LandmarkSet
from repro.data.schema import SPLITS
from repro.errors import DataError

__all__ = ["check_gestures", "person_disjoint_split", "validate"]


def check_gestures(names: Iterable[str], vocabulary: Sequence[str], *, source: str) -> None:
    """Raise :class:`DataError` naming ``source`` and the vocabulary if a name is outside it.

    The one rule for every input path (tables, video sidecars, in-memory sets): a gesture the
    vocabulary lacks would otherwise become an extra class that the model happily predicts.
    """
    unknown = sorted(set(names) - set(vocabulary))
    if unknown:
        raise DataError(
            f"unknown gesture name(s) {unknown}; the vocabulary is {list(vocabulary)} "
            "(set data.gestures to change it)",
            source=source,
            field="gesture",
        )


def person_disjoint_split(meta: pd.DataFrame, fraction: float, seed: int, source: str) -> np.ndarray:
    """Seeded ``train``/``test`` labels per row of ``meta``, no person in both (the table
    import's rule for tables without a ``split`` column; also the ``.pose`` import's, where
    person = sign language)."""
    persons = np.array(sorted(meta["person_id"].unique()), dtype=object)
    if len(persons) < 2:
        raise DataError(
            "the table has no 'split' column and only one person, so no person-disjoint "
            "train/test split exists; add a 'split' column (train/test/people)",
            source=source,
        )
    if not 0.0 < fraction < 1.0:
        raise DataError(f"test_person_fraction must be in (0, 1), got {fraction}", source=source)
    rng = np.random.default_rng(seed)
    n_test = min(len(persons) - 1, max(1, int(round(fraction * len(persons)))))
    test = set(rng.permutation(persons)[:n_test])
    return np.where(meta["person_id"].isin(test), "test", "train").astype(object)


def validate(data: LandmarkSet, *, gestures: Iterable[str], min_valid_frames: int) -> list[str]:
    """Check the cross-video rules of a :class:`LandmarkSet`; return non-fatal warnings.

    Raises :class:`DataError` for a gesture outside ``gestures`` (it would become a class of
    its own), a video with fewer than ``min_valid_frames`` detected frames, a split that lacks
    one of the ``gestures``, or no training videos.
    """
    vocabulary = tuple(gestures)
    source = data.source
    check_gestures(data.meta["gesture"], vocabulary, source=source)
    counts = data.valid_frame_counts()
    short = np.flatnonzero(counts < min_valid_frames)
    if short.size:
        examples = ", ".join(
            f"'{data.meta['video_id'].iloc[i]}' ({counts[i]})" for i in short[:5]
        )
        raise DataError(
            f"{short.size} video(s) have fewer than {min_valid_frames} frames with a detected "
            f"hand: {examples}; lower data.min_valid_frames or drop them",
            source=source,
        )
    splits = data.meta["split"]
    if not (splits == "train").any():
        raise DataError("no videos in split 'train'; the model needs training videos", source=source)
    for name in [s for s in SPLITS if (splits == s).any()]:
        present = set(data.meta.loc[splits == name, "gesture"])
        lacking = [g for g in vocabulary if g not in present]
        if lacking:
            raise DataError(
                f"split '{name}' has no videos of gesture(s) {lacking}; every split needs all of "
                f"{list(vocabulary)}",
                source=source,
                field="split",
            )
    warnings = []
    train_persons = set(data.meta.loc[splits == "train", "person_id"])
    for name in ("test", "people"):
        overlap = train_persons & set(data.meta.loc[splits == name, "person_id"])
        if overlap:
            warnings.append(
                f"{source}: {len(overlap)} person(s) appear in both 'train' and '{name}' "
                f"(e.g. {sorted(overlap)[:3]}); '{name}' accuracy is then not person-independent"
            )
    return warnings
