"""Baselines on the same features as the GMM.

* **Maharani et al. (2018)**, the paper's Silhouette baseline: K-means clustering and an SVM.
  K-means with the same K on the same points gives the baseline silhouettes (Tables III/IV);
  its clusters, mapped to gestures and voted like the GMM's components, give a K-means
  accuracy; an SVM trained on each video's feature vector gives the baseline accuracy.
* **Supervised reference**: logistic regression on the same per-video vectors -- what a
  labelled model reaches on these features, i.e. the ceiling for the unsupervised ones.
"""
from __future__ import annotations

import numpy as np

from repro.config.stages import REFERENCE_MODELS  # the baseline schema's options
from repro.evaluation.metrics import silhouette
from repro.model.voting import count_votes, majority_decision, map_components

__all__ = ["KMeansBaseline", "fit_svm", "fit_reference", "REFERENCE_MODELS"]



class KMeansBaseline:
    """K-means on the GMM's points, with the GMM's mapping and vote.

    Parameters
    ----------
    n_clusters : int
    seed : int
    mapping : {'hungarian', 'majority'}
    """

    def __init__(self, n_clusters: int, *, seed: int, mapping: str = "hungarian"):
        self.n_clusters = n_clusters
        self.seed = seed
        self.mapping = mapping

    def fit(self, points: np.ndarray, point_labels: np.ndarray, n_classes: int) -> "KMeansBaseline":
        """``points`` (n, d), ``point_labels`` (n,) class indices of the points' videos."""
        from sklearn.cluster import KMeans

        self.kmeans_ = KMeans(n_clusters=self.n_clusters, n_init=10, random_state=self.seed).fit(points)
        contingency = np.zeros((self.n_clusters, n_classes), dtype=np.int64)
        np.add.at(contingency, (self.kmeans_.labels_, point_labels), 1)
        self.mapping_ = map_components(contingency, self.mapping)
        self.labels_ = self.kmeans_.labels_
        self.n_classes_ = n_classes
        return self

    def clusters(self, points: np.ndarray) -> np.ndarray:
        return self.kmeans_.predict(points)

    def predict_videos(self, points: np.ndarray, n_voters: int) -> np.ndarray:
        """Class index per video from its ``n_voters`` consecutive points."""
        votes = self.mapping_[self.clusters(points)].reshape(-1, n_voters)
        counts = count_votes(votes, self.n_classes_)
        # Ties: the cluster closest to more of the video's points is not defined by K-means,
        # so ties go to the earlier class (documented in the README).
        return majority_decision(counts)

    def silhouette(self, points: np.ndarray, *, metric: str = "euclidean"):
        return silhouette(points, self.clusters(points), metric=metric)


def fit_svm(X: np.ndarray, y: np.ndarray, *, kernel: str = "rbf", C: float = 1.0):
    """SVM on per-video feature vectors ``X`` (n_videos, D)."""
    from sklearn.svm import SVC

    return SVC(kernel=kernel, C=C).fit(X, y)


def fit_reference(X: np.ndarray, y: np.ndarray, *, kind: str = "logistic_regression", seed: int = 0):
    """Supervised reference on per-video feature vectors ``X`` (n_videos, D)."""
    if kind not in REFERENCE_MODELS:
        raise ValueError(f"baseline.reference must be one of {', '.join(REFERENCE_MODELS)}, got '{kind}'")
    from sklearn.linear_model import LogisticRegression

    return LogisticRegression(max_iter=2000, random_state=seed).fit(X, y)
