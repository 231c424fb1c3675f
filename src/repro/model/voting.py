"""From component assignments to gestures: the component -> class mapping and the vote.

Shared by the GMM classifier and the K-means baseline, so both are judged by the same rules.
"""
from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment

from repro.model.defaults import MAPPINGS, VOTING_RULES

__all__ = [
    "MAPPINGS", "VOTING_RULES", "TIE_RTOL", "first_max", "canonical_order", "map_components", "count_votes",
    "majority_decision",
]


TIE_RTOL = 1e-9
"""Two floats that a decision compares (log-responsibilities, summed log-responsibilities,
component means) are a tie when they differ by at most this fraction of their scale (at least
1). Ties go to the earlier candidate, so a decision never hangs on the last bits: BLAS kernels
and SIMD paths of other CPUs move these values by 1e-16 to 1e-12 relative (measured:
docs/determinism.md), values that are mathematically equal (a symmetric point, two starts that
reach one optimum) differ by that much, while candidates that really differ are apart by far
more than 1e-9."""


def first_max(values: np.ndarray, axis: int = -1) -> np.ndarray:
    """Index of the first entry within :data:`TIE_RTOL` of the maximum along ``axis``
    (``np.argmax`` with near-ties going to the earlier index; an all ``-inf`` slice gives 0)."""
    values = np.asarray(values, dtype=float)
    top = np.max(values, axis=axis, keepdims=True)
    finite_top = np.where(np.isfinite(top), top, 0.0)
    slack = TIE_RTOL * np.maximum(1.0, np.abs(finite_top))
    return np.argmax(values >= top - slack, axis=axis)


def _quantised(values: np.ndarray) -> np.ndarray:
    """``values`` (n, d) rounded to :data:`TIE_RTOL` of each column's scale, so that sorting by
    them does not depend on the last bits."""
    scale = np.maximum(np.max(np.abs(values), axis=0, keepdims=True), np.finfo(float).tiny)
    return np.round(values / (scale * TIE_RTOL)) * TIE_RTOL


def canonical_order(means: np.ndarray, mapping: np.ndarray | None = None) -> np.ndarray:
    """Order of mixture components that depends on the fit, not on how EM happened to label it.

    Components sort by the class they map to (``mapping``, class index; ``-1``, a component
    mapped to no class, after all others), then lexicographically by their mean (first
    coordinate first), each coordinate rounded to :data:`TIE_RTOL` of its scale so that last
    bits cannot swap two components; components with equal means keep their order.
    Without ``mapping``, the order is by mean only.

    Returns
    -------
    order : ndarray of shape (K,)
        ``order[i]`` is the current index of the component that goes to position ``i``.
    """
    means = np.asarray(means, dtype=float)
    quantised = _quantised(means)
    keys = [quantised[:, j] for j in reversed(range(means.shape[1]))]  # np.lexsort: last key primary
    if mapping is not None:
        mapping = np.asarray(mapping)
        keys.append(np.where(mapping < 0, np.iinfo(np.int64).max, mapping))
    return np.lexsort(keys)  # stable: equal keys keep their order


def map_components(contingency: np.ndarray, how: str = "hungarian") -> np.ndarray:
    """Class index per component from the (K, n_classes) contingency table.

    ``hungarian``: the one-to-one assignment maximising the number of agreeing points
    (scipy ``linear_sum_assignment``); components left over when K exceeds the number of
    classes take their majority class. ``majority``: each component takes its most frequent class.
    """
    majority = contingency.argmax(axis=1)
    if how == "majority":
        return majority
    if how != "hungarian":
        raise ValueError(f"mapping must be one of {MAPPINGS}, got '{how}'")
    rows, cols = linear_sum_assignment(contingency, maximize=True)
    mapping = majority.copy()
    mapping[rows] = cols
    return mapping


def count_votes(votes: np.ndarray, n_classes: int) -> np.ndarray:
    """Votes per class: ``votes`` (n_videos, n_voters) of class indices (-1 = no class) ->
    counts (n_videos, n_classes)."""
    n = votes.shape[0]
    counts = np.zeros((n, n_classes), dtype=np.int64)
    rows = np.repeat(np.arange(n), votes.shape[1])
    flat = votes.reshape(-1)
    keep = flat >= 0
    np.add.at(counts, (rows[keep], flat[keep]), 1)
    return counts


def majority_decision(counts: np.ndarray, tie_break: np.ndarray | None = None) -> np.ndarray:
    """Class with most votes per video; among tied classes the larger ``tie_break`` score
    (e.g. summed log-responsibility) wins, then the earlier class (also when the scores are
    within :data:`TIE_RTOL` of each other: :func:`first_max`)."""
    tied = counts == counts.max(axis=1, keepdims=True)
    if tie_break is None:
        return tied.argmax(axis=1)
    score = np.where(tied, tie_break, -np.inf)
    return np.where(np.isfinite(score).any(axis=1), first_max(score, axis=1), tied.argmax(axis=1))
