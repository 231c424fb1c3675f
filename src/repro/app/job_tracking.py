"""A job's MLflow run: created (:func:`open_run`) by this process's tracking worker
(:mod:`repro.app.tracking_client`) while the pipeline computes (:class:`OpeningRun`), joined
when the run is needed, ended without masking the job's own error (:func:`safe_end`)."""
from __future__ import annotations

import logging
import threading
import time
from pathlib import Path
from typing import Any

from repro.config import as_plain
from repro.errors import ConfigError
from repro.manifest import JOB_FILE, RESULTS_FILE, SWEEP_FILE
from repro.app.job_record import read_json, write_json
from repro.app.mlflow_store import resolve_uri
from repro.app.run_record import job_params, run_label, run_tags
from repro.app.tracking_client import RemoteTracker

__all__ = ["OpeningRun", "open_run", "parent_run_id", "safe_end"]

log = logging.getLogger("repro.app.sweep")

PARENT_WAIT_S = 120.0
"""How long a job waits for its sweep's parent run still being opened before it opens its run
without one (the sweep's tracking worker gone, or the store unreachable for that long)."""


class OpeningRun:
    """The job's MLflow run being created (:func:`open_run`) while the pipeline computes. The
    work -- importing mlflow (~1.4 s, once per worker), opening the store, creating the run with
    its params -- is the tracking worker's, on another core; a background thread here waits for
    its reply, so the run is named in ``job.json`` as soon as it exists.

    :meth:`wait` joins it when the run is needed: it records the run in ``job.json`` and, if
    the store could not be reached, removes a results.json the pipeline wrote meanwhile (a run
    that could not be recorded did not complete) and raises the ConfigError. :meth:`settle` is
    for error paths: the run if it was created, else None, never an exception; a run the thread
    creates after :meth:`settle` gave up on it is ended by the thread itself with the status
    the job ended with, so an interrupted job never waits for the store, and never leaves its
    run RUNNING.
    """

    def __init__(self, settings, key, out_dir, overrides, job_num, sweep, *, previous: dict, record: dict, uri: str,
                 reap_stale: bool = False):
        self.tracker = None
        self.error: BaseException | None = None
        self.previous = previous
        self._reap_stale = reap_stale
        # Until the main thread joins (wait) or gives up (settle), the thread owns job.json and
        # names the live run in it; the lock orders that write against the main thread's.
        self._lock = threading.Lock()
        self._abandoned: tuple[str, Any] | None = None
        self._record, self._job_file, self._uri = record, Path(out_dir) / JOB_FILE, uri
        self._thread = threading.Thread(target=self._open, name="repro-mlflow-open", daemon=True,
                                        args=(settings, key, out_dir, overrides, job_num, sweep))
        self._thread.start()

    def _open(self, *args) -> None:
        try:
            tracker = open_run(*args, reap_stale=self._reap_stale)
            with self._lock:
                abandoned = self._abandoned
                if abandoned is None:
                    self.tracker = tracker
                    self._name_run(self._record)
                    write_json(self._record, self._job_file)  # so that an observer can find the live run
            if abandoned is not None:
                safe_end(tracker, *abandoned)
                return
            if self.previous.get("mlflow_run_id") and self.previous.get("mlflow_tracking_uri") == tracker.uri:
                # this job directory's earlier results are being replaced: so is their run
                tracker.supersede(self.previous["mlflow_run_id"])
        except BaseException as exc:  # handed to the main thread by wait()
            self.error = exc

    def wait(self, record: dict, out_dir: Path, uri: str, *, results_written: bool = False):
        start = time.perf_counter()
        self._thread.join()
        record["tracking_wait_s"] = round(time.perf_counter() - start, 4)
        if self.error is not None:
            if results_written:
                (out_dir / RESULTS_FILE).unlink(missing_ok=True)
            raise self.error
        self._name_run(record)
        write_json(record, out_dir / JOB_FILE)
        return self.tracker

    def _name_run(self, record: dict) -> None:
        t = self.tracker
        record.update(mlflow_run_id=t.run_id, mlflow_run_name=t.name, mlflow_tracking_uri=self._uri,
                      mlflow_experiment_id=t.experiment_id, tracking_via=t.via)

    def settle(self, status: str, error: Any, *, timeout: float):
        """The run, if it exists within ``timeout`` seconds, for the caller to end as ``status``;
        else None, and the thread ends the run as ``status`` (with ``error``) once it exists."""
        self._thread.join(timeout)
        with self._lock:
            if self.tracker is None:
                self._abandoned = (status, error)
            return self.tracker


def open_run(settings, key: str, out_dir: Path, overrides: list[str], job_num, sweep: dict, *,
              reap_stale: bool = False):
    """Create the job's MLflow run (RUNNING) with its params and tags; a ConfigError naming
    the URI if the store cannot be reached. ``reap_stale``: first mark KILLED the runs of
    SIGKILLed processes (a sweep does this once at its start)."""
    t = settings.tracking
    uri = resolve_uri(t.uri)
    name, user_tags = getattr(settings, "name", None), list(getattr(settings, "tags", None) or [])
    label = t.run_name or name or run_label(overrides, settings.experiment)
    if job_num is not None:
        label = f"{label} #{job_num}"
    tracker = RemoteTracker(uri, t.experiment_name, label, parent_run_id=parent_run_id(sweep),
                            sqlite_wal=t.sqlite_wal, reap_stale=reap_stale)
    tags = run_tags(overrides=overrides, run_dir=out_dir, seed=settings.seed, run_key=key,
                    experiment=settings.experiment or "", job_num=job_num, sweep_id=sweep.get("sweep_id") or None,
                    name=name, tags=",".join(map(str, user_tags)) or None)
    try:
        # a run created whose params then failed to log is ended FAILED by the worker itself
        # (repro.app.tracking_worker._start); here start either names the run or raises
        tracker.start(job_params(as_plain(settings)), tags)
    except Exception as exc:
        raise ConfigError(f"tracking: cannot log to MLflow at {uri}: {type(exc).__name__}: {exc}") from exc
    return tracker


def parent_run_id(sweep: dict, *, timeout: float = PARENT_WAIT_S, poll_s: float = 0.02) -> str | None:
    """The sweep's parent run id (None outside a sweep, or if it has none). A sweep on a local
    launcher opens its parent while its jobs start (``sweep.json`` says ``parent_pending``): then
    wait, in the run-opening thread (off the job's critical path), until ``sweep.json`` names it."""
    deadline = time.monotonic() + timeout
    while sweep.get("parent_pending") and sweep.get("sweep_dir") and time.monotonic() < deadline:
        time.sleep(poll_s)
        sweep = read_json(Path(sweep["sweep_dir"]) / SWEEP_FILE) or sweep
    if sweep.get("parent_pending"):
        log.warning("the sweep's parent MLflow run was not opened within %.0f s; this job's run has no parent", timeout)
    return sweep.get("parent_run_id")


def safe_end(tracker, status: str, error) -> None:
    """End ``tracker``'s run as ``status``; a tracking error is logged, never raised."""
    try:
        tracker.end(status, error)
    except Exception as exc:  # never mask the original error with a tracking error
        log.warning("could not end MLflow run %s as %s: %s", tracker.run_id, status, exc)
