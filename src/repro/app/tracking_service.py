"""A sweep's tracking service: the sweep's tracking worker also logs the jobs' MLflow runs.

The tracking worker of a sweep (:mod:`repro.app.tracking_worker` started with ``--listen PATH``
by :func:`repro.app.tracking_client.sweep_worker`) has imported mlflow and opened the store for
the parent run anyway. :func:`listen` makes it serve the worker's protocol on the Unix socket
``PATH`` as well, which the sweep's process names in :data:`SOCKET_ENV` before the launcher
starts its job processes; their :mod:`repro.app.tracking_client` connects to it instead of
starting a worker of its own, so a job pays neither the mlflow import nor the store opening (a
worker per job process would, on a machine whose cores the jobs already fill), and the sweep's
process never imports mlflow at all (nor pays its ~0.5 s interpreter teardown).

One thread per connection; the caller's ``serve`` function is given a per-connection state dict
(so that the worker can tell, when the sweep ends, which connections still have a run open:
:func:`connections`). A job process that dies closes its connection, and its open run is ended
KILLED. This module imports no mlflow: the sweep's process reads :data:`SOCKET_ENV` from here.
"""
from __future__ import annotations

import logging
import socket
import threading
from pathlib import Path
from typing import IO, Callable

__all__ = ["SOCKET_ENV", "close", "connections", "listen"]

log = logging.getLogger("repro.app.tracking")

SOCKET_ENV = "REPRO_TRACKING_SOCKET"
"""The environment variable naming a sweep's tracking service socket."""

_state: dict = {}
_connections: list[tuple[threading.Thread, dict]] = []
_connections_lock = threading.Lock()

ServeFunction = Callable[[IO[str], IO[str], dict], None]


def _connection(conn: socket.socket, state: dict, serve: ServeFunction) -> None:
    with conn, conn.makefile("r", encoding="utf-8") as requests, conn.makefile("w", encoding="utf-8") as replies:
        try:
            serve(requests, replies, state)
        except Exception as exc:  # a broken connection is the job's problem, not the sweep's
            log.warning("tracking service: a connection ended with %s: %s", type(exc).__name__, exc)


def _accept(listener: socket.socket, serve: ServeFunction) -> None:
    while True:
        try:
            conn, _ = listener.accept()
        except OSError:  # closed by close()
            return
        state: dict = {}
        thread = threading.Thread(target=_connection, args=(conn, state, serve), name="repro-tracking-conn",
                                  daemon=True)
        with _connections_lock:
            _connections.append((thread, state))
        thread.start()


def listen(path: str, serve: ServeFunction) -> None:
    """Accept connections on a new Unix socket at ``path``, each served by ``serve(requests,
    replies, state)`` in a thread of its own. Binding is immediate (no mlflow needed), so the
    socket exists before the worker has finished importing mlflow; early requests wait for it."""
    close()
    listener = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    listener.bind(path)
    listener.listen(64)
    _state.update(listener=listener, path=path)
    threading.Thread(target=_accept, args=(listener, serve), name="repro-tracking-service", daemon=True).start()


def connections() -> list[tuple[threading.Thread, dict]]:
    """(thread, state) of every connection still being served."""
    with _connections_lock:
        return [(t, s) for t, s in _connections if t.is_alive()]


def close() -> None:
    """Stop accepting connections (open ones are served on) and remove the socket and, if
    empty, the folder it is in (a private temporary folder)."""
    listener = _state.pop("listener", None)
    if listener is None:
        return
    listener.close()
    path = Path(_state.pop("path"))
    path.unlink(missing_ok=True)
    try:
        path.parent.rmdir()
    except OSError:
        pass
