"""A reproduction is a set of seeds: the whole protocol repeated, claims judged over the spread.

``eval.n_seeds = N`` runs the paper's protocol for the seeds ``seed .. seed + N - 1`` in one
process (imports, compiled kernels and the stage cache are shared). Replicate ``i`` shifts every
seed of the run -- the data's, EM's start and the baselines' -- by ``i``, so each replicate draws
new persons, new noise and a new initialisation, and a stage seed fixed by the user stays fixed
*relative* to the run seed. The first seed is the headline run (its files, figures and notes are
written); the others add one row of metrics each to ``replicates.csv`` and to the distribution
the claims are judged on (:func:`repro.evaluation.protocol.judge`).

A seed that the data preset was calibrated on (``data.calibration_seeds``) is refused: the data
were tuned on it, so its results are no evidence.
"""
from __future__ import annotations

import logging
from dataclasses import replace
from typing import Any

from threadpoolctl import threadpool_limits

from repro.store.cache import StageCache
from repro.config import RunConfig
from repro.errors import ConfigError
from repro.evaluation.protocol import replicate_metrics
from repro.run.experiment import fit_experiment
from repro.run.extensions import Extensions

__all__ = ["MAX_SEED", "replicate_seeds", "shifted", "run_replicates"]

log = logging.getLogger("repro.run.pipeline")

MAX_SEED = 2**32 - 1
"""numpy's seed range: every replicate seed must lie in [0, MAX_SEED]."""


def replicate_seeds(cfg: RunConfig) -> list[int]:
    """The run's seeds, ``seed .. seed + eval.n_seeds - 1``, checked against the calibration.

    Raises
    ------
    ConfigError
        ``eval.n_seeds < 1``, a seed outside numpy's range, or a seed the data preset was
        calibrated on.
    """
    n = cfg.eval.n_seeds
    if n < 1:
        raise ConfigError(f"eval.n_seeds must be >= 1, got {n}")
    seeds = list(range(cfg.seed, cfg.seed + n))
    if seeds[0] < 0 or seeds[-1] > MAX_SEED:
        raise ConfigError(f"seeds {seeds[0]}..{seeds[-1]} (seed={cfg.seed}, eval.n_seeds={n}) must lie in [0, {MAX_SEED}]")
    used = sorted(set(seeds) & set(cfg.data.calibration_seeds))
    if used:
        cal = cfg.data.calibration_seeds
        raise ConfigError(
            f"seed(s) {used} were used to calibrate this data preset (data.calibration_seeds = "
            f"{min(cal)}..{max(cal)}): a seed the data were tuned on is no evidence; choose seed >= "
            f"{max(cal) + 1} (experiment=paper_tables uses seed=1000)"
        )
    return seeds


def shifted(cfg: RunConfig, offset: int) -> RunConfig:
    """``cfg`` with every seed moved by ``offset`` (the run's, EM's start, the baselines')."""
    if offset == 0:
        return cfg
    return replace(
        cfg, seed=cfg.seed + offset,
        model=replace(cfg.model, random_state=cfg.model.random_state + offset),
        baseline=replace(cfg.baseline, seed=cfg.baseline.seed + offset),
    )


def _one(cfg: RunConfig, seed: int, offset: int, cache: StageCache | None,
         extensions: Extensions | None) -> dict[str, Any]:
    with threadpool_limits(1):
        rep = shifted(cfg, offset)
        exp = fit_experiment(rep, cache=cache, extensions=extensions)
        metrics, undefined = replicate_metrics(exp, rep, cache)
    return {"seed": seed, "metrics": metrics, "undefined": undefined}


def run_replicates(
    cfg: RunConfig, seeds: list[int], *, cache: StageCache | None = None, workers: int = 1, progress: Any = None,
    extensions: Extensions | None = None,
) -> list[dict[str, Any]]:
    """Metrics of every replicate seed but the first (the headline run, computed by the caller).

    Parameters
    ----------
    cfg : RunConfig
        The headline run's config (seed ``seeds[0]``).
    seeds : list of int
        From :func:`replicate_seeds`.
    cache : StageCache, optional
        Each replicate's data, features, model and evaluation are cached stages like a run's.
    workers : int
        Processes (joblib's loky); the results do not depend on it (each replicate is a pure
        function of its config and seed).
    progress : callable, optional
        Called as ``progress(done, total, seed)`` after each replicate, in seed order.
    extensions : Extensions, optional
        The caller's data sources (:mod:`repro.run.extensions`), used by every replicate.

    Returns
    -------
    list of dict
        ``{"seed", "metrics", "undefined"}`` per replicate seed in ``seeds[1:]``, in order.
    """
    todo = [(seed, seed - seeds[0]) for seed in seeds[1:]]
    if workers > 1 and len(todo) > 1:
        from joblib import Parallel, delayed

        runs = Parallel(n_jobs=min(workers, len(todo)), backend="loky", return_as="generator")(
            delayed(_one)(cfg, seed, offset, cache, extensions) for seed, offset in todo)
    else:
        runs = (_one(cfg, seed, offset, cache, extensions) for seed, offset in todo)
    out = []
    for i, run in enumerate(runs, start=1):
        out.append(run)
        if progress is not None:
            progress(i, len(todo), run["seed"])
    return out
