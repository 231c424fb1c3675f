"""A job's MLflow run: created (:func:`open_run`) in a background thread while the pipeline
computes (:class:`OpeningRun`), joined when the run is needed, ended without masking the
job's own error (:func:`safe_end`)."""
from __future__ import annotations

import logging
import threading
import time
from pathlib import Path

from repro.config import as_plain
from repro.errors import ConfigError
from repro.manifest import JOB_FILE, RESULTS_FILE
from repro.app.job_record import write_json
from repro.app.mlflow_store import resolve_uri
from repro.app.run_record import job_params, run_label, run_tags
from repro.app.tracking import RunTracker

__all__ = ["OpeningRun", "open_run", "safe_end"]

log = logging.getLogger("repro.app.sweep")


class OpeningRun:
    """The job's MLflow run being created in a background thread (:func:`open_run`).

    :meth:`wait` joins it when the run is needed: it records the run in ``job.json`` and, if
    the store could not be reached, removes a results.json the pipeline wrote meanwhile (a run
    that could not be recorded did not complete) and raises the ConfigError. :meth:`settle` is
    for error paths: the run if it was created, else None, never an exception.
    """

    def __init__(self, settings, key, out_dir, overrides, job_num, sweep, *, previous: dict, record: dict, uri: str,
                 background: bool = True, reap_stale: bool = False):
        self.tracker = None
        self.error: BaseException | None = None
        self.previous = previous
        self._reap_stale = reap_stale
        # The main thread leaves job.json alone until it joins this thread (wait / settle), so
        # the thread can name the live run in it as soon as the run exists.
        self._record, self._job_file, self._uri = record, Path(out_dir) / JOB_FILE, uri
        self._thread = threading.Thread(target=self._open, name="repro-mlflow-open", daemon=True,
                                        args=(settings, key, out_dir, overrides, job_num, sweep))
        if background:
            self._thread.start()
        else:
            self._open(settings, key, out_dir, overrides, job_num, sweep)
            if self.error is not None:  # in line: fail (or stop) before any work, as before
                raise self.error

    def _join(self, timeout: float | None = None) -> None:
        if self._thread.ident is not None:
            self._thread.join(timeout)

    def _open(self, *args) -> None:
        try:
            self.tracker = open_run(*args, reap_stale=self._reap_stale)
            uri = self.tracker.uri
            self._name_run(self._record)
            write_json(self._record, self._job_file)  # so that an observer can find the live run
            if self.previous.get("mlflow_run_id") and self.previous.get("mlflow_tracking_uri") == uri:
                # this job directory's earlier results are being replaced: so is their run
                self.tracker.supersede(self.previous["mlflow_run_id"])
        except BaseException as exc:  # handed to the main thread by wait()
            self.error = exc

    def wait(self, record: dict, out_dir: Path, uri: str, *, results_written: bool = False):
        start = time.perf_counter()
        self._join()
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
                      mlflow_experiment_id=t.experiment_id)

    def settle(self, timeout: float = 60.0):
        self._join(timeout)
        return self.tracker if not self._thread.is_alive() else None


def open_run(settings, key: str, out_dir: Path, overrides: list[str], job_num, sweep: dict, *,
              reap_stale: bool = False):
    """Create the job's MLflow run (RUNNING) with its params and tags; a ConfigError naming
    the URI if the store cannot be reached. ``reap_stale``: first mark KILLED the runs of
    SIGKILLed processes (a sweep does this once at its start)."""
    t = settings.tracking
    uri = resolve_uri(t.uri)
    label = t.run_name or run_label(overrides, settings.experiment)
    if job_num is not None:
        label = f"{label} #{job_num}"
    tracker = RunTracker(uri, t.experiment_name, label, parent_run_id=sweep.get("parent_run_id"),
                         sqlite_wal=t.sqlite_wal, reap_stale=reap_stale)
    tags = run_tags(overrides=overrides, run_dir=out_dir, seed=settings.seed, run_key=key,
                    experiment=settings.experiment or "", job_num=job_num, sweep_id=sweep.get("sweep_id") or None)
    try:
        tracker.start(job_params(as_plain(settings)), tags)
    except Exception as exc:
        if tracker.run_id is not None:  # created, then logging failed: do not leave it RUNNING
            safe_end(tracker, "FAILED", exc)
        raise ConfigError(f"tracking: cannot log to MLflow at {uri}: {type(exc).__name__}: {exc}") from exc
    return tracker


def safe_end(tracker, status: str, error) -> None:
    """End ``tracker``'s run as ``status``; a tracking error is logged, never raised."""
    try:
        tracker.end(status, error)
    except Exception as exc:  # never mask the original error with a tracking error
        log.warning("could not end MLflow run %s as %s: %s", tracker.run_id, status, exc)
