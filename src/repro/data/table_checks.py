"""Column checks of a landmark table being read: each raises a one-line :class:`DataError`
naming the file, the column and the first offending line (or row, for Parquet) and video."""
from __future__ import annotations

import numpy as np
import pandas as pd

from repro.data.schema import MAX_ABS_COORDINATE
from repro.errors import DataError

__all__ = ["where", "first_bad", "integer_column", "coordinate_column", "checked_frame_count"]


def where(i: int, df: pd.DataFrame, offset: int) -> str:
    """``line N, video 'v'`` of row ``i`` (``row i`` for formats without lines)."""
    where = f"line {i + offset}" if offset else f"row {i}"
    video = df["video_id"].iloc[i] if "video_id" in df.columns else None
    return where + (f", video '{video}'" if video is not None and not pd.isna(video) else "")


def first_bad(mask: np.ndarray, df: pd.DataFrame, column: str, offset: int) -> str:
    i = int(np.flatnonzero(mask)[0])
    value = df[column].iloc[i]
    value = value.item() if isinstance(value, np.generic) else value  # 300000, not np.int64(300000)
    return f"{int(mask.sum())} bad value(s), first {value!r} at {where(i, df, offset)}"


def integer_column(df, column, source, offset, low, high, hint=""):
    raw = df[column]
    num = pd.to_numeric(raw, errors="coerce").to_numpy(dtype=float)
    bad = ~np.isfinite(num) | (num != np.round(num))
    if bad.any():
        raise DataError(
            f"expected integers; {first_bad(bad, df, column, offset)}", source=source, field=column
        )
    out_of_range = (num < low) | ((num > high) if high is not None else False)
    if np.any(out_of_range):
        span = f"{low}-{high}" if high is not None else f">= {low}"
        raise DataError(
            f"expected values {span}; {first_bad(np.asarray(out_of_range), df, column, offset)}{hint}",
            source=source,
            field=column,
        )
    return num.astype(np.int64)


def coordinate_column(df, column, source, offset):
    raw = df[column]
    num = pd.to_numeric(raw, errors="coerce").to_numpy(dtype=float)
    not_numeric = np.isnan(num) & raw.notna().to_numpy()
    if not_numeric.any():
        raise DataError(
            f"expected numbers in metres (empty or NaN for a missing detection); "
            f"{first_bad(not_numeric, df, column, offset)}",
            source=source,
            field=column,
        )
    infinite = np.isinf(num)
    if infinite.any():
        raise DataError(
            f"expected finite values (NaN for missing); {first_bad(infinite, df, column, offset)}",
            source=source,
            field=column,
        )
    huge = np.abs(num) > MAX_ABS_COORDINATE
    if huge.any():
        raise DataError(
            f"expected camera-frame coordinates within +-{MAX_ABS_COORDINATE:g} (metres); "
            f"{first_bad(huge, df, column, offset)}",
            source=source,
            field=column,
        )
    return num


def checked_frame_count(frame, video_codes, video_ids, df, source, offset, ratio) -> int:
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
            f"{where(int(np.argmax(frame)), df, offset)}) but the table has {distinct} distinct "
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
