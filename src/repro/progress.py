"""Progress lines of long loops: ``[k/N] what, elapsed 1:02, ETA 3:10``.

One plain line per step through logging (logger ``repro.progress``), so it reaches the console
whether or not stdout is a terminal, and the run's log file. Loops of many short steps are
rate-limited (at most one line per :data:`MIN_INTERVAL_S`, and always the last step). Quiet mode
is the environment variable :data:`QUIET_ENV` (set by ``repro ... -q``), so that it reaches worker
processes and SLURM tasks too. The shell's sweep progress and quiet-mode switches are in
:mod:`repro.app.progress`.
"""
from __future__ import annotations

import logging
import os
import sys
import time
from typing import Callable, Iterable, Iterator, TypeVar

T = TypeVar("T")

__all__ = ["MIN_INTERVAL_S", "QUIET_ENV", "Progress", "clock_text", "is_quiet", "iterate"]

log = logging.getLogger("repro.progress")

MIN_INTERVAL_S = 5.0
"""At most one progress line per this many seconds in a loop of many steps (the last step always)."""
QUIET_ENV = "REPRO_QUIET"
"""Set to 1 by ``-q`` / ``--quiet``: only warnings, errors and the final line on the console."""


def is_quiet() -> bool:
    return os.environ.get(QUIET_ENV, "") not in ("", "0")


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
                 logger: logging.Logger | None = None, growing: bool = False) -> None:
        self.total, self.desc, self.unit = total, desc, unit
        self.growing = growing
        """The total grows as the work is found (a search): reaching it is not the end, so the
        last line is logged when the context closes, not each time ``n`` catches up with it."""
        self.n = 0
        self._logged_n: int | None = None
        self.min_interval = min_interval
        self._clock = clock
        self._log = logger or log
        self.started = clock()
        self._last: float | None = None

    def __enter__(self) -> "Progress":
        return self

    def __exit__(self, *exc) -> None:
        if self.growing and self.n and self._logged_n != self.n:
            self._emit("")
        return None

    def _emit(self, detail: str) -> None:
        self._last, self._logged_n = self._clock(), self.n
        self._log.info("%s", self.line(detail))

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
        last_step = not self.growing and self.total is not None and self.n >= self.total
        if last_step or self._last is None or now - self._last >= self.min_interval:
            self._emit(detail)


def iterate(iterable: Iterable[T], *, total: int, desc: str, unit: str = "") -> Iterator[T]:
    """The items of ``iterable``, with a rate-limited :class:`Progress` line as each is done."""
    bar = Progress(total, desc, unit=unit)
    for item in iterable:
        yield item
        bar.update(1)


