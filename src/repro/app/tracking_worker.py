"""The tracking worker: a process that logs a run process's MLflow runs (one at a time).

Started by :mod:`repro.app.tracking_client` at the start of ``repro run`` (or of a sweep
worker's first job), it imports mlflow and MLflow's ORM on the other core while the run process
composes its config and computes; importing is GIL-bound Python, which a thread cannot hide.

Protocol: JSON lines (never pickle). Every request on stdin gets one reply on the protocol
stream, in order: ``{"ok": true, ...}`` or ``{"ok": false, "kind": <exception class>,
"error": <one line>}``. Requests (``op``): ``start`` (creates the run, replies its id and name),
``supersede``, ``metrics``, ``dataset``, ``artifacts``, ``text``, ``end``.

When stdin closes with a run still open (the run process died, e.g. SIGKILL), the run is ended
KILLED. The worker ignores SIGINT: a Ctrl-C is the run process's to handle, which then ends the
run KILLED through ``end``. Anything MLflow prints goes to stderr, never into the protocol.
"""
from __future__ import annotations

import contextlib
import json
import os
import signal
import sys
from typing import IO, Any

from repro.app.tracking import RunTracker

__all__ = ["serve", "main", "KILLED_BY_EOF"]

KILLED_BY_EOF = "the run process ended without closing the run (killed)"


def _start(state: dict, msg: dict) -> dict:
    previous = state.get("tracker")
    if previous is not None and not previous.ended:  # abandoned by its run process
        previous.end("KILLED", "abandoned by its run process")
    tracker = RunTracker(msg["uri"], msg["experiment"], msg["label"], parent_run_id=msg.get("parent_run_id"),
                         sqlite_wal=msg.get("sqlite_wal", True), reap_stale=msg.get("reap_stale", False),
                         owner_pid=msg.get("owner_pid"))
    state["tracker"] = tracker
    try:
        tracker.start(msg.get("params", {}), msg.get("tags", {}))
    except Exception as exc:
        if tracker.run_id is not None:  # created, then logging failed: do not leave it RUNNING
            try:
                tracker.end("FAILED", exc)
            except Exception:
                pass
        raise
    return {"run_id": tracker.run_id, "name": tracker.name, "experiment_id": tracker.experiment_id}


def _handle(state: dict, msg: dict) -> dict:
    op = msg.get("op")
    if op == "start":
        return _start(state, msg)
    tracker = state.get("tracker")
    if tracker is None:
        raise RuntimeError(f"tracking worker: {op!r} before a run was started")
    if op == "supersede":
        tracker.supersede(msg["run_id"])
    elif op == "metrics":
        tracker.log_metrics(msg.get("metrics", {}), msg.get("tags", {}))
    elif op == "dataset":
        tracker.log_dataset(msg["sha256"], name=msg["name"], source=msg["source"])
    elif op == "artifacts":
        tracker.log_artifacts(msg["directory"])
    elif op == "text":
        tracker.log_text(msg["text"], msg["name"])
    elif op == "end":
        error = msg.get("error")
        tracker.end_described(msg["status"], tuple(error) if error else None)
    else:
        raise RuntimeError(f"tracking worker: unknown request {op!r}")
    return {}


def serve(requests: IO[str], replies: IO[str], *, lock: Any = None) -> None:
    """Answer ``requests`` (JSON lines) until end of input, then end an open run KILLED.

    ``lock`` (held around each request) serialises the MLflow calls of several connections
    served by one process (:mod:`repro.app.tracking_service`)."""
    lock = lock or contextlib.nullcontext()
    state: dict[str, Any] = {}
    try:
        for line in requests:
            if not line.strip():
                continue
            try:
                with lock:
                    reply = {"ok": True, **_handle(state, json.loads(line))}
            except Exception as exc:
                reply = {"ok": False, "kind": type(exc).__name__, "error": str(exc) or type(exc).__name__}
            replies.write(json.dumps(reply) + "\n")
            replies.flush()
    finally:  # end of input, or a connection reset by a killed run process
        tracker = state.get("tracker")
        if tracker is not None and tracker.run_id is not None and not tracker.ended:
            with lock:
                tracker.end("KILLED", KILLED_BY_EOF)


def main() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    replies = os.fdopen(os.dup(1), "w", encoding="utf-8")
    os.dup2(2, 1)  # MLflow's prints go to stderr, not into the protocol
    sys.stdout = sys.stderr
    # The expensive part of a run's tracking, done before the first request arrives.
    import mlflow  # noqa: F401
    import mlflow.store.tracking.sqlalchemy_store  # noqa: F401

    serve(sys.stdin, replies)
    # Every run is ended and committed by now; skip the interpreter's teardown (SQLAlchemy's
    # pools, MLflow's atexit hooks: ~0.4 s) that would hold the caller's inherited stderr open.
    sys.stderr.flush()
    os._exit(0)


if __name__ == "__main__":  # pragma: no cover
    main()
