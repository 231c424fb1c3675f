"""The statistics of a reproduction, in one place: intervals, tests, bounds and replicates.

Every interval, test and "which overrides are replicates" rule that a claim verdict, a sweep's
``aggregate.csv`` or a report shows comes from this module, and every formula here is
scipy.stats's own (``t``, ``binomtest(...).proportion_ci``, ``wilcoxon``, ``fisher_exact``,
``betabinom``, ``bootstrap``), not a hand-written copy; the counts of the empirical predictive
check and Holm's step-down adjustment (not in scipy) are the only arithmetic written here.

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

from repro.config.stages import DEFAULT_REPLICATE_KEYS  # the sweep schema's default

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
    "ZERO_METHOD",
    "signed_rank_p",
    "PredictiveCheck",
    "predictive_check",
    "BetaBinomialFit",
    "fit_betabinom",
    "CountCheck",
    "count_predictive_check",
    "PairedComparison",
    "paired_comparison",
    "holm",
    "TwoSampleDistance",
    "two_sample_distance",
    "parse_override",
    "normalise_overrides",
    "is_replicate_key",
    "split_replicates",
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
    Wilcoxon signed-rank test with Pratt's treatment of ties (:data:`ZERO_METHOD`; ``None``
    below two non-zero differences; 1.0 when every difference is zero); ``effect_size``: standardised mean difference (mean / sd, Cohen's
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
        p = signed_rank_p(d)
    effect = None if not m.sd else float(m.mean / m.sd)
    return PairedDifference(m.mean, m.low, m.high, m.sd, m.n, pos, neg, ties, p, effect)


# --------------------------------------------------------------------------- predictive checks

ZERO_METHOD = "pratt"
"""How the signed-rank tests treat zero differences (ties of a pair): Pratt's method keeps them
in the ranking and drops them from the statistic, so ties weaken the evidence instead of being
discarded (``"wilcox"`` drops them before ranking, and with 11 of 20 tied pairs tests 9)."""


def signed_rank_p(x: Sequence[float], *, alternative: str = "two-sided") -> float | None:
    """p-value of the Wilcoxon signed-rank test of ``x`` about 0 (``scipy.stats.wilcoxon`` with
    :data:`ZERO_METHOD`); 1.0 when every value is 0, ``None`` below two non-zero values."""
    x = _finite(x)
    nonzero = int(np.count_nonzero(x))
    if x.size and nonzero == 0:
        return 1.0
    if nonzero < 2:
        return None
    return float(_st.wilcoxon(x, zero_method=ZERO_METHOD, alternative=alternative).pvalue)


def _rank_p(n_low: int, n_high: int, n: int) -> float:
    """Two-sided rank p-value with the small-sample correction: 2 (1 + #{as extreme}) / (1 + n),
    capped at 1 (the new value counted as one more member of the sample)."""
    return min(1.0, 2.0 * (1 + min(n_low, n_high)) / (1 + n))


@dataclass(frozen=True)
class PredictiveCheck:
    """A value (the paper's) against the empirical predictive distribution of one experiment.

    ``n_at_or_below`` / ``n_at_or_above``: replicates on each side of ``value`` (ties count on
    both); ``p_value``: two-sided rank p, ``2 (1 + min(#<=, #>=)) / (1 + n)`` capped at 1, valid
    when the paper's experiment and the replicates are exchangeable; ``p_floor``: the smallest p
    ``n`` replicates can give (``2 / (1 + n)``); ``low``/``high``: the replicate values between
    which the value has p > alpha (``None`` on a side where ``n`` is too small to reject).
    """

    value: float
    n: int
    n_at_or_below: int
    n_at_or_above: int
    p_value: float | None
    p_floor: float | None
    low: float | None
    high: float | None
    alpha: float

    @property
    def beyond_range(self) -> bool:
        """The value lies beyond every replicate on one side (its p is the floor)."""
        return self.n > 0 and min(self.n_at_or_below, self.n_at_or_above) == 0

    def to_dict(self) -> dict[str, Any]:
        return {**asdict(self), "beyond_range": self.beyond_range}


def predictive_check(values: Iterable[float | None], value: float, *, confidence: float = CONFIDENCE) -> PredictiveCheck:
    """The paper's value against the replicates as draws of one paper-sized experiment.

    Parameters
    ----------
    values : iterable of float or None
        One value per replicate (each replicate is one experiment of the paper's size).
    value : float
        The paper's value.
    confidence : float
        The central share; ``alpha = 1 - confidence``.

    Returns
    -------
    PredictiveCheck
        Its p-value does not shrink as replicates are added when the paper's value is a draw of
        the same distribution (unlike a test of the replicate mean): the estimand is one
        experiment, not the mean over many.
    """
    x = np.sort(_finite(values))
    n, alpha, value = int(x.size), round(1.0 - confidence, 12), float(value)
    if n == 0:
        return PredictiveCheck(value, 0, 0, 0, None, None, None, None, alpha)
    below, above = int((x <= value).sum()), int((x >= value).sum())
    # the fewest replicates that must lie on each side for p > alpha
    j = next(j for j in range(n + 1) if _rank_p(j, j, n) > alpha or j == n)
    low, high = (None, None) if j == 0 else (float(x[j - 1]), float(x[n - j]))
    return PredictiveCheck(value, n, below, above, _rank_p(below, above, n), _rank_p(0, 0, n), low, high, alpha)


@dataclass(frozen=True)
class BetaBinomialFit:
    """Beta(a, b) distribution of the success rate of one experiment, fitted to per-replicate
    counts; ``method`` says how (``maximum likelihood`` or ``pooled binomial``), ``rho`` the
    intra-experiment correlation 1 / (a + b + 1), ``homogeneity_chi2``/``_df``/``_p`` Pearson's test
    that every replicate shares one rate (``scipy.stats.chi2_contingency``)."""

    a: float
    b: float
    method: str
    mean: float
    rho: float
    homogeneity_chi2: float | None
    homogeneity_df: int | None
    homogeneity_p: float | None

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def fit_betabinom(successes: Sequence[int], trials: Sequence[int]) -> BetaBinomialFit:
    """Beta-binomial fitted to per-replicate counts ``successes[i]`` of ``trials[i]``.

    Maximum likelihood of ``sum(scipy.stats.betabinom.logpmf(k_i, n_i, a, b))`` over the mean
    ``a / (a + b)`` (logit) and the precision ``a + b`` (log), started from the method of moments.
    When the replicates show no overdispersion (the ML precision reaches the pooled number of
    trials ``N``, or every trial succeeded or failed) the rate's distribution is the pooled
    binomial's Jeffreys posterior Beta(K + 1/2, N - K + 1/2): the predictive then is never
    narrower than the pooled binomial's, and the fit is deterministic (no optimiser at a bound).
    """
    from scipy.optimize import minimize

    k = np.asarray([int(v) for v in successes], dtype=float)
    n = np.asarray([int(v) for v in trials], dtype=float)
    if k.size == 0 or k.size != n.size or (n <= 0).any() or (k < 0).any() or (k > n).any():
        raise ValueError(f"counts need 0 <= successes <= trials > 0 per replicate, got {list(k)} of {list(n)}")
    K, N = float(k.sum()), float(n.sum())
    chi2 = df = hp = None
    if k.size >= 2 and 0 < K < N:
        res = _st.chi2_contingency(np.column_stack([k, n - k]), correction=False)
        chi2, df, hp = float(res.statistic), int(res.dof), float(res.pvalue)
    pooled = BetaBinomialFit(K + 0.5, N - K + 0.5, "pooled binomial (Jeffreys posterior)", (K + 0.5) / (N + 1),
                             1.0 / (N + 2), chi2, df, hp)
    if k.size < 2 or K in (0.0, N):
        return pooled
    mu0 = K / N
    rate = k / n
    var_between = max(float(rate.var(ddof=1)) - mu0 * (1 - mu0) * float(np.mean(1 / n)), 1e-12)
    s0 = min(max(mu0 * (1 - mu0) / var_between - 1.0, 1e-2), N)  # method of moments, clipped

    def nll(theta: np.ndarray) -> float:
        mu, s = 1.0 / (1.0 + math.exp(-theta[0])), math.exp(theta[1])
        return -float(_st.betabinom.logpmf(k, n, mu * s, (1 - mu) * s).sum())

    logit = math.log(mu0 / (1 - mu0))
    fit = minimize(nll, np.array([logit, math.log(s0)]), method="L-BFGS-B",
                   bounds=[(logit - 10, logit + 10), (math.log(1e-3), math.log(N))])
    mu, s = 1.0 / (1.0 + math.exp(-fit.x[0])), math.exp(fit.x[1])
    if s >= 0.999 * N:  # no overdispersion detectable: the binomial limit
        return pooled
    return BetaBinomialFit(mu * s, (1 - mu) * s, "maximum likelihood", mu, 1.0 / (s + 1), chi2, df, hp)


@dataclass(frozen=True)
class CountCheck:
    """The paper's count of ``n_new`` trials against the beta-binomial predictive of one
    experiment of that size: ``p_value`` two-sided, ``2 min(P(X <= k), P(X >= k))`` capped at 1;
    ``interval``: the counts with p > alpha; ``binomial_interval``: the same from the pooled
    binomial (Jeffreys), for comparison."""

    successes: int
    n_new: int
    p_value: float
    interval: tuple[int, int]
    binomial_interval: tuple[int, int]
    alpha: float
    fit: BetaBinomialFit

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["interval"], d["binomial_interval"] = list(self.interval), list(self.binomial_interval)
        return d


def _count_p(dist, n_new: int) -> np.ndarray:
    j = np.arange(n_new + 1)
    return np.minimum(1.0, 2.0 * np.minimum(dist.cdf(j), dist.sf(j - 1)))


def _consistent_counts(p: np.ndarray, alpha: float) -> tuple[int, int]:
    ok = np.flatnonzero(p > alpha)
    return (int(ok[0]), int(ok[-1])) if ok.size else (int(np.argmax(p)), int(np.argmax(p)))


def count_predictive_check(
    successes: Sequence[int], trials: Sequence[int], k_paper: int, n_new: int, *, confidence: float = CONFIDENCE
) -> CountCheck:
    """``k_paper`` of ``n_new`` against ``scipy.stats.betabinom(n_new, a, b)``, ``(a, b)`` from
    :func:`fit_betabinom` of the per-replicate counts."""
    alpha = round(1.0 - confidence, 12)
    fit = fit_betabinom(successes, trials)
    p = _count_p(_st.betabinom(int(n_new), fit.a, fit.b), int(n_new))
    K, N = int(sum(int(v) for v in successes)), int(sum(int(v) for v in trials))
    p_binom = _count_p(_st.betabinom(int(n_new), K + 0.5, N - K + 0.5), int(n_new))
    return CountCheck(int(k_paper), int(n_new), float(p[int(k_paper)]), _consistent_counts(p, alpha),
                      _consistent_counts(p_binom, alpha), alpha, fit)


@dataclass(frozen=True)
class PairedComparison:
    """Paired effects ``d = a - b`` per replicate (one experiment each) and the tests on them.

    ``p_value``: two-sided Wilcoxon signed-rank (:data:`ZERO_METHOD`) that the effects are
    centred on 0; ``direction``: sign of the signed-rank sum (+1, -1, 0); ``p_equivalence``: TOST,
    the larger of the one-sided signed-rank p's that the effects lie above ``-delta`` and below
    ``+delta`` (``None`` without a margin); ``margin``: the paper's own effect and
    ``share_at_margin`` the share of replicates showing it or more, with its Wilson interval
    (the predictive probability that one paper-sized experiment shows the paper's margin).
    """

    n: int
    mean: float | None
    median: float | None
    n_positive: int
    n_negative: int
    n_ties: int
    direction: int
    p_value: float | None
    delta: float | None
    p_equivalence: float | None
    margin: float
    share_at_margin: float | None
    share_interval: tuple[float | None, float | None]

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["share_interval"] = list(self.share_interval)
        return d


def paired_comparison(
    a: Sequence[float | None], b: Sequence[float | None], *, margin: float = 0.0, delta: float | None = None,
    confidence: float = CONFIDENCE,
) -> PairedComparison:
    """Paired effects of ``a`` over ``b`` (same replicate); pairs with a missing side are dropped."""
    if len(a) != len(b):
        raise ValueError(f"paired values need equal lengths, got {len(a)} and {len(b)}")
    d = _finite([x - y for x, y in zip(a, b) if x is not None and y is not None])
    n = int(d.size)
    pos, neg = int((d > 0).sum()), int((d < 0).sum())
    if n == 0:
        return PairedComparison(0, None, None, 0, 0, 0, 0, None, delta, None, float(margin), None, (None, None))
    ranks = _st.rankdata(np.abs(d))  # Pratt: zeros take part in the ranking, then count for neither side
    direction = int(np.sign(float((np.sign(d) * ranks).sum())))
    p_eq = None
    if delta is not None and delta > 0:
        lo, hi = signed_rank_p(d + delta, alternative="greater"), signed_rank_p(d - delta, alternative="less")
        p_eq = None if lo is None or hi is None else max(lo, hi)
    hits = int((d >= margin).sum())
    return PairedComparison(n, float(d.mean()), float(np.median(d)), pos, neg, n - pos - neg, direction,
                            signed_rank_p(d), delta, p_eq, float(margin), hits / n,
                            proportion_interval(hits, n, confidence=confidence))


# --------------------------------------------------------------------------- multiplicity


def holm(p_values: Sequence[float | None]) -> list[float | None]:
    """Holm's step-down adjusted p-values (family-wise error control); ``None`` entries are not
    members of the family and stay ``None``. Adjusted ``p_(i) = max_{j <= i} min(1, (m - j + 1) p_(j))``
    over the ascending order (ties in the order by position)."""
    idx = [i for i, p in enumerate(p_values) if p is not None]
    order = sorted(idx, key=lambda i: (float(p_values[i]), i))
    m, running = len(order), 0.0
    out: list[float | None] = [None] * len(p_values)
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (m - rank) * float(p_values[i])))
        out[i] = running
    return out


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
