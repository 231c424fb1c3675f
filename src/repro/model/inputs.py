"""Input validation of the mixture estimator: feature arrays (n_videos, n_landmarks, d)."""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from sklearn.utils.validation import check_array

from repro.errors import DataError

__all__ = ["check_features"]


def check_features(X, *, name: str = "X") -> np.ndarray:
    """Validate features: (n_videos, n_landmarks, d), or (n_samples, d) read as one landmark
    per sample (generic tabular data). NaN/inf are errors, not metrics.

    Raises :class:`DataError` (a ``ValueError``) with scikit-learn's own wording for sparse,
    complex, non-numeric or empty input, so the estimator checks recognise it.
    """
    if sp.issparse(X):
        raise DataError(f"{name}: sparse input is not supported; pass a dense array of "
                        "shape (n_videos, n_landmarks, n_features)")
    try:
        X = check_array(X, allow_nd=True, dtype=np.float64, ensure_all_finite=False, input_name=name)
    except ValueError as exc:
        raise DataError(str(exc)) from exc
    if X.ndim == 2:
        X = X[:, None, :]
    if X.ndim != 3:
        raise DataError(
            f"{name} must have shape (n_videos, n_landmarks, n_features) -- e.g. (n, 21, 3) "
            f"variance features -- got shape {X.shape}; use make_pipeline(VarianceFeatures(), ...) "
            "for raw landmark clips"
        )
    bad = ~np.isfinite(X)
    if bad.any():
        video = int(np.flatnonzero(bad.any(axis=(1, 2)))[0])
        raise DataError(
            f"{name} contains {int(bad.sum())} NaN/inf feature value(s) (first in video index "
            f"{video}); features must be finite -- check the landmark data for landmarks never detected"
        )
    return X
