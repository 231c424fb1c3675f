"""EM from several starts: draw each start, run a backend's EM, keep the best, count worse optima."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
from sklearn.utils.validation import check_random_state

from repro.model.defaults import BACKEND_NAMES
from repro.model.em import EMResult, e_step, fit_em, initial_responsibilities, m_step
from repro.model.sklearn_em import fit_em_sklearn
from repro.model.voting import TIE_RTOL

__all__ = [
    "BACKENDS", "START_TIE_TOLERANCE_IN_TOL", "WORSE_OPTIMUM_TOLERANCE", "best_of_starts", "best_start",
    "count_worse_starts", "permute_components", "start_tie_tolerance",
]

BACKENDS = dict(zip(BACKEND_NAMES, (fit_em, fit_em_sklearn), strict=True))
"""EM implementation by ``backend`` name; both take the same initial parameters."""

WORSE_OPTIMUM_TOLERANCE = 0.01
"""A start ended in a *worse optimum* when its final mean log-likelihood (per point, in nats)
lies more than this below the best start's. EM stops when one iteration changes the mean
log-likelihood by less than ``tol`` (1e-3 by default), so starts that reach the same optimum
agree to about that; the bad optima met on landmark features lie about 1 nat per point lower,
far beyond this threshold."""

START_TIE_TOLERANCE_IN_TOL = 1e-6
"""A later EM start replaces the kept one only if its final mean log-likelihood is higher by
more than this many times EM's ``tol`` (:func:`start_tie_tolerance`; 1e-9 nats per point at
the default ``tol`` of 1e-3); so among starts within it of each other the first one drawn wins.
Why: several starts often reach one optimum, and their final values then differ only by the
rounding of their paths (5e-13 between two starts of the golden run), which other CPUs' BLAS
kernels and SIMD paths move by about 1e-15 (docs/determinism.md); choosing on such a
difference made the kept start, and so everything computed from its exact parameters, depend
on the machine. Why so far below ``tol``: EM stops once an iteration gains less than ``tol``,
so starts that stopped at slightly different points differ by up to about ``tol``; that
difference is the same on every machine, and keeping the higher one keeps the rule "the most
likely start" wherever the likelihoods really differ."""


def start_tie_tolerance(tol: float, best: float) -> float:
    """How much better (mean log-likelihood, nats per point) a start must be to replace the kept
    one: :data:`START_TIE_TOLERANCE_IN_TOL` times ``tol``, and never less than
    :data:`~repro.model.voting.TIE_RTOL` of ``|best|`` (at least 1), which keeps a tiny ``tol``
    (``tol=0``: EM runs to ``max_iter``) or a large log-likelihood clear of last-bit differences too."""
    return max(START_TIE_TOLERANCE_IN_TOL * tol, TIE_RTOL * max(1.0, abs(best)))


def _replaces(final: float, kept: float | None, tol: float) -> bool:
    return kept is None or final > kept + start_tie_tolerance(tol, kept)


def best_start(start_lls: np.ndarray, tol: float) -> int:
    """Index of the start :func:`best_of_starts` keeps, from every start's final mean
    log-likelihood in drawing order: the first start, replaced by each later one that is
    better by more than :func:`start_tie_tolerance`."""
    kept: int | None = None
    for i, final in enumerate(np.asarray(start_lls, dtype=float)):
        if _replaces(float(final), None if kept is None else float(start_lls[kept]), tol):
            kept = i
    if kept is None:
        raise ValueError("no EM start")
    return kept


def permute_components(result: EMResult, order: np.ndarray, covariance_type: str) -> EMResult:
    """``result`` with its components in ``order`` (``order[i]``: old index of new component
    ``i``); a ``tied`` covariance is shared, so it stays as it is."""
    shared = covariance_type == "tied"
    return replace(
        result,
        weights=result.weights[order],
        means=result.means[order],
        covariances=result.covariances if shared else result.covariances[order],
        precisions_cholesky=result.precisions_cholesky if shared else result.precisions_cholesky[order],
    )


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
) -> tuple[EMResult, np.ndarray, int]:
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
        The kept start (:func:`best_start`): the first drawn, replaced by each later start
        that is better by more than :func:`start_tie_tolerance`.
    finals : ndarray of shape (n_init,)
        Final mean log-likelihood of every start, in the order they were drawn.
    index : int
        Position of ``best`` in ``finals``.
    """
    run_em = BACKENDS[backend]
    rng = check_random_state(random_state)
    best: EMResult | None = None
    index = -1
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
        if _replaces(final, finals[index] if best is not None else None, tol):
            best, index = result, len(finals)
        finals.append(final)
    assert best is not None
    return best, np.asarray(finals, dtype=float), index


def count_worse_starts(start_lls: np.ndarray, *, tolerance: float = WORSE_OPTIMUM_TOLERANCE) -> int:
    """Starts whose final mean log-likelihood lies more than ``tolerance`` below the best."""
    return int(np.sum(start_lls < start_lls.max() - tolerance))
