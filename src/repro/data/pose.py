"""Real hand-landmark sequences from ``.pose`` files (pose-format) as a :class:`LandmarkSet`.

A ``.pose`` file (https://github.com/sign-language-processing/pose) holds the points of one
or more MediaPipe Holistic components per frame with a confidence each; a hand is the
component ``RIGHT_HAND_LANDMARKS`` or ``LEFT_HAND_LANDMARKS`` (21 points in MediaPipe order,
the project's :data:`~repro.data.schema.LANDMARK_NAMES`). A point of confidence 0 was not
detected and becomes NaN, so a missing hand is a dropout exactly as in the synthetic data.

Clips differ in length; in the :class:`LandmarkSet` they are padded with NaN to the longest,
and the metadata keep each clip's own ``n_frames`` and ``fps`` (plus ``language`` and
``letter`` from ``index.csv``) so that per-sequence statistics (:mod:`repro.realism.statistics`) see only
the recorded frames. Coordinates are whatever the file holds (the fingerspelling lexicon:
shoulder-width units, z effectively flat); statistics that compare with the synthetic hand
are made scale-free by dividing by the hand's size.
"""
from __future__ import annotations

import csv
import os
from pathlib import Path
from typing import Iterable

import numpy as np
import pandas as pd

from repro.data.schema import N_LANDMARKS
from repro.data.table import META_COLUMNS, LandmarkSet, write_table
from repro.errors import DataError, OptionalDependencyError

__all__ = ["HAND_COMPONENTS", "POSE_META_COLUMNS", "read_pose", "write_pose_table"]

HAND_COMPONENTS: dict[str, str] = {"right": "RIGHT_HAND_LANDMARKS", "left": "LEFT_HAND_LANDMARKS"}
"""Hand name -> pose-format component of MediaPipe Holistic."""

POSE_META_COLUMNS: tuple[str, ...] = (*META_COLUMNS, "language", "letter", "n_frames", "fps", "path")
"""Metadata of an imported ``.pose`` set: the landmark table's columns, then per clip its sign
language and letter (``index.csv``), its own length and frame rate, and its file."""

INDEX_FILE = "index.csv"


def _pose_class():
    try:
        from pose_format import Pose
    except ImportError as exc:  # pragma: no cover - pose-format is in the lock file
        raise OptionalDependencyError(
            "reading .pose files needs pose-format: .venv/bin/pip install pose-format"
        ) from exc
    return Pose


def _read_index(root: Path) -> dict[str, tuple[str, str]]:
    """``relative path -> (language, letter)`` from ``root/index.csv`` (first row per path)."""
    index = root / INDEX_FILE
    if not index.exists():
        return {}
    try:
        with open(index, newline="") as fh:
            rows = list(csv.DictReader(fh))
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise DataError(f"not a readable CSV file ({exc})", source=str(index)) from exc
    needed = ("path", "signed_language", "words")
    if rows and any(c not in rows[0] for c in needed):
        raise DataError(f"expected columns {list(needed)}, got {list(rows[0])}", source=str(index))
    labels: dict[str, tuple[str, str]] = {}
    for row in rows:
        # create_index.py copies ASL rows under another language code; the folder is the truth.
        labels.setdefault(row["path"], (row["signed_language"], row["words"]))
    return labels


def _hand_points(path: Path, hand: str) -> tuple[np.ndarray, float]:
    """``(frames, 21, 3)`` coordinates (NaN where confidence is 0) and the clip's fps."""
    Pose = _pose_class()
    try:
        pose = Pose.read(path.read_bytes())
    except OSError as exc:
        raise DataError(f"cannot read file ({exc})", source=str(path)) from exc
    except Exception as exc:  # pose-format raises struct/Value/Index errors for a bad file
        raise DataError(f"not a readable .pose file ({type(exc).__name__}: {exc})", source=str(path)) from exc
    component = HAND_COMPONENTS[hand]
    offset = 0
    for c in pose.header.components:
        if c.name == component:
            break
        offset += len(c.points)
    else:
        names = [c.name for c in pose.header.components]
        raise DataError(
            f"no component {component} (hand={hand!r}); the file has {names}", source=str(path)
        )
    if len(c.points) != N_LANDMARKS:
        raise DataError(f"{component} has {len(c.points)} points, expected {N_LANDMARKS}", source=str(path))
    data = np.asarray(pose.body.data.data, dtype=np.float64)
    conf = np.asarray(pose.body.confidence, dtype=np.float64)
    if data.ndim != 4 or data.shape[0] == 0:
        raise DataError(f"expected (frames, people, points, dims) with frames >= 1, got {data.shape}", source=str(path))
    xyz = np.full((data.shape[0], N_LANDMARKS, 3), np.nan)
    dims = min(3, data.shape[3])
    # First person only: the lexicon has one signer per clip.
    xyz[:, :, :dims] = data[:, 0, offset : offset + N_LANDMARKS, :dims]
    seen = conf[:, 0, offset : offset + N_LANDMARKS] > 0
    xyz[~seen] = np.nan
    if dims < 3:
        xyz[seen, 2] = 0.0
    fps = float(pose.body.fps)
    if not np.isfinite(fps) or fps <= 0:
        raise DataError(f"frame rate {fps} is not positive", source=str(path))
    return xyz, fps


def _pose_files(path: Path) -> tuple[Path, list[Path]]:
    if not path.exists():
        raise DataError("no such file or directory", source=str(path))
    if path.is_dir():
        files = sorted(path.rglob("*.pose"))
        if not files:
            raise DataError("directory holds no .pose files", source=str(path))
        return path, files
    if path.suffix != ".pose":
        raise DataError("expected a .pose file or a directory of them", source=str(path))
    return path.parent, [path]


def read_pose(
    path: str | os.PathLike,
    *,
    hand: str = "right",
    languages: Iterable[str] | None = None,
    letters: Iterable[str] | None = None,
    min_valid_frames: int = 2,
    skip_missing_hand: bool = False,
) -> LandmarkSet:
    """Read one ``.pose`` file or every ``.pose`` file under a directory.

    Parameters
    ----------
    path : path-like
        A ``.pose`` file, or a directory searched recursively (the fingerspelling lexicon:
        ``<language>/<clip>.pose`` with ``index.csv`` at the top).
    hand : {"right", "left"}
        Which hand's 21 landmarks to read.
    languages, letters : iterable of str, optional
        Keep only clips of these sign languages / letters (from ``index.csv``).
    min_valid_frames : int
        A clip in which the hand is complete in fewer frames is an error (or skipped).
    skip_missing_hand : bool
        Drop such clips instead of raising (their paths are in ``LandmarkSet.source``'s log
        line, see Returns); e.g. ``hand="right"`` over the lexicon, where Irish (``ise``)
        signers use the left hand.

    Returns
    -------
    LandmarkSet
        ``landmarks`` of shape ``(n_clips, max_frames, 21, 3)``, NaN for missing points and for
        the padding after a clip's end; ``meta`` with :data:`POSE_META_COLUMNS`: ``video_id`` =
        path relative to the root without suffix, ``person_id`` = language (the lexicon names no
        signer; a language's clips come from its own source), ``gesture`` = letter,
        ``split`` = ``"train"``. A file that ``index.csv`` does not list (or without an
        ``index.csv``) takes its folder's name as language and its file name as letter. ``fps`` is the median of the clips' frame rates.

    Raises
    ------
    DataError
        For a missing path, a directory without ``.pose`` files, an unreadable or corrupt file,
        a file without the chosen hand's component, an unknown hand name, a clip with too few
        frames with a complete hand, or filters that keep nothing.
    """
    if hand not in HAND_COMPONENTS:
        raise DataError(f"unknown hand {hand!r}; expected one of {sorted(HAND_COMPONENTS)}", field="hand")
    root_path = Path(path)
    root, files = _pose_files(root_path)
    labels = _read_index(root)
    keep_lang = None if languages is None else set(languages)
    keep_letter = None if letters is None else set(letters)

    clips, rows, skipped = [], [], []
    for file in files:
        rel = file.relative_to(root).as_posix()
        language, letter = labels.get(rel, (file.parent.name if file.parent != root else "unknown", file.stem))
        if (keep_lang is not None and language not in keep_lang) or (
            keep_letter is not None and letter not in keep_letter
        ):
            continue
        xyz, fps = _hand_points(file, hand)
        complete = int(np.isfinite(xyz).all(axis=(1, 2)).sum())
        if complete < min_valid_frames:
            if skip_missing_hand:
                skipped.append(rel)
                continue
            raise DataError(
                f"the {hand} hand is complete in {complete} of {len(xyz)} frames, fewer than "
                f"{min_valid_frames} (no hand?); choose the other hand or skip_missing_hand",
                source=str(file),
            )
        clips.append(xyz)
        rows.append((rel[: -len(".pose")], language, letter, "train", language, letter, len(xyz), fps, rel))
    if not clips:
        raise DataError(
            f"no clip left (languages={sorted(keep_lang) if keep_lang else 'all'}, "
            f"letters={sorted(keep_letter) if keep_letter else 'all'}, {len(skipped)} without the {hand} hand)",
            source=str(root_path),
        )
    longest = max(len(c) for c in clips)
    landmarks = np.full((len(clips), longest, N_LANDMARKS, 3), np.nan)
    for i, c in enumerate(clips):
        landmarks[i, : len(c)] = c
    meta = pd.DataFrame(rows, columns=list(POSE_META_COLUMNS)).astype(
        {c: object for c in ("video_id", "person_id", "gesture", "split", "language", "letter", "path")}
    )
    source = str(root_path) + (f" ({len(skipped)} clip(s) without the {hand} hand skipped)" if skipped else "")
    return LandmarkSet(landmarks, meta, fps=float(np.median(meta["fps"])), source=source)


def write_pose_table(path: str | os.PathLike, out: str | os.PathLike, **read_options) -> LandmarkSet:
    """Import ``.pose`` clips (:func:`read_pose`) and write them as the project's landmark table.

    The table (``.csv``, ``.csv.gz`` or ``.parquet`` by suffix) is what ``repro run
    data=landmarks data.path=OUT data.gestures=[...]`` reads: gesture = letter, person = sign
    language. Its ``split`` column is left out so that the table import makes its seeded,
    person- (here: language-) disjoint split. The padding after a clip's end is written as
    missing detections; the variance feature ignores those.

    Parameters
    ----------
    path : path-like
        A ``.pose`` file or a directory of them.
    out : path-like
        The table to write.
    **read_options
        Keyword arguments of :func:`read_pose` (``hand``, ``languages``, ``letters``,
        ``min_valid_frames``, ``skip_missing_hand``); ``skip_missing_hand`` defaults to true
        here, as ``data.skip_missing_hand`` does: a clip without the chosen hand is dropped.

    Returns
    -------
    LandmarkSet
        What was written.
    """
    data = read_pose(path, **{"skip_missing_hand": True, **read_options})
    write_table(data, out, with_split=False)
    return data
