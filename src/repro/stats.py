"""The statistics of a reproduction, in one place: intervals, tests, bounds and replicates.

Every interval, test and "which overrides are replicates" rule that a claim verdict, a sweep's
``aggregate.csv`` or a report shows comes from this module, and every formula here is
scipy.stats's own (``t``, ``binomtest(...).proportion_ci``, ``wilcoxon``, ``fisher_exact``,
``betabinom``, ``bootstrap``), not a hand-written copy.

Conventions
-----------
* ``confidence`` is two-sided (0.95 = a 95 % interval).
* An interval that cannot be formed (fewer than two values, no trials) is ``(None, None)``,
  never NaN, so JSON records stay valid and a reader sees "no interval" rather than a number.
* Bounded scores (accuracies, rates, fractions, NMI in [0, 1]; silhouettes in [-1, 1]) have
  their mean intervals clipped to their range: a t-interval of accuracies 1.0, 1.0, 0.9 may
  reach 1.04 arithmetically, the score cannot.
* Replicates: the overrides of a sweep that repeat an experiment (seeds by default, any key the
  user declares, e.g. ``data.path`` for a set of recordings) are what distributions run over;
  every other override names a group.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from fnmatch import fnmatchcase
from typing import Any, Callable, Iterable, Sequence

import numpy as np
from scipy import stats as _st

__all__ = [
    "CONFIDENCE",
    "DEFAULT_REPLICATE_KEYS",
    "MeanInterval",
    "PairedDifference",
    "metric_bounds",
    "clip_to_bounds",
    "mean_interval",
    "proportion_interval",
    "paired_difference",
    "fisher_two_proportions",
    "binomial_predictive_interval",
    "cluster_bootstrap_interval",
    "TwoSampleDistance",
    "two_sample_distance",
    "parse_override",
    "normalise_overrides",
    "is_replicate_key",
    "split_replicates",
]

CONFIDENCE = 0.95
"""Two-sided confidence of every interval the project reports."""

DEFAULT_REPLICATE_KEYS: tuple[str, ...] = ("seed", "*.seed")
"""Override keys (fnmatch patterns) that repeat an experiment rather than change it."""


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


def _finite(values: Iterable[Any]) -> np.ndarray:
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
    x = _finite(values)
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


def binomial_predictive_interval(
    successes: int, n: int, n_new: int, *, confidence: float = CONFIDENCE
) -> tuple[int, int]:
    """Interval of the number of successes in ``n_new`` new trials, given ``successes`` of ``n``.

    The posterior predictive of a binomial with Jeffreys' prior Beta(1/2, 1/2): the count in
    ``n_new`` trials follows ``betabinom(n_new, successes + 1/2, n - successes + 1/2)``. It
    answers "would a reproduction with this success rate often see the paper's 48 of 50?"
    and, unlike an interval of the rate alone, includes the binomial noise of the 50 trials.
    """
    a, b = int(successes) + 0.5, int(n) - int(successes) + 0.5
    low, high = _st.betabinom.interval(confidence, int(n_new), a, b)
    return int(low), int(high)


# --------------------------------------------------------------------------- paired differences


@dataclass(frozen=True)
class PairedDifference:
    """Paired differences ``a - b`` over replicates.

    ``mean``/``low``/``high``: mean difference and its t interval; ``p_value``: two-sided
    Wilcoxon signed-rank test (``None`` below two non-zero differences; 1.0 when every
    difference is zero); ``effect_size``: standardised mean difference (mean / sd, Cohen's
    d_z), ``None`` when the spread is zero.
    """

    mean: float | None
    low: float | None
    high: float | None
    sd: float | None
    n: int
    n_positive: int
    n_negative: int
    n_ties: int
    p_value: float | None
    effect_size: float | None

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def paired_difference(
    a: Sequence[float | None], b: Sequence[float | None], *, confidence: float = CONFIDENCE
) -> PairedDifference:
    """Differences of paired values (same replicate in ``a`` and ``b``); pairs with a missing
    side are dropped."""
    if len(a) != len(b):
        raise ValueError(f"paired values need equal lengths, got {len(a)} and {len(b)}")
    pairs = [(float(x), float(y)) for x, y in zip(a, b) if x is not None and y is not None]
    d = np.asarray([x - y for x, y in pairs if math.isfinite(x) and math.isfinite(y)], dtype=float)
    m = mean_interval(d, confidence=confidence)
    pos, neg = int((d > 0).sum()), int((d < 0).sum())
    ties = int(d.size) - pos - neg
    if pos + neg == 0:
        p = 1.0 if d.size else None
    elif pos + neg < 2:
        p = None
    else:
        p = float(_st.wilcoxon(d, zero_method="wilcox", alternative="two-sided").pvalue)
    effect = None if not m.sd else float(m.mean / m.sd)
    return PairedDifference(m.mean, m.low, m.high, m.sd, m.n, pos, neg, ties, p, effect)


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
    (used by :mod:`repro.realism` to compare synthetic with real hands)."""
    x, y = _finite(a), _finite(b)
    sizes = (_median_or_nan(x), _median_or_nan(y), int(x.size), int(y.size))
    if x.size == 0 or y.size == 0:
        return TwoSampleDistance(math.nan, math.nan, math.nan, *sizes)
    ks = _st.ks_2samp(x, y)
    return TwoSampleDistance(float(_st.wasserstein_distance(x, y)), float(ks.statistic), float(ks.pvalue), *sizes)


def _median_or_nan(x: np.ndarray) -> float:
    return float(np.median(x)) if x.size else math.nan


# --------------------------------------------------------------------------- overrides and replicates


def parse_override(text: str) -> tuple[str, str]:
    """``'a.b=c'`` -> ``('a.b', 'c')``; Hydra's ``+``/``++``/``~`` prefixes are dropped from the
    key; an override without ``=`` (``~key``) has value ``''``."""
    key, _, value = str(text).partition("=")
    return key.strip().lstrip("+~"), value.strip()


def normalise_overrides(overrides: str | Iterable[str]) -> tuple[str, ...]:
    """An override list (a sequence, or text: ``"a=1 b=2"``) as a sorted tuple of ``key=value``."""
    items = str(overrides).split() if isinstance(overrides, str) else [str(o) for o in overrides]
    return tuple(sorted(o.strip() for o in items if o.strip() and "=" in o))


def is_replicate_key(key: str, replicate_keys: Iterable[str] = DEFAULT_REPLICATE_KEYS) -> bool:
    """Whether an override key repeats the experiment (matches one of ``replicate_keys``)."""
    key = parse_override(key)[0] if "=" in key else key.lstrip("+~")
    return any(fnmatchcase(key, pattern) for pattern in replicate_keys)


def split_replicates(
    overrides: Iterable[str], replicate_keys: Iterable[str] = DEFAULT_REPLICATE_KEYS
) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """``(group, replicate)`` overrides of one job, each sorted: the group names what is
    compared, the replicate says which repetition this job is."""
    replicate_keys = tuple(replicate_keys)
    group, rep = [], []
    for o in normalise_overrides(list(overrides)):
        (rep if is_replicate_key(parse_override(o)[0], replicate_keys) else group).append(o)
    return tuple(group), tuple(rep)
