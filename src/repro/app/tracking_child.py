"""The logger process of one ``repro run``: started as the command starts, it imports mlflow and
its SQLite store (2-3 CPU-seconds) on another core while the run composes and computes, then
logs the finished run directory the run hands it.

The run's side is :func:`start` (the CLI, before Hydra composes), :func:`discard` (the run will
not log: tracking off, or a sweep's process logs it) and :func:`hand_over` (the finished
directory; None when there is no process or it failed, and the caller logs in its own process).
A run that ends in any other way (refused, failed before its record, interrupted) kills the
process at exit; a run killed outright closes its pipe, and the process ends without logging.

The process's side is :func:`main`, ``python -m repro.app.tracking_child``: it reads one JSON line
``{"path": RUN_DIR}`` from stdin, logs that run directory (:func:`repro.app.tracking_run.log_run`,
as :func:`repro.app.tracking.log_directory` does, with its retries and budget) and writes one JSON line: ``{"result": ...}`` or ``{"config_error":
...}``, with ``"log": [[level, message], ...]``, the warnings for the run's process to print.

This module imports nothing heavy: the CLI imports it before it knows what the command will do.
"""
from __future__ import annotations

import atexit
import json
import logging
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

_child: subprocess.Popen | None = None


def start() -> None:
    """Start the logger process (once; not when mlflow is already imported here, where logging
    in this process costs nothing more)."""
    global _child
    if _child is not None or "mlflow" in sys.modules:
        return
    try:
        # its own session: the terminal's Ctrl-C is the run's to handle
        _child = subprocess.Popen([sys.executable, "-m", "repro.app.tracking_child"], stdin=subprocess.PIPE,
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    except OSError as exc:
        logging.getLogger("repro.app.tracking").debug("tracking: no logger process (%s)", exc)
        return
    atexit.register(discard)


def discard() -> None:
    """Stop the logger process if it was not handed a directory (it holds nothing but imports)."""
    global _child
    child, _child = _child, None
    if child is not None and child.poll() is None:
        child.kill()
        child.communicate()


def hand_over(path: str | os.PathLike) -> dict[str, Any] | None:
    """The logger process's answer for the finished ``path`` (``result`` or ``config_error``, and
    ``log``), or None when there is no process or it ended without an answer."""
    global _child
    child, _child = _child, None
    if child is None:
        return None
    try:
        out, err = child.communicate(json.dumps({"path": str(Path(path).resolve())}) + "\n")
        return json.loads(out.strip().splitlines()[-1])
    except (OSError, ValueError, IndexError) as exc:
        child.kill()
        logging.getLogger("repro.app.tracking").debug("tracking: the logger process gave no answer (%s)", exc)
        return None


class _Kept(logging.Handler):
    def __init__(self) -> None:
        super().__init__(logging.WARNING)
        self.records: list[list] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.records.append([record.levelno, record.getMessage()])


def main() -> int:
    kept = _Kept()
    logger = logging.getLogger("repro")
    logger.addHandler(kept)
    logger.propagate = False  # printed by the run's process, in its own format
    from repro.app.tracking_run import _import_mlflow

    _import_mlflow(sqlite=True)  # the default store; a server's URI needs a subset of it
    line = sys.stdin.readline()
    if not line:
        return 0
    from repro.app.tracking_run import log_run
    from repro.errors import ConfigError

    try:
        answer = {"result": log_run(Path(json.loads(line)["path"]))}
    except ConfigError as exc:
        answer = {"config_error": str(exc)}
    answer["log"] = kept.records
    print(json.dumps(answer, default=str), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
