"""The life of one job of ``repro run`` (a single run or one job of a multirun).

Job side (:func:`execute_run`, called by ``repro run`` for a single run and for every job of a
multirun, in whatever process the launcher runs it):

1. write ``job.json`` (status ``running``, pid, host) in the job's output directory;
2. open the MLflow run (nested under the sweep's parent run when there is one);
3. in a multirun with ``sweep.resume=true``: if a complete result with the same *run key*
   (config hash + code version, :func:`repro.experiment.run_key`) exists, copy it instead of
   recomputing (status ``skipped``);
4. otherwise run the pipeline with the stage cache, and register the result for resume;
5. log metrics and artefacts, end the MLflow run FINISHED / FAILED / KILLED, and rewrite
   ``job.json`` with the final status, the error text and the metrics.

In a multirun a failing job does **not** raise: Hydra's basic sweeper stops at the first
exception and never calls ``on_multirun_end``, so a failure is recorded (MLflow FAILED,
``job.json``, ``error.txt``) and the job returns normally; the other jobs go on, and the
command's exit status is 1 when any job failed. Ctrl-C / SIGTERM still stop the sweep.
"""
from __future__ import annotations

import json
import logging
import os
import signal
import socket
import threading
import time
import traceback
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterator

from repro.atomic import write_json_atomic
from repro.cache import CacheEntry, StageCache, file_sha256
from repro.config import RunConfig, as_plain
from repro.errors import ConfigError, io_operation
from repro.experiment import run_key
from repro.manifest import (ERROR_FILE, JOB_FILE, REQUIRED_FILES, RESULTS_FILE, SWEEP_FILE, copy_run, earlier_run,
                             file_hashes, move_aside)
from repro.pipeline import run_pipeline
from repro.app.tracking import RunTracker, job_params, resolve_uri, run_label, run_tags

__all__ = ["JOB_FILE", "SWEEP_FILE", "execute_run", "read_json", "run_job", "write_json"]

log = logging.getLogger("repro.app.sweep")


OVERWRITE_KEY = "overwrite"
"""``repro run +overwrite=true``: move an earlier run's files aside instead of refusing the directory."""


def write_json(obj: Any, path: Path) -> None:
    write_json_atomic(obj, path, indent=1, default=str)


def read_json(path: Path) -> Any | None:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


class _Terminated(KeyboardInterrupt):
    """SIGTERM (a cluster's pre-emption, ``kill``) handled like Ctrl-C: the run ends KILLED."""


@contextmanager
def _sigterm_as_interrupt() -> Iterator[None]:
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        raise _Terminated(f"signal {signum}")

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _scalar_metrics(metrics: dict) -> dict[str, float]:
    return {k: v for k, v in metrics.items() if isinstance(v, (int, float)) and not isinstance(v, bool) and v is not None}


def _reuse(store, key: str, out_dir: Path) -> dict | None:
    """Results of a finished run with run key ``key``, copied into ``out_dir``; None if there
    is none or it no longer checks out (then its pointer is dropped)."""
    entry = store.load("run", key)
    if entry is None:
        return None
    src = Path(entry.data["run_dir"])
    files: dict[str, str] = entry.data["files"]
    try:
        missing = [name for name in REQUIRED_FILES if name not in files]
        if missing:
            raise ValueError(f"it lacks {', '.join(missing)}")
        for name, sha in files.items():
            if file_sha256(src / name) != sha:
                raise ValueError(f"{name} changed since the run finished")
        results = json.loads((src / RESULTS_FILE).read_text())
        if results.get("run_key") != key:
            raise ValueError("results.json belongs to another run key")
    except (OSError, ValueError) as exc:
        log.info("resume: earlier result in %s unusable (%s); running the job", src, exc)
        store.discard("run", key)
        return None
    if src.resolve() != out_dir.resolve():
        copy_run(src, out_dir, list(files))
    return {"results": results, "source": str(src), "mlflow_run_id": entry.data.get("mlflow_run_id"),
            "mlflow": entry.data.get("mlflow")}


def _register(store, key: str, out_dir: Path, tracker=None, *, tracked: bool = False) -> None:
    """Point run key ``key`` at ``out_dir``'s complete results and, once its MLflow run has
    ended FINISHED (``tracked``), at that run too."""
    files = file_hashes(out_dir)
    store.discard("run", key)  # the newest complete copy is the one to point at
    mlflow = ({"run_id": tracker.run_id, "run_name": tracker.name, "tracking_uri": tracker.uri,
               "experiment_id": tracker.experiment_id} if tracker is not None and tracked else None)
    store.store("run", key, CacheEntry(data={
        "run_dir": str(out_dir.resolve()), "files": files, "mlflow_run_id": tracker.run_id if tracker else None,
        "mlflow": mlflow, "finished": time.strftime("%Y-%m-%dT%H:%M:%S"),
    }))


def _earlier_run(reused: dict, uri: str | None) -> dict | None:
    """The FINISHED MLflow run of a reused job in the store this job logs to (registered under
    the run key when it ended), without opening the store: a resumed sweep's skipped jobs pay no
    ``import mlflow``. None means: log a new run."""
    earlier = reused.get("mlflow")
    if uri is None or not earlier or earlier.get("tracking_uri") != uri:
        return None
    return earlier


def _hydra_job() -> dict[str, Any]:
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    hc = HydraConfig.get()
    multirun = hc.mode == RunMode.MULTIRUN
    info = {
        "output_dir": Path(hc.runtime.output_dir),
        "multirun": multirun,
        "overrides": list(hc.overrides.task),
        "job_num": int(hc.job.num) if multirun else None,
        "sweep_dir": Path(str(hc.sweep.dir)) if multirun else None,
    }
    return info


def execute_run(cfg) -> dict[str, Any]:
    """Run one job from a composed Hydra config (see the module docstring).

    Returns
    -------
    dict
        ``status`` (``ok``, ``skipped`` or -- multirun only -- ``failed``), ``metrics``,
        ``run_key``, ``mlflow_run_id``.
    """
    from omegaconf import OmegaConf

    from omegaconf import open_dict

    with open_dict(cfg):  # a flag of this invocation, not of the experiment: not in the schema
        overwrite = cfg.pop(OVERWRITE_KEY, False)
    if not isinstance(overwrite, bool):
        raise ConfigError(f"+{OVERWRITE_KEY}={overwrite!r} is not allowed: expected true or false")
    settings = OmegaConf.to_object(cfg)
    assert isinstance(settings, RunConfig), type(settings)
    job = _hydra_job()
    return run_job(settings, job["output_dir"], overrides=job["overrides"], multirun=job["multirun"],
                   job_num=job["job_num"], sweep_dir=job["sweep_dir"], overwrite=overwrite)


def _claim_run_dir(out_dir: Path, key: str, *, multirun: bool, overwrite: bool) -> None:
    """Make ``out_dir`` this run's: refuse it when it holds another run's files, or with
    ``overwrite`` move them aside (:func:`repro.manifest.move_aside`). A multirun job meeting its
    own run key again (a resumed sweep) keeps them: resume decides; one meeting another key (the
    code changed since the sweep last ran) moves them aside, as a sweep cannot stop to ask."""
    with io_operation("create the run directory", out_dir):
        out_dir.mkdir(parents=True, exist_ok=True)
    earlier = earlier_run(out_dir)
    if earlier is None or (multirun and earlier["run_key"] == key):
        return
    if overwrite or multirun:
        with io_operation("move the earlier run's files aside", out_dir):
            moved = move_aside(out_dir, stamp=time.strftime("%Y%m%d-%H%M%S"))
        log.warning("moved the earlier run's files (%s) to %s", ", ".join(earlier["files"]), moved)
        return
    what = f"run key {earlier['run_key'][:12]}" if earlier["run_key"] else "no run key"
    raise ConfigError(
        f"{out_dir}: holds the files of another run ({what}, status {earlier['status'] or 'unknown'}: "
        f"{', '.join(earlier['files'])}); use a new directory, or add +{OVERWRITE_KEY}=true to move them "
        f"to {out_dir}/earlier-run-<time>/")


def run_job(settings, out_dir: Path, *, overrides: list[str], multirun: bool = False,
            job_num: int | None = None, sweep_dir: Path | None = None, overwrite: bool = False) -> dict[str, Any]:
    """:func:`execute_run` without Hydra: ``settings`` is a :class:`~repro.config.RunConfig`.

    ``overwrite``: an earlier run's files in ``out_dir`` are moved aside instead of refusing
    the directory (a :class:`~repro.errors.ConfigError` before anything is written).
    """
    out_dir = Path(out_dir)
    started = time.time()
    key = run_key(settings)
    previous = read_json(out_dir / JOB_FILE) or {}  # an earlier attempt of this job, in place
    _claim_run_dir(out_dir, key, multirun=multirun, overwrite=overwrite)
    if not (out_dir / JOB_FILE).is_file():  # moved aside: it was another run's
        previous = {}
    sweep = read_json(sweep_dir / SWEEP_FILE) if sweep_dir is not None else None
    sweep = sweep or {}
    record = _job_record(key, overrides, job_num, sweep, out_dir, started)
    with io_operation("write the job record", out_dir / JOB_FILE):
        write_json(record, out_dir / JOB_FILE)

    tracker = None
    opening: _OpeningRun | None = None
    store = None
    if settings.sweep.resume or settings.cache.enabled:
        store = StageCache(settings.cache.dir, enabled=True, verify=True)
    reused = None
    # One handler for the whole job: an interrupt at any point (even while mlflow is being
    # imported) leaves job.json saying "killed", and the MLflow run, if open, KILLED.
    try:
        with _sigterm_as_interrupt():
            reused = _reuse(store, key, out_dir) if (multirun and settings.sweep.resume and store) else None
            uri = resolve_uri(settings.tracking.uri) if settings.tracking.enabled else None
            earlier = _earlier_run(reused, uri) if reused is not None else None
            if earlier is not None:
                # the job and its MLflow run are both done: a resumed sweep counts it once
                record.update(mlflow_run_id=earlier["run_id"], mlflow_run_name=earlier["run_name"],
                              mlflow_tracking_uri=uri, mlflow_experiment_id=earlier["experiment_id"])
            elif settings.tracking.enabled:
                # Off the critical path: importing mlflow (~1.4 s), opening the store and
                # creating the run happen in a thread while the pipeline computes.
                # (A sweep job opens it in line: its worker pays the import once for all its
                # jobs, and a thread there was seen to break Ctrl-C of the whole sweep.)
                opening = _OpeningRun(settings, key, out_dir, overrides, job_num, sweep,
                                      previous=previous if multirun else {}, record=record, uri=uri,
                                      background=not multirun, reap_stale=not multirun)
            if reused is not None:
                if opening is not None:
                    tracker = opening.wait(record, out_dir, uri)
                results = reused["results"]
                record["status"] = "skipped"
                record["reused_from"] = reused["source"]
                log.info("resume: job %s already done in %s; reusing its results", job_num, reused["source"])
            else:
                # A resumed job's earlier files are only reusable as a whole: from here a failure
                # must not leave its results.json (or an older error.txt) beside this run's record.
                for name in (RESULTS_FILE, ERROR_FILE):
                    (out_dir / name).unlink(missing_ok=True)
                cache = StageCache.from_config(settings.cache)
                results = run_pipeline(settings, out_dir, cache=cache)
                if opening is not None:
                    tracker = opening.wait(record, out_dir, uri, results_written=True)
                record["status"] = "ok"
                if store is not None:
                    # Registered as soon as results.json exists: from here on a resumed sweep
                    # reuses this job even if the process dies while logging to MLflow.
                    _register(store, key, out_dir, tracker)
            metrics = _scalar_metrics(results["metrics"])
            if tracker is not None:
                timings = {f"time_{k}_s": v for k, v in results.get("timings", {}).items()}
                verdicts = {f"claim.{c['id']}": f"{c['verdict']} ({c['status']})" for c in results["claims"]}
                extra = {"repro.dataset_sha256": results.get("dataset_sha256", ""), "repro.status": record["status"]}
                if reused is not None:
                    extra["repro.reused_run_dir"] = reused["source"]
                    extra["repro.reused_mlflow_run_id"] = reused["mlflow_run_id"] or ""
                tracker.log_metrics({**metrics, **timings}, {**verdicts, **extra})
                if results.get("dataset_sha256"):
                    tracker.log_dataset(results["dataset_sha256"], name=f"{getattr(settings.data.source, 'value', settings.data.source)}-data",
                                        source=str(settings.data.path or f"synthetic seed={settings.seed}"))
                if settings.tracking.log_artifacts and reused is None:
                    tracker.log_artifacts(out_dir)
                tracker.end("FINISHED")
                if store is not None:  # a rerun finds this run and logs no duplicate
                    _register(store, key, out_dir, tracker, tracked=True)
    except KeyboardInterrupt as exc:
        tracker = tracker or (opening.settle() if opening is not None else None)
        # job.json first (one atomic write, ~1 ms): in a Ctrl-C'd sweep the launcher SIGKILLs its
        # workers soon after they get the SIGINT, and ending the MLflow run takes ~100 ms. A worker
        # killed even before this write shows as `incomplete`; the sweep reaps its MLflow run.
        record.update(status="killed", error=f"interrupted: {exc or 'Ctrl-C'}", finished=_now(),
                      duration_s=round(time.time() - started, 3))
        write_json(record, out_dir / JOB_FILE)
        if tracker is not None:
            _safe_end(tracker, "KILLED", f"interrupted ({type(exc).__name__}: {exc or 'Ctrl-C'})")
        raise
    except Exception as exc:
        tracker = tracker or (opening.settle() if opening is not None else None)
        if tracker is not None:
            _safe_end(tracker, "FAILED", exc)
            record["tracking_overhead_s"] = round(tracker.overhead_s, 4)
        return _fail(record, out_dir, exc, multirun, started)
    record.update(finished=_now(), duration_s=round(time.time() - started, 3), metrics=metrics,
                  cache={k: v.get("hit") for k, v in results.get("cache", {}).items()} if reused is None else {})
    if tracker is not None:
        record["tracking_overhead_s"] = round(tracker.overhead_s, 4)
    write_json(record, out_dir / JOB_FILE)
    return {"status": record["status"], "metrics": metrics, "run_key": key,
            "mlflow_run_id": record.get("mlflow_run_id")}


def _job_record(key: str | None, overrides: list[str], job_num: int | None, sweep: dict, out_dir: Path,
                started: float) -> dict[str, Any]:
    return {
        "status": "running", "run_key": key, "overrides": overrides, "job_num": job_num,
        "sweep_id": sweep.get("sweep_id"), "pid": os.getpid(), "host": socket.gethostname(),
        "started": time.strftime("%Y-%m-%dT%H:%M:%S", time.localtime(started)), "output_dir": str(out_dir),
    }


def record_refused_job(exc: Exception) -> dict[str, Any]:
    """A multirun job whose config :mod:`repro.validation` refused before it started: write its
    error record (``job.json`` failed, ``error.txt``) and return the failed job, so the sweep
    goes on and its summary names the job and the error (as for any failing job)."""
    job = _hydra_job()
    out_dir = job["output_dir"]
    out_dir.mkdir(parents=True, exist_ok=True)
    sweep = (read_json(job["sweep_dir"] / SWEEP_FILE) if job["sweep_dir"] is not None else None) or {}
    started = time.time()
    record = _job_record(None, job["overrides"], job["job_num"], sweep, out_dir, started)
    return _fail(record, out_dir, exc, True, started)


class _OpeningRun:
    """The job's MLflow run being created in a background thread (:func:`_open_run`).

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
            self.tracker = _open_run(*args, reap_stale=self._reap_stale)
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


def _open_run(settings, key: str, out_dir: Path, overrides: list[str], job_num, sweep: dict, *,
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
            _safe_end(tracker, "FAILED", exc)
        raise ConfigError(f"tracking: cannot log to MLflow at {uri}: {type(exc).__name__}: {exc}") from exc
    return tracker


def _now() -> str:
    return time.strftime("%Y-%m-%dT%H:%M:%S")


def _safe_end(tracker, status: str, error) -> None:
    try:
        tracker.end(status, error)
    except Exception as exc:  # never mask the original error with a tracking error
        log.warning("could not end MLflow run %s as %s: %s", tracker.run_id, status, exc)


def _fail(record: dict, out_dir: Path, exc: BaseException, multirun: bool, started: float) -> dict:
    text = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__))
    record.update(status="failed", error=f"{type(exc).__name__}: {exc}", finished=_now(),
                  duration_s=round(time.time() - started, 3))
    try:
        (out_dir / ERROR_FILE).write_text(text)
        write_json(record, out_dir / JOB_FILE)
    except OSError as record_exc:  # e.g. the disk that failed the run is full: report the cause
        log.warning("could not write the error record in %s: %s", out_dir, record_exc)
    if not multirun:
        raise exc
    log.error("job %s failed: %s (the sweep goes on; see %s)", record.get("job_num"), record["error"],
              out_dir / "error.txt")
    return {"status": "failed", "error": record["error"], "run_key": record["run_key"],
            "mlflow_run_id": record.get("mlflow_run_id")}
