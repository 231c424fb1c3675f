"""The Hydra callback of ``repro run -m``: the sweep directory, its parent MLflow run, its tables.

Jobs run in :mod:`repro.app.jobs`; the tables are :mod:`repro.app.sweep_summary`'s; where a
rerun resumes, and whether anything is left to do, is :mod:`repro.app.sweep_resume`'s.

:class:`SweepCallback` (in ``conf/run.yaml``'s ``hydra.callbacks``): ``on_multirun_start``
has the sweep's tracking worker reap runs of killed processes and open (or, resumed in place,
reopen) the parent MLflow run, and writes ``sweep.json`` (parent run id, sweep id) into the
sweep directory, where every job -- in any launcher's process or on any SLURM node sharing the
file system -- reads it. ``on_multirun_end`` reads every job's ``job.json``, writes
``summary.csv`` and ``aggregate.csv`` / ``aggregate_long.csv``, and has the worker log them to
the parent run and end it.

This process never imports mlflow: the MLflow work of the parent run is done by the sweep's
tracking worker (:func:`repro.app.tracking_client.sweep_worker`, :mod:`repro.app.sweep_parent`),
a process prestarted by ``repro run -m`` that imports mlflow on the other core while Hydra
composes the sweep, and that also serves the jobs' runs (:mod:`repro.app.tracking_service`).
"""
from __future__ import annotations

import logging
import os
import threading
import time
import uuid
from pathlib import Path
from typing import Any

import pandas as pd
from hydra.experimental.callback import Callback
from omegaconf import OmegaConf, open_dict, read_write

from repro.atomic import atomic_path
from repro.config import register_resolvers
from repro.app.job_record import read_json, write_json
from repro.app.sweep_resume import (FINISHED_SWEEPER, IN_PROCESS_LAUNCHER, completion, fingerprint, finished_sweep,
                                    nothing_left, planned_jobs, resume_dir, sweep_key, use_dir)
from repro.app.sweep_summary import (AGGREGATE_FILE, AGGREGATE_LONG_FILE, SUMMARY_FILE, aggregate_rows, collect_jobs,
                                     group_metrics, sweep_params, write_summary)
from repro.manifest import SWEEP_FILE
from repro.stats import DEFAULT_REPLICATE_KEYS
from repro.table_files import csv_text, unescape_frame
from repro.app.mlflow_store import resolve_uri
from repro.app.run_record import run_label, run_tags
from repro.app import tracking_client
from repro.app.tracking import describe_error, metric_values
from repro.app.tracking_service import SOCKET_ENV

# A launcher's worker process unpickles this module's callback before it resolves the job's
# config, so registering here makes ${repro_root:} and ${repro_pid:} resolvable there.
register_resolvers()

__all__ = ["SUMMARY_FILE", "SweepCallback", "finish_active", "settle"]

log = logging.getLogger("repro.app.sweep")


class _ProcessSweeps:
    """The multirun of this process: its open callback, and the outcome of the last one that
    finished. Hydra creates the callback; the CLI asks :func:`settle` / :func:`finish_active`."""

    def __init__(self) -> None:
        self.active: "SweepCallback | None" = None
        self.last: dict[str, Any] = {}
        # the parent run being opened while the jobs launch: (thread, its result); kept here,
        # not in the callback, which the launcher pickles meanwhile
        self.opening: tuple[threading.Thread, dict, threading.Lock] | None = None


_SWEEPS = _ProcessSweeps()

_LOCAL_LAUNCHERS = (IN_PROCESS_LAUNCHER, "hydra_plugins.hydra_joblib_launcher.joblib_launcher.JoblibLauncher")
"""Launchers whose jobs run on this host: their jobs start while the parent run is still being
opened (``sweep.json`` says ``parent_pending``; a job waits for it in its run-opening thread,
:func:`repro.app.job_tracking.open_run`). Any other launcher (SLURM, submitit) gets a parent run
that exists before its jobs are submitted."""
PARENT_JOIN_S = 120.0
"""How long the sweep's end waits for a parent run still being opened."""


class SweepCallback(Callback):
    """Hydra callback: parent MLflow run, ``summary.csv`` / ``aggregate.csv`` of a multirun.

    Holds only plain data, so launchers can pickle it into their worker processes.
    """

    def __init__(self) -> None:
        self.state: dict[str, Any] = {}

    def on_multirun_start(self, config, **kwargs: Any) -> None:
        sweep_dir = resume_dir(config)
        if sweep_dir is None:
            sweep_dir = Path(str(config.hydra.sweep.dir))
        else:
            use_dir(config, sweep_dir)
        resumed = (sweep_dir / SWEEP_FILE).is_file()
        sweep_dir.mkdir(parents=True, exist_ok=True)
        overrides = list(config.hydra.overrides.task)
        self.state = {
            "sweep_id": uuid.uuid4().hex, "sweep_dir": str(sweep_dir), "started": time.time(),
            "sweep_key": sweep_key(config), "overrides": overrides, "parent_run_id": None,
            "experiment": OmegaConf.select(config, "experiment"),
            "replicate_keys": list(OmegaConf.select(config, "sweep.replicate_keys", default=None)
                                   or DEFAULT_REPLICATE_KEYS),
            "resumed_in_place": resumed,
        }
        self.state["planned"] = planned_jobs(config)
        self.state["cache_dir"] = str(OmegaConf.select(config, "cache.dir", default=""))
        if OmegaConf.select(config, "sweep.resume", default=False):
            try:
                self.state["fingerprint"] = fingerprint(config)
            except Exception as exc:  # only an optimisation: such a sweep is never found complete
                log.debug("could not fingerprint the sweep: %s", exc)
        if resumed and self._resume_finished(config, sweep_dir):
            return
        if resumed:
            try:
                idle = nothing_left(config, self.state["planned"], sweep_dir)
            except Exception as exc:  # only an optimisation: the jobs then find out themselves
                log.debug("could not check the sweep's earlier results: %s", exc)
                idle = False
            if idle:
                log.info("resume: all %d jobs of %s are done; checking them in this process", len(self.state["planned"]), sweep_dir)
                with read_write(config), open_dict(config):
                    config.hydra.launcher = {"_target_": IN_PROCESS_LAUNCHER}
        write_json(self.state, sweep_dir / SWEEP_FILE)
        _SWEEPS.active = self
        # Hydra turns an exception in a callback into a warning and goes on, so failures here
        # are logged as errors; the jobs then run (and are tracked) without a parent run.
        try:
            tracking = OmegaConf.to_container(config.tracking, resolve=True) if "tracking" in config else {}
        except Exception as exc:
            log.error("sweep: could not read the tracking settings (%s: %s); jobs run without a parent run",
                      type(exc).__name__, exc)
            tracking = {}
        if not tracking.get("enabled"):
            tracking_client.stop_sweep_worker()  # prestarted by `repro run -m`, not needed
            return
        worker = tracking_client.sweep_worker()
        try:
            request = self._parent_request(tracking, config)
            if str(config.hydra.launcher.get("_target_", "")) in _LOCAL_LAUNCHERS:
                self._open_parent_in_background(worker, request)
            else:
                result: dict = {}
                _open_parent(worker, request, self.state, result, lock=threading.Lock(), background=False)
                self.state.update({k: v for k, v in result.items() if k != "parent_pending"})
        except Exception as exc:
            log.error("sweep: could not open the parent MLflow run (%s: %s); jobs run without one",
                      type(exc).__name__, exc)
        if worker.listening():  # the jobs' processes log through it (they inherit the variable)
            os.environ[SOCKET_ENV] = worker.socket_path

    def _resume_finished(self, config, sweep_dir: Path) -> bool:
        """A rerun of a sweep that ended complete, with nothing changed since
        (:func:`~repro.app.sweep_resume.finished_sweep`): it stays the earlier sweep (same sweep
        id and FINISHED parent run, which is not touched), launches nothing, and only writes its
        tables again from the jobs' records."""
        previous = read_json(sweep_dir / SWEEP_FILE) or {}
        try:
            done = bool(self.state.get("fingerprint")) and finished_sweep(
                config, previous, self.state["planned"], sweep_dir, fingerprint_now=self.state["fingerprint"])
        except Exception as exc:  # only an optimisation: the slower checks follow
            log.debug("could not check whether the sweep is complete: %s", exc)
            done = False
        if not done:
            return False
        keep = ("sweep_id", "parent_run_id", "parent_run_name", "tracking_uri", "experiment_name", "experiment_id",
                "complete")
        self.state.update({k: previous.get(k) for k in keep}, finished_before=True)
        log.info("resume: all %d jobs of %s are done and nothing changed since (parent run %s); nothing to run",
                 len(self.state["planned"]), sweep_dir, self.state.get("parent_run_id") or "none")
        with read_write(config), open_dict(config):
            config.hydra.sweeper = {"_target_": FINISHED_SWEEPER}
        write_json(self.state, sweep_dir / SWEEP_FILE)
        _SWEEPS.active = self
        tracking_client.stop_sweep_worker()  # nothing to track: MLflow is not opened at all
        return True

    def _parent_request(self, tracking: dict, config) -> dict:
        """The ``sweep_open`` request: what the parent run is (:mod:`repro.app.sweep_parent`)."""
        label = "sweep " + run_label(self.state["overrides"], self.state["experiment"], fallback="multirun")
        tags = run_tags(overrides=self.state["overrides"], sweep_dir=self.state["sweep_dir"],
                        sweep_key=self.state["sweep_key"], sweep_id=self.state["sweep_id"], role="sweep",
                        launcher=str(config.hydra.launcher.get("_target_", "")).rsplit(".", 1)[-1])
        return dict(uri=resolve_uri(tracking.get("uri")), experiment=tracking["experiment_name"], label=label,
                    sqlite_wal=tracking.get("sqlite_wal", True), sweep_key=self.state["sweep_key"],
                    sweep_dir=self.state["sweep_dir"], owner_pid=os.getpid(),
                    params={k: str(v) for k, v in sweep_params(self.state["overrides"]).items()},
                    tags={k: str(v) for k, v in tags.items()})

    def _open_parent_in_background(self, worker, request: dict) -> None:
        """Open the parent while Hydra checks the sweep's job configs (~0.2 s per job) and the
        jobs start: only a job's own run-opening thread waits for it (``parent_pending``)."""
        self.state["parent_pending"] = True
        write_json(self.state, Path(self.state["sweep_dir"]) / SWEEP_FILE)
        result: dict = {}
        lock = threading.Lock()
        thread = threading.Thread(target=_open_parent, args=(worker, request, dict(self.state), result),
                                  kwargs={"lock": lock, "background": True}, name="repro-sweep-parent", daemon=True)
        _SWEEPS.opening = (thread, result, lock)
        thread.start()

    def _join_parent(self) -> None:
        """The parent run opened in the background, if any, into this sweep's state."""
        opening, _SWEEPS.opening = _SWEEPS.opening, None
        if opening is None:
            return
        thread, result, lock = opening
        thread.join(PARENT_JOIN_S)
        with lock:
            if thread.is_alive():
                log.error("sweep: the parent MLflow run was not opened within %.0f s; the sweep ends without one",
                          PARENT_JOIN_S)
                result.clear()
                result["abandoned"] = True
            self.state.update({k: v for k, v in result.items() if k != "abandoned"})
        self.state.pop("parent_pending", None)

    def on_multirun_end(self, config, **kwargs: Any) -> None:
        try:
            self.finish()
        except Exception as exc:  # Hydra would only warn; the CLI retries and reports it
            log.error("sweep: writing the summary failed: %s: %s", type(exc).__name__, exc)

    def finish(self, interrupted: BaseException | None = None) -> dict[str, Any]:
        """Write summary/aggregate and end the parent run (also after an interrupted sweep)."""
        try:
            return self._finish(interrupted)
        finally:  # every job has returned: its run is ended (or its process is gone)
            tracking_client.stop_sweep_worker()

    def _finish(self, interrupted: BaseException | None) -> dict[str, Any]:
        if not self.state:
            return {}
        self._join_parent()
        sweep_dir = Path(self.state["sweep_dir"])
        rows = collect_jobs(sweep_dir, self.state["sweep_id"], since=self.state["started"])
        seen = {r.get("job_num") for r in rows}
        for num, overrides in enumerate(self.state.get("planned") or []):
            if num not in seen:  # an interrupted sweep: say which jobs never ran
                rows.append({"job_num": num, "overrides": overrides, "status": "not started",
                             "error": "the sweep stopped before this job started"})
        rows.sort(key=lambda r: (r.get("job_num") is None, r.get("job_num") or 0))
        keys = write_summary(rows, sweep_dir / SUMMARY_FILE)
        wide, long = aggregate_rows(rows, keys, replicate_keys=self.state.get("replicate_keys") or DEFAULT_REPLICATE_KEYS)
        for frame, name in ((wide, AGGREGATE_FILE), (long, AGGREGATE_LONG_FILE)):
            with atomic_path(sweep_dir / name) as tmp:
                tmp.write_text(csv_text(frame))
        counts = {s: sum(r.get("status") == s for r in rows)
                  for s in ("ok", "skipped", "failed", "killed", "incomplete", "not started")}
        counts["not_started"] = counts.pop("not started")
        n_bad = counts["failed"] + counts["killed"] + counts["incomplete"] + counts["not_started"]
        outcome = {"sweep_dir": str(sweep_dir), "n_jobs": len(rows), **{f"n_{k}": v for k, v in counts.items()},
                   "n_bad": n_bad, "parent_run_id": self.state.get("parent_run_id"),
                   "interrupted": interrupted is not None, "wall_s": round(time.time() - self.state["started"], 3)}
        closed = True
        if self.state.get("parent_run_id") and not self.state.get("finished_before"):
            try:
                self._close_parent(outcome, interrupted)
            except Exception as exc:  # the summary on disk and the exit status still stand
                closed = False
                log.error("sweep: could not close the parent MLflow run %s: %s", self.state["parent_run_id"], exc)
        if not self.state.get("finished_before"):
            # what a rerun checks to find it has nothing to do (only if everything succeeded)
            self.state["complete"] = completion(self.state, rows) if closed and interrupted is None and not n_bad else None
            write_json(self.state, sweep_dir / SWEEP_FILE)
        _SWEEPS.last = dict(outcome)
        self.state = {}
        _SWEEPS.active = None
        log.info(
            "sweep done: %d jobs, %d ok, %d skipped (already done), %d failed%s%s -- %s, %s",
            len(rows), counts["ok"], counts["skipped"], counts["failed"],
            f", {counts['killed'] + counts['incomplete']} killed/incomplete" if counts["killed"] + counts["incomplete"] else "",
            f", {counts['not_started']} not started" if counts["not_started"] else "",
            sweep_dir / SUMMARY_FILE, sweep_dir / AGGREGATE_FILE,
        )
        return outcome

    def _close_parent(self, outcome: dict, interrupted: BaseException | None) -> None:
        """Have the sweep's tracking worker log the outcome, the group metrics and the tables
        to the parent run and end it (:func:`repro.app.sweep_parent.close_parent`)."""
        sweep_dir = Path(self.state["sweep_dir"])
        metrics = {k: v for k, v in outcome.items() if k.startswith("n_") or k == "wall_s"}
        unreadable = None
        try:
            metrics.update(group_metrics(unescape_frame(pd.read_csv(sweep_dir / AGGREGATE_FILE))))
        except Exception as exc:  # the parent is ended all the same; the error is raised after
            unreadable = exc
        if interrupted is not None:
            status, error = "KILLED", f"sweep interrupted: {type(interrupted).__name__} {interrupted}"
        elif outcome["n_bad"]:
            status, error = "FAILED", f"{outcome['n_bad']} of {outcome['n_jobs']} jobs did not succeed (see summary.csv)"
        else:
            status, error = "FINISHED", None
        tracking_client.sweep_worker().call(
            "sweep_close", uri=self.state["tracking_uri"], experiment=self.state["experiment_name"],
            run_id=self.state["parent_run_id"], reap=interrupted is not None or bool(outcome["n_incomplete"]),
            metrics=metric_values(metrics), status=status,
            error=list(describe_error(error)) if error is not None else None,
            artifacts=[str(sweep_dir / name) for name in (SUMMARY_FILE, AGGREGATE_FILE, AGGREGATE_LONG_FILE)])
        if unreadable is not None:
            raise unreadable


def _open_parent(worker, request: dict, state: dict, result: dict, *, lock: threading.Lock, background: bool) -> None:
    """Have the sweep's tracking worker reap, then reopen or start the parent run; put the
    parent's fields in ``result`` and write ``state`` with them to ``sweep.json`` (where the jobs
    find the parent), unless the sweep's end gave up on it (``result["abandoned"]``). In the
    background a failure is logged here; otherwise it is raised."""
    start = time.perf_counter()
    try:
        reply = worker.call("sweep_open", **request)
    except Exception as exc:
        if not background:
            raise
        log.error("sweep: could not open the parent MLflow run (%s: %s); jobs run without one",
                  type(exc).__name__, exc)
    else:
        log.debug("sweep: parent run %s opened by the tracking worker in %.2f s", reply["run_id"],
                  time.perf_counter() - start)
        if reply["reaped"]:
            log.info("marked %d run(s) of killed processes KILLED", reply["reaped"])
        if reply["resumed"]:
            log.info("resuming sweep %s (MLflow parent run %s)", state["sweep_dir"], reply["run_id"])
        with lock:
            result.update(parent_run_id=reply["run_id"], parent_run_name=reply["name"], tracking_uri=request["uri"],
                          experiment_name=request["experiment"], experiment_id=reply["experiment_id"])
    finally:
        with lock:
            result["parent_pending"] = False
            if not result.get("abandoned"):
                write_json({**state, **result}, Path(state["sweep_dir"]) / SWEEP_FILE)


def finish_active(interrupted: BaseException | None = None) -> dict[str, Any]:
    """Close the sweep of this process if one is open (the CLI calls it when Hydra is
    interrupted or raises before ``on_multirun_end``)."""
    if _SWEEPS.active is None:
        return {}
    try:
        return _SWEEPS.active.finish(interrupted)
    except Exception as exc:  # best effort: the original error is what the user must see
        log.warning("could not finish the sweep summary: %s", exc)
        return {}


def settle() -> dict[str, Any] | None:
    """After Hydra returns: the outcome of this process's multirun (``{}`` after a single run),
    finishing it first if ``on_multirun_end`` failed (Hydra only warns); ``None`` if its
    summary could not be written."""
    if _SWEEPS.active is not None:
        finish_active()
        if not _SWEEPS.last:
            return None
    outcome, _SWEEPS.last = _SWEEPS.last, {}
    return outcome
