"""Which worlds the paper's Table III makes plausible: rejection ABC with Hotelling's prediction
region of one paper-sized experiment (:mod:`repro.multiverse`)."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Iterable, Mapping, Sequence

import numpy as np
from scipy import stats as sstats

from repro.claims import evidence_class
from repro.claims.estimands import ALPHA

__all__ = ["CONDITIONING", "Conditioning", "condition", "conditioning_targets", "claim_class", "plain"]

CONDITIONING = "conditioning"
"""The evidence class of the claims the worlds are conditioned on (never counted)."""


@dataclass(frozen=True)
class Conditioning:
    """How plausible a paper-sized experiment of one world makes the observed values."""

    accepted: bool
    p_value: float | None
    d2: float | None
    """Mahalanobis distance squared of the observation to the replicates' mean (sample covariance)."""
    statistic: float | None
    """The F statistic ``n (n - k) / (k (n - 1) (n + 1)) d2``."""
    critical: float | None
    """``F_{1-alpha}(k, n - k)``: accepted iff ``statistic <= critical``."""
    kernel_weight: float | None
    n: int
    means: list[float]
    sds: list[float]
    reason: str

    def to_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


def condition(values: np.ndarray | Sequence[Sequence[float]], observed: Sequence[float], *,
              alpha: float = ALPHA) -> Conditioning:
    """Accept or reject one world (rejection ABC, Hotelling's prediction region; module docstring).

    Parameters
    ----------
    values : (n, k) array
        The world's replicates of the ``k`` conditioning statistics (rows with a missing value
        are dropped).
    observed : sequence of k floats
        The paper's values.
    """
    x = np.asarray(values, dtype=float)
    y = np.asarray(observed, dtype=float)
    if x.ndim != 2 or x.shape[1] != y.size:
        raise ValueError(f"values must be (n, {y.size}), got {x.shape}")
    x = x[np.all(np.isfinite(x), axis=1)]
    n, k = x.shape
    means = x.mean(axis=0).tolist() if n else [math.nan] * k
    sds = x.std(axis=0, ddof=1).tolist() if n > 1 else [math.nan] * k
    if n < k + 2:
        return Conditioning(False, None, None, None, None, None, n, means, sds,
                            f"{n} replicate(s): at least {k + 2} are needed for a prediction region of {k} statistic(s)")
    cov = np.atleast_2d(np.cov(x, rowvar=False, ddof=1))
    diff = y - x.mean(axis=0)
    d2 = float(diff @ np.linalg.pinv(cov, hermitian=True) @ diff)
    if not np.all(np.linalg.eigvalsh(cov) > 1e-15 * max(1.0, float(np.trace(cov)))):
        # a degenerate world (a statistic without spread) makes only its own values plausible
        acc = bool(np.allclose(diff, 0.0))
        return Conditioning(acc, 1.0 if acc else 0.0, d2, None, None, math.exp(-d2 / 2), n, means, sds,
                            "the replicates have no spread in some direction: accepted only at their exact mean")
    stat = n * (n - k) / (k * (n - 1) * (n + 1)) * d2
    p = float(sstats.f.sf(stat, k, n - k))
    crit = float(sstats.f.isf(alpha, k, n - k))
    acc = p > alpha
    reason = (f"Mahalanobis d2 {d2:.3g} over n={n} replicates: F = {stat:.3g} vs F_{1 - alpha:g}({k}, {n - k}) = "
              f"{crit:.3g}, p = {p:.3g}: {'accepted' if acc else 'rejected'}")
    return Conditioning(acc, p, d2, stat, crit, math.exp(-d2 / 2), n, means, sds, reason)


def conditioning_targets(specs: Iterable[Mapping[str, Any]], data_source: str = "synthetic") -> dict[str, float]:
    """metric -> paper value of the point claims of evidence class ``conditioning``."""
    out = {}
    for s in specs:
        if claim_class(s, data_source) == CONDITIONING and plain(s.get("rule")) == "predictive":
            out[str(s["metric"])] = float(s["paper_value"])
    return out


def plain(v: Any) -> Any:
    """An enum member's value, anything else as it is (a claim spec's fields as YAML gives them)."""
    return getattr(v, "value", v)


def claim_class(spec: Mapping[str, Any], data_source: str) -> str:
    """A claim spec's evidence class for worlds of ``data_source`` (:func:`repro.claims.evidence_class`)."""
    return evidence_class(spec, data_source=data_source)
