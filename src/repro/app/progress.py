"""Progress of the commands: a sweep's finished jobs, one line each, and quiet mode.

The line and its rate limit are the core's (:mod:`repro.progress`, re-exported here); a sweep
prints every finished job.

Quiet mode (``repro ... -q``) is the environment variable :data:`QUIET_ENV`, so that it reaches a
launcher's worker processes and SLURM tasks too: the console then shows only warnings, errors and
the command's final line (:func:`final`).
"""
from __future__ import annotations

import logging
import sys
import threading
import time
from pathlib import Path

from repro.progress import MIN_INTERVAL_S, QUIET_ENV, Progress, clock_text, is_quiet, iterate
from repro.app.job_record import read_json
from repro.run.file_names import JOB_FILE

__all__ = ["MIN_INTERVAL_S", "QUIET_ENV", "Progress", "SweepProgress", "clock_text", "final", "is_quiet", "iterate",
           "quiet_overrides"]

log = logging.getLogger("repro.progress")


def quiet_overrides() -> list[str]:
    """Hydra overrides that raise the console handlers to WARNING (the log files keep INFO)."""
    return ["+hydra.job_logging.handlers.console.level=WARNING",
            "+hydra.hydra_logging.handlers.console.level=WARNING"]


def final(message: str, *args, logger: logging.Logger | None = None) -> None:
    """The command's last line (where its results are, how many jobs succeeded): logged at INFO
    as usual; in quiet mode also written to stderr, where the console handler no longer shows it."""
    (logger or log).info(message, *args)
    if is_quiet():
        print(message % args if args else message, file=sys.stderr, flush=True)


class SweepProgress:
    """One line per finished job of a sweep, from the sweep's own record: a background thread in
    the sweep's process watches ``<sweep_dir>/<job>/job.json`` (written by every launcher's
    workers and SLURM tasks on the shared file system) and logs each job whose record of this
    sweep (``sweep_id``) is no longer ``running``: ``[k/N] job 3 ok 12.3 s, elapsed 1:02, ETA 3:10``.
    """

    POLL_S = 0.5

    def __init__(self, sweep_dir, sweep_id: str, n_jobs: int, *, started: float | None = None) -> None:
        self.sweep_dir, self.sweep_id = Path(sweep_dir), sweep_id
        self.bar = Progress(n_jobs, min_interval=0.0)
        if started is not None:  # the sweep's own start (wall clock) -> the bar's monotonic clock
            self.bar.started -= max(0.0, time.time() - started)
        self.seen: set[str] = set()
        self._mtimes: dict[str, float] = {}
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._run, name="repro-sweep-progress", daemon=True)

    def start(self) -> "SweepProgress":
        self._thread.start()
        return self

    def _run(self) -> None:
        while not self._stop.wait(self.POLL_S):
            self.scan()

    def scan(self) -> None:
        """Log a line for each job that finished since the last scan (job-number order)."""
        with self._lock:
            try:
                dirs = sorted((d for d in self.sweep_dir.iterdir() if d.name.isdigit() and d.name not in self.seen),
                              key=lambda d: int(d.name))
            except OSError:
                return
            for d in dirs:
                path = d / JOB_FILE
                try:
                    mtime = path.stat().st_mtime
                except OSError:
                    continue
                if self._mtimes.get(d.name) == mtime:
                    continue
                self._mtimes[d.name] = mtime
                job = read_json(path)
                if not isinstance(job, dict) or job.get("sweep_id") != self.sweep_id or job.get("status") == "running":
                    continue
                self.seen.add(d.name)
                took = job.get("duration_s")
                took = f" {float(took):.1f} s" if isinstance(took, (int, float)) else ""
                self.bar.update(1, f"job {d.name} {job.get('status')}{took}")

    def stop(self) -> None:
        """Stop watching, after a last scan (every finished job has its line before the sweep's)."""
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(5.0)
        self.scan()
