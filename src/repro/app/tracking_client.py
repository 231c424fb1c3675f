"""The run process's side of the tracking worker (:mod:`repro.app.tracking_worker`).

:func:`prestart` starts this process's worker (``repro run`` calls it first thing, before Hydra
and the pipeline's imports); :class:`RemoteTracker` is a :class:`~repro.app.tracking.RunTracker`
whose calls go to it. One worker per process, kept warm: the jobs a sweep worker runs one after
another share it, so only the first pays for importing mlflow and opening the store.

Only :meth:`RemoteTracker.start` and :meth:`RemoteTracker.end` wait for the worker; the logging
calls between them are queued, and their errors are raised by ``end`` (before the run could be
ended FINISHED). When ``end`` returns, the run is ended with everything logged.

A sweep's process has a worker of its own (:func:`sweep_worker`, prestarted by ``repro run -m``
through :func:`prestart_sweep`): it opens and closes the parent run and listens on a Unix socket
(:attr:`_Channel.socket_path`) that the sweep names in ``REPRO_TRACKING_SOCKET`` for its jobs'
processes; a job's :class:`RemoteTracker` connects there rather than starting a worker.
"""
from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any, Mapping

from repro.errors import ConfigError
from repro.app.tracking import TrackerBase, describe_error, metric_values
from repro.app.tracking_service import SOCKET_ENV

__all__ = ["RemoteTracker", "TrackingWorkerError", "prestart", "prestart_sweep", "stop_sweep_worker", "sweep_worker"]


class TrackingWorkerError(RuntimeError):
    """A request the tracking worker could not carry out, or a worker that died."""


class _Channel:
    """The pipe to one worker process; replies come in request order.

    ``listen``: start a sweep's worker, serving jobs on a Unix socket at that path; otherwise
    connect to the sweep's service named in ``REPRO_TRACKING_SOCKET``, else start a worker."""

    def __init__(self, *, listen: str | None = None):
        self.proc = None
        self.socket_path = listen or os.environ.get(SOCKET_ENV) or None
        self.sock = None if listen else _connect(self.socket_path)
        if self.sock is not None:  # a sweep's service (repro.app.tracking_service)
            self.writer = self.sock.makefile("w", encoding="utf-8")
            self.reader = self.sock.makefile("r", encoding="utf-8")
        else:
            self.proc = subprocess.Popen(
                [sys.executable, "-m", "repro.app.tracking_worker", *(["--listen", listen] if listen else [])],
                stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, encoding="utf-8", bufsize=1,
                # its own session: a terminal's Ctrl-C is the run process's to handle
                start_new_session=True)
            self.writer, self.reader = self.proc.stdin, self.proc.stdout
            if not listen:
                self.socket_path = None
        self.owner = os.getpid()  # a forked child must not share its parent's pipe
        self.lock = threading.RLock()
        self.pending = 0
        self.errors: list[dict] = []
        self._closed = False  # the service closed the connection

    def alive(self) -> bool:
        if self.proc is not None:
            return self.proc.poll() is None
        # a sweep's worker removes its socket when the sweep ends: this connection is then stale
        return not self._closed and os.path.exists(self.socket_path)

    def current(self) -> bool:
        """Whether this channel is still the one to use: alive, in this process, and (a job
        process reused by a later sweep, e.g. a joblib worker) for the sweep now named."""
        return self.owner == os.getpid() and self.alive() and (
            self.sock is None or self.socket_path == os.environ.get(SOCKET_ENV))

    def listening(self, timeout: float = 10.0) -> bool:
        """Whether a sweep's worker accepts connections on :attr:`socket_path`: it binds it
        first thing (~0.1 s after starting, before importing mlflow); waits up to ``timeout``."""
        deadline = time.monotonic() + timeout
        while self.socket_path and self.alive():
            if os.path.exists(self.socket_path):
                return True
            if time.monotonic() > deadline:
                return False
            time.sleep(0.01)
        return False

    def post(self, op: str, **fields: Any) -> None:
        line = json.dumps({"op": op, **fields}) + "\n"
        with self.lock:
            try:
                self.writer.write(line)
                self.writer.flush()
            except (BrokenPipeError, OSError, ValueError) as exc:
                raise TrackingWorkerError(f"the tracking worker is gone ({exc})") from exc
            self.pending += 1

    def drain(self) -> dict:
        """Read every outstanding reply; the last one is returned, failures are collected."""
        reply: dict = {"ok": True}
        with self.lock:
            while self.pending:
                line = self.reader.readline()
                if not line:
                    self.pending, self._closed = 0, True
                    how = f"exit status {self.proc.wait()}" if self.proc is not None else "connection closed"
                    raise TrackingWorkerError(f"the tracking worker ended ({how})")
                self.pending -= 1
                reply = json.loads(line)
                if not reply.get("ok"):
                    self.errors.append(reply)
        return reply

    def call(self, op: str, **fields: Any) -> dict:
        with self.lock:
            self.drain()
            self.errors.clear()  # of an earlier run, not this request's
            self.post(op, **fields)
            reply = self.drain()
            self.errors.clear()
        if not reply.get("ok"):
            _raise(reply)
        return reply


def _raise(reply: dict):
    if reply.get("kind") == "ConfigError":
        raise ConfigError(reply["error"])
    raise TrackingWorkerError(f"{reply.get('kind')}: {reply.get('error')}")


def _connect(path: str | None) -> socket.socket | None:
    """A connection to the sweep's tracking service at ``path``, or None (none, or gone)."""
    if not path:
        return None
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    try:
        sock.connect(path)
    except OSError:
        sock.close()
        return None
    return sock


_channel: _Channel | None = None
_sweep: _Channel | None = None
_released: list[_Channel] = []
_channel_lock = threading.Lock()


def prestart() -> None:
    """Start this process's tracking worker now, if it is not running."""
    _acquire()


def prestart_sweep() -> None:
    """Start this process's sweep tracking worker now (``repro run -m``), so that it imports
    mlflow on the other core while Hydra composes the sweep."""
    sweep_worker()


def sweep_worker() -> _Channel:
    """This process's sweep tracking worker (started if it is not running): the channel for
    ``sweep_open`` / ``sweep_close``, whose :attr:`~_Channel.socket_path` the jobs connect to."""
    global _sweep
    with _channel_lock:
        if _sweep is None or _sweep.owner != os.getpid() or not _sweep.alive():
            _sweep = _Channel(listen=os.path.join(tempfile.mkdtemp(prefix="repro-tracking-"), "socket"))
        return _sweep


def stop_sweep_worker() -> None:
    """Let the sweep's worker go: no new job connects (the socket is removed and no longer
    named in ``REPRO_TRACKING_SOCKET``); the worker ends once its jobs' runs are ended. Not
    waited for: it exits without the interpreter's teardown, on its own."""
    global _sweep
    with _channel_lock:
        channel, _sweep = _sweep, None
    if channel is None or channel.owner != os.getpid():
        return
    if os.environ.get(SOCKET_ENV) == channel.socket_path:
        del os.environ[SOCKET_ENV]
    try:
        channel.writer.close()  # end of input: the worker ends a parent left open KILLED
    except OSError:
        pass
    _released.append(channel)  # its process is not waited for, but not forgotten (Popen.__del__ warns)
    path = Path(channel.socket_path)
    path.unlink(missing_ok=True)
    try:
        path.parent.rmdir()
    except OSError:
        pass


def _acquire() -> _Channel:
    global _channel
    with _channel_lock:
        service = os.environ.get(SOCKET_ENV)
        if _channel is None or not _channel.current() or (
                _channel.sock is None and service and os.path.exists(service)):  # a sweep's worker serves now
            _channel = _Channel()
        return _channel


class RemoteTracker(TrackerBase):
    """A :class:`~repro.app.tracking.RunTracker` (same parameters, attributes and calls) whose
    MLflow calls run in this process's tracking worker. ``overhead_s`` is the time the run
    process spent on tracking: sending requests and waiting for the worker."""

    def __init__(self, uri: str, experiment: str, label: str, *, parent_run_id: str | None = None,
                 sqlite_wal: bool = True, reap_stale: bool = False):
        super().__init__(uri, experiment, label, parent_run_id=parent_run_id, sqlite_wal=sqlite_wal,
                         reap_stale=reap_stale)
        self._channel = _acquire()

    @property
    def via(self) -> str:
        """Which worker logs this run: ``"sweep worker"`` (a sweep's, through its socket) or
        ``"own worker"`` (this process's); recorded in ``job.json`` as ``tracking_via``."""
        return "sweep worker" if self._channel.sock is not None else "own worker"

    def start(self, params: Mapping[str, str], tags: Mapping[str, str]) -> "RemoteTracker":
        reply = self._timed(
            self._channel.call, "start", uri=self.uri, experiment=self.experiment, label=self.label,
            parent_run_id=self.parent_run_id, sqlite_wal=self.sqlite_wal, reap_stale=self.reap_stale,
            owner_pid=os.getpid(), params={k: str(v) for k, v in params.items()},
            tags={k: str(v) for k, v in tags.items()})
        self.run_id, self.name, self.experiment_id = reply["run_id"], reply["name"], reply["experiment_id"]
        return self

    def supersede(self, run_id: str) -> None:
        self._timed(self._channel.post, "supersede", run_id=run_id)

    def log_dataset(self, sha256: str, *, name: str, source: str) -> None:
        self._timed(self._channel.post, "dataset", sha256=sha256, name=name, source=source)

    def log_metrics(self, metrics: Mapping[str, Any], tags: Mapping[str, str] | None = None) -> None:
        self._timed(self._channel.post, "metrics", metrics=metric_values(metrics),
                    tags={k: str(v) for k, v in (tags or {}).items()})

    def log_artifacts(self, directory: str | os.PathLike) -> None:
        self._timed(self._channel.post, "artifacts", directory=str(Path(directory).resolve()))

    def log_text(self, text: str, name: str) -> None:
        self._timed(self._channel.post, "text", text=text, name=name)

    def end(self, status: str = "FINISHED", error: BaseException | str | None = None) -> None:
        """End the run as ``status`` once every queued call is done; if one of them failed, a
        FINISHED run is not ended and the failure is raised (the caller then ends it FAILED)."""
        if self.run_id is None or self.ended:
            return
        self._timed(self._end, status, error)

    def _end(self, status, error):
        channel = self._channel
        with channel.lock:
            channel.drain()  # a dead worker raises TrackingWorkerError here
            failed = list(channel.errors)
            channel.errors.clear()
            if failed and status == "FINISHED":
                _raise(failed[0])
            channel.call("end", status=status, error=list(describe_error(error)) if error is not None else None)
        self.ended = status
