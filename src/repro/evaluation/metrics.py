"""Evaluation metrics: silhouette as the paper uses it, accuracy with honest intervals,
agreement of clusters with gestures, and timing (intervals: :mod:`repro.evaluation.stats`).

The paper's Silhouette score (Tables III/IV) is read here as
``sklearn.metrics.silhouette_score`` of the points the GMM was fitted on, labelled by their most
responsible component -- a measure of how well separated the model's own clusters are, not of
whether they match the gestures. ARI/NMI against the true gestures and accuracy sit beside it
for that reason.
"""
from __future__ import annotations

import time
from typing import Callable, Sequence

import numpy as np
from sklearn import metrics as skm

from repro.evaluation.stats import proportion_interval

__all__ = [
    "silhouette",
    "accuracy_with_interval",
    "cluster_agreement",
    "per_class_scores",
    "confusion",
    "best_time",
]


def silhouette(points: np.ndarray, labels: np.ndarray, *, metric: str = "euclidean") -> tuple[float | None, str | None]:
    """Silhouette score of ``points`` (n, d) under ``labels`` (n,).

    Returns ``(score, None)``, or ``(None, reason)`` where the score is undefined (fewer than
    2 or more than n - 1 distinct labels): an explicit gap, never a silent NaN.
    """
    n_labels = len(np.unique(labels))
    if n_labels < 2:
        return None, f"undefined: all {len(labels)} points fall into one cluster"
    if n_labels > len(labels) - 1:
        return None, f"undefined: {n_labels} clusters for {len(labels)} points"
    return float(skm.silhouette_score(points, labels, metric=metric)), None


def accuracy_with_interval(y_true: Sequence, y_pred: Sequence) -> dict[str, float]:
    """Accuracy, number correct, n, and the Wilson 95 % interval."""
    y_true, y_pred = np.asarray(y_true), np.asarray(y_pred)
    correct = int((y_true == y_pred).sum())
    n = len(y_true)
    low, high = proportion_interval(correct, n)
    return {"accuracy": correct / n if n else float("nan"), "correct": correct, "n": n, "ci_low": low, "ci_high": high}


def cluster_agreement(true_labels: Sequence, clusters: Sequence) -> dict[str, float]:
    """Adjusted Rand index and normalised mutual information of clusters vs. true labels."""
    return {
        "ari": float(skm.adjusted_rand_score(true_labels, clusters)),
        "nmi": float(skm.normalized_mutual_info_score(true_labels, clusters)),
    }


def per_class_scores(y_true: Sequence, y_pred: Sequence, classes: Sequence[str]) -> dict[str, dict[str, float]]:
    """Precision and recall per class (0 where undefined, e.g. a class never predicted)."""
    precision, recall, f1, support = skm.precision_recall_fscore_support(
        y_true, y_pred, labels=list(classes), zero_division=0
    )
    return {
        c: {"precision": float(p), "recall": float(r), "f1": float(f), "support": int(s)}
        for c, p, r, f, s in zip(classes, precision, recall, f1, support)
    }


def confusion(y_true: Sequence, y_pred: Sequence, classes: Sequence[str]) -> list[list[int]]:
    """Confusion matrix (rows: true class, columns: predicted), as nested lists."""
    return skm.confusion_matrix(y_true, y_pred, labels=list(classes)).tolist()


def best_time(fn: Callable[[], object], *, repeats: int = 5) -> float:
    """Fastest wall time of ``repeats`` calls of ``fn`` (the least disturbed by other load)."""
    best = float("inf")
    for _ in range(max(1, repeats)):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return best
