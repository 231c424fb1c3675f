"""A sweep in MLflow: its parent run and the nesting of its jobs' runs.

The sweep's process opens (or, resumed in place, reopens) the parent at the start
(:func:`open_parent`) and logs the finished sweep directory at its end (:func:`log_sweep`, also
behind ``repro log SWEEP_DIR``): the parent found or created, every job's run logged if pending and
nested under the parent, then the parent's counts, per-group metrics, tables and status.

Who logs a job's run: in a sweep whose jobs run on this machine (basic, joblib, submitit_local:
:func:`sweep_logs_jobs`) the sweep's own process does (:func:`log_jobs`, before it writes the
tables), so mlflow is imported once per sweep rather than once per worker; a SLURM job logs itself
on its node. Either way a job never waits for MLflow, and a run that could not be logged stays
``pending`` for ``repro log``.
"""
from __future__ import annotations

import logging
import os
import time
from pathlib import Path
from typing import Any, Mapping

from repro.errors import ConfigError
from repro.run.file_names import JOB_FILE, SWEEP_FILE
from repro.app.job_record import read_json, write_json
from repro.app.tracking_run import (_STATUS, _client, _deadline, _find, _first_wait, _log_job, _mark, _retrying, _settings,
                                _write_run, describe_tracking_error, metric_values)

__all__ = ["log_jobs", "log_sweep", "open_parent", "sweep_logs_jobs"]

log = logging.getLogger("repro.app.tracking")


def sweep_logs_jobs(launcher_target: str) -> bool:
    """Whether the sweep's process logs the runs of its jobs: yes for launchers whose jobs run on
    this machine, no for SLURM's (a node logs its own job; the sweep's process may end first)."""
    return "slurm" not in launcher_target.lower()


def _parent_content(state: Mapping[str, Any]) -> dict[str, Any]:
    parent = state.get("parent") or {}
    return {"label": parent.get("label") or "sweep", "params": parent.get("params") or {},
            "tags": parent.get("tags") or {}, "metrics": {}, "status": "RUNNING"}


def _parent_identity(state: Mapping[str, Any]) -> dict[str, str]:
    return {"repro.sweep_key": state.get("sweep_key") or "", "repro.sweep_dir": str(state.get("sweep_dir") or "")}


def _parent_fields(info: Mapping[str, str], settings: Mapping[str, Any]) -> dict[str, Any]:
    return {"parent_run_id": info["run_id"], "parent_run_name": info["run_name"], "tracking_uri": settings["uri"],
            "experiment_name": settings["experiment"], "experiment_id": info["experiment_id"]}


def _open(sweep_file: Path, state: dict, settings: dict, deadline: float, *, reopen: bool) -> dict[str, str]:
    """Find or create the parent (RUNNING) and name it in ``sweep.json``, where jobs read it."""
    def attempt():
        client, exp_id = _client(settings)
        found = _find(client, exp_id, _parent_identity(state))
        if reopen and found is not None and found.info.status != "RUNNING":
            client.update_run(found.info.run_id, status="RUNNING")  # resumed: running again
        return _write_run(client, exp_id, _parent_content(state), identity=_parent_identity(state),
                          parent_run_id=None, log_artifacts=False)

    info = _retrying(attempt, deadline, first_wait_s=_first_wait(settings))
    fresh = read_json(sweep_file) or state  # re-read: only the parent's fields are this function's
    fresh.update(_parent_fields(info, settings))
    write_json(fresh, sweep_file)
    state.update(_parent_fields(info, settings))
    return info


def open_parent(sweep_dir: str | os.PathLike) -> str | None:
    """The sweep's start: its parent run, RUNNING, named in ``sweep.json``; None (logged) if the
    store cannot be reached within the budget -- the sweep's end, or ``repro log``, creates it."""
    sweep_file = Path(sweep_dir) / SWEEP_FILE
    state = read_json(sweep_file) or {}
    settings = _settings(state, None)
    try:
        return _open(sweep_file, state, settings, _deadline(settings, None), reopen=True)["run_id"]
    except Exception as exc:
        log.error("sweep: could not open the parent MLflow run at %s (%s); the jobs run all the same and "
                  "the sweep's end (or `repro log %s`) creates it", settings["uri"],
                  describe_tracking_error(exc, settings["uri"]), sweep_dir)
        return None


def log_jobs(sweep_dir: str | os.PathLike, *, uri: str | None = None, deadline: float | None = None,
             parent_run_id: str | None = None) -> dict[str, Any]:
    """Log every finished job of ``sweep_dir`` whose run is pending (or logged before its parent
    existed), nested under ``parent_run_id`` (default: ``sweep.json``'s). Returns ``children``
    (jobs with a run), ``pending`` and the ``errors``. A run logged here is also noted in the
    resume index (as a job that logged itself notes it), so a rerun reuses it."""
    sweep_dir = Path(sweep_dir)
    state = read_json(sweep_dir / SWEEP_FILE) or {}
    parent_run_id = parent_run_id or state.get("parent_run_id")
    if deadline is None:
        deadline = _deadline(_settings(state, uri), None)
    children, pending, errors = 0, 0, []
    for job_dir in sorted((d for d in sweep_dir.iterdir() if (d / JOB_FILE).is_file()),
                          key=lambda d: (len(d.name), d.name)):
        job = read_json(job_dir / JOB_FILE) or {}
        if job.get("status") not in _STATUS:
            continue  # running (its process died): counted incomplete in the outcome
        settings = _settings(job, uri or (state.get("tracking") or {}).get("uri"))
        block = job.get("tracking") or {}
        if block.get("status") == "logged" and block.get("uri") == settings["uri"] and (
                block.get("parent_run_id") or block.get("reused") or not parent_run_id):
            children += 1  # a reused run keeps its own parent
            continue
        result = _log_job(job_dir, job, settings, deadline, parent_run_id)
        if result["status"] != "logged":
            pending += 1
            errors.append(result["error"])
            continue
        children += 1
        if job.get("status") == "ok" and job.get("run_key") and state.get("cache_dir"):
            from repro.app.job_resume import note_logged

            note_logged(state["cache_dir"], job["run_key"], job_dir, result)
    return {"children": children, "pending": pending, "errors": errors}


def log_sweep(sweep_dir: Path, uri: str | None, budget_s: float | None) -> dict[str, Any]:
    """The finished sweep directory in MLflow: the parent (found or created), each job's run
    (:func:`log_jobs`), then the parent's counts, per-group metrics, tables and status (from
    ``sweep.json``'s ``outcome``, written by the sweep's end; a sweep that never ended is KILLED)."""
    from repro.app.sweep_summary import (AGGREGATE_FILE, AGGREGATE_LONG_FILE, SUMMARY_FILE, collect_jobs,
                                         group_metrics, outcome_of)

    sweep_file = sweep_dir / SWEEP_FILE
    state = read_json(sweep_file)
    if state is None:
        raise ConfigError(f"{sweep_file}: not readable JSON")
    settings = _settings(state, uri)
    deadline = _deadline(settings, budget_s)
    outcome = state.get("outcome") or {**outcome_of(collect_jobs(sweep_dir)), "status": "KILLED",
                                       "error": "the sweep ended without writing its summary (killed?)"}
    metrics = {k: v for k, v in outcome.items() if k.startswith("n_") or k == "wall_s"}
    try:
        import pandas as pd

        from repro.store.table_files import unescape_frame

        metrics.update(group_metrics(unescape_frame(pd.read_csv(sweep_dir / AGGREGATE_FILE))))
    except (OSError, ValueError):  # no aggregate (a killed sweep): the counts still go
        pass
    start = time.perf_counter()
    try:
        info = _open(sweep_file, state, settings, deadline, reopen=False)
    except Exception as exc:
        error = describe_tracking_error(exc, settings["uri"])
        _mark(sweep_file, state, settings, error=error)
        log.warning("tracking: sweep %s is complete on disk but not in MLflow at %s (%s); `repro log %s` logs it later",
                    sweep_dir, settings["uri"], error, sweep_dir)
        return {"status": "pending", "uri": settings["uri"], "error": error}
    jobs = log_jobs(sweep_dir, uri=uri or settings["uri"], deadline=deadline, parent_run_id=info["run_id"])
    errors = list(jobs["errors"])
    content = {**_parent_content(state), "metrics": metric_values(metrics), "status": outcome.get("status") or "FINISHED",
               "extra_artifacts": [p for p in (sweep_dir / n for n in (SUMMARY_FILE, AGGREGATE_FILE, AGGREGATE_LONG_FILE))
                                   if p.is_file()]}
    if outcome.get("error"):
        content["tags"] = {**content["tags"], "repro.error": outcome["error"]}

    def close_attempt():
        client, exp_id = _client(settings)
        return _write_run(client, exp_id, content, identity=_parent_identity(state), parent_run_id=None,
                          log_artifacts=False)

    try:  # ended with its status even when some jobs' runs are pending: never left RUNNING
        info = _retrying(close_attempt, deadline, first_wait_s=_first_wait(settings))
    except Exception as exc:
        errors.append(describe_tracking_error(exc, settings["uri"]))
    state = read_json(sweep_file) or state
    if jobs["pending"] or errors:
        _mark(sweep_file, state, settings, error=f"{jobs['pending']} job run(s) not logged; {errors[0]}" if errors else None)
        return {"status": "pending", "uri": settings["uri"], "error": errors[0] if errors else None,
                "children": jobs["children"], **info}
    _mark(sweep_file, state, settings, logged=info)
    log.debug("tracking: sweep %s logged in %.2f s", sweep_dir, time.perf_counter() - start)
    return {"status": "logged", "uri": settings["uri"], "error": None, "children": jobs["children"], **info}
