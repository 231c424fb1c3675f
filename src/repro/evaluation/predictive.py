"""Predictive checks: would one experiment of the paper's size show the paper's number?

The paper's value is set against the distribution of one paper-sized experiment, not against the
mean of many: the empirical rank check of replicate values (:func:`predictive_check`) and, for
counts, the beta-binomial fitted to per-replicate counts (:func:`count_predictive_check`) or the
pooled binomial's (:func:`binomial_predictive_interval`). The distributions are scipy.stats's
(``betabinom``, ``chi2_contingency``); the rank p-value's counts are the only arithmetic written
here. Conventions as in :mod:`repro.evaluation.stats`.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any, Iterable, Sequence

import numpy as np
from scipy import stats as _st

from repro.evaluation.stats import CONFIDENCE, finite_values

__all__ = [
    "binomial_predictive_interval",
    "PredictiveCheck",
    "predictive_check",
    "BetaBinomialFit",
    "fit_betabinom",
    "CountCheck",
    "count_predictive_check",
]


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
    x = np.sort(finite_values(values))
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
