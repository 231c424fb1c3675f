"""Logging one finished run directory to MLflow (:func:`log_run`), and what it is built from:
the settings a run recorded, retries with bounded back-off inside ``tracking.retry_budget_s``,
batched writes within MLflow's per-request limits, and the run's content read from its files.
The entry point is :func:`repro.app.tracking.log_directory`; see there for the design.
"""
from __future__ import annotations

import errno
import json
import logging
import math
import os
import socket
import threading
import time
import uuid
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping

from repro.claims.vocabulary import EVIDENCE
from repro.config.stages import TrackingConfig
from repro.errors import ConfigError
from repro.run.file_names import JOB_FILE, RESULTS_FILE, SWEEP_FILE
from repro.app.job_record import read_json, write_json
from repro.app.mlflow_store import experiment_id, get_client, resolve_uri, sqlite_path
from repro.app.run_index import verdict_counts
from repro.app.run_record import MAX_VALUE, dataset_input, job_params, run_label, run_tags

__all__ = ["describe_tracking_error", "log_run", "logged_by_sweep", "metric_values", "new_record_id",
           "settings_record"]

log = logging.getLogger("repro.app.tracking")

_MAX_PARAMS, _MAX_TAGS, _MAX_METRICS = 100, 100, 1000  # MLflow's per-request limits
_BACKOFF_FIRST_S, _BACKOFF_MAX_S = 0.5, 8.0
_STATUS = {"ok": "FINISHED", "skipped": "FINISHED", "failed": "FAILED", "killed": "KILLED"}
_SKIPPED_FILES = (JOB_FILE,)  # rewritten with the tracking result after the copy
_PERMANENT_CODES = ("INVALID_PARAMETER_VALUE", "RESOURCE_ALREADY_EXISTS", "RESOURCE_DOES_NOT_EXIST", "BAD_REQUEST")


# ----------------------------------------------------------------------------- settings

def settings_record(cfg: TrackingConfig) -> dict[str, Any]:
    """``job.json`` / ``sweep.json``'s ``tracking`` block at the start of a run: where and how it
    is to be logged (``repro log`` reads it back), status ``pending`` (or ``off``)."""
    return {"status": "pending" if cfg.enabled else "off", "uri": resolve_uri(cfg.uri) if cfg.enabled else None,
            "experiment": cfg.experiment_name, "run_name": cfg.run_name, "log_artifacts": cfg.log_artifacts,
            "sqlite_wal": cfg.sqlite_wal, "retry_budget_s": cfg.retry_budget_s,
            "request_timeout_s": cfg.request_timeout_s}


def new_record_id() -> str:
    return uuid.uuid4().hex


def _settings(record: Mapping[str, Any], uri: str | None) -> dict[str, Any]:
    defaults = TrackingConfig()
    got = {**settings_record(defaults), **(record.get("tracking") or {})}
    got["uri"] = uri or got.get("uri") or resolve_uri(None)
    if got.get("status") == "off":  # `repro log` of a run that was not tracked: defaults but the uri
        got.update(log_artifacts=defaults.log_artifacts)
    return got


# ----------------------------------------------------------------------------- errors and retries

def describe_tracking_error(exc: BaseException, uri: str) -> str:
    """One line for a failure to log to ``uri`` (SQLAlchemy's messages carry the SQL statement
    and a link on further lines): a full disk under a SQLite store names the store's file."""
    text = str(exc).strip()
    path = sqlite_path(uri)
    full = "database or disk is full" in text.lower() or "no space left" in text.lower() or \
        getattr(exc, "errno", None) == errno.ENOSPC
    if path is not None and full:
        return (f"{path}: the SQLite tracking store cannot grow (database or disk is full): expected free space "
                "on its file system; free some, or point tracking.uri at a store elsewhere")
    for cause, said in (("Connection refused", "connection refused"), ("timed out", "no answer (timed out)"),
                        ("Name or service not known", "unknown host")):
        if cause in text:
            return f"{uri}: {said}"
    first = text.splitlines()[0] if text else ""
    return f"{type(exc).__name__}: {first[:300]}" if first else type(exc).__name__


def _permanent(exc: BaseException) -> bool:
    """Errors that another attempt cannot fix (the store is not an MLflow store, a request MLflow
    refuses); anything else -- connection, timeout, 5xx, a locked or full database -- is retried."""
    return isinstance(exc, ConfigError) or getattr(exc, "error_code", None) in _PERMANENT_CODES


def _retrying(fn: Callable[[], Any], deadline: float, *, first_wait_s: float = 0.0) -> Any:
    """``fn()`` with bounded exponential back-off until ``deadline`` (time.monotonic()); the first
    attempt is waited for at least ``first_wait_s`` (a budget of 0 means one attempt).

    Each attempt runs in a daemon thread joined against the deadline, so a server that accepts
    connections but never answers cannot hold the run past its budget; an attempt left behind
    then creates at most a RUNNING run tagged with its identity, which ``repro log`` completes."""
    delay, first = _BACKOFF_FIRST_S, True
    while True:
        box: dict[str, Any] = {}

        def attempt() -> None:
            try:
                box["value"] = fn()
            except BaseException as exc:  # handed to the caller's thread
                box["error"] = exc

        thread = threading.Thread(target=attempt, name="repro-tracking", daemon=True)
        thread.start()
        thread.join(max(first_wait_s if first else 0.0, deadline - time.monotonic()))
        first = False
        if thread.is_alive():
            raise TimeoutError("no answer within the retry budget (tracking.retry_budget_s)")
        if "error" not in box:
            return box.get("value")
        exc = box["error"]
        if _permanent(exc) or time.monotonic() + delay >= deadline:
            raise exc
        log.debug("tracking: %s; retrying in %.1f s", type(exc).__name__, delay)
        time.sleep(delay)
        delay = min(2 * delay, _BACKOFF_MAX_S)


def _import_mlflow(sqlite: bool = True) -> None:
    import mlflow  # noqa: F401

    if sqlite:
        import mlflow.store.tracking.sqlalchemy_store  # noqa: F401 -- a SQLite store's ORM


def _deadline(settings: Mapping[str, Any], budget_s: float | None) -> float:
    """When the retry budget ends. The budget is for the store; importing mlflow (1-4 s on a busy
    machine, never a network wait) is done before the clock starts."""
    _import_mlflow(sqlite_path(settings["uri"]) is not None)
    budget = settings.get("retry_budget_s") if budget_s is None else budget_s
    return time.monotonic() + max(0.0, float(budget or 0.0))


def _first_wait(settings: Mapping[str, Any]) -> float:
    return float(settings.get("request_timeout_s") or 10.0)


def _client(settings: Mapping[str, Any]):
    uri = settings["uri"]
    if uri.startswith(("http://", "https://")):
        # this module retries (within the budget); MLflow's own retries would multiply it
        os.environ.setdefault("MLFLOW_HTTP_REQUEST_MAX_RETRIES", "0")
        os.environ.setdefault("MLFLOW_HTTP_REQUEST_TIMEOUT", str(max(1, int(settings.get("request_timeout_s") or 10))))
    client = get_client(uri, sqlite_wal=settings.get("sqlite_wal", True))
    return client, experiment_id(client, uri, settings["experiment"])


# ----------------------------------------------------------------------------- MLflow writes

def _batches(items: list, size: int) -> list[list]:
    return [items[i: i + size] for i in range(0, len(items), size)] or [[]]


def _log_batched(client, run_id: str, *, metrics: Mapping[str, float] = {}, params: Mapping[str, str] = {},
                 tags: Mapping[str, Any] = {}) -> None:
    from mlflow.entities import Metric, Param, RunTag

    now = int(time.time() * 1000)
    m = _batches([Metric(k[:250], v, now, 0) for k, v in metrics.items()], _MAX_METRICS)
    p = _batches([Param(k[:250], str(v)[:MAX_VALUE]) for k, v in params.items()], _MAX_PARAMS)
    t = _batches([RunTag(k, str(v)[:MAX_VALUE]) for k, v in tags.items()], _MAX_TAGS)
    for i in range(max(len(m), len(p), len(t))):
        client.log_batch(run_id, metrics=m[i] if i < len(m) else [], params=p[i] if i < len(p) else [],
                         tags=t[i] if i < len(t) else [])


def _same(logged: float | None, value: float) -> bool:
    return logged is not None and (logged == value or (math.isnan(logged) and math.isnan(value)))


def _find(client, exp_id: str, tags: Mapping[str, str]):
    where = " and ".join(f"tags.`{k}` = '{v}'" for k, v in tags.items())
    found = client.search_runs([exp_id], filter_string=where, order_by=["attributes.start_time DESC"], max_results=1)
    return found[0] if len(found) else None


def _upload(client, run_id: str, directory: Path, *, exclude: Iterable[str], already: set[str]) -> None:
    for path in sorted(directory.iterdir()):
        if path.name in exclude or ".tmp-" in path.name or path.name in already:
            continue
        if path.is_dir():
            client.log_artifacts(run_id, str(path), artifact_path=path.name)
        else:
            client.log_artifact(run_id, str(path))


def _write_run(client, exp_id: str, content: dict[str, Any], *, identity: Mapping[str, str],
               parent_run_id: str | None, log_artifacts: bool) -> dict[str, str]:
    """Find (by ``identity``) or create the run of ``content`` and complete it: params and
    metrics it lacks, every tag, artefacts it lacks, the status."""
    run = _find(client, exp_id, identity)
    base = {**identity, **({"mlflow.parentRunId": parent_run_id} if parent_run_id else {})}
    if run is None:
        run = client.create_run(exp_id, run_name=content["label"], tags=base)
        have_params, have_metrics, have_artifacts, status = {}, {}, set(), "RUNNING"
    else:
        have_params, have_metrics, status = run.data.params, run.data.metrics, run.info.status
        have_artifacts = {a.path for a in client.list_artifacts(run.info.run_id)}
    run_id = run.info.run_id
    name = f"{content['label']}-{run_id[:12]}"
    _log_batched(client, run_id,
                 params={k: v for k, v in content["params"].items() if k[:250] not in have_params},
                 metrics={k: v for k, v in content["metrics"].items() if not _same(have_metrics.get(k[:250]), v)},
                 tags={**content["tags"], **base, "mlflow.runName": name})
    has_inputs = bool(getattr(getattr(run, "inputs", None), "dataset_inputs", None))
    if content.get("dataset") and not has_inputs:
        client.log_inputs(run_id, [dataset_input(**content["dataset"])])
    if log_artifacts and content.get("artifacts_dir"):
        _upload(client, run_id, Path(content["artifacts_dir"]), exclude=_SKIPPED_FILES, already=have_artifacts)
    for artefact in content.get("extra_artifacts", ()):
        if Path(artefact).name not in have_artifacts:
            client.log_artifact(run_id, str(artefact))
    superseded = content.get("supersedes")
    if superseded and superseded != run_id:
        try:  # soft-deleted, restorable: a job directory keeps one run per job
            client.set_tag(superseded, "repro.superseded_by", run_id)
            client.delete_run(superseded)
        except Exception as exc:  # already deleted, or never in this store
            log.info("could not retire the earlier run %s: %s", superseded, exc)
    if status != content["status"]:
        client.set_terminated(run_id, status=content["status"])
    return {"run_id": run_id, "run_name": name, "experiment_id": exp_id}


# ----------------------------------------------------------------------------- what a directory holds

def metric_values(metrics: Mapping[str, Any]) -> dict[str, float]:
    """The loggable metrics of ``metrics``: numbers as floats (bools as 0/1), the rest left out."""
    return {k: float(v) for k, v in metrics.items() if v is not None and isinstance(v, (int, float))}


def _git_tags(results: Mapping[str, Any]) -> dict[str, str] | None:
    git = (results.get("provenance") or {}).get("git")
    if not git:
        return None
    dirty = git.get("dirty")
    return {"commit": git.get("commit") or "unknown", "dirty": "unknown" if dirty is None else str(bool(dirty)).lower()}


def _job_content(run_dir: Path, job: Mapping[str, Any], settings: Mapping[str, Any]) -> dict[str, Any]:
    """What the MLflow run of a finished job directory holds, from its files only."""
    results = read_json(run_dir / RESULTS_FILE) if job.get("status") in ("ok", "skipped") else None
    results = results or {}
    config = results.get("config") or {}
    overrides = list(job.get("overrides") or [])
    name, user_tags = config.get("name"), list(config.get("tags") or [])
    label = settings.get("run_name") or name or run_label(overrides, config.get("experiment") or job.get("experiment"))
    if job.get("job_num") is not None:
        label = f"{label} #{job['job_num']}"
    tags = run_tags(overrides=overrides, run_dir=run_dir, seed=config.get("seed"), run_key=job.get("run_key"),
                    experiment=config.get("experiment") or "", job_num=job.get("job_num"), sweep_id=job.get("sweep_id"),
                    git=_git_tags(results), versions=results.get("versions"),
                    name=name, tags=",".join(map(str, user_tags)) or None)
    tags.update({"repro.status": job.get("status"), "repro.host": job.get("host") or socket.gethostname()})
    tags.update({f"claim.{c['id']}": f"{c['verdict']} ({c['status']})" for c in results.get("claims") or []})
    if results.get("claims"):  # what `repro ls --uri` counts: the measured claims' verdicts
        tags["repro.verdicts"] = json.dumps(verdict_counts(
            c["verdict"] for c in results["claims"] if c.get("class") == EVIDENCE))
    if results.get("dataset_sha256"):
        tags["repro.dataset_sha256"] = results["dataset_sha256"]
    if job.get("reused_from"):
        tags["repro.reused_run_dir"] = job["reused_from"]
    if job.get("error"):
        tags["repro.error"] = job["error"]
    metrics = metric_values({**(results.get("metrics") or {}),
                             **{f"time_{k}_s": v for k, v in (results.get("timings") or {}).items()}})
    dataset = None
    if results.get("dataset_sha256"):
        data = config.get("data") or {}
        dataset = {"sha256": results["dataset_sha256"], "name": f"{data.get('source', 'synthetic')}-data",
                   "source": str(data.get("path") or f"synthetic seed={config.get('seed')}")}
    return {"label": label, "params": job_params(config) if config else {}, "tags": tags, "metrics": metrics,
            "dataset": dataset, "status": _STATUS[job["status"]], "supersedes": job.get("supersedes"),
            # a reused job's files are its source's, logged with that run
            "artifacts_dir": None if job.get("status") == "skipped" else str(run_dir)}


# ----------------------------------------------------------------------------- one run

def log_run(path: Path, *, uri: str | None = None, budget_s: float | None = None,
            parent_run_id: str | None = None) -> dict[str, Any]:
    """:func:`repro.app.tracking.log_directory` of a run directory."""
    job = read_json(path / JOB_FILE)
    if job is None:
        raise ConfigError(f"{path}: no readable {JOB_FILE} or {SWEEP_FILE}: not a run or sweep directory of `repro run`")
    if job.get("status") not in _STATUS:
        raise ConfigError(f"{path / JOB_FILE} says the run {job.get('status') or 'has no status'} "
                          f"(pid {job.get('pid')} on {job.get('host')}): only a finished run is logged")
    settings = _settings(job, uri)
    return _log_job(path, job, settings, _deadline(settings, budget_s), parent_run_id)


def logged_by_sweep(sweep: Mapping[str, Any] | None) -> bool:
    """Whether a job of the sweep recorded in ``sweep`` (its ``sweep.json``) leaves its run to the
    sweep's process (:func:`repro.app.tracking_sweep.sweep_logs_jobs`) instead of logging it."""
    return bool(sweep) and sweep.get("jobs_logged_by") == "sweep" and bool(sweep.get("tracking"))


def _sweep_parent_id(run_dir: Path, job: Mapping[str, Any]) -> str | None:
    if job.get("job_num") is None:
        return None
    return (read_json(run_dir.parent / SWEEP_FILE) or {}).get("parent_run_id")


def _log_job(run_dir: Path, job: dict, settings: dict, deadline: float, parent_run_id: str | None) -> dict[str, Any]:
    start = time.perf_counter()
    parent_run_id = parent_run_id or _sweep_parent_id(run_dir, job)

    def attempt():
        content = _job_content(run_dir, job, settings)
        client, exp_id = _client(settings)
        return _write_run(client, exp_id, content, identity={"repro.record_id": job.get("record_id") or ""},
                          parent_run_id=parent_run_id, log_artifacts=settings.get("log_artifacts", True))

    if not job.get("record_id"):  # a record of an older version: give it an identity now
        job["record_id"] = new_record_id()
    try:
        info = _retrying(attempt, deadline, first_wait_s=_first_wait(settings))
    except KeyboardInterrupt:
        _mark(run_dir / JOB_FILE, job, settings, error="interrupted while logging", elapsed=time.perf_counter() - start)
        raise
    except Exception as exc:
        error = describe_tracking_error(exc, settings["uri"])
        _mark(run_dir / JOB_FILE, job, settings, error=error, elapsed=time.perf_counter() - start)
        log.warning("tracking: %s is complete on disk but not in MLflow at %s (%s); `repro log %s` logs it later",
                    run_dir, settings["uri"], error, run_dir)
        return {"status": "pending", "uri": settings["uri"], "error": error}
    job.update(mlflow_run_id=info["run_id"], mlflow_run_name=info["run_name"], mlflow_tracking_uri=settings["uri"],
               mlflow_experiment_id=info["experiment_id"])
    _mark(run_dir / JOB_FILE, job, settings, logged=info, parent_run_id=parent_run_id,
          elapsed=time.perf_counter() - start)
    return {"status": "logged", "uri": settings["uri"], "error": None, **info}


def _mark(record_file: Path, record: dict, settings: dict, *, error: str | None = None,
          logged: Mapping[str, str] | None = None, parent_run_id: str | None = None, elapsed: float = 0.0) -> None:
    block = {**settings, "status": "logged" if logged else "pending", "error": error}
    if logged:
        block.update(run_id=logged["run_id"], parent_run_id=parent_run_id)
    record["tracking"] = block
    if record_file.name == JOB_FILE:
        record["tracking_overhead_s"] = round(elapsed, 4)
    write_json(record, record_file)
