"""A job's own record: ``job.json`` (status, pid, host, run key, MLflow run, metrics) and, for
a failed job, ``error.txt``; written by :mod:`repro.app.jobs`, read by the sweep's tables and
``repro report``."""
from __future__ import annotations

import json
import logging
import os
import socket
import time
import traceback
import uuid
from pathlib import Path
from typing import Any

from repro.store.atomic import write_json_atomic
from repro.run.manifest import ERROR_FILE, JOB_FILE

__all__ = ["fail", "new_record", "now", "read_json", "write_json"]

log = logging.getLogger("repro.app.sweep")


def write_json(obj: Any, path: Path) -> None:
    """``obj`` as indented JSON at ``path``, atomically (readers never see half a file)."""
    write_json_atomic(obj, path, indent=1, default=str)


def read_json(path: Path) -> Any | None:
    """The JSON at ``path``, or None if it is missing or unreadable."""
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def new_record(key: str | None, overrides: list[str], job_num: int | None, sweep: dict, out_dir: Path,
                started: float, *, record_id: str | None = None, tracking: dict | None = None) -> dict[str, Any]:
    """``job.json`` of a job that has just started (status ``running``). ``record_id`` is the
    run's identity in MLflow (tag ``repro.record_id``: :func:`repro.app.tracking.log_directory`);
    ``tracking`` where it is to be logged (:func:`repro.app.tracking.settings_record`)."""
    return {
        "status": "running", "run_key": key, "overrides": overrides, "job_num": job_num,
        "sweep_id": sweep.get("sweep_id"), "pid": os.getpid(), "host": socket.gethostname(),
        "started": time.strftime("%Y-%m-%dT%H:%M:%S", time.localtime(started)), "output_dir": str(out_dir),
        "record_id": record_id or uuid.uuid4().hex, "tracking": tracking or {"status": "off"},
    }


def now() -> str:
    return time.strftime("%Y-%m-%dT%H:%M:%S")


def fail(record: dict, out_dir: Path, exc: BaseException, started: float) -> dict:
    """Record ``exc`` as the job's failure (``error.txt``, ``job.json``); return the failed job."""
    text = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__))
    record.update(status="failed", error=f"{type(exc).__name__}: {exc}", finished=now(),
                  duration_s=round(time.time() - started, 3))
    try:
        (out_dir / ERROR_FILE).write_text(text)
        write_json(record, out_dir / JOB_FILE)
    except OSError as record_exc:  # e.g. the disk that failed the run is full: report the cause
        log.warning("could not write the error record in %s: %s", out_dir, record_exc)
    return {"status": "failed", "error": record["error"], "run_key": record["run_key"],
            "mlflow_run_id": record.get("mlflow_run_id")}
