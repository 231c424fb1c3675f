"""The tracking worker: a process that logs a run process's MLflow runs (one at a time).

Started by :mod:`repro.app.tracking_client` at the start of ``repro run`` (or of a sweep
worker's first job), it imports mlflow and MLflow's ORM on the other core while the run process
composes its config and computes; importing is GIL-bound Python, which a thread cannot hide.

A sweep's worker (``--listen PATH``, started as ``repro run -m`` starts) also opens and closes
the sweep's parent run (``sweep_open`` / ``sweep_close``: :mod:`repro.app.sweep_parent`) and
serves the jobs' processes on the Unix socket ``PATH`` (:mod:`repro.app.tracking_service`),
bound before mlflow is imported. When the sweep's process closes stdin, the worker stops
listening, waits (up to :data:`DRAIN_S`) for the jobs' runs still open to be ended or their
processes to die, and exits.

Protocol: JSON lines (never pickle). Every request on stdin gets one reply on the protocol
stream, in order: ``{"ok": true, ...}`` or ``{"ok": false, "kind": <exception class>,
"error": <one line>}``. Requests (``op``): ``start`` (creates the run, replies its id and name),
``supersede``, ``metrics``, ``dataset``, ``artifacts``, ``text``, ``end``; a sweep's:
``sweep_open`` (replies the parent's id), ``sweep_close``.

When stdin closes with a run still open (the run process died, e.g. SIGKILL), the run is ended
KILLED; so is a sweep's parent run when the sweep's process dies. The worker ignores SIGINT
(and runs in a session of its own): a Ctrl-C is the run process's to handle, which then ends
the run KILLED through ``end``. Anything MLflow prints goes to stderr, never into the protocol.
"""
from __future__ import annotations

import contextlib
import json
import os
import signal
import sys
import threading
import time
from typing import IO, Any

from repro.app import tracking_service
from repro.app.sweep_parent import close_parent, open_parent
from repro.app.tracking import RunTracker

__all__ = ["DRAIN_S", "KILLED_BY_EOF", "main", "serve"]

KILLED_BY_EOF = "the run process ended without closing the run (killed)"
SWEEP_KILLED_BY_EOF = "the sweep's process ended without closing its parent run (killed)"
DRAIN_S = 30.0
"""How long a sweep's worker, once the sweep's process is done, waits for jobs' runs still open
(a Ctrl-C'd sweep's jobs end theirs KILLED, or die and their connection closes) before it ends
them KILLED itself."""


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
    if op == "sweep_open":
        state["parent"], reply = open_parent(msg)
        return reply
    if op == "sweep_close":
        parent, state["parent"] = state.get("parent"), None
        close_parent(parent, msg)
        return {}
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


def _open_run(state: dict) -> RunTracker | None:
    tracker = state.get("tracker")
    return tracker if tracker is not None and tracker.run_id is not None and not tracker.ended else None


def serve(requests: IO[str], replies: IO[str], *, lock: Any = None, state: dict | None = None) -> None:
    """Answer ``requests`` (JSON lines) until end of input, then end an open run KILLED.

    ``lock`` (held around each request) serialises the MLflow calls of several connections
    served by one process (:mod:`repro.app.tracking_service`); ``state`` (the connection's
    open runs) lets the caller see whether a run is still open."""
    lock = lock or contextlib.nullcontext()
    state = {} if state is None else state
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
        tracker, parent = _open_run(state), state.get("parent")
        if tracker is not None:
            with lock:
                tracker.end("KILLED", KILLED_BY_EOF)
        if parent is not None and not parent.ended:
            with lock:
                parent.end("KILLED", SWEEP_KILLED_BY_EOF)


def _drain_service(lock: Any) -> None:
    """The sweep is over: stop listening; wait for the jobs' runs still open, then end those
    KILLED (connections of idle job processes, whose runs are ended, are not waited for)."""
    tracking_service.close()
    deadline = time.monotonic() + DRAIN_S
    for thread, state in tracking_service.connections():
        if _open_run(state) is not None:
            thread.join(max(0.0, deadline - time.monotonic()))
    for _, state in tracking_service.connections():
        tracker = _open_run(state)
        if tracker is not None:
            with lock:
                tracker.end("KILLED", "the sweep ended while this job's run was still open")


def main(argv: list[str] | None = None) -> None:
    args = sys.argv[1:] if argv is None else argv
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    replies = os.fdopen(os.dup(1), "w", encoding="utf-8")
    os.dup2(2, 1)  # MLflow's prints go to stderr, not into the protocol
    sys.stdout = sys.stderr
    lock = threading.Lock()  # MLflow calls one at a time, whatever the connection
    listening = args[:1] == ["--listen"]
    if listening:  # a sweep's worker: jobs may connect from now on (their requests wait for the import)
        try:
            tracking_service.listen(args[1], lambda requests, answers, state: serve(requests, answers, lock=lock,
                                                                                    state=state))
        except OSError as exc:  # its folder already removed: the sweep needed no tracking
            listening = False
            if os.path.isdir(os.path.dirname(args[1])):
                print(f"repro tracking worker: cannot listen on {args[1]}: {exc}", file=sys.stderr)
    # The expensive part of a run's tracking, done before the first request arrives.
    import mlflow  # noqa: F401
    import mlflow.store.tracking.sqlalchemy_store  # noqa: F401

    serve(sys.stdin, replies, lock=lock)
    if listening:
        _drain_service(lock)
    # Every run is ended and committed by now; skip the interpreter's teardown (SQLAlchemy's
    # pools, MLflow's atexit hooks: ~0.4 s) that would hold the caller's inherited stderr open.
    sys.stderr.flush()
    os._exit(0)


if __name__ == "__main__":  # pragma: no cover
    main()
