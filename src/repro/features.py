"""Per-landmark clip features and their normalisation.

The paper's feature (Sec. III-C-1): for each of the 21 landmarks, the variance of x, y and z
over the frames of the video -- a (21, 3) matrix per video. Missing detections (NaN) are
left out of each landmark's statistics. Alternatives for ablations:

``std``       square root of the variance;
``range``     max - min over the frames;
``velocity``  mean absolute frame-to-frame change, per second;
``temporal``  per time segment, the mean offset from the clip's mean position: unlike the
              others this depends on the order of the frames (a time-reversed clip differs).

Variance is the population variance (ddof = 0, as ``numpy.var``). Features are normalised with
statistics fitted on the training points only and applied unchanged to every other split
("normalised as per the training model", Algorithm 2).
"""
from __future__ import annotations

from typing import Sequence

import numpy as np
from sklearn.base import BaseEstimator, TransformerMixin

from repro.data.schema import LANDMARK_NAMES, N_LANDMARKS
from repro.errors import ConfigError, DataError
from repro.feature_options import FEATURE_KINDS, NORMALISATIONS, Z_REFERENCES

__all__ = [
    "FEATURE_KINDS",
    "Z_REFERENCES",
    "NORMALISATIONS",
    "landmark_features",
    "wrist_relative",
    "feature_names",
    "VarianceFeatures",
    "PointNormaliser",
]


def wrist_relative(landmarks: np.ndarray) -> np.ndarray:
    """z relative to the wrist, as MediaPipe reports it (the wrist's own z becomes 0).

    Motion along the optical axis -- the paper's push -- then disappears from z.
    """
    out = np.array(landmarks, dtype=float, copy=True)
    out[..., 2] -= landmarks[..., :1, 2]
    return out


def feature_names(kind: str, n_segments: int = 3) -> list[str]:
    """Names of the per-landmark feature columns, e.g. ``['f_x', 'f_y', 'f_z']``."""
    if kind == "temporal":
        return [f"f_{a}_s{s}" for s in range(n_segments) for a in "xyz"]
    return ["f_x", "f_y", "f_z"]


def _validate_landmarks(
    landmarks, *, min_valid_frames: int, video_ids, source
) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray] | None]:
    """The landmarks as float64, and ``(finite mask, per-coordinate valid-frame counts)``
    -- or None when nothing is missing (the fast path)."""
    arr = np.asarray(landmarks, dtype=float)
    if arr.ndim != 4 or arr.shape[2:] != (N_LANDMARKS, 3):
        raise DataError(
            f"landmarks must have shape (n_videos, n_frames, {N_LANDMARKS}, 3), got {arr.shape}",
            source=source,
        )
    if arr.shape[1] < 2:
        raise DataError(f"clips need at least 2 frames, got {arr.shape[1]}", source=source)
    finite = np.isfinite(arr)
    if finite.all() and arr.shape[1] >= min_valid_frames:
        return arr, None
    if np.isinf(arr).any():
        raise DataError("landmarks contain infinite values; use NaN for a missing detection", source=source)
    count = np.count_nonzero(finite, axis=1)  # (n, 21, 3) frames in which each coordinate was seen
    valid = count.min(axis=2)
    short = valid < min_valid_frames
    if short.any():
        v, l = np.argwhere(short)[0]
        name = video_ids[v] if video_ids is not None else f"index {v}"
        raise DataError(
            f"video '{name}': landmark {l} ({LANDMARK_NAMES[l]}) has {valid[v, l]} valid frame(s), "
            f"fewer than features.min_valid_frames={min_valid_frames} ({int(short.any(axis=1).sum())} "
            "video(s) affected); the clip is too short or the hand was rarely detected",
            source=source,
        )
    return arr, (finite, count)


def _nan_variance(x: np.ndarray, missing: tuple[np.ndarray, np.ndarray] | None) -> np.ndarray:
    """Variance over axis 1 ignoring NaN; ``missing`` is (finite mask, valid counts) from
    :func:`_validate_landmarks`, or None when nothing is missing (then it is ``np.var``)."""
    if missing is None:
        return x.var(axis=1)
    finite, count = missing
    # Masked reductions (where=) instead of filling: one pass less than np.nanvar's copy.
    mean = x.sum(axis=1, where=finite) / count
    dev = x - mean[:, None]  # NaN stays NaN; masked out below
    np.square(dev, out=dev)
    return dev.sum(axis=1, where=finite) / count


def _nan_range(x: np.ndarray) -> np.ndarray:
    return np.fmax.reduce(x, axis=1) - np.fmin.reduce(x, axis=1)


def _velocity(x: np.ndarray, fps: float) -> np.ndarray:
    step = np.abs(np.diff(x, axis=1))  # NaN where either frame is missing
    valid = np.isfinite(step)
    count = valid.sum(axis=1)
    total = np.where(valid, step, 0.0).sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        speed = total / count * fps
    # A landmark never seen in two consecutive frames has no speed: treat it as still.
    return np.where(count > 0, speed, 0.0)


def _temporal(x: np.ndarray, n_segments: int) -> np.ndarray:
    n, t = x.shape[:2]
    if n_segments < 1 or n_segments > t:
        raise ConfigError(f"features.temporal_segments must be in 1..{t} (frames per clip), got {n_segments}")
    centre = np.nanmean(x, axis=1, keepdims=True)
    offsets = x - centre
    bounds = np.linspace(0, t, n_segments + 1).round().astype(int)
    segs = []
    for a, b in zip(bounds[:-1], bounds[1:]):
        seg = offsets[:, a:b]
        valid = np.isfinite(seg)
        count = valid.sum(axis=1)
        mean = np.where(valid, seg, 0.0).sum(axis=1) / np.maximum(count, 1)
        segs.append(mean)  # a segment without detections contributes 0 offset
    return np.concatenate(segs, axis=2)  # (n, 21, 3 * S), segment-major


def landmark_features(
    landmarks,
    *,
    kind: str = "variance",
    min_valid_frames: int = 2,
    fps: float = 30.0,
    n_segments: int = 3,
    video_ids: Sequence[str] | None = None,
    source: str | None = None,
) -> np.ndarray:
    """Per-landmark features of each clip.

    Parameters
    ----------
    landmarks : array-like of shape (n_videos, n_frames, 21, 3)
        Landmark coordinates, NaN for missing detections.
    kind : {'variance', 'std', 'range', 'velocity', 'temporal'}
    min_valid_frames : int
        A landmark detected in fewer frames of a video raises :class:`DataError` naming the video.
    fps : float
        Frame rate (``velocity`` is per second).
    n_segments : int
        Segments of the ``temporal`` feature.
    video_ids : sequence of str, optional
        Names used in error messages.
    source : str, optional
        File the landmarks came from, for error messages.

    Returns
    -------
    ndarray of shape (n_videos, 21, 3) -- (n_videos, 21, 3 * n_segments) for ``temporal``
    """
    if kind not in FEATURE_KINDS:
        raise ConfigError(f"features.kind must be one of {FEATURE_KINDS}, got '{kind}'")
    x, missing = _validate_landmarks(landmarks, min_valid_frames=min_valid_frames, video_ids=video_ids, source=source)
    if kind == "variance":
        return _nan_variance(x, missing)
    if kind == "std":
        return np.sqrt(_nan_variance(x, missing))
    if kind == "range":
        return _nan_range(x)
    if kind == "velocity":
        return _velocity(x, fps)
    return _temporal(x, n_segments)


class VarianceFeatures(TransformerMixin, BaseEstimator):
    """Transformer: landmark clips (n_videos, n_frames, 21, 3) -> features (n_videos, 21, d).

    Parameters
    ----------
    kind : {'variance', 'std', 'range', 'velocity', 'temporal'}, default='variance'
    z_reference : {'camera', 'wrist'}, default='camera'
        ``wrist`` subtracts the wrist's z first (MediaPipe's convention).
    min_valid_frames : int, default=2
    fps : float, default=30.0
    n_segments : int, default=3
    """

    def __init__(self, kind: str = "variance", *, z_reference: str = "camera", min_valid_frames: int = 2,
                 fps: float = 30.0, n_segments: int = 3):
        self.kind = kind
        self.z_reference = z_reference
        self.min_valid_frames = min_valid_frames
        self.fps = fps
        self.n_segments = n_segments

    def _check_params(self) -> None:
        if self.z_reference not in Z_REFERENCES:
            raise ConfigError(f"z_reference must be one of {Z_REFERENCES}, got '{self.z_reference}'")

    def fit(self, X, y=None):
        """Check the parameters and the clips' shape; nothing is learnt (the transform is stateless).

        Parameters
        ----------
        X : array-like of shape (n_videos, n_frames, 21, 3)
        y : ignored

        Returns
        -------
        self, with ``clip_shape_`` = (n_frames, 21, 3) of the clips seen
        """
        self._check_params()
        arr, _ = _validate_landmarks(_dense(X), min_valid_frames=0, video_ids=None, source=None)
        self.clip_shape_ = arr.shape[1:]
        return self

    def transform(self, X, *, video_ids: Sequence[str] | None = None, source: str | None = None):
        """Features of each clip, shape (n_videos, 21, d) (see :func:`landmark_features`)."""
        self._check_params()
        X = _dense(X)
        if self.z_reference == "wrist":
            X = wrist_relative(X)
        return landmark_features(
            X, kind=self.kind, min_valid_frames=self.min_valid_frames, fps=self.fps,
            n_segments=self.n_segments, video_ids=video_ids, source=source,
        )

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.requires_fit = False  # stateless: transform works on any clips without fit
        tags.input_tags.allow_nan = True  # NaN = landmark not detected in that frame
        return tags


def _dense(X) -> np.ndarray:
    """Clips as a float64 array; sparse or complex input is a :class:`DataError` (a ValueError)."""
    if hasattr(X, "toarray") or type(X).__module__.startswith("scipy.sparse"):
        raise DataError("landmarks: sparse input is not supported; pass an array (n_videos, n_frames, 21, 3)")
    arr = np.asarray(X)
    if np.iscomplexobj(arr):
        raise DataError("landmarks: Complex data not supported")
    return np.asarray(arr, dtype=float)


class PointNormaliser(TransformerMixin, BaseEstimator):
    """Per-dimension normalisation of features (n_videos, n_landmarks, d), fitted on the
    training points (every landmark of every training video) and applied unchanged elsewhere.

    Parameters
    ----------
    method : {'zscore', 'none', 'log_zscore', 'robust'}, default='zscore'
        ``log_zscore`` takes ``log(f + eps)`` first (variances span orders of magnitude);
        ``robust`` centres on the median and divides by the inter-quartile range.
    eps : float, default=1e-12
        Offset of the logarithm (``log_zscore``).

    Attributes
    ----------
    center_ : ndarray of shape (d,)
    scale_ : ndarray of shape (d,)
        A dimension with zero spread gets scale 1 (it is constant; dividing would give NaN).
    """

    def __init__(self, method: str = "zscore", *, eps: float = 1e-12):
        self.method = method
        self.eps = eps

    def _pre(self, X: np.ndarray) -> np.ndarray:
        if self.method != "log_zscore":
            return X
        if np.any(X < 0):
            raise ConfigError(
                "features.normalise=log_zscore needs non-negative features (variance, std, range, "
                "velocity); the temporal feature is signed -- use zscore or robust"
            )
        return np.log(X + self.eps)

    def fit(self, X, y=None):
        if self.method not in NORMALISATIONS:
            raise ConfigError(f"features.normalise must be one of {NORMALISATIONS}, got '{self.method}'")
        X = np.asarray(X, dtype=float)
        pts = self._pre(X).reshape(-1, X.shape[-1])
        d = pts.shape[1]
        if self.method == "none":
            center, scale = np.zeros(d), np.ones(d)
        elif self.method == "robust":
            q1, med, q3 = np.percentile(pts, [25, 50, 75], axis=0)
            center, scale = med, q3 - q1
        else:
            center, scale = pts.mean(axis=0), pts.std(axis=0)
        self.center_ = center
        self.scale_ = np.where(scale > 0, scale, 1.0)
        return self

    def transform(self, X):
        X = np.asarray(X, dtype=float)
        return (self._pre(X) - self.center_) / self.scale_

    def to_dict(self) -> dict:
        return {"method": self.method, "eps": self.eps, "center": self.center_.tolist(), "scale": self.scale_.tolist()}
