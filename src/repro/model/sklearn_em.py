"""scikit-learn's EM as a backend: :class:`sklearn.mixture.GaussianMixture` run from given
initial parameters, returning the same :class:`~repro.model.em.EMResult` as :func:`~repro.model.em.fit_em`."""
from __future__ import annotations

import warnings

import numpy as np

from repro.errors import ModelError
from repro.model.em import EMResult

__all__ = ["fit_em_sklearn"]


def _precisions(covariances: np.ndarray, covariance_type: str) -> np.ndarray:
    if covariance_type in ("full", "tied"):
        return np.linalg.inv(covariances)
    return 1.0 / covariances


def fit_em_sklearn(
    X: np.ndarray, *, weights: np.ndarray, means: np.ndarray, covariances: np.ndarray,
    covariance_type: str, reg_covar: float, tol: float, max_iter: int,
) -> EMResult:
    """:func:`~repro.model.em.fit_em` (same parameters, same result) computed by scikit-learn."""
    from sklearn.exceptions import ConvergenceWarning
    from sklearn.mixture import GaussianMixture

    # Explicit initial parameters make scikit-learn start where the paper backend starts;
    # its own init is then unused ("random_from_data" is merely the cheapest to skip).
    gm = GaussianMixture(
        n_components=means.shape[0],
        covariance_type=covariance_type,
        tol=tol,
        reg_covar=reg_covar,
        max_iter=max_iter,
        n_init=1,
        init_params="random_from_data",
        weights_init=weights,
        means_init=means,
        precisions_init=_precisions(covariances, covariance_type),
        random_state=0,
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        try:
            gm.fit(X)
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
