"""The in-memory landmark table: :class:`LandmarkSet`, landmark clips of many videos plus one
metadata row per video.

Landmarks are one array of shape ``(n_videos, n_frames, 21, 3)`` (float64 metres, NaN where the
detector found nothing) plus a metadata frame with one row per video (:data:`META_COLUMNS`).
The file format around it is :mod:`repro.data.table`.
"""
from __future__ import annotations

import hashlib
from dataclasses import dataclass
from typing import Sequence

import numpy as np
import pandas as pd

from repro.data.schema import N_LANDMARKS
from repro.errors import DataError

__all__ = ["LandmarkSet", "META_COLUMNS"]

META_COLUMNS: tuple[str, ...] = ("video_id", "person_id", "gesture", "split")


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
