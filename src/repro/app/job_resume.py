"""Resume by run key: a finished job's results reused in place of recomputing them.

The resume index lives in the stage cache (``<cache dir>/run/<run key>``): :func:`register`
points a run key at a complete run directory (and, once it is logged to MLflow, at that run); :func:`reuse` copies such a result into a new job directory after checking its files'
hashes; :func:`untouched` is the cheap check (sizes and modification times, as ``make`` and
git do) a sweep with nothing left to do relies on; :func:`finished_run` says whether a reused
job's MLflow run is in the store this job logs to, without opening the store.
"""
from __future__ import annotations

import json
import logging
import os
import time
from pathlib import Path

from repro.store.cache import CacheEntry, file_sha256
from repro.run.manifest import REQUIRED_FILES, RESULTS_FILE, copy_run, file_hashes

__all__ = ["file_stats", "finished_run", "input_stats", "note_logged", "register", "reuse", "untouched"]

log = logging.getLogger("repro.app.sweep")


def reuse(store, key: str, out_dir: Path) -> dict | None:
    """Results of a finished run with run key ``key``, copied into ``out_dir``; None if there
    is none or it no longer checks out (then its pointer is dropped)."""
    entry = store.load("run", key)
    if entry is None:
        return None
    src = Path(entry.data["run_dir"])
    files: dict[str, str] = entry.data["files"]
    try:
        missing = [name for name in REQUIRED_FILES if name not in files]
        if missing:
            raise ValueError(f"it lacks {', '.join(missing)}")
        for name, sha in files.items():
            if file_sha256(src / name) != sha:
                raise ValueError(f"{name} changed since the run finished")
        results = json.loads((src / RESULTS_FILE).read_text())
        if results.get("run_key") != key:
            raise ValueError("results.json belongs to another run key")
    except (OSError, ValueError) as exc:
        log.info("resume: earlier result in %s unusable (%s); running the job", src, exc)
        store.discard("run", key)
        return None
    if src.resolve() != out_dir.resolve():
        copy_run(src, out_dir, list(files))
    return {"results": results, "source": str(src), "mlflow_run_id": entry.data.get("mlflow_run_id"),
            "mlflow": entry.data.get("mlflow")}


def file_stats(run_dir: Path, names) -> dict[str, list[int]]:
    """``[size, mtime_ns]`` of each of ``names`` in ``run_dir``."""
    return {name: [(st := (Path(run_dir) / name).stat()).st_size, st.st_mtime_ns] for name in names}


def input_stats(settings) -> dict[str, list[int]]:
    """``[size, mtime_ns]`` of the data file a run reads (``data.path``, whose content is part of
    its run key), by absolute path; empty for synthetic data."""
    path = settings.data.path
    if not path or not os.path.isfile(path):
        return {}
    st = os.stat(path)
    return {os.path.abspath(path): [st.st_size, st.st_mtime_ns]}


def untouched(entry, run_dir: Path) -> bool:
    """Whether the files a resume-index entry registered in ``run_dir`` still have the sizes and
    modification times they had then (no hashing: a changed stat sends the caller to the full
    check of :func:`reuse`)."""
    stats = entry.data.get("stats")
    if not stats or set(stats) != set(entry.data.get("files") or {}):
        return False
    try:
        return file_stats(run_dir, stats) == stats
    except OSError:
        return False


def register(store, key: str, out_dir: Path, mlflow: dict | None = None, *,
             files: dict[str, str] | None = None) -> dict[str, str]:
    """Point run key ``key`` at ``out_dir``'s complete results and, once they are logged to
    MLflow, at that run too (``mlflow``: ``run_id``, ``run_name``, ``tracking_uri``,
    ``experiment_id``).

    ``files``: the hashes an earlier call of this job returned (its files have not changed
    since), so that they are not hashed twice. Returns the hashes.
    """
    files = files if files is not None else file_hashes(out_dir)
    store.discard("run", key)  # the newest complete copy is the one to point at
    store.store("run", key, CacheEntry(data={
        "run_dir": str(out_dir.resolve()), "files": files, "stats": file_stats(out_dir, files),
        "mlflow_run_id": (mlflow or {}).get("run_id"), "mlflow": mlflow,
        "finished": time.strftime("%Y-%m-%dT%H:%M:%S"),
    }))
    return files


def note_logged(cache_dir: str | os.PathLike, key: str, run_dir: Path, logged: dict) -> None:
    """Add the MLflow run ``logged`` (``run_id``, ``run_name``, ``uri``, ``experiment_id``) to
    the resume index's entry of ``key`` if that entry points at ``run_dir`` and names no run yet:
    what :func:`register` records when a job logs itself, for a job the sweep's process logged."""
    from repro.store.cache import StageCache

    if not (Path(cache_dir) / "run").is_dir():
        return
    store = StageCache(cache_dir, enabled=True, verify=False)
    entry = store.load("run", key)
    if entry is None or entry.data.get("mlflow") or Path(entry.data["run_dir"]) != Path(run_dir).resolve():
        return
    register(store, key, Path(run_dir), {"run_id": logged["run_id"], "run_name": logged["run_name"],
                                         "tracking_uri": logged["uri"], "experiment_id": logged["experiment_id"]},
             files=entry.data["files"])


def finished_run(reused: dict, uri: str | None) -> dict | None:
    """The FINISHED MLflow run of a reused job in the store this job logs to (registered under
    the run key when it ended), without opening the store: a resumed sweep's skipped jobs pay no
    ``import mlflow``. None means: log a new run."""
    earlier = reused.get("mlflow")
    if uri is None or not earlier or earlier.get("tracking_uri") != uri:
        return None
    return earlier
