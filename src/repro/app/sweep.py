"""The Hydra callback of ``repro run -m``: the sweep directory, its parent MLflow run, its tables.

Jobs run in :mod:`repro.app.jobs`; the tables are :mod:`repro.app.sweep_summary`'s; where a
rerun resumes, and whether anything is left to do, is :mod:`repro.app.sweep_resume`'s.

:class:`SweepCallback` (in ``conf/run.yaml``'s ``hydra.callbacks``): ``on_multirun_start``
writes ``sweep.json`` (sweep id, what the parent run is, where it is tracked) into the sweep
directory, where every job -- in any launcher's process or on any SLURM node sharing the file
system -- reads it, and opens (or, resumed in place, reopens) the parent MLflow run in a
background thread (:func:`repro.app.tracking_sweep.open_parent`), so the launch does not wait for
``import mlflow`` or the store; in a local sweep it also logs the jobs' runs once they ended
(:func:`repro.app.tracking_sweep.log_jobs`, before the tables). ``on_multirun_end`` reads every job's ``job.json``, writes
``summary.csv`` and ``aggregate.csv`` / ``aggregate_long.csv`` and the outcome into
``sweep.json``, then logs the finished sweep directory (:func:`repro.app.tracking.log_directory`:
the jobs' runs still pending, the parent's metrics, tables and status), as ``repro log`` would.
"""
from __future__ import annotations

import logging
import threading
import time
import uuid
from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback
from omegaconf import OmegaConf, open_dict, read_write

from repro.store.atomic import atomic_path
from repro.config import register_resolvers
from repro.config.stages import TrackingConfig
from repro.app.job_record import read_json, write_json
from repro.app.sweep_resume import (FINISHED_SWEEPER, completion, fingerprint, finished_sweep, planned_jobs, resume_dir,
                                    sweep_key, use_dir)
from repro.app.sweep_summary import (AGGREGATE_FILE, AGGREGATE_LONG_FILE, SUMMARY_FILE, aggregate_rows, collect_jobs,
                                     outcome_of, sweep_params, write_summary)
from repro.run.manifest import SWEEP_FILE
from repro.config.stages import DEFAULT_REPLICATE_KEYS
from repro.store.table_files import csv_text
from repro.app.run_record import run_label, run_tags
from repro.app import tracking, tracking_sweep
from repro.app.progress import SweepProgress, final

# A launcher's worker process unpickles this module's callback before it resolves the job's
# config, so registering here makes ${repro_root:} and ${repro_pid:} resolvable there.
register_resolvers()

__all__ = ["SUMMARY_FILE", "SweepCallback", "finish_active", "settle"]

log = logging.getLogger("repro.app.sweep")


def _refuse_unsafe_store(settings: TrackingConfig) -> None:
    """A store no job may log to (:func:`repro.app.mlflow_store.check_store`: e.g. SQLite with WAL
    on a network file system) ends the sweep before it starts: one line, exit 2."""
    import sys

    from repro.app.mlflow_store import check_store
    from repro.errors import ConfigError

    try:
        check_store(tracking.settings_record(settings)["uri"], sqlite_wal=settings.sqlite_wal)
    except ConfigError as exc:
        print(f"repro run: error: {exc}", file=sys.stderr)
        raise SystemExit(2) from None


class _ProcessSweeps:
    """The multirun of this process: its open callback, and the outcome of the last one that
    finished. Hydra creates the callback; the CLI asks :func:`settle` / :func:`finish_active`."""

    def __init__(self) -> None:
        self.active: "SweepCallback | None" = None
        self.last: dict[str, Any] = {}
        # the thread opening the parent run while the jobs launch; kept here, not in the
        # callback, which the launcher pickles meanwhile
        self.opening: threading.Thread | None = None
        # the lines per finished job (repro.app.progress), also kept out of the pickled callback
        self.progress: SweepProgress | None = None


_SWEEPS = _ProcessSweeps()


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
        # Hydra turns an exception in a callback into a warning and goes on, so failures here
        # are logged as errors; the jobs then run (and are tracked) without a parent run.
        try:
            raw = OmegaConf.to_container(config.tracking, resolve=True) if "tracking" in config else None
            settings = None if raw is None else TrackingConfig(
                **{k: v for k, v in raw.items() if k in TrackingConfig.__dataclass_fields__})
        except Exception as exc:
            log.error("sweep: could not read the tracking settings (%s: %s); jobs run without a parent run",
                      type(exc).__name__, exc)
            settings = None
        if settings is not None and settings.enabled:
            _refuse_unsafe_store(settings)
            self.state["tracking"] = tracking.settings_record(settings)
            self.state["parent"] = self._parent_description(config)
            launcher = str(config.hydra.launcher.get("_target_", ""))
            self.state["jobs_logged_by"] = "sweep" if tracking_sweep.sweep_logs_jobs(launcher) else "job"
        write_json(self.state, sweep_dir / SWEEP_FILE)
        _SWEEPS.active = self
        _SWEEPS.progress = SweepProgress(sweep_dir, self.state["sweep_id"], len(self.state["planned"]),
                                         started=self.state["started"]).start()
        if "tracking" in self.state:
            _SWEEPS.opening = threading.Thread(target=tracking_sweep.open_parent, args=(sweep_dir,),
                                               name="repro-sweep-parent", daemon=True)
            _SWEEPS.opening.start()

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
        return True

    def _parent_description(self, config) -> dict:
        """What the parent run is (label, params, tags), kept in ``sweep.json`` so that the sweep's
        end and ``repro log`` log the same parent."""
        label = "sweep " + run_label(self.state["overrides"], self.state["experiment"], fallback="multirun")
        tags = run_tags(overrides=self.state["overrides"], sweep_dir=self.state["sweep_dir"],
                        sweep_key=self.state["sweep_key"], sweep_id=self.state["sweep_id"], role="sweep",
                        launcher=str(config.hydra.launcher.get("_target_", "")).rsplit(".", 1)[-1])
        return {"label": label, "params": {k: str(v) for k, v in sweep_params(self.state["overrides"]).items()},
                "tags": {k: str(v) for k, v in tags.items()}}

    def _join_parent(self) -> None:
        """Wait for the parent run being opened (at most the retry budget): the sweep's end
        must not create a second one beside it."""
        opening, _SWEEPS.opening = _SWEEPS.opening, None
        if opening is not None:
            opening.join((self.state.get("tracking") or {}).get("retry_budget_s", 30.0) + 5.0)

    def on_multirun_end(self, config, **kwargs: Any) -> None:
        try:
            self.finish()
        except Exception as exc:  # Hydra would only warn; the CLI retries and reports it
            log.error("sweep: writing the summary failed: %s: %s", type(exc).__name__, exc)

    def finish(self, interrupted: BaseException | None = None) -> dict[str, Any]:
        """Write summary/aggregate and log the sweep (also after an interrupted sweep)."""
        if not self.state:
            return {}
        watching, _SWEEPS.progress = _SWEEPS.progress, None
        if watching is not None:
            watching.stop()
        self._join_parent()
        sweep_dir = Path(self.state["sweep_dir"])
        if tracking.logged_by_sweep(self.state) and not self.state.get("finished_before"):
            # before the tables, so that summary.csv names every job's run
            tracking_sweep.log_jobs(sweep_dir)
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
        counts = outcome_of(rows, interrupted)
        outcome = {"sweep_dir": str(sweep_dir), **counts, "interrupted": interrupted is not None,
                   "wall_s": round(time.time() - self.state["started"], 3)}
        state = {**self.state, **{k: v for k, v in (read_json(sweep_dir / SWEEP_FILE) or {}).items()
                                  if k in ("parent_run_id", "parent_run_name", "tracking_uri", "experiment_name",
                                           "experiment_id")}}
        closed = True
        if not state.get("finished_before"):
            state["outcome"] = {k: v for k, v in outcome.items() if k != "sweep_dir"}
            write_json(state, sweep_dir / SWEEP_FILE)
            if "tracking" in state:  # the jobs' runs still pending, the parent's metrics, tables, status
                closed = tracking.log_directory(sweep_dir)["status"] == "logged"
                state = read_json(sweep_dir / SWEEP_FILE) or state
            # what a rerun checks to find it has nothing to do (only if everything succeeded)
            ok = closed and interrupted is None and not counts["n_bad"]
            state["complete"] = completion(state, collect_jobs(sweep_dir, state["sweep_id"])) if ok else None
            write_json(state, sweep_dir / SWEEP_FILE)
        outcome["parent_run_id"] = state.get("parent_run_id")
        _SWEEPS.last = dict(outcome)
        self.state = {}
        _SWEEPS.active = None
        final(
            "sweep done: %d jobs, %d ok, %d skipped (already done), %d failed%s%s -- %s, %s",
            len(rows), counts["n_ok"], counts["n_skipped"], counts["n_failed"],
            f", {counts['n_killed'] + counts['n_incomplete']} killed/incomplete" if counts["n_killed"] + counts["n_incomplete"] else "",
            f", {counts['n_not_started']} not started" if counts["n_not_started"] else "",
            sweep_dir / SUMMARY_FILE, sweep_dir / AGGREGATE_FILE, logger=log,
        )
        return outcome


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
