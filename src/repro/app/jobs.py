"""The life of one job of ``repro run`` (a single run or one job of a multirun).

Job side (:func:`execute_run`, called by ``repro run`` for a single run and for every job of a
multirun, in whatever process the launcher runs it):

1. write ``job.json`` (status ``running``, pid, host, its identity ``record_id`` and where it is
   to be tracked) in the job's output directory;
2. in a multirun with ``sweep.resume=true``: if a complete result with the same *run key*
   (config hash + code version, :func:`repro.run.experiment.run_key`) exists, copy it instead of
   recomputing (status ``skipped``);
3. otherwise run the pipeline with the stage cache, and register the result for resume;
4. rewrite ``job.json`` with the final status, the error text and the metrics -- the record is
   complete here;
5. then copy the finished directory to MLflow (:func:`repro.app.tracking.log_directory`: retried
   within ``tracking.retry_budget_s``; a failure leaves ``"tracking": {"status": "pending"}`` and a
   warning, never a failed job) -- except in a local sweep, whose own process logs its jobs
   (:mod:`repro.app.tracking_sweep`), so that a worker never imports mlflow.

In a multirun a failing job does **not** raise: Hydra's basic sweeper stops at the first
exception and never calls ``on_multirun_end``, so a failure is recorded (``job.json``,
``error.txt``, MLflow FAILED) and the job returns normally; the other jobs go on, and the
command's exit status is 1 when any job failed. Ctrl-C / SIGTERM still stop the sweep (an
interrupted job is not logged: ``repro log`` records it KILLED later).
"""
from __future__ import annotations

import logging
import os
import signal
import threading
import time
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterator

from repro.store.cache import StageCache
from repro.config import RunConfig
from repro.errors import ConfigError, io_operation
from repro.run.experiment import run_key
from repro.run.manifest import ERROR_FILE, JOB_FILE, RESULTS_FILE, SWEEP_FILE, earlier_run, move_aside
from repro.run.pipeline import run_pipeline
from repro.app.config_check import OVERWRITE_KEY
from repro.app.extensions import EXTENSIONS
from repro.app.job_record import fail, new_record, now, read_json, write_json
from repro.app.job_resume import finished_run, input_stats, register, reuse
from repro.app.mlflow_store import check_store
from repro.app import tracking_child
from repro.app.tracking import log_finished, logged_by_sweep, settings_record

__all__ = ["execute_run", "record_refused_job", "run_job"]

log = logging.getLogger("repro.app.sweep")


class _Terminated(KeyboardInterrupt):
    """SIGTERM (a cluster's pre-emption, ``kill``) handled like Ctrl-C: the run ends KILLED."""


class _Requeued(SystemExit):
    """The SLURM task was checkpointed and requeued by submitit (:mod:`repro.app.slurm_requeue`):
    the process ends, the requeued task runs the job again from the stage cache."""


@contextmanager
def _sigterm_as_interrupt() -> Iterator[None]:
    """SIGTERM ends the run KILLED; in a SLURM task run by submitit, SIGTERM while the job
    still runs (a pre-emption notice) and submitit's time-limit warning requeue it instead."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    from repro.app.slurm_requeue import job_running, requeue_handler

    submitit = requeue_handler()

    def handler(signum, frame):
        if submitit is not None and (signum == submitit[0] or job_running()):
            try:
                submitit[1](signum, frame)  # checkpoint, `scontrol requeue`, sys.exit
            except SystemExit as exc:
                raise _Requeued(exc.code) from None
            except Exception as exc:  # not requeued (timed out too often, scontrol refused)
                raise _Terminated(f"signal {signum}, not requeued: {exc}") from None
        raise _Terminated(f"signal {signum}")

    signals = [signal.SIGTERM] + ([submitit[0]] if submitit is not None else [])
    previous = {s: signal.signal(s, handler) for s in signals}
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h)


def _slurm_task_id() -> str:
    """The SLURM id the sweep's submitit knows the task by (``<array>_<index>`` in an array)."""
    array, index = os.environ.get("SLURM_ARRAY_JOB_ID"), os.environ.get("SLURM_ARRAY_TASK_ID")
    return f"{array}_{index}" if array and index else os.environ["SLURM_JOB_ID"]


def _scalar_metrics(metrics: dict) -> dict[str, float]:
    return {k: v for k, v in metrics.items() if isinstance(v, (int, float)) and not isinstance(v, bool) and v is not None}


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
        overwrite = cfg.pop(OVERWRITE_KEY, False)  # a bool: repro.app.config_check checked it
    settings = OmegaConf.to_object(cfg)
    assert isinstance(settings, RunConfig), type(settings)
    job = _hydra_job()
    return run_job(settings, job["output_dir"], overrides=job["overrides"], multirun=job["multirun"],
                   job_num=job["job_num"], sweep_dir=job["sweep_dir"], overwrite=overwrite)


def _claim_run_dir(out_dir: Path, key: str, *, multirun: bool, overwrite: bool) -> None:
    """Make ``out_dir`` this run's: refuse it when it holds another run's files, or with
    ``overwrite`` move them aside (:func:`repro.run.manifest.move_aside`). A multirun job meeting its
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
    key = run_key(settings, EXTENSIONS)
    tracking = settings_record(settings.tracking)
    sweep = (read_json(sweep_dir / SWEEP_FILE) if sweep_dir is not None else None) or {}
    # a local sweep's process logs its jobs' runs itself: this process then never imports mlflow
    log_here = settings.tracking.enabled and not logged_by_sweep(sweep)
    if settings.tracking.enabled:
        # a store it could never (or must not) log to is refused before any work
        check_store(tracking["uri"], sqlite_wal=settings.tracking.sqlite_wal)
    if log_here:
        tracking_child.start()  # started by the CLI already, unless run_job is called directly
    else:
        tracking_child.discard()
    previous = read_json(out_dir / JOB_FILE) or {}  # an earlier attempt of this job, in place
    _claim_run_dir(out_dir, key, multirun=multirun, overwrite=overwrite)
    if not (out_dir / JOB_FILE).is_file():  # moved aside: it was another run's
        previous = {}
    # A job resumed in place stays the same MLflow run; one whose run key changed replaces its run.
    same = previous.get("run_key") == key
    record = new_record(key, overrides, job_num, sweep, out_dir, started,
                        record_id=previous.get("record_id") if same else None, tracking=tracking)
    if not same and previous.get("mlflow_run_id") and previous.get("mlflow_tracking_uri") == tracking["uri"]:
        record["supersedes"] = previous["mlflow_run_id"]
    record["inputs"] = input_stats(settings)  # what a rerun of a finished sweep checks is unchanged
    if os.environ.get("SLURM_JOB_ID"):  # which task ran it, and how often SLURM requeued that task
        record["slurm"] = {"job_id": _slurm_task_id(), "restart_count": int(os.environ.get("SLURM_RESTART_COUNT", 0))}
    with io_operation("write the job record", out_dir / JOB_FILE):
        write_json(record, out_dir / JOB_FILE)

    store = None
    if settings.sweep.resume or settings.cache.enabled:
        store = StageCache(settings.cache.dir, enabled=True, verify=True)
    hashes = None  # of the results registered for resume, reused when the MLflow run is added
    try:
        with _sigterm_as_interrupt():
            reused = reuse(store, key, out_dir) if (multirun and settings.sweep.resume and store) else None
            if reused is not None:
                results = reused["results"]
                record.update(status="skipped", reused_from=reused["source"])
                log.info("resume: job %s already done in %s; reusing its results", job_num, reused["source"])
            else:
                # A resumed job's earlier files are only reusable as a whole: from here a failure
                # must not leave its results.json (or an older error.txt) beside this run's record.
                for name in (RESULTS_FILE, ERROR_FILE):
                    (out_dir / name).unlink(missing_ok=True)
                results = run_pipeline(settings, out_dir, cache=StageCache.from_config(settings.cache),
                                       extensions=EXTENSIONS)
                record["status"] = "ok"
                if store is not None:
                    # Registered as soon as results.json exists: from here on a resumed sweep
                    # reuses this job even if the process dies while logging to MLflow.
                    hashes = register(store, key, out_dir)
    except (KeyboardInterrupt, _Requeued) as exc:
        # Not logged now: a Ctrl-C'd sweep's launcher SIGKILLs its workers soon after the SIGINT;
        # a requeued job rewrites this record when it runs again.
        error = "requeued by SLURM (pre-empted or near its time limit)" if isinstance(exc, _Requeued) \
            else f"interrupted: {exc or 'Ctrl-C'}"
        record.update(status="killed", error=error, finished=now(), duration_s=round(time.time() - started, 3))
        write_json(record, out_dir / JOB_FILE)
        raise
    except Exception as exc:
        failed = fail(record, out_dir, exc, started)
        if log_here:
            failed["mlflow_run_id"] = _log(out_dir).get("run_id")
        if not multirun:
            raise
        log.error("job %s failed: %s (the sweep goes on; see %s)", job_num, record["error"], out_dir / ERROR_FILE)
        return failed
    metrics = _scalar_metrics(results["metrics"])
    record.update(finished=now(), duration_s=round(time.time() - started, 3), metrics=metrics,
                  cache={k: v.get("hit") for k, v in results.get("cache", {}).items()} if reused is None else {})
    earlier = finished_run(reused, tracking["uri"]) if reused is not None else None
    if earlier is not None:  # the reused job's MLflow run is in this store: a resumed sweep counts it once
        record.update(mlflow_run_id=earlier["run_id"], mlflow_run_name=earlier["run_name"],
                      mlflow_tracking_uri=tracking["uri"], mlflow_experiment_id=earlier["experiment_id"])
        record["tracking"] = {**tracking, "status": "logged", "run_id": earlier["run_id"], "reused": True,
                              "error": None}
    write_json(record, out_dir / JOB_FILE)  # the record is complete: MLflow only copies it
    if log_here and earlier is None:
        logged = _log(out_dir)
        if logged["status"] == "logged" and store is not None and reused is None:
            # a rerun finds this run and logs no duplicate
            register(store, key, out_dir, {"run_id": logged["run_id"], "run_name": logged["run_name"],
                                           "tracking_uri": logged["uri"], "experiment_id": logged["experiment_id"]},
                     files=hashes)
        record = read_json(out_dir / JOB_FILE) or record
    return {"status": record["status"], "metrics": metrics, "run_key": key,
            "mlflow_run_id": record.get("mlflow_run_id")}


def _log(out_dir: Path) -> dict[str, Any]:
    """:func:`~repro.app.tracking.log_finished` of a finished job; a record it cannot read (the disk that failed the
    run) is a warning, never an error masking the run's own outcome."""
    try:
        return log_finished(out_dir)
    except ConfigError as exc:
        log.warning("tracking: %s", exc)
        return {"status": "pending", "error": str(exc)}


def record_refused_job(exc: Exception) -> dict[str, Any]:
    """A multirun job whose config :mod:`repro.config.validation` refused before it started: write its
    error record (``job.json`` failed, ``error.txt``) and return the failed job, so the sweep
    goes on and its summary names the job and the error (as for any failing job)."""
    job = _hydra_job()
    out_dir = job["output_dir"]
    out_dir.mkdir(parents=True, exist_ok=True)
    sweep = (read_json(job["sweep_dir"] / SWEEP_FILE) if job["sweep_dir"] is not None else None) or {}
    started = time.time()
    # its own tracking settings were refused with the rest: it is logged where the sweep is, as
    # a FAILED child, like any failed job
    swept = sweep.get("tracking") or {}
    tracking = {**swept, "status": "pending"} if swept.get("uri") else None
    record = new_record(None, job["overrides"], job["job_num"], sweep, out_dir, started, tracking=tracking)
    failed = fail(record, out_dir, exc, started)
    if tracking is not None and not logged_by_sweep(sweep):
        failed["mlflow_run_id"] = _log(out_dir).get("run_id")
    return failed


