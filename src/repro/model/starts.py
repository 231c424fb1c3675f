"""EM from several starts: draw each start, run a backend's EM, keep the best, count worse optima."""
from __future__ import annotations

import numpy as np
from sklearn.utils.validation import check_random_state

from repro.model.em import EMResult, e_step, fit_em, initial_responsibilities, m_step
from repro.model.sklearn_em import fit_em_sklearn

__all__ = ["BACKENDS", "WORSE_OPTIMUM_TOLERANCE", "best_of_starts", "count_worse_starts"]

BACKENDS = {"paper": fit_em, "sklearn": fit_em_sklearn}
"""EM implementation by ``backend`` name; both take the same initial parameters."""

WORSE_OPTIMUM_TOLERANCE = 0.01
"""A start ended in a *worse optimum* when its final mean log-likelihood (per point, in nats)
lies more than this below the best start's. EM stops when one iteration changes the mean
log-likelihood by less than ``tol`` (1e-3 by default), so starts that reach the same optimum
agree to about that; the bad optima met on landmark features lie about 1 nat per point lower
(issue 10), far beyond this threshold."""


def best_of_starts(
    points: np.ndarray,
    n_components: int,
    *,
    backend: str,
    n_init: int,
    init_params: str,
    random_state,
    covariance_type: str,
    reg_covar: float,
    tol: float,
    max_iter: int,
) -> tuple[EMResult, np.ndarray]:
    """Best of ``n_init`` EM starts and every start's final mean log-likelihood.

    Parameters
    ----------
    points : ndarray of shape (n, d)
    n_components : int
    backend : {'paper', 'sklearn'}
        Key of :data:`BACKENDS`.
    n_init : int
        Starts, each from its own draw of ``init_params`` (one generator for all of them).
    init_params, random_state, covariance_type, reg_covar, tol, max_iter
        As :class:`~repro.model.classifier.GestureGMMClassifier` takes them.

    Returns
    -------
    best : EMResult
        The start with the highest final mean log-likelihood (the first on a tie).
    finals : ndarray of shape (n_init,)
        Final mean log-likelihood of every start, in the order they were drawn.
    """
    run_em = BACKENDS[backend]
    rng = check_random_state(random_state)
    best: EMResult | None = None
    finals: list[float] = []
    for _ in range(n_init):
        resp = initial_responsibilities(points, n_components, init=init_params, random_state=rng)
        w0, m0, c0 = m_step(points, resp, reg_covar=reg_covar, covariance_type=covariance_type)
        result = run_em(
            points, weights=w0, means=m0, covariances=c0, covariance_type=covariance_type,
            reg_covar=reg_covar, tol=tol, max_iter=max_iter,
        )
        # the mean log-likelihood *after* the last M-step (the trace's last entry is the one
        # entering it): the number lower_bound_ reports, so starts and the kept fit agree
        final, _ = e_step(points, result.weights, result.means, result.precisions_cholesky, covariance_type)
        if best is None or final > max(finals):
            best = result
        finals.append(final)
    assert best is not None
    return best, np.asarray(finals, dtype=float)


def count_worse_starts(start_lls: np.ndarray, *, tolerance: float = WORSE_OPTIMUM_TOLERANCE) -> int:
    """Starts whose final mean log-likelihood lies more than ``tolerance`` below the best."""
    return int(np.sum(start_lls < start_lls.max() - tolerance))
