"""What the command-line benchmarks share: this environment's ``repro`` command and the wall
time of one subprocess (a helper module, not a benchmark: ``run_all.py`` skips ``_*.py``)."""
from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Mapping, Sequence

REPRO = Path(sys.executable).with_name("repro")
"""The ``repro`` entry point installed beside the interpreter running the benchmark."""


def timed_run(command: Sequence[str | os.PathLike], *, cwd: str | os.PathLike | None = None,
              env: Mapping[str, str] | None = None, log: str | os.PathLike | None = None) -> float:
    """Wall seconds of ``command`` run to completion, its output captured (and written to
    ``log`` when given, stdout then stderr).

    A failing command ends the benchmark (``sys.exit``) with the command and the tail of its
    stderr: a figure of a command that failed is not a measurement.
    """
    argv = [str(c) for c in command]
    start = time.perf_counter()
    proc = subprocess.run(argv, cwd=cwd, env=None if env is None else dict(env), capture_output=True, text=True)
    wall = time.perf_counter() - start
    if log is not None:
        Path(log).write_text(proc.stdout + proc.stderr)
    if proc.returncode != 0:
        sys.exit(f"benchmark: `{' '.join(argv)}` failed (exit {proc.returncode}):\n{proc.stderr[-3000:]}")
    return wall
