"""GestureGMMClassifier: the paper's unsupervised GMM recogniser as a scikit-learn estimator.

Fit: every landmark of every training video is one point (granularity ``points``; the paper's
80 x 21 = 1680 points of 3 variances), a K-component Gaussian mixture is fitted by EM, and
components are mapped to gestures with the training labels (the paper does not say how; the
Hungarian assignment on the component x gesture contingency table is the default).
Predict: each landmark goes to its most responsible component, i.e. votes for that
component's gesture, and the video takes the majority over its 21 landmarks (Table II).
"""
from __future__ import annotations

import warnings
from numbers import Integral, Real

import numpy as np
import scipy.sparse as sp
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.utils._param_validation import Interval, StrOptions
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import check_array, column_or_1d, check_is_fitted, check_random_state

from repro.errors import DataError, ModelError
from repro.model.voting import count_votes, majority_decision, map_components
from repro.model.em import (
    COVARIANCE_TYPES,
    EMResult,
    e_step,
    fit_em,
    initial_responsibilities,
    logsumexp,
    m_step,
    precision_cholesky,
)

__all__ = ["GestureGMMClassifier", "WORSE_OPTIMUM_TOLERANCE"]

WORSE_OPTIMUM_TOLERANCE = 0.01
"""A start ended in a *worse optimum* when its final mean log-likelihood (per point, in nats)
lies more than this below the best start's. EM stops when one iteration changes the mean
log-likelihood by less than ``tol`` (1e-3 by default), so starts that reach the same optimum
agree to about that; the bad optima met on landmark features lie about 1 nat per point lower
(issue 10), far beyond this threshold."""

_INITS = ("kmeans", "k-means++", "random", "random_from_data")


def _check_features(X, *, name: str = "X") -> np.ndarray:
    """Validate features: (n_videos, n_landmarks, d), or (n_samples, d) read as one landmark
    per sample (generic tabular data). NaN/inf are errors, not metrics.

    Raises :class:`DataError` (a ``ValueError``) with scikit-learn's own wording for sparse,
    complex, non-numeric or empty input, so the estimator checks recognise it.
    """
    if sp.issparse(X):
        raise DataError(f"{name}: sparse input is not supported; pass a dense array of "
                        "shape (n_videos, n_landmarks, n_features)")
    try:
        X = check_array(X, allow_nd=True, dtype=np.float64, ensure_all_finite=False, input_name=name)
    except ValueError as exc:
        raise DataError(str(exc)) from exc
    if X.ndim == 2:
        X = X[:, None, :]
    if X.ndim != 3:
        raise DataError(
            f"{name} must have shape (n_videos, n_landmarks, n_features) -- e.g. (n, 21, 3) "
            f"variance features -- got shape {X.shape}; use make_pipeline(VarianceFeatures(), ...) "
            "for raw landmark clips"
        )
    bad = ~np.isfinite(X)
    if bad.any():
        video = int(np.flatnonzero(bad.any(axis=(1, 2)))[0])
        raise DataError(
            f"{name} contains {int(bad.sum())} NaN/inf feature value(s) (first in video index "
            f"{video}); features must be finite -- check the landmark data for landmarks never detected"
        )
    return X


def _sklearn_precisions(covariances: np.ndarray, covariance_type: str) -> np.ndarray:
    if covariance_type in ("full", "tied"):
        return np.linalg.inv(covariances)
    return 1.0 / covariances


class GestureGMMClassifier(ClassifierMixin, BaseEstimator):
    """Gaussian-mixture gesture recogniser with landmark voting.

    Parameters
    ----------
    n_components : int or None, default=None
        Number of mixture components K; ``None`` uses the number of classes in ``y``
        (the paper: K = number of tasks).
    backend : {'paper', 'sklearn'}, default='paper'
        ``paper``: the paper's EM in numpy (:mod:`repro.model.em`). ``sklearn``:
        :class:`sklearn.mixture.GaussianMixture`. Both start from identical initial parameters.
    covariance_type : {'full', 'diag', 'spherical', 'tied'}, default='full'
    reg_covar : float, default=1e-6
        Added to covariance diagonals; keeps collapsed components invertible.
    tol : float, default=1e-3
        Convergence threshold on the change of the mean log-likelihood.
    max_iter : int, default=100
    n_init : int, default=1
        Number of EM starts (each from its own draw of ``init_params``); the one with the
        highest final mean log-likelihood is kept. The paper describes a single run of EM.
    init_params : {'kmeans', 'k-means++', 'random', 'random_from_data'}, default='kmeans'
    random_state : int, RandomState or None, default=None
    granularity : {'points', 'videos'}, default='points'
        ``points``: each landmark of each video is one d-dimensional point (the paper).
        ``videos``: each video is one ``n_landmarks * d`` vector.
    mapping : {'hungarian', 'majority'}, default='hungarian'
        Component -> class assignment from the training labels. ``hungarian``: one-to-one
        assignment maximising agreement (scipy ``linear_sum_assignment``); components left
        over when K exceeds the number of classes take their majority class. ``majority``:
        each component takes the most frequent class among its points.
    voting : {'majority', 'sum_log_prob'}, default='majority'
        ``majority``: the class with most landmark votes; ties go to the class with the larger
        summed log-responsibility, then to the earlier class. ``sum_log_prob``: the class with
        the largest sum over landmarks of log class-responsibility.

    Attributes
    ----------
    classes_ : ndarray of shape (n_classes,)
    n_components_ : int
    weights_ : ndarray of shape (K,)
    means_ : ndarray of shape (K, D)
    covariances_ : ndarray (shape by covariance_type)
    precisions_cholesky_ : ndarray
    converged_ : bool
    n_iter_ : int
    lower_bound_ : float
        Final mean log-likelihood of the training points.
    log_likelihood_trace_ : ndarray of shape (n_iter_,)
        Mean log-likelihood entering each EM iteration of the best initialisation.
    start_log_likelihoods_ : ndarray of shape (n_init,)
        Mean log-likelihood of the training points under every EM start's final parameters,
        in the order the starts were drawn; the kept start is the highest (``lower_bound_``).
    best_start_ : int
        Index of the kept start in ``start_log_likelihoods_``.
    n_worse_starts_ : int
        Starts whose final mean log-likelihood lies more than
        :data:`WORSE_OPTIMUM_TOLERANCE` below the best one (a worse local optimum).
    mapping_ : ndarray of shape (K,)
        Class index of each component (-1: a component that maps to no class).
    contingency_ : ndarray of shape (K, n_classes)
        Training points per (argmax component, true class).
    n_landmarks_ : int
        Landmarks per video seen in fit (21 for the paper's features).
    """

    _parameter_constraints: dict = {
        "n_components": [Interval(Integral, 1, None, closed="left"), None],
        "backend": [StrOptions({"paper", "sklearn"})],
        "covariance_type": [StrOptions(set(COVARIANCE_TYPES))],
        "reg_covar": [Interval(Real, 0.0, None, closed="left")],
        "tol": [Interval(Real, 0.0, None, closed="left")],
        "max_iter": [Interval(Integral, 1, None, closed="left")],
        "n_init": [Interval(Integral, 1, None, closed="left")],
        "init_params": [StrOptions(set(_INITS))],
        "random_state": ["random_state"],
        "granularity": [StrOptions({"points", "videos"})],
        "mapping": [StrOptions({"hungarian", "majority"})],
        "voting": [StrOptions({"majority", "sum_log_prob"})],
    }

    def __init__(
        self,
        n_components: int | None = None,
        *,
        backend: str = "paper",
        covariance_type: str = "full",
        reg_covar: float = 1e-6,
        tol: float = 1e-3,
        max_iter: int = 100,
        n_init: int = 1,
        init_params: str = "kmeans",
        random_state=None,
        granularity: str = "points",
        mapping: str = "hungarian",
        voting: str = "majority",
    ):
        self.n_components = n_components
        self.backend = backend
        self.covariance_type = covariance_type
        self.reg_covar = reg_covar
        self.tol = tol
        self.max_iter = max_iter
        self.n_init = n_init
        self.init_params = init_params
        self.random_state = random_state
        self.granularity = granularity
        self.mapping = mapping
        self.voting = voting

    # ------------------------------------------------------------------ geometry

    def points(self, X) -> np.ndarray:
        """The points the mixture lives on: (n_videos * n_landmarks, d) for ``points``
        granularity, (n_videos, n_landmarks * d) for ``videos``."""
        X = _check_features(X)
        return X.reshape(-1, X.shape[2]) if self.granularity == "points" else X.reshape(X.shape[0], -1)

    def _voters(self, X: np.ndarray) -> tuple[np.ndarray, int]:
        """Points and voters per video (21 landmarks, or 1 for ``videos`` granularity)."""
        n, L, _ = X.shape
        if self.granularity == "points":
            return X.reshape(n * L, -1), L
        return X.reshape(n, -1), 1

    # ------------------------------------------------------------------ fit

    def fit(self, X, y=None):
        """Fit the mixture on training features and map components to classes.

        Parameters
        ----------
        X : array-like of shape (n_videos, n_landmarks, d)
            Per-landmark features of each training video (e.g. variances, normalised).
        y : array-like of shape (n_videos,), optional
            Gesture of each video; used only to map components to gestures. Without it, the
            classes are the component indices.

        Returns
        -------
        self
        """
        self._validate_params()
        X = _check_features(X)
        points, voters = self._voters(X)
        if y is None:
            classes = None
            labels = None
        else:
            y = column_or_1d(y, warn=True)  # (n, 1) -> (n,) with sklearn's DataConversionWarning
            check_classification_targets(y)  # a continuous target is a ValueError, as in sklearn
            if y.shape != (X.shape[0],):
                raise DataError(f"y must have one label per video ({X.shape[0]}), got shape {y.shape}")
            classes, labels = np.unique(y, return_inverse=True)
        K = self.n_components if self.n_components is not None else (
            len(classes) if classes is not None else None
        )
        if K is None:
            raise ModelError(
                f"{type(self).__name__} requires y to be passed, but the target y is None "
                "(n_components=None takes K from the number of classes in y; set n_components to fit without labels)"
            )
        if K > points.shape[0]:
            raise ModelError(
                f"n_components={K} exceeds the number of points ({points.shape[0]}); "
                f"{'reduce n_components or ' if self.granularity == 'videos' else ''}add training videos"
            )
        n_distinct = len(np.unique(points, axis=0))
        if K > n_distinct:
            raise ModelError(
                f"n_components={K} exceeds the {n_distinct} distinct training points; the mixture "
                "cannot separate identical points"
            )

        best, start_lls = self._fit_mixture(points, K)
        self.start_log_likelihoods_ = start_lls
        self.best_start_ = int(np.argmax(start_lls))
        self.n_worse_starts_ = _count_worse(start_lls)
        self.n_components_ = K
        self.n_landmarks_ = X.shape[1]
        self.n_features_in_ = X.shape[2]  # features per landmark (3 variances for the paper)
        self.weights_ = best.weights
        self.means_ = best.means
        self.covariances_ = best.covariances
        self.precisions_cholesky_ = best.precisions_cholesky
        self.converged_ = best.converged
        self.n_iter_ = best.n_iter
        self.log_likelihood_trace_ = best.log_likelihood_trace
        self.lower_bound_, log_resp = e_step(
            points, best.weights, best.means, best.precisions_cholesky, self.covariance_type
        )
        if not best.converged:
            warnings.warn(
                f"EM did not converge in {self.max_iter} iterations (tol={self.tol}); increase "
                "max_iter or tol",
                RuntimeWarning,
                stacklevel=2,
            )

        components = log_resp.argmax(axis=1)
        if classes is None:
            self.classes_ = np.arange(K)
            self.mapping_ = np.arange(K)
            self.contingency_ = np.diag(np.bincount(components, minlength=K))
        else:
            point_labels = np.repeat(labels, voters)
            contingency = np.zeros((K, len(classes)), dtype=np.int64)
            np.add.at(contingency, (components, point_labels), 1)
            self.classes_ = classes
            self.contingency_ = contingency
            self.mapping_ = map_components(contingency, self.mapping)
        return self

    def _fit_mixture(self, points: np.ndarray, K: int) -> tuple[EMResult, np.ndarray]:
        """Best of ``n_init`` EM starts and every start's final mean log-likelihood (n_init,)."""
        rng = check_random_state(self.random_state)
        best: EMResult | None = None
        finals: list[float] = []
        for _ in range(self.n_init):
            resp = initial_responsibilities(points, K, init=self.init_params, random_state=rng)
            w0, m0, c0 = m_step(points, resp, reg_covar=self.reg_covar, covariance_type=self.covariance_type)
            if self.backend == "paper":
                result = fit_em(
                    points, weights=w0, means=m0, covariances=c0, covariance_type=self.covariance_type,
                    reg_covar=self.reg_covar, tol=self.tol, max_iter=self.max_iter,
                )
            else:
                result = self._fit_sklearn(points, K, w0, m0, c0)
            # the mean log-likelihood *after* the last M-step (the trace's last entry is the one
            # entering it): the number lower_bound_ reports, so starts and the kept fit agree
            final, _ = e_step(points, result.weights, result.means, result.precisions_cholesky, self.covariance_type)
            if best is None or final > max(finals):
                best = result
            finals.append(final)
        assert best is not None
        return best, np.asarray(finals, dtype=float)

    def _fit_sklearn(self, points, K, w0, m0, c0) -> EMResult:
        from sklearn.exceptions import ConvergenceWarning
        from sklearn.mixture import GaussianMixture

        # Explicit initial parameters make scikit-learn start where the paper backend starts;
        # its own init is then unused ("random_from_data" is merely the cheapest to skip).
        gm = GaussianMixture(
            n_components=K,
            covariance_type=self.covariance_type,
            tol=self.tol,
            reg_covar=self.reg_covar,
            max_iter=self.max_iter,
            n_init=1,
            init_params="random_from_data",
            weights_init=w0,
            means_init=m0,
            precisions_init=_sklearn_precisions(c0, self.covariance_type),
            random_state=0,
        )
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            try:
                gm.fit(points)
            except ValueError as exc:  # scikit-learn's message for an ill-defined covariance
                raise ModelError(
                    f"scikit-learn GaussianMixture failed: {exc} (increase model.reg_covar)"
                ) from exc
        return EMResult(
            weights=gm.weights_,
            means=gm.means_,
            covariances=gm.covariances_,
            precisions_cholesky=gm.precisions_cholesky_,
            log_likelihood_trace=np.asarray(gm.lower_bounds_, dtype=float),
            n_iter=int(gm.n_iter_),
            converged=bool(gm.converged_),
        )

    # ------------------------------------------------------------------ predict

    def predict_log_resp(self, X) -> np.ndarray:
        """Log-responsibilities of every voter, shape (n_videos, n_voters, K).

        ``n_voters`` is the number of landmarks (``points``) or 1 (``videos``).
        """
        check_is_fitted(self, "means_")
        X = _check_features(X)
        if X.shape[1] != self.n_landmarks_:
            raise DataError(f"X has {X.shape[1]} landmarks per video; the model was fitted on {self.n_landmarks_}")
        if X.shape[2] != self.n_features_in_:
            raise DataError(
                f"X has {X.shape[2]} features, but {type(self).__name__} is expecting "
                f"{self.n_features_in_} features as input (per landmark)"
            )
        points, voters = self._voters(X)
        _, log_resp = e_step(points, self.weights_, self.means_, self.precisions_cholesky_, self.covariance_type)
        return log_resp.reshape(X.shape[0], voters, -1)

    def predict_components(self, X) -> np.ndarray:
        """Most responsible component of every voter, shape (n_videos, n_voters)."""
        return self.predict_log_resp(X).argmax(axis=2)

    def class_log_resp(self, X) -> np.ndarray:
        """Log of each class's share of responsibility per voter, shape (n_videos, n_voters, n_classes).

        A class's share is the sum of the responsibilities of the components mapped to it
        (``-inf`` for a class no component maps to).
        """
        return self._class_log_resp(self.predict_log_resp(X))

    def _class_log_resp(self, log_resp: np.ndarray) -> np.ndarray:
        out = np.full(log_resp.shape[:2] + (len(self.classes_),), -np.inf)
        for c in range(len(self.classes_)):
            members = self.mapping_ == c
            if members.any():
                out[..., c] = logsumexp(log_resp[..., members], axis=2)
        return out

    def vote_counts(self, X) -> np.ndarray:
        """Landmark votes per class, shape (n_videos, n_classes) (the paper's Table II count)."""
        check_is_fitted(self, "means_")
        votes = self.mapping_[self.predict_components(X)]  # (n, voters) class index or -1
        return count_votes(votes, len(self.classes_))

    def decide(self, X) -> dict[str, np.ndarray]:
        """Everything the vote produces, from one E-step.

        Returns
        -------
        dict with
            ``predicted`` (n_videos,) class index, ``counts`` (n_videos, n_classes) landmark
            votes, ``summed_log_resp`` (n_videos, n_classes), ``components`` (n_videos,
            n_voters) argmax component, ``log_resp`` (n_videos, n_voters, K).
        """
        log_resp = self.predict_log_resp(X)
        components = log_resp.argmax(axis=2)
        counts = count_votes(self.mapping_[components], len(self.classes_))
        summed = self._class_log_resp(log_resp).sum(axis=1)  # (n, C), -inf: class without component
        if self.voting == "sum_log_prob":
            decision = summed.argmax(axis=1)
        else:
            decision = majority_decision(counts, summed)
        return {
            "predicted": decision,
            "counts": counts,
            "summed_log_resp": summed,
            "components": components,
            "log_resp": log_resp,
        }

    def predict(self, X) -> np.ndarray:
        """Gesture of each video, shape (n_videos,)."""
        check_is_fitted(self, "means_")  # before classes_ is read: NotFittedError, not AttributeError
        return self.classes_[self.decide(X)["predicted"]]

    def predict_proba(self, X) -> np.ndarray:
        """Class probabilities per video, shape (n_videos, n_classes).

        ``majority`` voting: the share of landmark votes each class received. ``sum_log_prob``:
        the normalised ``exp`` of the summed log class-responsibilities (the posterior if the
        landmarks were independent).
        """
        d = self.decide(X)
        if self.voting == "sum_log_prob":
            summed = d["summed_log_resp"]
            return np.exp(summed - logsumexp(summed, axis=1)[:, None])
        counts = d["counts"]
        return counts / np.maximum(counts.sum(axis=1, keepdims=True), 1)

    # ------------------------------------------------------------------ persistence

    def to_dict(self) -> dict:
        """Parameters and fitted state as JSON-ready lists (no pickle)."""
        check_is_fitted(self, "means_")
        params = self.get_params()
        if not isinstance(params["random_state"], (int, type(None))):
            params["random_state"] = None
        return {
            "estimator": "repro.GestureGMMClassifier",
            "params": params,
            "classes": [str(c) for c in self.classes_],
            "n_components": int(self.n_components_),
            "n_landmarks": int(self.n_landmarks_),
            "weights": self.weights_.tolist(),
            "means": self.means_.tolist(),
            "covariances": np.asarray(self.covariances_).tolist(),
            "mapping": self.mapping_.tolist(),
            "contingency": self.contingency_.tolist(),
            "converged": bool(self.converged_),
            "n_iter": int(self.n_iter_),
            "lower_bound": float(self.lower_bound_),
            "log_likelihood_trace": self.log_likelihood_trace_.tolist(),
            "start_log_likelihoods": self.start_log_likelihoods_.tolist(),
            "n_worse_starts": int(self.n_worse_starts_),
        }

    @classmethod
    def from_dict(cls, state: dict) -> "GestureGMMClassifier":
        """Rebuild a fitted classifier written by :meth:`to_dict`."""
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
        clf.best_start_ = int(np.argmax(clf.start_log_likelihoods_))
        clf.n_worse_starts_ = int(state["n_worse_starts"])
        return clf


def _count_worse(start_lls: np.ndarray, *, tolerance: float = WORSE_OPTIMUM_TOLERANCE) -> int:
    """Starts whose final mean log-likelihood lies more than ``tolerance`` below the best."""
    return int(np.sum(start_lls < start_lls.max() - tolerance))
