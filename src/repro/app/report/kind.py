"""What a directory given to ``repro report`` is -- a run, a robot noise sweep, a sweep, or none
of them -- decided from its top level alone, before the report's heavy dependencies (pandas,
scipy, jinja2, matplotlib, mlflow) load, so that a directory that is neither is refused at once.
"""
from __future__ import annotations

from pathlib import Path

from repro.run.file_names import MULTIRUN_FILE, NOISE_CURVE_FILE, RESULTS_FILE, SUMMARY_FILE, SWEEP_FILE

__all__ = ["SWEEP_MARKERS", "is_sweep_dir", "not_a_run_or_sweep", "refusal"]

SWEEP_MARKERS = (MULTIRUN_FILE, SWEEP_FILE, SUMMARY_FILE, f"{SUMMARY_FILE}.gz")
"""Files only a sweep directory of ``repro run -m`` holds (Hydra's, then repro's; a snapshot
stores large CSVs gzip-compressed)."""


def is_sweep_dir(path: Path) -> bool:
    """Whether ``path`` looks like a sweep directory, decided from its top level only (fast on
    any directory): a sweep file (:data:`SWEEP_MARKERS`), or a job directory named by its number
    (Hydra's ``0/``, ``1/``, ...) holding ``.hydra/`` or results.json."""
    if any((path / name).is_file() for name in SWEEP_MARKERS):
        return True
    return any(child.name.isdigit() and ((child / ".hydra").is_dir() or (child / RESULTS_FILE).is_file())
               for child in path.iterdir() if child.is_dir())


def not_a_run_or_sweep(path: Path) -> str:
    """The one-line refusal of a directory that is neither a run nor a sweep."""
    return (f"{path}: neither a run nor a sweep directory -- expected results.json (a run of `repro run`) "
            f"or a sweep of `repro run -m` ({MULTIRUN_FILE} / {SWEEP_FILE} and job directories 0/, 1/, ...)")


def refusal(path: str | Path) -> str | None:
    """Why ``path`` cannot be reported on (one line), or None if it may be a run, a robot noise
    sweep or a sweep (whose files the report then reads and checks)."""
    path = Path(path)
    if not path.exists():
        return f"{path}: no such directory (expected a run or sweep directory of `repro run`)"
    if not path.is_dir():
        return f"{path}: not a directory (expected a run or sweep directory of `repro run`)"
    if (path / RESULTS_FILE).is_file() or (path / NOISE_CURVE_FILE).is_file() or is_sweep_dir(path):
        return None
    return not_a_run_or_sweep(path)
