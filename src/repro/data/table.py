"""The landmark table's file format: the long table (one row per video, frame and landmark) on
disk and a :class:`~repro.data.landmark_set.LandmarkSet` in memory, read and written.

On disk, see :data:`repro.data.schema.TABLE_COLUMNS`, as CSV (optionally gzipped) or Parquet.
Any table that follows the format can be imported, whoever produced it. Reading validates
everything a later stage relies on (:mod:`repro.data.table_checks` per column,
:mod:`repro.data.validate` across videos) and raises :class:`~repro.errors.DataError` naming
the file, the column and the first offending line, so a bad file never reaches numpy.

``LandmarkSet`` and ``META_COLUMNS`` are re-exported: most callers import the table type from here.
"""
from __future__ import annotations

import gzip
import os
from pathlib import Path
from typing import Iterable

import numpy as np
import pandas as pd

from repro.store.atomic import atomic_path
from repro.data.landmark_set import META_COLUMNS, LandmarkSet
from repro.data.schema import (
    DEFAULT_GESTURES,
    MAX_FRAME_RATIO,
    MAX_FRAMES,
    N_LANDMARKS,
    OPTIONAL_COLUMNS,
    SPLITS,
    TABLE_COLUMNS,
)
from repro.data.table_checks import checked_frame_count, coordinate_column, first_bad, integer_column
from repro.data.validate import check_gestures, person_disjoint_split, validate
from repro.errors import ConfigError, DataError, OptionalDependencyError
from repro.store.table_files import csv_text, read_parquet, unescape_frame, write_parquet

__all__ = ["LandmarkSet", "META_COLUMNS", "TABLE_FORMATS", "read_table", "write_table", "to_long"]

TABLE_FORMATS: tuple[str, ...] = ("csv", "csv.gz", "parquet")
"""File formats of the long table, named by the file's suffix."""

_STRING_COLUMNS = META_COLUMNS
_COORDS = ("x", "y", "z")
# Spellings of a missing coordinate. Only coordinates can be missing: ids are read as plain
# strings, so a person called 'NA' or a video called 'null' keeps its name.
_MISSING_COORDINATE = ("", "NaN", "nan", "NAN", "-NaN", "-nan", "NA", "N/A", "n/a", "null", "NULL", "None")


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
    CSV ids that a spreadsheet would take for formulas are escaped (:mod:`repro.store.table_files`;
    :func:`read_table` reads them back as written); Parquet pages carry checksums.
    """
    path = Path(path)
    fmt = _format_of(path)
    long = to_long(data, with_split=with_split)
    with atomic_path(path) as tmp:
        if fmt == "parquet":
            _require_pyarrow(path)
            write_parquet(long, tmp)
        else:
            # repr-precision floats: reading back gives bit-identical arrays.
            text = csv_text(long, na_rep="")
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
        return read_parquet(path), 0  # page checksums verified: a file written over is refused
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
    if _format_of(path) != "parquet":  # CSV ids escaped against spreadsheet formulas (repro.store.table_files)
        unescape_frame(df, _STRING_COLUMNS)
    for column in _STRING_COLUMNS:
        if column == "split" and not has_split:
            continue
        values = df[column].astype("string")
        blank = (values.isna() | (values.str.strip() == "")).to_numpy()
        if blank.any():
            raise DataError(
                f"expected a non-empty name; {first_bad(blank, df, column, offset)}",
                source=source,
                field=column,
            )
        df[column] = values.str.strip()

    frame = integer_column(
        df, "frame", source, offset, 0, int(max_frames) - 1,
        hint=f" (the cap on a clip's length is max_frames={int(max_frames)})",
    )
    landmark = integer_column(df, "landmark", source, offset, 0, N_LANDMARKS - 1)
    xyz = np.stack([coordinate_column(df, c, source, offset) for c in _COORDS], axis=1)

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

    n_frames = checked_frame_count(frame, video_codes, video_ids, df, source, offset, max_frame_ratio)
    landmarks = np.full((len(video_ids), n_frames, N_LANDMARKS, 3), np.nan)
    landmarks[video_codes, frame, landmark] = xyz

    if not has_split:
        meta["split"] = person_disjoint_split(meta, test_person_fraction, split_seed, source)
    meta = meta.loc[:, list(META_COLUMNS)]
    data = LandmarkSet(landmarks, meta, fps=float(fps), source=source)
    validate(data, gestures=vocabulary, min_valid_frames=min_valid_frames)
    return data
