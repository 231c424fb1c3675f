"""How real is a hand? Per-sequence statistics computed identically on synthetic and real clips.

Every statistic is one number per sequence, computed from the first ``dims`` coordinates (2:
x and y, because the real lexicon's z is flat) of the frames the sequence actually has
(``lengths``; the padding of shorter clips is not a dropout), and made scale-free by the
sequence's **hand size** ``h`` = the median over frames of the wrist-to-middle-MCP distance
(the palm's length, which finger curl does not change):

``bone_cv``
    Per bone (:data:`repro.data.schema.BONES`), the coefficient of variation (s.d. / mean,
    ddof 0) of its length over the complete frames; the sequence's value is the median over
    the 20 bones (per bone: :func:`bone_cv_per_bone`). A rigid hand seen without noise
    has 0 in 3-D; in 2-D, rotation out of the image plane adds foreshortening.
``bone_autocorr``
    Per bone, the lag-1 autocorrelation of its length over consecutive complete frames (how
    much of the length error persists to the next frame: 0 for independent per-frame noise);
    the median over the 20 bones. NaN with fewer than 8 complete frames.
``jitter``
    Per landmark, the median over frames of ``|p[t+1] - 2 p[t] + p[t-1]| / h`` (the norm of the
    second difference, hand sizes per frame^2), over frame triples that are all complete; the
    sequence's value is the median over the 21 landmarks. For white noise of s.d. ``s`` per axis
    and no motion it is ``s / h * sqrt(12 ln 2)`` in 2-D (the second difference is normal with
    variance ``6 s^2`` per axis; its 2-D norm is Rayleigh).
``dropout_rate``
    Fraction of frames in which the hand is incomplete (any landmark missing).
``dropout_run``
    Mean length (frames) of the runs of incomplete frames; NaN without any.
``finger_spread``
    Median over complete frames of the mean distance between neighbouring fingertips
    (thumb-index, index-middle, middle-ring, ring-pinky), over ``h``.
``wrist_travel``
    The wrist's range of motion: norm of the per-axis 5-95 % percentile range of its
    position over complete frames, over ``h``.

Two statistics see anatomy, and are one number per **group** (a gesture or letter) rather than
per sequence (:func:`anatomy_spread`; :data:`GROUP_STATISTICS`): per sequence and bone, the
median over complete frames of the bone's length over the palm (wrist to middle MCP); per
person, the mean of that over the person's sequences of the group; per bone, the coefficient
of variation of it across the group's persons; then the median over the 15 finger bones
(``finger_ratio_spread``) or over the 4 other palm bones, wrist to thumb CMC, index, ring and
pinky MCP (``palm_ratio_spread``). A group needs 3 persons (else NaN).

The comparison is made in one space and at one rate (:func:`image_coordinates`,
:func:`retime`): synthetic camera-frame points are projected to the image, as MediaPipe's
landmarks are, and re-timed the way the real lexicon's preprocessing re-timed its clips.

:data:`NOISE_STATISTICS` are the ones that resampling in time changes (interpolation smooths
noise); they should be compared on non-interpolated clips only.

The **missing rate** (:func:`missing_rate`) is the one number of ``dropout_rate`` that two sets
are compared by: the mean over the clips that show the hand (at least one complete frame) of
their share of incomplete frames. A clip without the hand is no dropout rate (41 of the 600 real
lexicon clips never show the right hand; within the 559 that do, 0.66 % of frames miss it), and
per-clip rates that are 0 in 92 % of the clips make a two-sample distance of their
distributions a count of a few clips, which flips with the seed.
"""
from __future__ import annotations

import warnings
from typing import Mapping, Sequence

import numpy as np

from repro.data.schema import BONES, FINGERS, N_LANDMARKS
from repro.data.table import LandmarkSet
from repro.errors import DataError
from repro.evaluation.stats import TwoSampleDistance, two_sample_distance

__all__ = [
    "STATISTICS", "SEQUENCE_STATISTICS", "GROUP_STATISTICS", "NOISE_STATISTICS", "HAND_SIZE_BONE",
    "FINGER_BONES", "PALM_BONES", "sequence_statistics", "anatomy_spread", "statistics_of", "bone_cv_per_bone",
    "hand_size", "image_coordinates", "retime", "retime_all", "compare", "summary", "missing_rate",
    "missing_rate_se", "tracked_segments",
]

SEQUENCE_STATISTICS: tuple[str, ...] = (
    "bone_cv", "bone_autocorr", "jitter", "dropout_rate", "dropout_run", "finger_spread", "wrist_travel",
)
GROUP_STATISTICS: tuple[str, ...] = ("finger_ratio_spread", "palm_ratio_spread")
STATISTICS: tuple[str, ...] = SEQUENCE_STATISTICS + GROUP_STATISTICS
"""Every realism statistic: per sequence, then per group (gesture or letter)."""
NOISE_STATISTICS: frozenset[str] = frozenset({"bone_cv", "bone_autocorr", "jitter"})
HAND_SIZE_BONE: tuple[int, int] = (0, FINGERS["middle"][0])
"""(wrist, middle MCP): the palm, whose length defines the hand size ``h``."""
_TIPS = tuple(chain[-1] for chain in FINGERS.values())
PALM_BONES: tuple[int, ...] = tuple(k for k, (p, _) in enumerate(BONES) if p == 0 and BONES[k] != HAND_SIZE_BONE)
"""Indices into :data:`BONES` of the wrist-rooted bones but the palm that is the unit."""
FINGER_BONES: tuple[int, ...] = tuple(k for k, (p, _) in enumerate(BONES) if p != 0)


def _check(landmarks: np.ndarray, lengths, dims: int) -> tuple[np.ndarray, np.ndarray]:
    arr = np.asarray(landmarks, dtype=np.float64)
    if arr.ndim != 4 or arr.shape[2] != N_LANDMARKS or arr.shape[3] < dims:
        raise DataError(f"landmarks must have shape (n, t, {N_LANDMARKS}, >= {dims}), got {arr.shape}")
    if dims not in (2, 3):
        raise DataError(f"dims must be 2 or 3, got {dims}")
    n, t = arr.shape[:2]
    lens = np.full(n, t, dtype=np.int64) if lengths is None else np.asarray(lengths, dtype=np.int64)
    if lens.shape != (n,) or (lens < 1).any() or (lens > t).any():
        raise DataError(f"lengths must be {n} integers in 1..{t}")
    return arr[..., :dims], lens


def hand_size(points: np.ndarray) -> float:
    """Median palm length of one sequence ``(t, 21, dims)`` over its complete frames (NaN if none)."""
    a, b = HAND_SIZE_BONE
    d = np.linalg.norm(points[:, b] - points[:, a], axis=-1)
    d = d[np.isfinite(d)]
    return float(np.median(d)) if d.size else float("nan")


def bone_cv_per_bone(landmarks: np.ndarray, *, lengths: Sequence[int] | None = None, dims: int = 2) -> np.ndarray:
    """Coefficient of variation of each bone's length, shape ``(n, 20)`` (NaN: < 2 frames)."""
    arr, lens = _check(landmarks, lengths, dims)
    out = np.full((arr.shape[0], len(BONES)), np.nan)
    parent = [p for p, _ in BONES]
    child = [c for _, c in BONES]
    for i, t in enumerate(lens):
        seq = arr[i, :t]
        length = np.linalg.norm(seq[:, child] - seq[:, parent], axis=-1)  # (t, 20)
        ok = np.isfinite(length)
        count = ok.sum(axis=0)
        with np.errstate(invalid="ignore", divide="ignore"):
            mean = np.where(ok, length, 0.0).sum(axis=0) / count
            var = np.where(ok, (length - mean) ** 2, 0.0).sum(axis=0) / count
            out[i] = np.where(count >= 2, np.sqrt(var) / mean, np.nan)
    return out


def _bone_autocorr(seq: np.ndarray) -> float:
    """Median over bones of the lag-1 autocorrelation of the bone length, ``seq (t, 21, dims)``."""
    parent = [p for p, _ in BONES]
    child = [c for _, c in BONES]
    length = np.linalg.norm(seq[:, child] - seq[:, parent], axis=-1)  # (t, 20)
    ok = np.isfinite(length).all(axis=1)
    pairs = ok[1:] & ok[:-1]
    if ok.sum() < 8 or not pairs.any():
        return float("nan")
    dev = length - length[ok].mean(axis=0)
    num = (dev[1:][pairs] * dev[:-1][pairs]).sum(axis=0)
    den = (dev[ok] ** 2).sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        r = num / den
    r = r[np.isfinite(r)]
    return float(np.median(r)) if r.size else float("nan")


def _runs(flags: np.ndarray) -> np.ndarray:
    """Lengths of the runs of True in a 1-D boolean array."""
    padded = np.concatenate([[False], flags, [False]])
    edges = np.flatnonzero(np.diff(padded.astype(np.int8)))
    return edges[1::2] - edges[::2]


def sequence_statistics(
    landmarks: np.ndarray, *, lengths: Sequence[int] | None = None, dims: int = 2
) -> dict[str, np.ndarray]:
    """Every statistic of :data:`STATISTICS` per sequence.

    Parameters
    ----------
    landmarks : ndarray of shape (n, t, 21, >= dims)
        NaN for missing detections (and for padding beyond ``lengths``).
    lengths : sequence of int, optional
        Frames each sequence really has (default: all ``t``).
    dims : {2, 3}
        Coordinates used: x, y (2) or x, y, z (3).

    Returns
    -------
    dict of str -> ndarray of shape (n,)
        :data:`SEQUENCE_STATISTICS`; NaN where a statistic is undefined (e.g. ``dropout_run`` without dropouts, anything
        needing complete frames of a sequence that has none).
    """
    arr, lens = _check(landmarks, lengths, dims)
    n = arr.shape[0]
    out = {name: np.full(n, np.nan) for name in SEQUENCE_STATISTICS}
    cv = bone_cv_per_bone(arr, lengths=lens, dims=dims)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN rows give NaN, as documented
        out["bone_cv"] = np.nanmedian(cv, axis=1) if n else out["bone_cv"]
    for i, t in enumerate(lens):
        seq = arr[i, :t]
        complete = np.isfinite(seq).all(axis=(1, 2))
        out["dropout_rate"][i] = 1.0 - complete.mean()
        runs = _runs(~complete)
        if runs.size:
            out["dropout_run"][i] = runs.mean()
        out["bone_autocorr"][i] = _bone_autocorr(seq)
        h = hand_size(seq)
        if not np.isfinite(h) or h <= 0 or not complete.any():
            continue
        good = seq[complete]
        if t >= 3:
            second = seq[2:] - 2.0 * seq[1:-1] + seq[:-2]  # (t-2, 21, dims)
            mag = np.linalg.norm(second, axis=-1) / h
            triple = complete[2:] & complete[1:-1] & complete[:-2]
            if triple.any():
                out["jitter"][i] = np.median(np.median(mag[triple], axis=0))
        tips = good[:, list(_TIPS)]
        gaps = np.linalg.norm(np.diff(tips, axis=1), axis=-1).mean(axis=1)
        out["finger_spread"][i] = np.median(gaps) / h
        lo, hi = np.percentile(good[:, 0], [5.0, 95.0], axis=0)
        out["wrist_travel"][i] = np.linalg.norm(hi - lo) / h
    return out


def _bone_ratios(arr: np.ndarray, lens: np.ndarray) -> np.ndarray:
    """Per sequence and bone, the median over complete frames of bone length / palm length, ``(n, 20)``."""
    parent = [p for p, _ in BONES]
    child = [c for _, c in BONES]
    a, b = HAND_SIZE_BONE
    out = np.full((arr.shape[0], len(BONES)), np.nan)
    for i, t in enumerate(lens):
        seq = arr[i, :t]
        seq = seq[np.isfinite(seq).all(axis=(1, 2))]
        if not len(seq):
            continue
        palm = np.linalg.norm(seq[:, b] - seq[:, a], axis=-1)
        ok = palm > 0
        if ok.any():
            length = np.linalg.norm(seq[ok][:, child] - seq[ok][:, parent], axis=-1)
            out[i] = np.median(length / palm[ok, None], axis=0)
    return out


def anatomy_spread(landmarks: np.ndarray, *, groups: Sequence, persons: Sequence,
                   lengths: Sequence[int] | None = None, dims: int = 2) -> dict[str, np.ndarray]:
    """:data:`GROUP_STATISTICS` (see the module docstring), one value per group in sorted order.

    Parameters
    ----------
    landmarks : ndarray of shape (n, t, 21, >= dims)
    groups, persons : sequences of length n
        Each sequence's gesture (or letter) and person (for the lexicon: the language).
    """
    arr, lens = _check(landmarks, lengths, dims)
    groups, persons = np.asarray(groups), np.asarray(persons)
    if groups.shape != (arr.shape[0],) or persons.shape != (arr.shape[0],):
        raise DataError(f"groups and persons must have {arr.shape[0]} entries each")
    ratios = _bone_ratios(arr, lens)
    names = sorted(set(groups.tolist()))
    out = {name: np.full(len(names), np.nan) for name in GROUP_STATISTICS}
    for g, group in enumerate(names):
        rows = groups == group
        per_person = []
        for person in sorted(set(persons[rows].tolist())):
            mine = ratios[rows & (persons == person)]
            mine = mine[np.isfinite(mine).all(axis=1)]
            if len(mine):
                per_person.append(mine.mean(axis=0))
        per_person = np.array(per_person)
        if len(per_person) < 3:
            continue
        cv = per_person.std(axis=0) / per_person.mean(axis=0)
        out["finger_ratio_spread"][g] = float(np.median(cv[list(FINGER_BONES)]))
        out["palm_ratio_spread"][g] = float(np.median(cv[list(PALM_BONES)]))
    return out


def statistics_of(data: LandmarkSet, *, dims: int = 2, landmarks: np.ndarray | None = None,
                  lengths: Sequence[int] | None = None) -> dict[str, np.ndarray]:
    """Every statistic of :data:`STATISTICS` of a :class:`LandmarkSet` (groups: its gestures,
    persons: its ``person_id``).

    ``landmarks`` and ``lengths`` replace the set's own (e.g. projected or re-timed points of
    the same sequences); by default clip lengths come from the ``n_frames`` metadata column
    when present (imported ``.pose`` clips), else all frames count.
    """
    if landmarks is None:
        landmarks = data.landmarks
        if lengths is None and "n_frames" in data.meta.columns:
            lengths = data.meta["n_frames"].to_numpy()
    out = sequence_statistics(landmarks, lengths=lengths, dims=dims)
    out.update(anatomy_spread(landmarks, groups=data.meta["gesture"].to_numpy(),
                              persons=data.meta["person_id"].to_numpy(), lengths=lengths, dims=dims))
    return out


def image_coordinates(landmarks: np.ndarray, focal_px: float) -> np.ndarray:
    """Camera-frame points ``(..., 3)`` in metres -> perspective image coordinates ``(..., 2)``
    in pixels, ``focal_px * (x / z, y / z)`` (the principal point is a shift, which no realism
    statistic sees). MediaPipe's normalised image coordinates are these over the image size; the
    lexicon's ``.pose`` points are pixels rescaled to the shoulders. Every statistic divides by
    the hand size, so only the perspective matters, not the scale."""
    arr = np.asarray(landmarks, dtype=np.float64)
    with np.errstate(invalid="ignore", divide="ignore"):
        return focal_px * arr[..., :2] / arr[..., 2:3]


def retime(seq: np.ndarray, *, fps: float, factor: float) -> np.ndarray:
    """One sequence ``(t, 21, d)`` re-timed as the lexicon's preprocessing re-timed its clips.

    The wheel's ``preprocess_files.py`` calls pose-format's ``interpolate(round(fps / factor))``:
    ``round(t * new_fps / fps)`` frames on the same [0, 1] span, each landmark interpolated
    (cubic; quadratic / linear with 3 / 2 valid frames) through its valid frames only, so
    interior gaps are filled and frames before the first / after the last valid one stay
    missing (NaN). ``factor`` <= 1 returns the sequence unchanged.
    """
    from scipy.interpolate import interp1d

    seq = np.asarray(seq, dtype=np.float64)
    if factor <= 1.0:
        return seq
    t = seq.shape[0]
    new_fps = round(fps / factor)
    new_t = max(round(t * new_fps / fps), 1)
    steps, new_steps = np.linspace(0.0, 1.0, t), np.linspace(0.0, 1.0, new_t)
    out = np.full((new_t,) + seq.shape[1:], np.nan)
    valid = np.isfinite(seq).all(axis=-1)  # (t, 21)
    if valid.all() and t > 3:
        return interp1d(steps, seq, axis=0, kind="cubic")(new_steps)
    for l in range(seq.shape[1]):
        have = steps[valid[:, l]]
        if not have.size:
            continue
        if have.size == 1:
            out[new_steps == have[0], l] = seq[valid[:, l], l][0]
            continue
        kind = "cubic" if have.size > 3 else "quadratic" if have.size > 2 else "linear"
        inside = (new_steps >= have[0]) & (new_steps <= have[-1])
        out[inside, l] = interp1d(have, seq[valid[:, l], l], axis=0, kind=kind)(new_steps[inside])
    return out


def retime_all(landmarks: np.ndarray, *, fps: float, factors: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    """:func:`retime` of every sequence of ``(n, t, 21, d)``, sequence ``i`` by
    ``factors[i % len(factors)]``; returns the padded ``(n, t', 21, d)`` and each one's length."""
    parts = [retime(seq, fps=fps, factor=float(factors[i % len(factors)])) for i, seq in enumerate(landmarks)]
    lengths = np.array([len(p) for p in parts], dtype=np.int64)
    out = np.full((len(parts), int(lengths.max()) if len(parts) else 0) + landmarks.shape[2:], np.nan)
    for i, p in enumerate(parts):
        out[i, : len(p)] = p
    return out, lengths


def compare(a: Mapping[str, np.ndarray], b: Mapping[str, np.ndarray], *,
            names: Sequence[str] = STATISTICS) -> dict[str, TwoSampleDistance]:
    """Per statistic, :func:`repro.evaluation.stats.two_sample_distance` of the per-sequence values of
    ``a`` and ``b`` (Wasserstein-1, Kolmogorov-Smirnov; NaNs dropped)."""
    return {name: two_sample_distance(a[name], b[name]) for name in names}


def summary(values: Mapping[str, np.ndarray], *, names: Sequence[str] = STATISTICS) -> dict[str, dict[str, float]]:
    """Median and 10/90 % quantiles of each statistic (NaNs dropped), for presets and reports."""
    out = {}
    for name in names:
        v = np.asarray(values[name], dtype=float)
        v = v[np.isfinite(v)]
        q = np.quantile(v, [0.1, 0.5, 0.9]) if v.size else [float("nan")] * 3
        out[name] = {"q10": float(q[0]), "median": float(q[1]), "q90": float(q[2]), "n": int(v.size)}
    return out


def missing_rate(values: Mapping[str, np.ndarray]) -> float:
    """Mean ``dropout_rate`` over the clips that show the hand (rate < 1: at least one complete
    frame), NaN without any; see the module docstring."""
    v = np.asarray(values["dropout_rate"], dtype=float)
    v = v[np.isfinite(v) & (v < 1.0)]
    return float(v.mean()) if v.size else float("nan")


def missing_rate_se(values: Mapping[str, np.ndarray]) -> float:
    """Standard error of :func:`missing_rate`: the s.d. (ddof 1) of the per-clip rates of the clips
    that show the hand over the square root of their number, NaN with fewer than 2. Clips, not
    frames, are the independent units: a clip's missing frames come in runs at its ends."""
    v = np.asarray(values["dropout_rate"], dtype=float)
    v = v[np.isfinite(v) & (v < 1.0)]
    return float(v.std(ddof=1) / np.sqrt(v.size)) if v.size > 1 else float("nan")


def tracked_segments(track: np.ndarray, *, min_frames: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """A detector's per-frame track ``(t, 21, d)`` (NaN where no hand was found) cut into its runs
    of consecutive frames with a complete hand, each run of at least ``min_frames`` frames one
    sequence: the padded ``(n, t', 21, d)`` and each one's length. A long recording without
    labels (``dancer.avi``) becomes sequences the per-sequence statistics apply to; gaps are
    cut, not bridged, so the noise statistics see tracked frames only."""
    arr = np.asarray(track, dtype=np.float64)
    if arr.ndim != 3 or arr.shape[1] != N_LANDMARKS:
        raise DataError(f"track must have shape (t, {N_LANDMARKS}, d), got {arr.shape}")
    complete = np.isfinite(arr).all(axis=(1, 2))
    padded = np.concatenate([[False], complete, [False]])
    edges = np.flatnonzero(np.diff(padded.astype(np.int8)))
    runs = [(a, b) for a, b in zip(edges[::2], edges[1::2]) if b - a >= min_frames]
    lengths = np.array([b - a for a, b in runs], dtype=np.int64)
    out = np.full((len(runs), int(lengths.max()) if runs else 0) + arr.shape[1:], np.nan)
    for i, (a, b) in enumerate(runs):
        out[i, : b - a] = arr[a:b]
    return out, lengths
