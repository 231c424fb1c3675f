"""Progress lines of the long commands: a sweep's jobs, the robot's episodes, calibration's fits.

One plain line per step -- ``[k/N] what, elapsed 1:02, ETA 3:10`` -- through logging (logger
``repro.progress``), so it reaches the console whether or not stdout is a terminal, and the run's
log file beside the other records. Loops of many short steps are rate-limited (at most one line
per :data:`MIN_INTERVAL_S`, and always the last step); a sweep prints every finished job.

Quiet mode (``repro ... -q``) is the environment variable :data:`QUIET_ENV`, so that it reaches a
launcher's worker processes and SLURM tasks too: the console then shows only warnings, errors and
the command's final line (:func:`final`).
"""
from __future__ import annotations

import logging
import os
import sys
import threading
import time
from pathlib import Path
from typing import Callable, Iterable, Iterator, TypeVar

from repro.app.job_record import read_json
from repro.file_names import JOB_FILE

T = TypeVar("T")

__all__ = ["MIN_INTERVAL_S", "QUIET_ENV", "Progress", "SweepProgress", "clock_text", "final", "is_quiet", "iterate",
           "quiet_overrides"]

log = logging.getLogger("repro.progress")

MIN_INTERVAL_S = 5.0
"""At most one progress line per this many seconds in a loop of many steps (the last step always)."""
QUIET_ENV = "REPRO_QUIET"
"""Set to 1 by ``-q`` / ``--quiet``: only warnings, errors and the final line on the console."""


def is_quiet() -> bool:
    return os.environ.get(QUIET_ENV, "") not in ("", "0")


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


def clock_text(seconds: float) -> str:
    """``62`` -> ``1:02``; ``3725`` -> ``1:02:05``."""
    s = max(0, int(round(seconds)))
    h, rest = divmod(s, 3600)
    m, s = divmod(rest, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


class Progress:
    """Count steps of a known (or growing) total and log ``[k/N] desc detail, elapsed, ETA``.

    The interface is the small part of tqdm's the commands used (``update``, ``total``, ``n``,
    ``set_description``, a context manager), so a loop can take either. ``min_interval`` 0 logs
    every step (a sweep's jobs); the ETA is the mean time per step so far times the steps left.
    """

    def __init__(self, total: int | None = None, desc: str = "", *, unit: str = "",
                 min_interval: float = MIN_INTERVAL_S, clock: Callable[[], float] = time.monotonic,
                 logger: logging.Logger | None = None) -> None:
        self.total, self.desc, self.unit = total, desc, unit
        self.n = 0
        self.min_interval = min_interval
        self._clock = clock
        self._log = logger or log
        self.started = clock()
        self._last: float | None = None

    def __enter__(self) -> "Progress":
        return self

    def __exit__(self, *exc) -> None:
        return None

    def set_description(self, desc: str) -> None:
        self.desc = desc

    def line(self, detail: str = "") -> str:
        elapsed = self._clock() - self.started
        total = self.total if self.total and self.total >= self.n else None
        head = f"[{self.n}/{total if total is not None else '?'}]"
        what = " ".join(p for p in (self.desc, detail or self.unit) if p)
        text = f"{head} {what}, elapsed {clock_text(elapsed)}" if what else f"{head} elapsed {clock_text(elapsed)}"
        if total is not None and 0 < self.n < total:
            text += f", ETA {clock_text(elapsed / self.n * (total - self.n))}"
        return text

    def update(self, n: int = 1, detail: str = "") -> None:
        """``n`` more steps done; log a line if the last was at least ``min_interval`` ago, or
        this is the last step."""
        self.n += n
        now = self._clock()
        last_step = self.total is not None and self.n >= self.total
        if last_step or self._last is None or now - self._last >= self.min_interval:
            self._last = now
            self._log.info("%s", self.line(detail))


def iterate(iterable: Iterable[T], *, total: int, desc: str, unit: str = "") -> Iterator[T]:
    """The items of ``iterable``, with a rate-limited :class:`Progress` line as each is done."""
    bar = Progress(total, desc, unit=unit)
    for item in iterable:
        yield item
        bar.update(1)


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
