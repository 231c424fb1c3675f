"""How far synthetic hands are from real ones, in the real clips' space and at their rate.

The measure the realism calibration (:mod:`repro.realism.calibration`), the run's realism
evidence (:mod:`repro.realism.evidence`) and the multiverse's realism screen share: per
statistic the Wasserstein distance between synthetic and real per-clip values (for the missing
rate the difference of the rates, :data:`RATE_STATISTICS`), and :func:`objective`, their sum over
:data:`MATCHED`, each divided by the real 10-90 % spread.

**Same space, same rate.** Synthetic clips are compared in the real clips' space and at their
rate (:func:`synthetic_statistics`): their camera-frame points are projected to the image
(:func:`repro.realism.statistics.image_coordinates`), as MediaPipe's landmarks are, and each clip is
re-timed the way the lexicon's preprocessing re-timed the real clips
(:func:`repro.realism.statistics.retime`, by the real languages' time factors, cycled over the synthetic
clips). Re-timing interpolates through missing frames, so the synthetic dropout rate is
measured after it too: frames missing at a clip's ends, as on the real side.
"""
from __future__ import annotations

import copy
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from repro.data.lexicon import INTERPOLATED_LANGUAGES
from repro.data.table import LandmarkSet
from repro.realism.statistics import (
    NOISE_STATISTICS, STATISTICS, compare, image_coordinates, missing_rate, retime_all, statistics_of, summary,
)
from repro.synth.generate import GeneratorConfig, SplitPlan, generate

__all__ = [
    "MATCHED", "VIEW_MATCHED_GESTURES", "RATE_STATISTICS", "real_statistics", "synthetic_statistics",
    "pooled_statistics", "distance_to_real", "distance_rows", "nearer", "real_spreads", "objective",
]

MATCHED: tuple[str, ...] = (
    "bone_cv", "bone_autocorr", "jitter", "dropout_rate", "finger_spread", "finger_ratio_spread", "palm_ratio_spread",
)
"""Statistics the search matches; the others of :data:`repro.realism.statistics.STATISTICS` are reported."""
VIEW_MATCHED_GESTURES: tuple[str, ...] = ("wave", "push")
"""Synthetic gestures compared with the real clips: their palm faces the camera, as a
fingerspelling hand does. ``pick`` and ``stack`` hold the palm down, seen edge-on by the
synthetic camera (2-D palm length 0.013 m against 0.085 m in 3-D), so any statistic divided by
the 2-D hand size is inflated for them by the view, not by the sensor."""
RATE_STATISTICS: dict[str, Any] = {"dropout_rate": missing_rate}
"""Statistics compared by one rate of each set (their difference) rather than by the distance
between per-clip distributions: the missing rate within clips that show the hand."""


def real_statistics(
    data: LandmarkSet, *, interpolated: Iterable[str] | None = INTERPOLATED_LANGUAGES
) -> tuple[dict[str, np.ndarray], bool]:
    """Realism statistics of real clips, noise statistics only where not re-interpolated.

    Returns the statistics (:data:`~repro.realism.statistics.NOISE_STATISTICS` set to NaN for clips of
    the ``interpolated`` languages, metadata column ``language``) and whether the noise
    statistics are certified free of interpolation: ``False`` when ``interpolated`` is None,
    i.e. unknown (the lexicon's case, :data:`repro.data.lexicon.INTERPOLATION_RULE`); they
    are then computed on every clip, and the caller must say so (the synthetic side is then
    re-timed like them, :func:`synthetic_statistics`).
    """
    stats = statistics_of(data)
    if interpolated is None:
        return stats, False
    resampled = data.meta["language"].isin(set(interpolated)).to_numpy()
    for name in NOISE_STATISTICS:
        stats[name] = np.where(resampled, np.nan, stats[name])
    return stats, True


def _search_plan(base: GeneratorConfig, videos_per_gesture: int) -> GeneratorConfig:
    cfg = copy.deepcopy(base)
    cfg.splits = SplitPlan(
        train_persons=max(1, videos_per_gesture // 2), train_videos_per_gesture=videos_per_gesture,
        test_persons=0, test_videos_per_gesture=0, people_persons=0,
    )
    return cfg


def synthetic_statistics(
    cfg: GeneratorConfig, *, seed: int, gestures: Sequence[str] = VIEW_MATCHED_GESTURES,
    videos_per_gesture: int = 20, time_factors: Sequence[float] | None = None,
) -> dict[str, np.ndarray]:
    """Realism statistics of ``videos_per_gesture`` synthetic clips per gesture of ``cfg``
    (training-split plan, two clips per person), in image coordinates and, with
    ``time_factors``, re-timed like the real clips (clip ``i`` by ``time_factors[i % len]``)."""
    data = generate(_search_plan(cfg, videos_per_gesture), seed=seed, gestures=list(gestures))
    points = image_coordinates(data.landmarks, cfg.sensor.focal_px)
    lengths = None
    if time_factors:
        points, lengths = retime_all(points, fps=cfg.fps, factors=list(time_factors))
    return statistics_of(data, landmarks=points, lengths=lengths)


def pooled_statistics(cfg: GeneratorConfig, *, seeds: Sequence[int], **kw) -> dict[str, np.ndarray]:
    """:func:`synthetic_statistics` of each seed, concatenated (per-clip and per-group values)."""
    parts = [synthetic_statistics(cfg, seed=int(s), **kw) for s in seeds]
    return {name: np.concatenate([p[name] for p in parts]) for name in parts[0]}


def distance_to_real(synth: Mapping[str, np.ndarray], real: Mapping[str, np.ndarray], *,
                     names: Sequence[str] = STATISTICS) -> dict[str, float]:
    """Per statistic, how far the synthetic set is from the real one: the Wasserstein-1 distance
    of their per-clip (per-group) values, or for :data:`RATE_STATISTICS` the absolute difference
    of the two sets' rates. NaN when either side is undefined."""
    out = {}
    w = compare(synth, real, names=[n for n in names if n not in RATE_STATISTICS])
    for name in names:
        if name in RATE_STATISTICS:
            out[name] = float(abs(RATE_STATISTICS[name](synth) - RATE_STATISTICS[name](real)))
        else:
            out[name] = float(w[name].wasserstein)
    return out


def distance_rows(synth, real) -> dict[str, dict[str, float]]:
    """Per statistic, :func:`repro.realism.statistics.compare`'s two-sample distances plus ``distance``
    (:func:`distance_to_real`) and, for rate statistics, both sets' ``rate``."""
    rows = {k: v.to_dict() for k, v in compare(synth, real).items()}
    for name, d in distance_to_real(synth, real).items():
        rows[name]["distance"] = d
        if name in RATE_STATISTICS:
            rows[name]["rate"] = RATE_STATISTICS[name](synth)
            rows[name]["rate_real"] = RATE_STATISTICS[name](real)
    return rows


def nearer(w_candidate: float, w_reference: float) -> bool:
    """Whether a Wasserstein distance to the real hands is below the reference's (an undefined
    candidate distance never is; an undefined reference one always is beaten by a defined one)."""
    return bool(np.isfinite(w_candidate) and (not np.isfinite(w_reference) or w_candidate < w_reference))


def real_spreads(real: Mapping[str, np.ndarray], names: Sequence[str]) -> dict[str, float]:
    """Per statistic, the real 10-90 % spread that :func:`objective` divides its distance by."""
    out = {}
    for name in names:
        s = summary(real, names=[name])[name]
        # A statistic that is (almost) constant on the real side, like the dropout rate
        # (0 in 90 % of clips), is measured on an absolute floor instead of a zero spread.
        out[name] = max(s["q90"] - s["q10"], 0.01)
    return out


def objective(real: Mapping[str, np.ndarray], synth: Mapping[str, np.ndarray], *,
              names: Sequence[str] = MATCHED, spreads: Mapping[str, float] | None = None) -> float:
    """Sum over ``names`` of :func:`distance_to_real` / real 10-90 % spread (a statistic
    undefined on the synthetic side counts as its full spread, 1 per statistic)."""
    spreads = spreads or real_spreads(real, names)
    d = distance_to_real(synth, real, names=names)
    return float(sum(d[n] / spreads[n] if np.isfinite(d[n]) else 1.0 for n in names))
