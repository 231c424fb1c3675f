"""The paper's EM: monotone log-likelihood and agreement with scikit-learn."""
from __future__ import annotations

import numpy as np
import pytest
from sklearn.mixture import GaussianMixture

from repro.errors import ModelError
from repro.model.em import COVARIANCE_TYPES, e_step, fit_em, initial_responsibilities, m_step, precision_cholesky


def _blobs(seed=0, n=150):
    rng = np.random.default_rng(seed)
    centres = np.array([[0, 0, 0], [4, 0, 1], [0, 5, -2], [3, 3, 3.0]])
    scales = np.array([0.5, 1.0, 0.8, 1.5])
    return np.concatenate([rng.normal(c, s, (n, 3)) for c, s in zip(centres, scales)])


def _start(X, covariance_type, init="random", seed=0, reg=1e-6):
    resp = initial_responsibilities(X, 4, init=init, random_state=np.random.RandomState(seed))
    return m_step(X, resp, reg_covar=reg, covariance_type=covariance_type)


def _sk_precisions(c, covariance_type):
    return np.linalg.inv(c) if covariance_type in ("full", "tied") else 1.0 / c


@pytest.mark.filterwarnings("ignore::sklearn.exceptions.ConvergenceWarning")  # max_iter is the point here
@pytest.mark.parametrize("covariance_type", COVARIANCE_TYPES)
def test_agrees_with_sklearn_from_the_same_start(covariance_type):
    X = _blobs()
    w, m, c = _start(X, covariance_type, init="k-means++")
    ours = fit_em(X, weights=w, means=m, covariances=c, covariance_type=covariance_type, tol=1e-10, max_iter=60)
    sk = GaussianMixture(
        4, covariance_type=covariance_type, tol=1e-10, max_iter=60, reg_covar=1e-6,
        weights_init=w, means_init=m, precisions_init=_sk_precisions(c, covariance_type),
    ).fit(X)
    assert ours.n_iter == sk.n_iter_ and ours.n_iter > 3
    np.testing.assert_allclose(ours.log_likelihood_trace, sk.lower_bounds_, atol=1e-6, rtol=0)
    np.testing.assert_allclose(ours.weights, sk.weights_, atol=1e-6)
    np.testing.assert_allclose(ours.means, sk.means_, atol=1e-6)
    np.testing.assert_allclose(ours.covariances, sk.covariances_, atol=1e-6)
    _, ours_resp = e_step(X, ours.weights, ours.means, ours.precisions_cholesky, covariance_type)
    np.testing.assert_allclose(np.exp(ours_resp), sk.predict_proba(X), atol=1e-6)


@pytest.mark.parametrize("covariance_type", COVARIANCE_TYPES)
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_log_likelihood_never_decreases(covariance_type, seed):
    X = _blobs(seed)
    w, m, c = _start(X, covariance_type, seed=seed, reg=0.0)
    result = fit_em(X, weights=w, means=m, covariances=c, covariance_type=covariance_type, reg_covar=0.0,
                    tol=1e-12, max_iter=200)
    trace = result.log_likelihood_trace
    assert len(trace) > 5
    assert np.all(np.diff(trace) >= -1e-10 * np.abs(trace[:-1]))


def test_m_step_is_the_papers_weighted_formulas():
    rng = np.random.default_rng(4)
    X = rng.normal(size=(40, 3))
    resp = rng.dirichlet(np.ones(2), size=40)
    w, m, c = m_step(X, resp, reg_covar=0.0, covariance_type="full")
    for k in range(2):
        r = resp[:, k]
        nk = r.sum()
        mu = (r[:, None] * X).sum(axis=0) / nk  # eq. (8)
        sigma = ((r[:, None] * (X - mu)).T @ (X - mu)) / nk  # eq. (9)
        np.testing.assert_allclose(m[k], mu, rtol=1e-12)
        np.testing.assert_allclose(c[k], sigma, rtol=1e-10, atol=1e-14)
        assert w[k] == pytest.approx(nk / 40, rel=1e-12)  # eq. (12)


def test_e_step_matches_direct_density():
    from scipy.stats import multivariate_normal

    X = _blobs()[:50]
    w, m, c = _start(X, "full")
    prec = precision_cholesky(c, "full")
    mean_ll, log_resp = e_step(X, w, m, prec, "full")
    dens = np.stack([wk * multivariate_normal(mk, ck).pdf(X) for wk, mk, ck in zip(w, m, c)], axis=1)
    assert mean_ll == pytest.approx(np.log(dens.sum(axis=1)).mean(), rel=1e-10)
    np.testing.assert_allclose(np.exp(log_resp), dens / dens.sum(axis=1, keepdims=True), atol=1e-10)


def test_singular_covariance_is_a_clear_error():
    X = np.zeros((10, 3))
    X[:5, 0] = 1.0  # all points on a line: covariance rank 1
    resp = np.zeros((10, 2))
    resp[:5, 0] = resp[5:, 1] = 1
    w, m, c = m_step(X, resp, reg_covar=0.0, covariance_type="full")
    with pytest.raises(ModelError, match="reg_covar"):
        fit_em(X, weights=w, means=m, covariances=c, reg_covar=0.0)
    w, m, c = m_step(X, resp, reg_covar=1e-6, covariance_type="full")
    result = fit_em(X, weights=w, means=m, covariances=c, reg_covar=1e-6)  # regularised: fine
    assert np.all(np.isfinite(result.log_likelihood_trace))


def test_logsumexp_matches_scipy():
    from scipy.special import logsumexp as scipy_lse

    from repro.model.em import logsumexp

    a = np.random.default_rng(0).normal(size=(5, 4)) * 300
    a[1] = -np.inf
    a[2, 0] = -np.inf
    for axis in (0, 1):
        np.testing.assert_allclose(logsumexp(a, axis=axis), scipy_lse(a, axis=axis))
