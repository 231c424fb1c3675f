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

import logging
import signal
import threading
import time
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterator

from repro.cache import StageCache
from repro.config import RunConfig
from repro.errors import ConfigError, io_operation
from repro.experiment import run_key
from repro.manifest import ERROR_FILE, JOB_FILE, RESULTS_FILE, SWEEP_FILE, earlier_run, move_aside
from repro.pipeline import run_pipeline
from repro.app.config_check import OVERWRITE_KEY
from repro.app.job_record import fail, new_record, now, read_json, write_json
from repro.app.job_resume import finished_run, input_stats, register, reuse
from repro.app.job_tracking import OpeningRun, safe_end
from repro.app.mlflow_store import resolve_uri

__all__ = ["execute_run", "record_refused_job", "run_job"]

log = logging.getLogger("repro.app.sweep")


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
    record = new_record(key, overrides, job_num, sweep, out_dir, started)
    record["inputs"] = input_stats(settings)  # what a rerun of a finished sweep checks is unchanged
    with io_operation("write the job record", out_dir / JOB_FILE):
        write_json(record, out_dir / JOB_FILE)

    tracker = None
    opening: OpeningRun | None = None
    store = None
    if settings.sweep.resume or settings.cache.enabled:
        store = StageCache(settings.cache.dir, enabled=True, verify=True)
    reused = None
    hashes = None  # of the results registered for resume, reused when the MLflow run is added
    # One handler for the whole job: an interrupt at any point (even while mlflow is being
    # imported) leaves job.json saying "killed", and the MLflow run, if open, KILLED.
    try:
        with _sigterm_as_interrupt():
            reused = reuse(store, key, out_dir) if (multirun and settings.sweep.resume and store) else None
            uri = resolve_uri(settings.tracking.uri) if settings.tracking.enabled else None
            earlier = finished_run(reused, uri) if reused is not None else None
            if earlier is not None:
                # the job and its MLflow run are both done: a resumed sweep counts it once
                record.update(mlflow_run_id=earlier["run_id"], mlflow_run_name=earlier["run_name"],
                              mlflow_tracking_uri=uri, mlflow_experiment_id=earlier["experiment_id"])
            elif settings.tracking.enabled:
                # Off the critical path: importing mlflow (~1.4 s), opening the store and
                # creating the run happen in a thread while the pipeline computes.
                opening = OpeningRun(settings, key, out_dir, overrides, job_num, sweep,
                                     previous=previous if multirun else {}, record=record, uri=uri,
                                     reap_stale=not multirun)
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
                    hashes = register(store, key, out_dir, tracker)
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
                    register(store, key, out_dir, tracker, tracked=True, files=hashes)
    except KeyboardInterrupt as exc:
        why = f"interrupted ({type(exc).__name__}: {exc or 'Ctrl-C'})"
        # A sweep job does not wait long for a store still being opened: the launcher of a
        # Ctrl-C'd sweep kills its workers soon, and a worker stuck here would hold up the
        # sweep's own shutdown. The opening thread ends the run KILLED if it gets that far.
        wait_s = 1.0 if multirun else 60.0
        tracker = tracker or (opening.settle("KILLED", why, timeout=wait_s) if opening is not None else None)
        # job.json first (one atomic write, ~1 ms): in a Ctrl-C'd sweep the launcher SIGKILLs its
        # workers soon after they get the SIGINT, and ending the MLflow run takes ~100 ms. A worker
        # killed even before this write shows as `incomplete`; the sweep reaps its MLflow run.
        record.update(status="killed", error=f"interrupted: {exc or 'Ctrl-C'}", finished=now(),
                      duration_s=round(time.time() - started, 3))
        write_json(record, out_dir / JOB_FILE)
        if tracker is not None:
            safe_end(tracker, "KILLED", why)
        raise
    except Exception as exc:
        tracker = tracker or (opening.settle("FAILED", exc, timeout=60.0) if opening is not None else None)
        if tracker is not None:
            safe_end(tracker, "FAILED", exc)
            record["tracking_overhead_s"] = round(tracker.overhead_s, 4)
        return fail(record, out_dir, exc, multirun, started)
    record.update(finished=now(), duration_s=round(time.time() - started, 3), metrics=metrics,
                  cache={k: v.get("hit") for k, v in results.get("cache", {}).items()} if reused is None else {})
    if tracker is not None:
        record["tracking_overhead_s"] = round(tracker.overhead_s, 4)
    write_json(record, out_dir / JOB_FILE)
    return {"status": record["status"], "metrics": metrics, "run_key": key,
            "mlflow_run_id": record.get("mlflow_run_id")}


def record_refused_job(exc: Exception) -> dict[str, Any]:
    """A multirun job whose config :mod:`repro.validation` refused before it started: write its
    error record (``job.json`` failed, ``error.txt``) and return the failed job, so the sweep
    goes on and its summary names the job and the error (as for any failing job)."""
    job = _hydra_job()
    out_dir = job["output_dir"]
    out_dir.mkdir(parents=True, exist_ok=True)
    sweep = (read_json(job["sweep_dir"] / SWEEP_FILE) if job["sweep_dir"] is not None else None) or {}
    started = time.time()
    record = new_record(None, job["overrides"], job["job_num"], sweep, out_dir, started)
    return fail(record, out_dir, exc, True, started)


