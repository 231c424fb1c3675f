"""From component assignments to gestures: the component -> class mapping and the vote.

Shared by the GMM classifier and the K-means baseline, so both are judged by the same rules.
"""
from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment

__all__ = ["MAPPINGS", "VOTING_RULES", "map_components", "count_votes", "majority_decision"]

MAPPINGS = ("hungarian", "majority")
"""How components become classes (:func:`map_components`)."""
VOTING_RULES = ("majority", "sum_log_prob")
"""How a video's voter decisions become one class (the classifier's ``voting``)."""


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
    (e.g. summed log-responsibility) wins, then the earlier class."""
    tied = counts == counts.max(axis=1, keepdims=True)
    if tie_break is None:
        return tied.argmax(axis=1)
    score = np.where(tied, tie_break, -np.inf)
    return np.where(np.isfinite(score).any(axis=1), score.argmax(axis=1), tied.argmax(axis=1))
