"""MLflow as a copy of the run directory.

The run directory is the record: ``results.json`` and ``job.json``'s final status are written
before MLflow is touched. :func:`log_directory` then copies a *finished* directory into MLflow --
a run directory as one run, a sweep directory as its parent run with one nested run per job
(:mod:`repro.app.tracking_sweep`) -- in batches (MLflow's per-request limits), with retries and
bounded exponential back-off inside ``tracking.retry_budget_s``. It is the one function behind
the end of ``repro run``, the end of a sweep and ``repro log DIR``, so they cannot drift.

Idempotent: a run is found by the identity tag ``repro.record_id`` (``job.json``'s
``record_id``, kept by a job resumed in place), a sweep's parent by ``repro.sweep_key`` and
``repro.sweep_dir``; found runs are completed (missing params, metrics, artefacts; tags and
status), never duplicated.

If logging fails within the budget the run still stands: ``job.json`` (``sweep.json``) gets
``"tracking": {"status": "pending", "error": ...}``, one warning line names the URI and what
failed, and nothing computed is touched. mlflow is imported only inside these functions
(``import mlflow`` and its SQLite store cost 2-3 CPU-seconds that ``tracking=none`` runs never pay).
A run that logs itself pays them in its logger process (:mod:`repro.app.tracking_child`), which
imports mlflow on another core while the run composes and computes; :func:`log_finished` hands it
the finished directory.

This module is the entry point; the work is in :mod:`repro.app.tracking_run` (one run),
:mod:`repro.app.tracking_sweep` (a sweep's parent, who logs its jobs) and
:mod:`repro.app.tracking_commands` (``repro robot``, a report's attachment).
"""
from __future__ import annotations

import logging
import os
from pathlib import Path
from typing import Any

from repro.errors import ConfigError
from repro.run.file_names import SWEEP_FILE
from repro.app import tracking_child
from repro.app.tracking_run import (describe_tracking_error, log_run, logged_by_sweep, metric_values, new_record_id,
                                    settings_record)
from repro.app.tracking_sweep import log_sweep

__all__ = ["describe_tracking_error", "log_directory", "log_finished", "logged_by_sweep", "metric_values",
           "new_record_id", "settings_record"]

log = logging.getLogger("repro.app.tracking")


def log_directory(path: str | os.PathLike, *, uri: str | None = None, budget_s: float | None = None,
                  parent_run_id: str | None = None) -> dict[str, Any]:
    """Log the finished run directory or sweep directory ``path`` to MLflow, or complete it.

    ``uri`` / ``budget_s`` override the directory's recorded settings (``job.json`` /
    ``sweep.json``'s ``tracking`` block). Returns ``{"status": "logged" | "pending", "uri", "error",
    "run_id", ...}`` and records the same in the directory's record; a directory that is not a
    finished run or sweep is a :class:`~repro.errors.ConfigError` before any MLflow call.
    """
    path = Path(path)
    if (path / SWEEP_FILE).is_file():
        return log_sweep(path, uri, budget_s)
    return log_run(path, uri=uri, budget_s=budget_s, parent_run_id=parent_run_id)



def log_finished(path: str | os.PathLike) -> dict[str, Any]:
    """:func:`log_directory` of the finished ``path``, by the run's logger process
    (:mod:`repro.app.tracking_child`) if there is one, in this process if not (or it failed).
    Warnings it logged are logged here."""
    answer = tracking_child.hand_over(path)
    if answer is None:
        return log_directory(path)
    for level, message in answer["log"]:
        log.log(level, "%s", message)
    if "config_error" in answer:
        raise ConfigError(answer["config_error"])
    return answer["result"]
