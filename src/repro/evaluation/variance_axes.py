"""Which axes a gesture's motion lies along: the share of each axis in the landmark variance.

The paper describes each gesture by its dominant directions (Fig. 4: wave x-y, pick y, stack
x-y-z, push z; Fig. 6, x and y only). For one video, the share of axis ``a`` is the variance
summed over its landmarks along ``a`` divided by the variance summed over landmarks and axes;
a gesture's share is the mean over its videos (each video weighs the same). The claims'
``dominant_axes`` rule (:mod:`repro.claims`) reads the metrics this module names.

Shares are computed on the *raw* variance features (before normalisation): a z-score per
coordinate would rescale every axis to unit spread and erase exactly what is measured.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

from repro.errors import DataError

__all__ = ["AXES", "axis_share_key", "axis_shares", "axis_share_metrics"]

AXES = ("x", "y", "z")


def axis_share_key(prefix: str, gesture: str, axis: str) -> str:
    """Metric name of one share: ``<prefix>_<gesture>_<axis>``, e.g. ``axis_share_train_push_z``."""
    return f"{prefix}_{gesture}_{axis}"


def axis_shares(features: np.ndarray, gestures: Sequence[str]) -> dict[str, dict[str, float | None]]:
    """Mean share of each axis in the variance of each gesture's videos.

    Parameters
    ----------
    features : ndarray of shape (n_videos, n_landmarks, 3)
        Raw per-landmark variances along x, y, z (not normalised).
    gestures : sequence of str, length n_videos
        Gesture of each video.

    Returns
    -------
    dict
        ``{gesture: {axis: share}}``; shares of a gesture sum to 1. ``None`` for a gesture
        whose every video has zero variance (no motion: the share is undefined). Videos with
        zero variance are left out of their gesture's mean.

    Raises
    ------
    DataError
        Wrong shape, a label count that does not match, or negative / non-finite variances.
    """
    X = np.asarray(features, dtype=float)
    labels = np.asarray(gestures)
    if X.ndim != 3 or X.shape[2] != len(AXES):
        raise DataError(f"features must have shape (n_videos, n_landmarks, 3), got {X.shape}")
    if labels.shape != (X.shape[0],):
        raise DataError(f"gestures must have one label per video ({X.shape[0]}), got shape {labels.shape}")
    if not np.all(np.isfinite(X)) or np.any(X < 0):
        raise DataError("features must be finite, non-negative variances (the raw variance features, "
                        "not normalised ones)")
    per_axis = X.sum(axis=1)  # (n_videos, 3)
    total = per_axis.sum(axis=1)
    moving = total > 0
    out: dict[str, dict[str, float | None]] = {}
    for g in sorted(set(labels.tolist())):
        mask = (labels == g) & moving
        if not mask.any():
            out[str(g)] = {a: None for a in AXES}
            continue
        share = (per_axis[mask] / total[mask, None]).mean(axis=0)
        out[str(g)] = {a: float(s) for a, s in zip(AXES, share)}
    return out


def axis_share_metrics(
    features: np.ndarray, gestures: Sequence[str], *, prefix: str = "axis_share"
) -> dict[str, float | None]:
    """:func:`axis_shares` flattened to metrics ``<prefix>_<gesture>_<axis>``.

    The claims read ``axis_share_train_*`` (Fig. 4: the training videos) and
    ``axis_share_test_*`` (Fig. 6: the test videos); pass ``prefix`` accordingly.
    """
    return {
        axis_share_key(prefix, g, a): v
        for g, shares in axis_shares(features, gestures).items()
        for a, v in shares.items()
    }
