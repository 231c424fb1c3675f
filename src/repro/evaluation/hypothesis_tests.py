"""Tests on paired replicates: signed-rank, paired differences, TOST equivalence and Holm's adjustment.

A claim that one score beats another is judged on the per-replicate effects ``a - b`` (one
experiment each); the tests are scipy.stats's (``wilcoxon``, ``rankdata``), Holm's step-down
adjustment (not in scipy) is the only arithmetic written here. Conventions as in
:mod:`repro.evaluation.stats`.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any, Sequence

import numpy as np
from scipy import stats as _st

from repro.evaluation.stats import CONFIDENCE, finite_values, mean_interval, proportion_interval

__all__ = [
    "ZERO_METHOD",
    "signed_rank_p",
    "PairedDifference",
    "paired_difference",
    "PairedComparison",
    "paired_comparison",
    "holm",
]

ZERO_METHOD = "pratt"
"""How the signed-rank tests treat zero differences (ties of a pair): Pratt's method keeps them
in the ranking and drops them from the statistic, so ties weaken the evidence instead of being
discarded (``"wilcox"`` drops them before ranking, and with 11 of 20 tied pairs tests 9)."""


def signed_rank_p(x: Sequence[float], *, alternative: str = "two-sided") -> float | None:
    """p-value of the Wilcoxon signed-rank test of ``x`` about 0 (``scipy.stats.wilcoxon`` with
    :data:`ZERO_METHOD`); 1.0 when every value is 0, ``None`` below two non-zero values."""
    x = finite_values(x)
    nonzero = int(np.count_nonzero(x))
    if x.size and nonzero == 0:
        return 1.0
    if nonzero < 2:
        return None
    return float(_st.wilcoxon(x, zero_method=ZERO_METHOD, alternative=alternative).pvalue)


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
    d = finite_values([x - y for x, y in zip(a, b) if x is not None and y is not None])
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
