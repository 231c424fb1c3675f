"""MLflow tracking: one MLflow run per ``repro run``, nested under a sweep's parent run.

With :mod:`repro.app.mlflow_store`, :mod:`repro.app.run_record` and the tracking worker the only
modules that import mlflow, and only inside functions: ``import mlflow`` costs about a second, which ``repro --help``
and ``tracking=none`` runs should not pay.

What a run records (see docs/tracking.md):

* **params** -- the resolved config flattened to dotted keys (``model.covariance_type``); the
  paper's claim list is one digest param (its text is in the ``config.yaml`` artefact);
* **metrics** -- every scalar of results.json ``metrics`` plus stage timings, in one
  ``log_batch`` per stage (never one call per value: each call is a database transaction);
* **tags** -- git commit and dirty flag, dataset sha256, seed, the Hydra override string, run
  key, package versions, claim verdicts, host and pid (used to reap runs of killed processes);
* **artefacts** -- the run directory (config.yaml, results.json, features.csv, claims.md,
  model.json, em_trace.csv, figures, Hydra's .hydra/).

Status is honest: FINISHED only after the results were written and logged; FAILED with the
error text (tag ``repro.error`` and artefact ``error.txt``) when the pipeline raises; KILLED on
Ctrl-C / SIGTERM. A job's run is logged by its tracking worker (:mod:`repro.app.tracking_worker`),
which ends it KILLED when the run process dies without ending it (SIGKILL). A run left RUNNING
anyway (both processes killed, a host crash) is marked KILLED by the next sweep start or single
``repro run`` on this host (:func:`reap_stale_runs`).

The store itself (SQLite creation, WAL, clients) is :mod:`repro.app.mlflow_store`'s; what a
run records (params, tags, dataset input) is :mod:`repro.app.run_record`'s.
"""
from __future__ import annotations

import logging
import os
import socket
import time
import traceback
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterable, Iterator, Mapping

from repro.errors import ConfigError
from repro.app.mlflow_store import experiment_id, get_client, reap_stale_runs, resolve_uri
from repro.app.run_record import MAX_VALUE, dataset_input

__all__ = ["RunTracker", "TrackerBase", "attach_report", "describe_error", "metric_values", "tracked_command"]

log = logging.getLogger("repro.app.tracking")

_MAX_PARAMS = 100  # MLflow's per-request limits
_MAX_TAGS = 100
_MAX_METRICS = 1000


def _batches(items: list, size: int) -> Iterator[list]:
    for i in range(0, len(items), size):
        yield items[i : i + size]


class TrackerBase:
    """What every run tracker holds, in this process or through a tracking worker
    (:class:`RunTracker`, :class:`repro.app.tracking_client.RemoteTracker`): where and under
    which name the run is logged, the run once it exists, and the seconds its calls took."""

    def __init__(self, uri: str, experiment: str, label: str, *, parent_run_id: str | None,
                 sqlite_wal: bool, reap_stale: bool):
        self.uri, self.experiment, self.label = uri, experiment, label
        self.parent_run_id, self.sqlite_wal, self.reap_stale = parent_run_id, sqlite_wal, reap_stale
        self.run_id: str | None = None
        self.experiment_id: str | None = None
        self.name: str | None = None
        self.overhead_s = 0.0
        """Seconds spent in tracking calls (import, store, logging, artefacts; or waiting for
        the worker that does them)."""
        self.ended: str | None = None

    # Every public call adds its wall time to the overhead figure the benchmark reports.
    def _timed(self, fn, *args, **kwargs):
        start = time.perf_counter()
        try:
            return fn(*args, **kwargs)
        finally:
            self.overhead_s += time.perf_counter() - start


class RunTracker(TrackerBase):
    """One MLflow run: created RUNNING at :meth:`start`, ended honestly by :meth:`end`.

    Parameters
    ----------
    uri : str
        Tracking URI.
    experiment : str
        Experiment name.
    label : str
        Readable part of the run name; ``-<first 12 hex digits of the run id>`` is appended,
        which makes the name unique (run ids are uuid4s).
    parent_run_id : str, optional
        Makes this a nested run (tag ``mlflow.parentRunId``).
    reap_stale : bool, default False
        Before creating the run, mark KILLED the experiment's RUNNING runs of processes that
        no longer exist on this host (:func:`reap_stale_runs`): a single ``repro run`` cleans
        up after a SIGKILLed one, as a sweep start does.
    """

    def __init__(self, uri: str, experiment: str, label: str, *, parent_run_id: str | None = None,
                 sqlite_wal: bool = True, reap_stale: bool = False, owner_pid: int | None = None):
        super().__init__(uri, experiment, label, parent_run_id=parent_run_id, sqlite_wal=sqlite_wal,
                         reap_stale=reap_stale)
        # the process whose death ends the run (repro.pid, judged by reap_stale_runs): the
        # run process, also when a tracking worker (repro.app.tracking_worker) logs for it
        self.owner_pid = owner_pid or os.getpid()

    def start(self, params: Mapping[str, str], tags: Mapping[str, str]) -> "RunTracker":
        return self._timed(self._start, params, tags)

    def _start(self, params, tags):
        from mlflow.entities import Param, RunTag

        client = get_client(self.uri, sqlite_wal=self.sqlite_wal)
        exp_id = experiment_id(client, self.uri, self.experiment)
        if self.reap_stale:
            reaped = reap_stale_runs(client, exp_id)
            if reaped:
                log.info("marked %d run(s) of killed processes KILLED", len(reaped))
        base_tags = {"repro.host": socket.gethostname(), "repro.pid": str(self.owner_pid)}
        if self.parent_run_id:
            base_tags["mlflow.parentRunId"] = self.parent_run_id
        self.experiment_id = exp_id
        run = client.create_run(exp_id, run_name=self.label, tags=base_tags)
        self.run_id = run.info.run_id
        self.name = f"{self.label}-{self.run_id[:12]}"
        all_tags = [RunTag("mlflow.runName", self.name)] + [
            RunTag(k, str(v)[:MAX_VALUE]) for k, v in tags.items()
        ]
        all_params = [Param(k[:250], v) for k, v in params.items()]
        # One transaction for the first 100 params and tags, further ones only if needed.
        p_batches = list(_batches(all_params, _MAX_PARAMS)) or [[]]
        t_batches = list(_batches(all_tags, _MAX_TAGS)) or [[]]
        for i in range(max(len(p_batches), len(t_batches))):
            client.log_batch(
                self.run_id,
                params=p_batches[i] if i < len(p_batches) else [],
                tags=t_batches[i] if i < len(t_batches) else [],
            )
        return self

    def reopen(self, run_id: str, tags: Mapping[str, str]) -> "RunTracker":
        """Continue an existing run (a resumed sweep's parent): RUNNING again, owned by
        ``owner_pid`` (``repro.pid``: :func:`reap_stale_runs` judges it by that process, the
        sweep's, also when its tracking worker reopens it), ``tags`` updated."""
        return self._timed(self._reopen, run_id, tags)

    def _reopen(self, run_id, tags):
        from mlflow.entities import RunTag

        client = get_client(self.uri, sqlite_wal=self.sqlite_wal)
        run = client.get_run(run_id)
        self.run_id, self.experiment_id = run_id, run.info.experiment_id
        self.name = run.data.tags.get("mlflow.runName") or run.info.run_name
        client.update_run(run_id, status="RUNNING")
        own = {"repro.host": socket.gethostname(), "repro.pid": str(self.owner_pid)}
        items = [RunTag(k, str(v)[:MAX_VALUE]) for k, v in {**tags, **own}.items()]
        for batch in _batches(items, _MAX_TAGS):
            client.log_batch(run_id, tags=batch)
        if "repro.error" in run.data.tags:  # the error of the attempt this one resumes
            client.delete_tag(run_id, "repro.error")
        return self

    def supersede(self, run_id: str) -> None:
        """Soft-delete ``run_id`` (restorable with ``mlflow runs restore``), tagged
        ``repro.superseded_by`` this run: a job rerun in place replaces its earlier run, so a
        sweep directory has one run per job."""
        def go():
            client = get_client(self.uri)
            try:
                client.set_tag(run_id, "repro.superseded_by", self.run_id)
                client.delete_run(run_id)
            except Exception as exc:  # already deleted, or never in this store
                log.info("could not retire the earlier run %s: %s", run_id, exc)
        self._timed(go)

    def log_dataset(self, sha256: str, *, name: str, source: str) -> None:
        """Record the run's dataset (:func:`dataset_input`) with ``log_inputs``."""
        self._timed(lambda: get_client(self.uri).log_inputs(self.run_id, [dataset_input(sha256, name=name, source=source)]))

    def log_metrics(self, metrics: Mapping[str, Any], tags: Mapping[str, str] | None = None) -> None:
        """Log scalar metrics (None skipped, bools as 0/1) and tags, in as few batches as allowed."""
        self._timed(self._log_metrics, metrics, tags or {})

    def _log_metrics(self, metrics, tags):
        from mlflow.entities import Metric, RunTag

        now = int(time.time() * 1000)
        items = [Metric(k[:250], v, now, 0) for k, v in metric_values(metrics).items()]
        tag_items = [RunTag(k, str(v)[:MAX_VALUE]) for k, v in tags.items()]
        client = get_client(self.uri)
        m_batches = list(_batches(items, _MAX_METRICS)) or [[]]
        t_batches = list(_batches(tag_items, _MAX_TAGS)) or [[]]
        for i in range(max(len(m_batches), len(t_batches))):
            client.log_batch(self.run_id, metrics=m_batches[i] if i < len(m_batches) else [],
                             tags=t_batches[i] if i < len(t_batches) else [])

    def log_artifacts(self, directory: str | os.PathLike) -> None:
        self._timed(self._log_artifacts, directory)

    def _log_artifacts(self, directory, exclude=("job.json",)):
        # job.json is rewritten after the run ends (final status, overhead), so a copy taken
        # now would say "running"; temporary files of atomic writes are skipped too.
        directory = Path(directory)
        if not directory.is_dir():
            return
        client = get_client(self.uri)
        for path in sorted(directory.iterdir()):
            if path.name in exclude or ".tmp-" in path.name:
                continue
            if path.is_dir():
                client.log_artifacts(self.run_id, str(path), artifact_path=path.name)
            else:
                client.log_artifact(self.run_id, str(path))

    def log_text(self, text: str, name: str) -> None:
        self._timed(lambda: get_client(self.uri).log_text(self.run_id, text, name))

    def end(self, status: str = "FINISHED", error: BaseException | str | None = None) -> None:
        """Terminate the run; ``error`` (FAILED / KILLED) is stored as tag and ``error.txt``."""
        if self.run_id is None or self.ended:
            return
        self._timed(self._end, status, describe_error(error) if error is not None else None)

    def end_described(self, status: str, error: tuple[str, str] | None) -> None:
        """:meth:`end` with the error already described (:func:`describe_error`), as a
        tracking worker receives it."""
        if self.run_id is None or self.ended:
            return
        self._timed(self._end, status, error)

    def _end(self, status, error):
        client = get_client(self.uri)
        if error is not None:
            summary, text = error
            try:
                client.set_tag(self.run_id, "repro.error", summary[:MAX_VALUE] or "error")
                client.log_text(self.run_id, text, "error.txt")
            except Exception as exc:  # the status below matters more than the text
                log.warning("could not record the error of run %s: %s", self.run_id, exc)
        client.set_terminated(self.run_id, status=status)
        self.ended = status


def metric_values(metrics: Mapping[str, Any]) -> dict[str, float]:
    """The loggable metrics of ``metrics``: numbers as floats (bools as 0/1), the rest left out."""
    return {k: float(v) for k, v in metrics.items() if v is not None and isinstance(v, (int, float))}


def describe_error(error: BaseException | str) -> tuple[str, str]:
    """(one-line summary, full text with traceback) of a run's error."""
    if isinstance(error, str):
        return error, error
    text = "".join(traceback.format_exception(type(error), error, error.__traceback__))
    return f"{type(error).__name__}: {error}", text


def attach_report(run: Mapping[str, str], files: Iterable[str | os.PathLike], *, artifact_path: str = "report") -> None:
    """Log report files as artefacts (under ``report/``) of an existing run.

    ``run`` is the record the report found (``run_id``, ``tracking_uri``: a job's ``job.json``
    or a sweep's ``sweep.json``); a :class:`ConfigError` names the store if it is unreachable.
    """
    uri = run.get("tracking_uri") or resolve_uri(None)
    try:
        client = get_client(uri)
        for path in files:
            client.log_artifact(run["run_id"], str(path), artifact_path=artifact_path)
    except ConfigError:
        raise
    except Exception as exc:
        raise ConfigError(f"tracking: cannot attach the report to MLflow run {run['run_id']} at {uri}: "
                          f"{type(exc).__name__}: {exc}") from exc


@contextmanager
def tracked_command(cfg, *, label: str, params: Mapping[str, str], tags: Mapping[str, str],
                    out_dir: str | os.PathLike):
    """One MLflow run around a non-pipeline command (e.g. ``repro robot``), ended honestly.

    ``cfg`` is a :class:`repro.config.TrackingConfig`; with ``cfg.enabled`` false nothing is
    logged and ``None`` is yielded. The run is FINISHED (after the files of ``out_dir`` are
    logged as artefacts) only if the body returns; an exception ends it FAILED with the error,
    Ctrl-C ends it KILLED.
    """
    if not cfg.enabled:
        yield None
        return
    tracker = RunTracker(resolve_uri(cfg.uri), cfg.experiment_name, cfg.run_name or label, sqlite_wal=cfg.sqlite_wal)
    tracker.start(params, tags)
    try:
        yield tracker
    except KeyboardInterrupt:
        tracker.end("KILLED", "interrupted (SIGINT)")
        raise
    except BaseException as exc:
        tracker.end("FAILED", exc)
        raise
    if cfg.log_artifacts:
        tracker.log_artifacts(out_dir)
    tracker.end("FINISHED")
