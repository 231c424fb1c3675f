"""Intervals, bounds and distances of a reproduction's numbers, on scipy.stats.

Every interval that a claim verdict, a sweep's ``aggregate.csv`` or a report shows comes from this
module (the tests on paired replicates are :mod:`repro.evaluation.hypothesis_tests`, the
predictive checks of one paper-sized experiment :mod:`repro.evaluation.predictive`, the rule of
which overrides are replicates :mod:`repro.evaluation.replicate_keys`), and every formula is
scipy.stats's own (``t``, ``binomtest(...).proportion_ci``, ``fisher_exact``, ``bootstrap``,
``wasserstein_distance``, ``ks_2samp``), not a hand-written copy.

Conventions
-----------
* ``confidence`` is two-sided (0.95 = a 95 % interval).
* An interval that cannot be formed (fewer than two values, no trials) is ``(None, None)``,
  never NaN, so JSON records stay valid and a reader sees "no interval" rather than a number.
* Bounded scores (accuracies, rates, fractions, NMI in [0, 1]; silhouettes in [-1, 1]) have
  their mean intervals clipped to their range: a t-interval of accuracies 1.0, 1.0, 0.9 may
  reach 1.04 arithmetically, the score cannot.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any, Callable, Iterable, Sequence

import numpy as np
from scipy import stats as _st

__all__ = [
    "CONFIDENCE",
    "MeanInterval",
    "metric_bounds",
    "clip_to_bounds",
    "finite_values",
    "mean_interval",
    "proportion_interval",
    "fisher_two_proportions",
    "cluster_bootstrap_interval",
    "TwoSampleDistance",
    "two_sample_distance",
]

CONFIDENCE = 0.95
"""Two-sided confidence of every interval the project reports."""


# --------------------------------------------------------------------------- bounds


def metric_bounds(metric: str) -> tuple[float, float] | None:
    """Range of a bounded score, from its name; ``None`` for unbounded metrics.

    Silhouettes lie in [-1, 1]; accuracies, success rates, fractions and NMI in [0, 1]. Times
    (``*_time_*``) are unbounded above even when their name contains one of those words.
    """
    if "silhouette" in metric:
        return (-1.0, 1.0)
    if "time" in metric:
        return None
    if any(t in metric for t in ("accuracy", "rate", "fraction")) or metric.startswith("nmi") or "_nmi" in metric:
        return (0.0, 1.0)
    return None


def clip_to_bounds(
    low: float | None, high: float | None, bounds: tuple[float, float] | None
) -> tuple[float | None, float | None]:
    """An interval clipped to ``bounds`` (``None`` ends stay ``None``)."""
    if bounds is None:
        return low, high
    clip = lambda v: None if v is None else min(max(float(v), bounds[0]), bounds[1])  # noqa: E731
    return clip(low), clip(high)


# --------------------------------------------------------------------------- means


@dataclass(frozen=True)
class MeanInterval:
    """Mean of ``n`` values, its Student-t interval and the sample standard deviation."""

    mean: float | None
    low: float | None
    high: float | None
    sd: float | None
    n: int

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def finite_values(values: Iterable[Any]) -> np.ndarray:
    """The finite values of ``values`` as floats (``None``, NaN and infinities left out)."""
    x = np.asarray([float(v) for v in values if v is not None], dtype=float)
    return x[np.isfinite(x)]


def mean_interval(
    values: Iterable[float | None],
    *,
    confidence: float = CONFIDENCE,
    bounds: tuple[float, float] | None = None,
) -> MeanInterval:
    """Mean and Student-t interval of the mean (``scipy.stats.t.interval``).

    Parameters
    ----------
    values : iterable of float or None
        One value per replicate; ``None`` and non-finite values are left out.
    confidence : float
        Two-sided confidence.
    bounds : (low, high), optional
        Range of the score (see :func:`metric_bounds`); the interval is clipped to it.

    Returns
    -------
    MeanInterval
        ``low``/``high``/``sd`` are ``None`` below two values; with zero spread the interval is
        the mean itself.
    """
    x = finite_values(values)
    n = int(x.size)
    if n == 0:
        return MeanInterval(None, None, None, None, 0)
    mean = float(x.mean())
    if n < 2:
        return MeanInterval(mean, None, None, None, 1)
    sd = float(x.std(ddof=1))
    if sd == 0.0:
        low = high = mean
    else:
        low, high = (float(v) for v in _st.t.interval(confidence, n - 1, loc=mean, scale=sd / math.sqrt(n)))
    low, high = clip_to_bounds(low, high, bounds)
    return MeanInterval(mean, low, high, sd, n)


# --------------------------------------------------------------------------- proportions


def proportion_interval(
    successes: int, n: int, *, confidence: float = CONFIDENCE
) -> tuple[float | None, float | None]:
    """Wilson score interval of ``successes`` of ``n`` (``binomtest(...).proportion_ci``)."""
    successes, n = int(successes), int(n)
    if n <= 0:
        return (None, None)
    if not 0 <= successes <= n:
        raise ValueError(f"successes must lie in [0, n={n}], got {successes}")
    ci = _st.binomtest(successes, n).proportion_ci(confidence_level=confidence, method="wilson")
    return float(ci.low), float(ci.high)


def fisher_two_proportions(k1: int, n1: int, k2: int, n2: int) -> float:
    """Two-sided p-value of Fisher's exact test that k1/n1 and k2/n2 share one proportion."""
    table = [[int(k1), int(n1) - int(k1)], [int(k2), int(n2) - int(k2)]]
    return float(_st.fisher_exact(table, alternative="two-sided").pvalue)


# --------------------------------------------------------------------------- clustered bootstrap


def cluster_bootstrap_interval(
    values: Sequence[float],
    clusters: Sequence[Any],
    statistic: Callable[[np.ndarray], float] = np.mean,
    *,
    confidence: float = CONFIDENCE,
    n_resamples: int = 999,
    seed: int = 0,
) -> tuple[float | None, float | None]:
    """Percentile bootstrap interval of ``statistic(values)`` resampling whole clusters.

    Within one run, the 21 landmarks of a video and the videos of one person are not
    independent; resampling persons (clusters) with replacement keeps that dependence, where
    resampling points would give intervals that are far too narrow. Uses
    ``scipy.stats.bootstrap`` on the cluster indices.
    """
    values = np.asarray(values, dtype=float)
    clusters = np.asarray(clusters)
    if values.shape[0] != clusters.shape[0]:
        raise ValueError(f"values and clusters need equal lengths, got {values.shape[0]} and {clusters.shape[0]}")
    ids, inverse = np.unique(clusters, return_inverse=True)
    if ids.size < 2:
        return (None, None)
    members = [np.flatnonzero(inverse == k) for k in range(ids.size)]

    def _stat(idx: np.ndarray) -> float:
        return float(statistic(values[np.concatenate([members[int(i)] for i in idx])]))

    res = _st.bootstrap(
        (np.arange(ids.size),), _stat, vectorized=False, n_resamples=n_resamples,
        confidence_level=confidence, method="percentile", rng=np.random.default_rng(seed),
    )
    return float(res.confidence_interval.low), float(res.confidence_interval.high)


# --------------------------------------------------------------------------- two samples


@dataclass(frozen=True)
class TwoSampleDistance:
    """How far apart two samples of one quantity are: Wasserstein-1 distance (in the quantity's
    unit), Kolmogorov-Smirnov statistic and p-value, and each sample's median and size (after
    dropping NaNs). The distances are NaN when either sample is empty."""

    wasserstein: float
    ks: float
    ks_pvalue: float
    median_a: float
    median_b: float
    n_a: int
    n_b: int

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def two_sample_distance(a: Iterable[Any], b: Iterable[Any]) -> TwoSampleDistance:
    """``scipy.stats.wasserstein_distance`` and ``ks_2samp`` of the finite values of ``a`` and ``b``
    (used by :mod:`repro.realism.statistics` to compare synthetic with real hands)."""
    x, y = finite_values(a), finite_values(b)
    sizes = (_median_or_nan(x), _median_or_nan(y), int(x.size), int(y.size))
    if x.size == 0 or y.size == 0:
        return TwoSampleDistance(math.nan, math.nan, math.nan, *sizes)
    ks = _st.ks_2samp(x, y)
    return TwoSampleDistance(float(_st.wasserstein_distance(x, y)), float(ks.statistic), float(ks.pvalue), *sizes)


def _median_or_nan(x: np.ndarray) -> float:
    return float(np.median(x)) if x.size else math.nan
