"""The landmark table: the in-memory :class:`LandmarkSet`, and the long file format around it.

In memory, landmarks are one array of shape ``(n_videos, n_frames, 21, 3)`` (float64 metres,
NaN where the detector found nothing) plus a metadata frame with one row per video
(``video_id, person_id, gesture, split``). On disk they are a long table with one row per
(video, frame, landmark) -- see :data:`repro.data.schema.TABLE_COLUMNS` -- as CSV (optionally
gzipped) or Parquet. Any table that follows the format can be imported, whoever produced it.

Reading validates everything a later stage relies on and raises :class:`~repro.errors.DataError`
naming the file, the column and the first offending line, so a bad file never reaches numpy.
"""
from __future__ import annotations

import gzip
import hashlib
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Sequence

import numpy as np
import pandas as pd

from repro.atomic import atomic_path
from repro.data.schema import (
    DEFAULT_GESTURES,
    MAX_ABS_COORDINATE,
    MAX_FRAME_RATIO,
    MAX_FRAMES,
    N_LANDMARKS,
    OPTIONAL_COLUMNS,
    SPLITS,
    TABLE_COLUMNS,
)
from repro.errors import ConfigError, DataError, OptionalDependencyError

__all__ = ["LandmarkSet", "read_table", "write_table", "to_long", "check_gestures", "validate", "META_COLUMNS",
           "TABLE_FORMATS"]

TABLE_FORMATS: tuple[str, ...] = ("csv", "csv.gz", "parquet")
"""File formats of the long table, named by the file's suffix."""

META_COLUMNS: tuple[str, ...] = ("video_id", "person_id", "gesture", "split")
_STRING_COLUMNS = ("video_id", "person_id", "gesture", "split")
_COORDS = ("x", "y", "z")
# Spellings of a missing coordinate. Only coordinates can be missing: ids are read as plain
# strings, so a person called 'NA' or a video called 'null' keeps its name.
_MISSING_COORDINATE = ("", "NaN", "nan", "NAN", "-NaN", "-nan", "NA", "N/A", "n/a", "null", "NULL", "None")


@dataclass(frozen=True, eq=False)
class LandmarkSet:
    """Landmark clips of many videos and what is known about each video.

    Parameters
    ----------
    landmarks : ndarray of shape (n_videos, n_frames, 21, 3)
        Camera-frame coordinates in metres; NaN marks a missing detection.
    meta : DataFrame with n_videos rows
        Columns ``video_id, person_id, gesture, split`` (strings), row ``i`` describing
        ``landmarks[i]``.
    fps : float
        Frame rate of the clips.
    source : str
        Where the data came from (a path, or ``"synthetic"``); used in error messages.
    """

    landmarks: np.ndarray
    meta: pd.DataFrame
    fps: float = 30.0
    source: str = "<memory>"

    def __post_init__(self) -> None:
        arr = self.landmarks
        if arr.ndim != 4 or arr.shape[2:] != (N_LANDMARKS, 3):
            raise DataError(
                f"landmarks must have shape (n_videos, n_frames, {N_LANDMARKS}, 3), got {arr.shape}",
                source=self.source,
            )
        if len(self.meta) != arr.shape[0]:
            raise DataError(
                f"metadata has {len(self.meta)} rows for {arr.shape[0]} videos", source=self.source
            )
        missing = [c for c in META_COLUMNS if c not in self.meta.columns]
        if missing:
            raise DataError(f"metadata lacks columns {missing}", source=self.source)

    @property
    def n_videos(self) -> int:
        return int(self.landmarks.shape[0])

    @property
    def n_frames(self) -> int:
        return int(self.landmarks.shape[1])

    def select(self, mask: np.ndarray | Sequence[bool]) -> "LandmarkSet":
        """The videos where ``mask`` is true, in their original order."""
        mask = np.asarray(mask, dtype=bool)
        return LandmarkSet(
            self.landmarks[mask],
            self.meta.loc[mask].reset_index(drop=True),
            fps=self.fps,
            source=self.source,
        )

    def split(self, name: str) -> "LandmarkSet":
        """The videos of one split (``train``, ``test`` or ``people``)."""
        return self.select(self.meta["split"].to_numpy() == name)

    def valid_frame_counts(self) -> np.ndarray:
        """Per video, the number of frames in which at least one landmark was detected."""
        detected = np.isfinite(self.landmarks).all(axis=3).any(axis=2)
        return detected.sum(axis=1)

    def sha256(self) -> str:
        """Content hash of metadata and coordinates, independent of the file format.

        NaNs are canonicalised so that a NaN parsed from a file and a NaN produced by numpy
        hash alike.
        """
        h = hashlib.sha256()
        h.update(self.meta.loc[:, list(META_COLUMNS)].to_csv(index=False, lineterminator="\n").encode())
        h.update(str(self.landmarks.shape).encode())
        canon = np.where(np.isnan(self.landmarks), np.nan, self.landmarks)
        h.update(np.ascontiguousarray(canon, dtype="<f8").tobytes())
        return h.hexdigest()


# --------------------------------------------------------------------------- writing


def to_long(data: LandmarkSet, *, with_split: bool = True) -> pd.DataFrame:
    """The long table (one row per video, frame and landmark) of ``data``; without ``split``
    if ``with_split`` is false (the reader then makes its seeded person-disjoint split)."""
    n, t, l, _ = data.landmarks.shape
    video = np.repeat(np.arange(n), t * l)
    columns = [c for c in TABLE_COLUMNS if with_split or c != "split"]
    long = {c: data.meta[c].to_numpy()[video] for c in META_COLUMNS if c in columns}
    long["frame"] = np.tile(np.repeat(np.arange(t), l), n)
    long["landmark"] = np.tile(np.arange(l), n * t)
    flat = data.landmarks.reshape(-1, 3)
    for i, c in enumerate(_COORDS):
        long[c] = flat[:, i]
    return pd.DataFrame(long, columns=columns)


def _format_of(path: Path) -> str:
    name = path.name.lower()
    for fmt in sorted(TABLE_FORMATS, key=len, reverse=True):  # .csv.gz before .csv
        if name.endswith(f".{fmt}"):
            return fmt
    raise DataError(
        "unknown table format; expected a file name ending in "
        + ", ".join(f".{f}" for f in TABLE_FORMATS), source=str(path),
    )


def write_table(data: LandmarkSet, path: str | os.PathLike, *, with_split: bool = True) -> Path:
    """Write ``data`` as a long table; the format follows the suffix (.csv, .csv.gz, .parquet).
    ``with_split=False`` leaves out the optional ``split`` column.

    The file is written to a temporary name and renamed, so a crash never leaves a partial
    table under the final name. Gzip output has a zero timestamp, so equal data gives equal bytes.
    """
    path = Path(path)
    fmt = _format_of(path)
    long = to_long(data, with_split=with_split)
    with atomic_path(path) as tmp:
        if fmt == "parquet":
            _require_pyarrow(path)
            long.to_parquet(tmp, index=False)
        else:
            # repr-precision floats: reading back gives bit-identical arrays.
            text = long.to_csv(index=False, lineterminator="\n", na_rep="")
            if fmt == "csv.gz":
                with open(tmp, "wb") as raw, gzip.GzipFile(
                    fileobj=raw, mode="wb", compresslevel=6, mtime=0, filename=""
                ) as gz:
                    gz.write(text.encode())
            else:
                tmp.write_text(text)
    return path


def _require_pyarrow(path: Path) -> None:
    try:
        import pyarrow  # noqa: F401
    except ImportError as exc:  # pragma: no cover - pyarrow is in the lock file
        raise OptionalDependencyError(
            f"{path}: reading/writing Parquet needs pyarrow: .venv/bin/pip install pyarrow"
        ) from exc


# --------------------------------------------------------------------------- reading


def _load_frame(path: Path) -> tuple[pd.DataFrame, int]:
    """Raw table and the offset between a row index and its line number in the file."""
    if not path.exists():
        raise DataError("no such file", source=str(path))
    if path.is_dir():
        raise DataError("is a directory; expected a landmark table file", source=str(path))
    fmt = _format_of(path)
    if fmt == "parquet":
        _require_pyarrow(path)
        try:
            return pd.read_parquet(path), 0
        except Exception as exc:  # pyarrow raises many types for a bad file
            raise DataError(f"not a readable Parquet file ({exc})", source=str(path)) from exc
    try:
        df = pd.read_csv(
            path,
            dtype={c: "string" for c in _STRING_COLUMNS},
            compression="gzip" if fmt == "csv.gz" else None,
            skipinitialspace=True,
            keep_default_na=False,
            na_values={c: list(_MISSING_COORDINATE) for c in _COORDS},
        )
    except pd.errors.EmptyDataError as exc:
        raise DataError("file is empty; expected a header line and rows", source=str(path)) from exc
    except (pd.errors.ParserError, UnicodeDecodeError, EOFError, OSError, gzip.BadGzipFile) as exc:
        raise DataError(f"not a readable CSV table ({exc})", source=str(path)) from exc
    return df, 2  # line 1 is the header


def _where(i: int, df: pd.DataFrame, offset: int) -> str:
    """``line N, video 'v'`` of row ``i`` (``row i`` for formats without lines)."""
    where = f"line {i + offset}" if offset else f"row {i}"
    video = df["video_id"].iloc[i] if "video_id" in df.columns else None
    return where + (f", video '{video}'" if video is not None and not pd.isna(video) else "")


def _first_bad(mask: np.ndarray, df: pd.DataFrame, column: str, offset: int) -> str:
    i = int(np.flatnonzero(mask)[0])
    value = df[column].iloc[i]
    value = value.item() if isinstance(value, np.generic) else value  # 300000, not np.int64(300000)
    return f"{int(mask.sum())} bad value(s), first {value!r} at {_where(i, df, offset)}"


def _integer_column(df, column, source, offset, low, high, hint=""):
    raw = df[column]
    num = pd.to_numeric(raw, errors="coerce").to_numpy(dtype=float)
    bad = ~np.isfinite(num) | (num != np.round(num))
    if bad.any():
        raise DataError(
            f"expected integers; {_first_bad(bad, df, column, offset)}", source=source, field=column
        )
    out_of_range = (num < low) | ((num > high) if high is not None else False)
    if np.any(out_of_range):
        span = f"{low}-{high}" if high is not None else f">= {low}"
        raise DataError(
            f"expected values {span}; {_first_bad(np.asarray(out_of_range), df, column, offset)}{hint}",
            source=source,
            field=column,
        )
    return num.astype(np.int64)


def _coordinate_column(df, column, source, offset):
    raw = df[column]
    num = pd.to_numeric(raw, errors="coerce").to_numpy(dtype=float)
    not_numeric = np.isnan(num) & raw.notna().to_numpy()
    if not_numeric.any():
        raise DataError(
            f"expected numbers in metres (empty or NaN for a missing detection); "
            f"{_first_bad(not_numeric, df, column, offset)}",
            source=source,
            field=column,
        )
    infinite = np.isinf(num)
    if infinite.any():
        raise DataError(
            f"expected finite values (NaN for missing); {_first_bad(infinite, df, column, offset)}",
            source=source,
            field=column,
        )
    huge = np.abs(num) > MAX_ABS_COORDINATE
    if huge.any():
        raise DataError(
            f"expected camera-frame coordinates within +-{MAX_ABS_COORDINATE:g} (metres); "
            f"{_first_bad(huge, df, column, offset)}",
            source=source,
            field=column,
        )
    return num


def read_table(
    path: str | os.PathLike,
    *,
    gestures: Iterable[str] = DEFAULT_GESTURES,
    min_valid_frames: int = 2,
    fps: float = 30.0,
    test_person_fraction: float = 0.25,
    split_seed: int = 0,
    max_frames: int = MAX_FRAMES,
    max_frame_ratio: float = MAX_FRAME_RATIO,
) -> LandmarkSet:
    """Read and validate a long landmark table.

    Parameters
    ----------
    path : path-like
        ``.csv``, ``.csv.gz`` or ``.parquet`` file with columns
        ``video_id, person_id, gesture, split, frame, landmark, x, y, z`` (``split`` optional).
        Rows absent for a (video, frame, landmark) are treated as missing detections.
    gestures : iterable of str
        The gesture vocabulary; any other gesture name is an error.
    min_valid_frames : int
        A video with fewer frames in which the hand was detected is an error.
    fps : float
        Frame rate of the clips (the table does not carry it).
    test_person_fraction : float
        Without a ``split`` column, this fraction of persons (at least one) becomes ``test``,
        the rest ``train``: a seeded, person-disjoint split.
    split_seed : int
        Seed of that split.
    max_frames : int
        Hard cap on the clip length: a frame index ``>= max_frames`` is an error.
    max_frame_ratio : float
        Frame indices must be dense (see :data:`repro.data.schema.MAX_FRAME_RATIO`): the
        landmark array's (video, frame) slots at most ``max_frame_ratio`` times the pairs the
        file has rows for, which implies the largest frame is below ``max_frame_ratio`` times
        the number of distinct frames. So the memory a table takes is proportional to its rows,
        never to a value in it.

    Returns
    -------
    LandmarkSet
        Videos in order of first appearance in the file.

    Raises
    ------
    DataError
        For a missing, empty or unreadable file, missing or extra columns, wrong types,
        landmark indices outside 0-20, frame indices at or beyond ``max_frames`` or too sparse,
        coordinates beyond +-:data:`~repro.data.schema.MAX_ABS_COORDINATE`, duplicate rows,
        unknown gesture or split names,
        inconsistent per-video metadata, too few valid frames, or a split lacking a gesture.
    """
    path = Path(path)
    source = str(path)
    vocabulary = tuple(gestures)
    if isinstance(max_frames, bool) or not isinstance(max_frames, (int, np.integer)) or max_frames < 1:
        raise ConfigError(f"max_frames must be an integer >= 1, got {max_frames!r}")
    if not max_frame_ratio >= 1.0:
        raise ConfigError(f"max_frame_ratio must be >= 1, got {max_frame_ratio!r}")
    df, offset = _load_frame(path)

    columns = [str(c) for c in df.columns]
    required = [c for c in TABLE_COLUMNS if c not in OPTIONAL_COLUMNS]
    missing = [c for c in required if c not in columns]
    extra = [c for c in columns if c not in TABLE_COLUMNS]
    if missing or extra:
        parts = []
        if missing:
            parts.append(f"missing column(s) {missing}")
        if extra:
            parts.append(f"unexpected column(s) {extra}")
        raise DataError(
            "; ".join(parts) + f"; expected exactly {list(TABLE_COLUMNS)} ('split' optional)",
            source=source,
        )
    if len(df) == 0:
        raise DataError("table has a header but no rows", source=source)

    has_split = "split" in df.columns
    for column in _STRING_COLUMNS:
        if column == "split" and not has_split:
            continue
        values = df[column].astype("string")
        blank = (values.isna() | (values.str.strip() == "")).to_numpy()
        if blank.any():
            raise DataError(
                f"expected a non-empty name; {_first_bad(blank, df, column, offset)}",
                source=source,
                field=column,
            )
        df[column] = values.str.strip()

    frame = _integer_column(
        df, "frame", source, offset, 0, int(max_frames) - 1,
        hint=f" (the cap on a clip's length is max_frames={int(max_frames)})",
    )
    landmark = _integer_column(df, "landmark", source, offset, 0, N_LANDMARKS - 1)
    xyz = np.stack([_coordinate_column(df, c, source, offset) for c in _COORDS], axis=1)

    check_gestures(df["gesture"], vocabulary, source=source)
    if has_split:
        bad_split = sorted(set(df["split"].unique()) - set(SPLITS))
        if bad_split:
            raise DataError(
                f"unknown split name(s) {bad_split}; expected {list(SPLITS)}", source=source, field="split"
            )

    dup = pd.DataFrame({"v": df["video_id"].to_numpy(), "f": frame, "l": landmark}).duplicated().to_numpy()
    if dup.any():
        i = int(np.flatnonzero(dup)[0])
        where = f"line {i + offset}" if offset else f"row {i}"
        raise DataError(
            f"duplicate row for video '{df['video_id'].iloc[i]}', frame {frame[i]}, landmark "
            f"{landmark[i]} at {where} ({int(dup.sum())} duplicate(s)); each (video_id, frame, "
            "landmark) must appear once",
            source=source,
        )

    video_codes, video_ids = pd.factorize(df["video_id"], sort=False)
    meta_cols = [c for c in META_COLUMNS[1:] if c in df.columns]
    per_video = df[meta_cols].groupby(video_codes, sort=True)
    for column in meta_cols:
        counts = per_video[column].nunique()
        if (counts > 1).any():
            vid = video_ids[int(counts.index[counts.to_numpy() > 1][0])]
            values = sorted(df.loc[df["video_id"] == vid, column].unique())
            raise DataError(
                f"video '{vid}' has several values {values}; expected one per video",
                source=source,
                field=column,
            )
    meta = per_video.first().reset_index(drop=True)
    meta.insert(0, "video_id", np.asarray(video_ids, dtype=object))
    meta = meta.astype(object)

    n_frames = _checked_frame_count(frame, video_codes, video_ids, df, source, offset, max_frame_ratio)
    landmarks = np.full((len(video_ids), n_frames, N_LANDMARKS, 3), np.nan)
    landmarks[video_codes, frame, landmark] = xyz

    if not has_split:
        meta["split"] = person_disjoint_split(meta, test_person_fraction, split_seed, source)
    meta = meta.loc[:, list(META_COLUMNS)]
    data = LandmarkSet(landmarks, meta, fps=float(fps), source=source)
    validate(data, gestures=vocabulary, min_valid_frames=min_valid_frames)
    return data


def _checked_frame_count(frame, video_codes, video_ids, df, source, offset, ratio) -> int:
    """Frames per clip of the dense landmark array, after checking that the file fills it.

    The array has ``n_videos x n_frames`` (video, frame) slots; at most ``ratio`` times the
    pairs the file holds rows for are allowed. That bounds memory by the rows of the file, and
    implies the largest frame is below ``ratio`` x the distinct frames. Raises
    :class:`DataError` (naming the offending line or video) before anything of a size taken
    from a value in the file is allocated.
    """
    n_frames = int(frame.max()) + 1
    filled = np.unique(video_codes.astype(np.int64) * n_frames + frame)  # (video, frame) pairs
    slots = len(video_ids) * n_frames
    if slots <= ratio * filled.size:
        return n_frames
    distinct = int(np.unique(frame).size)
    if n_frames > ratio * distinct:  # one index far beyond the others
        raise DataError(
            f"frame indices are too sparse: the largest is {n_frames - 1} (at "
            f"{_where(int(np.argmax(frame)), df, offset)}) but the table has {distinct} distinct "
            f"frame(s); frames are numbered 0, 1, 2, ... per video, so the largest must be below "
            f"{ratio:g} x the distinct frames ({int(ratio * distinct)})",
            source=source,
            field="frame",
        )
    per_video = np.bincount(filled // n_frames, minlength=len(video_ids))
    worst = int(np.argmin(per_video))
    raise DataError(
        f"frame indices are too sparse: {len(video_ids)} video(s) x {n_frames} frames would be "
        f"{slots} (video, frame) slots for the {filled.size} the file fills (at most {ratio:g} x "
        f"as many are allowed); e.g. video '{video_ids[worst]}' has rows for {per_video[worst]} "
        "frame(s)",
        source=source,
        field="frame",
    )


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
