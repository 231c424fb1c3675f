"""The paper's EM for a Gaussian mixture (its Algorithm 1), written out in numpy.

E-step: responsibilities ``r_nk = pi_k N(x_n | mu_k, Sigma_k) / sum_j pi_j N(x_n | mu_j, Sigma_j)``,
computed in log space with log-sum-exp. M-step: the paper's updates

* eq. (8)  ``mu_k = sum_n r_nk x_n / N_k``,
* eq. (9)  ``Sigma_k = sum_n r_nk (x_n - mu_k)(x_n - mu_k)^T / N_k``,
* eq. (12) ``pi_k = N_k / N``,

with ``N_k = sum_n r_nk``. Two additions the paper does not mention but any usable EM needs:
``reg_covar`` is added to every covariance diagonal (a component collapsing onto identical
points would otherwise make Sigma_k singular), and restricted covariance types (diag, spherical,
tied) are the maximum-likelihood updates under those constraints.

The loop, the convergence rule (``|L_i - L_{i-1}| < tol`` on the mean log-likelihood) and the
parametrisation by Cholesky factors of the precisions follow scikit-learn's
``GaussianMixture``, so the two can be checked against each other from the same initial
parameters (``tests/test_em.py``).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from repro.errors import ModelError

__all__ = [
    "COVARIANCE_TYPES",
    "INIT_PARAMS",
    "check_covariance_type",
    "EMResult",
    "fit_em",
    "m_step",
    "e_step",
    "log_gaussian_prob",
    "precision_cholesky",
    "initial_responsibilities",
    "logsumexp",
]

COVARIANCE_TYPES = ("full", "diag", "spherical", "tied")
INIT_PARAMS = ("kmeans", "k-means++", "random", "random_from_data")
"""How :func:`initial_responsibilities` draws a start (scikit-learn's ``init_params``)."""
_EPS = 10 * np.finfo(float).eps


@dataclass
class EMResult:
    """Parameters and diagnostics of one EM run.

    Attributes
    ----------
    weights : ndarray of shape (K,)
    means : ndarray of shape (K, d)
    covariances : ndarray
        (K, d, d) full, (K, d) diag, (K,) spherical, (d, d) tied.
    precisions_cholesky : ndarray, same shape as ``covariances``
    log_likelihood_trace : ndarray of shape (n_iter,)
        Mean log-likelihood of the data under the parameters entering each iteration
        (entry 0: the initial parameters) -- scikit-learn's ``lower_bounds_``.
    n_iter : int
        Number of M-steps performed.
    converged : bool
    """

    weights: np.ndarray
    means: np.ndarray
    covariances: np.ndarray
    precisions_cholesky: np.ndarray
    log_likelihood_trace: np.ndarray
    n_iter: int
    converged: bool

    @property
    def lower_bound(self) -> float:
        return float(self.log_likelihood_trace[-1])


def logsumexp(a: np.ndarray, axis: int) -> np.ndarray:
    """``log(sum(exp(a), axis))`` without overflow (max shift); -inf where all terms are -inf.

    scipy.special.logsumexp gives the same numbers but its array-API dispatch costs ~0.2 ms a
    call, which dominates recognising a single clip.
    """
    top = np.max(a, axis=axis, keepdims=True)
    top = np.where(np.isfinite(top), top, 0.0)
    with np.errstate(divide="ignore"):
        out = np.log(np.sum(np.exp(a - top), axis=axis, keepdims=True)) + top
    return np.squeeze(out, axis=axis)


def _unknown_type(covariance_type: str) -> ModelError:
    return ModelError(f"covariance_type must be one of {COVARIANCE_TYPES}, got '{covariance_type}'")


def check_covariance_type(covariance_type: str) -> None:
    """Refuse a covariance type outside :data:`COVARIANCE_TYPES` (one-line :class:`ModelError`).

    Called once where a fit starts (:func:`fit_em`; the estimator's ``fit`` checks its
    parameters itself). The per-iteration functions (:func:`m_step`, :func:`precision_cholesky`,
    :func:`log_gaussian_prob`) do not check: their branch on the type ends in the same error,
    so a direct caller's typo still fails, at no cost to the EM loop.
    """
    if covariance_type not in COVARIANCE_TYPES:
        raise _unknown_type(covariance_type)


def m_step(
    X: np.ndarray, resp: np.ndarray, *, reg_covar: float, covariance_type: str
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The paper's M-step, eqs. (8), (9) and (12).

    Parameters
    ----------
    X : ndarray of shape (n, d)
    resp : ndarray of shape (n, K)
        Responsibilities, rows summing to 1.
    reg_covar : float
        Added to the covariance diagonals.
    covariance_type : {'full', 'diag', 'spherical', 'tied'}

    Returns
    -------
    weights : ndarray of shape (K,)
    means : ndarray of shape (K, d)
    covariances : ndarray (shape by ``covariance_type``)
    """
    n, d = X.shape
    nk = resp.sum(axis=0) + _EPS  # N_k; eps keeps an empty component finite
    means = (resp.T @ X) / nk[:, None]  # eq. (8)
    if covariance_type == "tied":
        # Shared Sigma: sum_k sum_n r_nk (x_n - mu_k)(x_n - mu_k)^T / N
        cov = X.T @ X - (nk[:, None] * means).T @ means
        cov /= nk.sum()
        cov.flat[:: d + 1] += reg_covar
        covariances = cov
    else:
        diff = X[None, :, :] - means[:, None, :]  # (K, n, d)
        weighted = resp.T[:, :, None] * diff
        if covariance_type == "full":
            covariances = np.einsum("kni,knj->kij", weighted, diff) / nk[:, None, None]  # eq. (9)
            idx = np.arange(d)
            covariances[:, idx, idx] += reg_covar
        elif covariance_type in ("diag", "spherical"):
            var = np.einsum("kni,kni->ki", weighted, diff) / nk[:, None]
            var += reg_covar
            covariances = var if covariance_type == "diag" else var.mean(axis=1)
        else:
            raise _unknown_type(covariance_type)
    weights = nk / nk.sum()  # eq. (12): N_k / N (normalised so the eps does not leak)
    return weights, means, covariances


def precision_cholesky(covariances: np.ndarray, covariance_type: str) -> np.ndarray:
    """Cholesky factors of the precision matrices (scikit-learn's parametrisation).

    Raises
    ------
    ModelError
        If a covariance is not positive definite (a collapsed component): increase reg_covar.
    """
    message = (
        "a fitted covariance is not positive definite (a component collapsed onto too few "
        "distinct points); increase model.reg_covar or reduce model.n_components"
    )
    if covariance_type in ("full", "tied"):
        cov = covariances if covariance_type == "full" else covariances[None]
        try:
            chol = np.linalg.cholesky(cov)
        except np.linalg.LinAlgError as exc:
            raise ModelError(message) from exc
        d = cov.shape[-1]
        prec = np.linalg.solve(chol, np.broadcast_to(np.eye(d), cov.shape)).transpose(0, 2, 1)
        return prec if covariance_type == "full" else prec[0]
    if covariance_type in ("diag", "spherical"):
        if np.any(covariances <= 0.0) or not np.all(np.isfinite(covariances)):
            raise ModelError(message)
        return 1.0 / np.sqrt(covariances)
    raise _unknown_type(covariance_type)


def log_gaussian_prob(
    X: np.ndarray, means: np.ndarray, precisions_chol: np.ndarray, covariance_type: str
) -> np.ndarray:
    """``log N(x_n | mu_k, Sigma_k)`` for every point and component, shape (n, K)."""
    n, d = X.shape
    K = means.shape[0]
    if covariance_type in ("full", "tied"):
        P = precisions_chol if covariance_type == "full" else np.broadcast_to(precisions_chol, (K, d, d))
        log_det = np.log(np.diagonal(P, axis1=1, axis2=2)).sum(axis=1)
        y = np.einsum("nd,kde->kne", X, P) - np.einsum("kd,kde->ke", means, P)[:, None, :]
        maha = np.einsum("kne,kne->nk", y, y)
    elif covariance_type == "diag":
        log_det = np.log(precisions_chol).sum(axis=1)
        p2 = precisions_chol**2
        maha = (
            (means**2 * p2).sum(axis=1)[None, :]
            - 2.0 * X @ (means * p2).T
            + (X**2) @ p2.T
        )
    elif covariance_type == "spherical":
        log_det = d * np.log(precisions_chol)
        p2 = precisions_chol**2
        maha = (
            (means**2).sum(axis=1)[None, :] * p2
            - 2.0 * (X @ means.T) * p2
            + np.outer((X**2).sum(axis=1), p2)
        )
    else:
        raise _unknown_type(covariance_type)
    return -0.5 * (d * np.log(2.0 * np.pi) + maha) + log_det


def e_step(
    X: np.ndarray, weights: np.ndarray, means: np.ndarray, precisions_chol: np.ndarray, covariance_type: str
) -> tuple[float, np.ndarray]:
    """Mean log-likelihood (the paper's L in eq. (7), divided by n) and log-responsibilities (n, K)."""
    with np.errstate(divide="ignore"):
        weighted = log_gaussian_prob(X, means, precisions_chol, covariance_type) + np.log(weights)
    log_norm = logsumexp(weighted, axis=1)
    return float(np.mean(log_norm)), weighted - log_norm[:, None]


def fit_em(
    X: np.ndarray,
    *,
    weights: np.ndarray,
    means: np.ndarray,
    covariances: np.ndarray,
    covariance_type: str = "full",
    reg_covar: float = 1e-6,
    tol: float = 1e-3,
    max_iter: int = 100,
) -> EMResult:
    """Run EM from the given initial parameters until the mean log-likelihood changes by < tol.

    Parameters
    ----------
    X : ndarray of shape (n, d)
    weights, means, covariances : initial parameters (shapes as in :class:`EMResult`)
    covariance_type : {'full', 'diag', 'spherical', 'tied'}
    reg_covar : float
    tol : float
    max_iter : int

    Returns
    -------
    EMResult
    """
    check_covariance_type(covariance_type)  # once per run; the loop below does not check
    prec = precision_cholesky(covariances, covariance_type)
    trace: list[float] = []
    converged = False
    lower_bound = -np.inf
    n_iter = 0
    for n_iter in range(1, max_iter + 1):
        previous = lower_bound
        lower_bound, log_resp = e_step(X, weights, means, prec, covariance_type)
        weights, means, covariances = m_step(
            X, np.exp(log_resp), reg_covar=reg_covar, covariance_type=covariance_type
        )
        prec = precision_cholesky(covariances, covariance_type)
        trace.append(lower_bound)
        if abs(lower_bound - previous) < tol:
            converged = True
            break
    return EMResult(
        weights=weights,
        means=means,
        covariances=covariances,
        precisions_cholesky=prec,
        log_likelihood_trace=np.asarray(trace),
        n_iter=n_iter,
        converged=converged,
    )


def initial_responsibilities(
    X: np.ndarray, n_components: int, *, init: str, random_state: np.random.RandomState
) -> np.ndarray:
    """Initial responsibilities as scikit-learn's ``init_params`` define them.

    ``kmeans``: one-hot labels of a k-means fit; ``k-means++``: one-hot k-means++ seeds;
    ``random``: uniform random rows; ``random_from_data``: one-hot randomly chosen points.
    Both backends start from the M-step of these, so they start from identical parameters.
    """
    n = X.shape[0]
    resp = np.zeros((n, n_components))
    if init == "kmeans":
        from sklearn.cluster import KMeans

        labels = KMeans(n_clusters=n_components, n_init=1, random_state=random_state).fit(X).labels_
        resp[np.arange(n), labels] = 1.0
    elif init == "k-means++":
        from sklearn.cluster import kmeans_plusplus

        _, indices = kmeans_plusplus(X, n_components, random_state=random_state)
        resp[indices, np.arange(n_components)] = 1.0
    elif init == "random":
        resp = random_state.uniform(size=(n, n_components))
        resp /= resp.sum(axis=1)[:, None]
    elif init == "random_from_data":
        indices = random_state.choice(n, size=n_components, replace=False)
        resp[indices, np.arange(n_components)] = 1.0
    else:
        raise ModelError(f"init must be one of {INIT_PARAMS}, got '{init}'")
    return resp
