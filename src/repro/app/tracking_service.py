"""A sweep's tracking service: the sweep's own process logs its jobs' MLflow runs.

The process that launches a sweep has imported mlflow and opened the store already (for the
parent run) and waits while the jobs run. :func:`start` makes it serve the tracking worker's
protocol (:func:`repro.app.tracking_worker.serve`) on a Unix socket named in
:data:`SOCKET_ENV`, which the launcher's job processes inherit; their
:mod:`repro.app.tracking_client` connects to it instead of starting a worker of their own, so a
job pays neither the mlflow import nor the store opening (a worker per job process would, on a
machine whose cores the jobs already fill). One thread per connection; requests are handled one
at a time. A job process that dies closes its connection, and its open run is ended KILLED.
"""
from __future__ import annotations

import logging
import os
import socket
import tempfile
import threading
from pathlib import Path

from repro.app.tracking_worker import serve

__all__ = ["SOCKET_ENV", "start", "stop"]

log = logging.getLogger("repro.app.tracking")

SOCKET_ENV = "REPRO_TRACKING_SOCKET"
"""The environment variable naming a sweep's tracking service socket."""

_state: dict = {}
_handle_lock = threading.Lock()  # MLflow calls one at a time, whatever the connection


def _connection(conn: socket.socket) -> None:
    with conn, conn.makefile("r", encoding="utf-8") as requests, conn.makefile("w", encoding="utf-8") as replies:
        try:
            serve(requests, replies, lock=_handle_lock)
        except Exception as exc:  # a broken connection is the job's problem, not the sweep's
            log.warning("tracking service: a connection ended with %s: %s", type(exc).__name__, exc)


def _accept(listener: socket.socket) -> None:
    while True:
        try:
            conn, _ = listener.accept()
        except OSError:  # closed by stop()
            return
        threading.Thread(target=_connection, args=(conn,), name="repro-tracking-conn", daemon=True).start()


def start() -> str:
    """Serve on a new socket, named in ``os.environ[SOCKET_ENV]`` for processes started from now."""
    stop()
    folder = Path(tempfile.mkdtemp(prefix="repro-tracking-"))
    path = str(folder / "socket")
    listener = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    listener.bind(path)
    listener.listen(64)
    threading.Thread(target=_accept, args=(listener,), name="repro-tracking-service", daemon=True).start()
    _state.update(listener=listener, folder=folder, path=path)
    os.environ[SOCKET_ENV] = path
    return path


def stop() -> None:
    """Stop accepting connections (open ones are served to their end) and remove the socket."""
    listener = _state.pop("listener", None)
    if listener is None:
        return
    if os.environ.get(SOCKET_ENV) == _state.get("path"):
        del os.environ[SOCKET_ENV]
    listener.close()
    Path(_state.pop("path")).unlink(missing_ok=True)
    try:
        _state.pop("folder").rmdir()
    except OSError:
        pass
