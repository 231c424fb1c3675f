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
from dataclasses import KW_ONLY, dataclass
from numbers import Integral, Real

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.utils._param_validation import Interval, StrOptions
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import check_is_fitted, column_or_1d

from repro.errors import DataError, ModelError
from repro.model.defaults import GMM_DEFAULTS, GRANULARITIES, MAPPINGS, VOTING_RULES
from repro.model.em import COVARIANCE_TYPES, INIT_PARAMS, e_step, logsumexp
from repro.model.inputs import check_features
from repro.model.starts import (
    BACKENDS, WORSE_OPTIMUM_TOLERANCE, best_of_starts, count_worse_starts, permute_components,
)
from repro.model.state import classifier_state, restore_classifier
from repro.model.voting import (
    canonical_order, count_votes, first_max, majority_decision, map_components,
)

__all__ = ["GestureGMMClassifier", "GRANULARITIES", "WORSE_OPTIMUM_TOLERANCE"]



# A dataclass writes scikit-learn's __init__ (each parameter stored unchanged, as get_params and
# clone require) from the one list of fields below; eq/repr stay BaseEstimator's.
@dataclass(eq=False, repr=False)
class GestureGMMClassifier(ClassifierMixin, BaseEstimator):
    """Gaussian-mixture gesture recogniser with landmark voting.

    Every default is :data:`repro.model.defaults.GMM_DEFAULTS`, which the config schema's
    ``model.*`` (and ``voting.rule``) defaults read too: the API and ``repro run`` agree.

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
    n_init : int, default=10
        Number of EM starts (each from its own draw of ``init_params``); the one with the
        highest final mean log-likelihood is kept. The paper describes a single run of EM
        (``n_init=1``; interpretation ``em_restarts``).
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
        in the order the starts were drawn.
    best_start_ : int
        Index of the kept start in ``start_log_likelihoods_``: the highest, except that a later
        start replaces the kept one only when it is better by more than
        :func:`~repro.model.starts.start_tie_tolerance` (1e-9 at the default ``tol``), so of
        the starts that reach one optimum the first is kept, whatever the last bits say.
    n_worse_starts_ : int
        Starts whose final mean log-likelihood lies more than
        :data:`WORSE_OPTIMUM_TOLERANCE` below the best one (a worse local optimum).
    mapping_ : ndarray of shape (K,)
        Class index of each component (-1: a component that maps to no class). Components are
        in a canonical order (:func:`~repro.model.voting.canonical_order`): by the class they
        map to, then by mean; so fits that differ only in EM's labelling are equal.
    contingency_ : ndarray of shape (K, n_classes)
        Training points per (argmax component, true class).
    n_landmarks_ : int
        Landmarks per video seen in fit (21 for the paper's features).
    """

    _parameter_constraints = {  # no annotation: a class attribute, not a dataclass field
        "n_components": [Interval(Integral, 1, None, closed="left"), None],
        "backend": [StrOptions(set(BACKENDS))],
        "covariance_type": [StrOptions(set(COVARIANCE_TYPES))],
        "reg_covar": [Interval(Real, 0.0, None, closed="left")],
        "tol": [Interval(Real, 0.0, None, closed="left")],
        "max_iter": [Interval(Integral, 1, None, closed="left")],
        "n_init": [Interval(Integral, 1, None, closed="left")],
        "init_params": [StrOptions(set(INIT_PARAMS))],
        "random_state": ["random_state"],
        "granularity": [StrOptions(set(GRANULARITIES))],
        "mapping": [StrOptions(set(MAPPINGS))],
        "voting": [StrOptions(set(VOTING_RULES))],
    }

    # defaults: repro.model.defaults (the config schema reads the same ones)
    n_components: int | None = GMM_DEFAULTS.n_components
    _: KW_ONLY
    backend: str = GMM_DEFAULTS.backend
    covariance_type: str = GMM_DEFAULTS.covariance_type
    reg_covar: float = GMM_DEFAULTS.reg_covar
    tol: float = GMM_DEFAULTS.tol
    max_iter: int = GMM_DEFAULTS.max_iter
    n_init: int = GMM_DEFAULTS.n_init
    init_params: str = GMM_DEFAULTS.init_params
    random_state: int | np.random.RandomState | None = GMM_DEFAULTS.random_state
    granularity: str = GMM_DEFAULTS.granularity
    mapping: str = GMM_DEFAULTS.mapping
    voting: str = GMM_DEFAULTS.voting

    # ------------------------------------------------------------------ geometry

    def points(self, X) -> np.ndarray:
        """The points the mixture lives on: (n_videos * n_landmarks, d) for ``points``
        granularity, (n_videos, n_landmarks * d) for ``videos``."""
        X = check_features(X)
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
        X = check_features(X)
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

        best, start_lls, best_index = best_of_starts(
            points, K, backend=self.backend, n_init=self.n_init, init_params=self.init_params,
            random_state=self.random_state, covariance_type=self.covariance_type,
            reg_covar=self.reg_covar, tol=self.tol, max_iter=self.max_iter,
        )
        if not best.converged:
            warnings.warn(
                f"EM did not converge in {self.max_iter} iterations (tol={self.tol}); increase "
                "max_iter or tol",
                RuntimeWarning,
                stacklevel=2,
            )
        # EM labels its components in whatever order the start drew them: two starts reaching
        # one optimum label it differently. Sort by mean before mapping (so the mapping's
        # tie-breaks see one order), then by mapped class: equal fits give equal models.
        best = permute_components(best, canonical_order(best.means), self.covariance_type)
        lower_bound, log_resp = e_step(points, best.weights, best.means, best.precisions_cholesky,
                                       self.covariance_type)
        components = first_max(log_resp, axis=1)
        if classes is None:
            classes = np.arange(K)
            mapping = np.arange(K)
            contingency = np.diag(np.bincount(components, minlength=K))
        else:
            contingency = np.zeros((K, len(classes)), dtype=np.int64)
            np.add.at(contingency, (components, np.repeat(labels, voters)), 1)
            mapping = map_components(contingency, self.mapping)
            order = canonical_order(best.means, mapping)
            best = permute_components(best, order, self.covariance_type)
            contingency, mapping = contingency[order], mapping[order]

        self.start_log_likelihoods_ = start_lls
        self.best_start_ = best_index
        self.n_worse_starts_ = count_worse_starts(start_lls)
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
        self.lower_bound_ = lower_bound
        self.classes_ = classes
        self.contingency_ = contingency
        self.mapping_ = mapping
        return self

    # ------------------------------------------------------------------ predict

    def predict_log_resp(self, X) -> np.ndarray:
        """Log-responsibilities of every voter, shape (n_videos, n_voters, K).

        ``n_voters`` is the number of landmarks (``points``) or 1 (``videos``).
        """
        check_is_fitted(self, "means_")
        X = check_features(X)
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
        """Most responsible component of every voter, shape (n_videos, n_voters) (near-ties,
        within :data:`~repro.model.voting.TIE_RTOL`, go to the earlier component)."""
        return first_max(self.predict_log_resp(X), axis=2)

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
        components = first_max(log_resp, axis=2)
        counts = count_votes(self.mapping_[components], len(self.classes_))
        summed = self._class_log_resp(log_resp).sum(axis=1)  # (n, C), -inf: class without component
        if self.voting == "sum_log_prob":
            decision = first_max(summed, axis=1)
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
        """Parameters and fitted state as JSON-ready lists (no pickle; :mod:`repro.model.state`)."""
        return classifier_state(self)

    @classmethod
    def from_dict(cls, state: dict) -> "GestureGMMClassifier":
        """Rebuild a fitted classifier written by :meth:`to_dict`."""
        return restore_classifier(cls, state)
