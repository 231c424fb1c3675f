"""A fitted :class:`~repro.model.classifier.GestureGMMClassifier` as JSON-ready data and back (no pickle)."""
from __future__ import annotations

import numpy as np
from sklearn.utils.validation import check_is_fitted

from repro.errors import ModelError
from repro.model.em import precision_cholesky
from repro.model.starts import best_start

__all__ = ["classifier_state", "restore_classifier"]


def classifier_state(clf) -> dict:
    """Parameters and fitted state as JSON-ready lists (no pickle)."""
    check_is_fitted(clf, "means_")
    params = clf.get_params()
    if not isinstance(params["random_state"], (int, type(None))):
        params["random_state"] = None
    return {
        "estimator": "repro.GestureGMMClassifier",
        "params": params,
        "classes": [str(c) for c in clf.classes_],
        "n_components": int(clf.n_components_),
        "n_landmarks": int(clf.n_landmarks_),
        "weights": clf.weights_.tolist(),
        "means": clf.means_.tolist(),
        "covariances": np.asarray(clf.covariances_).tolist(),
        "mapping": clf.mapping_.tolist(),
        "contingency": clf.contingency_.tolist(),
        "converged": bool(clf.converged_),
        "n_iter": int(clf.n_iter_),
        "lower_bound": float(clf.lower_bound_),
        "log_likelihood_trace": clf.log_likelihood_trace_.tolist(),
        "start_log_likelihoods": clf.start_log_likelihoods_.tolist(),
        "n_worse_starts": int(clf.n_worse_starts_),
    }


def restore_classifier(cls, state: dict):
    """A fitted ``cls`` instance rebuilt from :func:`classifier_state`'s dict."""
    missing = [k for k in ("params", "start_log_likelihoods", "n_worse_starts") if k not in state]
    if missing:
        raise ModelError(
            f"model state lacks {missing}: it was written by an older repro without EM-start "
            "records; refit the model"
        )
    clf = cls(**state["params"])
    clf.classes_ = np.asarray(state["classes"], dtype=object)
    clf.n_components_ = int(state["n_components"])
    clf.n_landmarks_ = int(state["n_landmarks"])
    clf.weights_ = np.asarray(state["weights"])
    clf.means_ = np.asarray(state["means"])
    per_point = clf.means_.shape[1]
    clf.n_features_in_ = per_point if clf.granularity == "points" else per_point // clf.n_landmarks_
    clf.covariances_ = np.asarray(state["covariances"])
    clf.precisions_cholesky_ = precision_cholesky(clf.covariances_, clf.covariance_type)
    clf.mapping_ = np.asarray(state["mapping"], dtype=np.int64)
    clf.contingency_ = np.asarray(state["contingency"], dtype=np.int64)
    clf.converged_ = bool(state["converged"])
    clf.n_iter_ = int(state["n_iter"])
    clf.lower_bound_ = float(state["lower_bound"])
    clf.log_likelihood_trace_ = np.asarray(state["log_likelihood_trace"])
    clf.start_log_likelihoods_ = np.asarray(state["start_log_likelihoods"], dtype=float)
    clf.best_start_ = best_start(clf.start_log_likelihoods_, clf.tol)
    clf.n_worse_starts_ = int(state["n_worse_starts"])
    return clf
