"""Content keys of the stage cache: canonical JSON, digests, file hashes, and each stage's code version.

An entry's key (:meth:`repro.cache.StageCache.key`) is the sha256 of the stage name, its *code
version* -- a hash of the source files of the modules the stage runs (:data:`STAGES`) plus the
versions of numpy/scipy/scikit-learn/pandas, so editing the generator invalidates cached datasets
without anyone remembering to bump a number -- its resolved config (canonical JSON) and the keys
of its inputs.
"""
from __future__ import annotations

import hashlib
import json
import os
from importlib import metadata
from pathlib import Path
from typing import Any, Iterable

from repro import paths

__all__ = ["STAGES", "canonical_json", "digest", "code_version", "file_sha256"]

_SRC = paths.package_dir()

STAGES: dict[str, tuple[str, ...]] = {
    # stage -> source files (relative to src/repro) whose code decides the stage's output
    "data": ("synth", "data", "config"),
    "features": ("features.py",),
    "model": ("model",),
    "evaluation": ("metrics.py", "stats.py", "baselines.py", "crossval.py", "evaluation.py", "experiment.py"),
    "notes": ("notes.py", "experiment.py", "features.py", "model", "metrics.py", "stats.py"),  # reviewer notes
    "outputs": ("outputs.py", "features.py", "model"),  # deterministic files (features.csv)
    "robot": ("app/robot", "app/robot_stage.py", "config"),  # recognised clips executed, command latency
    "robot_filmstrips": ("app/robot", "app/robot_stage.py", "config"),  # offscreen filmstrips per task
    "run": (".",),  # the whole package: a finished run is only reused by identical code
}
"""Stages and the code each depends on (directories are taken whole)."""

_LIBRARIES = ("numpy", "scipy", "scikit-learn", "pandas")
_code_versions: dict[str, str] = {}


def canonical_json(obj: Any) -> str:
    """JSON with sorted keys and no whitespace: equal configs give equal strings."""
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False, default=str)


def digest(*parts: Any) -> str:
    """sha256 hex of the canonical JSON of ``parts``."""
    return hashlib.sha256(canonical_json(list(parts)).encode()).hexdigest()


def _source_files(names: Iterable[str]) -> list[Path]:
    files: list[Path] = []
    for name in names:
        path = _SRC / name
        if path.is_dir():
            files += sorted(p for p in path.rglob("*.py") if "__pycache__" not in p.parts)
        elif path.is_file():
            files.append(path)
    return sorted(set(files))


def code_version(stage: str) -> str:
    """Hash of the stage's source files and of the numerical libraries' versions (memoised)."""
    if stage not in _code_versions:
        h = hashlib.sha256()
        for path in _source_files(STAGES[stage]):
            h.update(str(path.relative_to(_SRC)).encode())
            h.update(path.read_bytes())
        for lib in _LIBRARIES:
            try:
                h.update(f"{lib}={metadata.version(lib)}".encode())
            except metadata.PackageNotFoundError:
                h.update(f"{lib}=none".encode())
        _code_versions[stage] = h.hexdigest()[:16]
    return _code_versions[stage]


def file_sha256(path: str | os.PathLike) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()
