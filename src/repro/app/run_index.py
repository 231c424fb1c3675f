"""What run and sweep directories hold, read back for ``repro ls`` and ``repro diff``.

The run directory is the record: a run's config comes from its ``results.json`` (the resolved
config the run used) or, for a run that did not finish, Hydra's ``.hydra/config.yaml``; its status
from ``job.json``; metrics and verdicts from ``results.json``. A sweep is its directory's
``sweep.json`` / ``multirun.yaml`` and its job directories (``0/``, ``1/``, ...).
"""
from __future__ import annotations

import json
import os
import time
from pathlib import Path
from typing import Any, Iterator, NamedTuple

from repro.run.file_names import JOB_FILE, MULTIRUN_FILE, RESULTS_FILE, SWEEP_FILE
from repro.app.report.kind import is_sweep_dir

__all__ = ["HEADLINE_METRICS", "Headline", "verdict_counts", "flatten", "is_run_dir", "read_run", "read_sweep",
           "sweep_jobs", "discover", "varying_overrides"]



class Headline(NamedTuple):
    """A headline metric: its key in results.json, its label in a figure, its column in a table."""

    key: str
    label: str
    short: str


HEADLINE_METRICS = (
    Headline("silhouette_train", "silhouette (train)", "sil_train"),
    Headline("silhouette_test", "silhouette (test)", "sil_test"),
    Headline("accuracy_test", "accuracy (test)", "acc_test"),
    Headline("accuracy_people", "accuracy (people)", "acc_people"),
)
"""The metrics ``repro ls`` shows per run (a sweep: their mean over its finished jobs) and a sweep
report plots per ablation axis, in the paper's order (Tables III/IV, then real-time accuracy)."""
_MAX_DEPTH = 6  # outputs/<command>/<date>/<time>: runs sit 3 levels down; a little slack


def verdict_counts(verdicts) -> dict[str, int]:
    """``{verdict: count}`` of the verdict words of measured claims, most frequent first, then by
    name (a stable order): the words as the runs recorded them."""
    counts: dict[str, int] = {}
    for verdict in verdicts:
        counts[verdict] = counts.get(verdict, 0) + 1
    return dict(sorted(counts.items(), key=lambda kv: (-kv[1], str(kv[0]))))


def _json(path: Path) -> Any:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def _yaml(path: Path) -> Any:
    import yaml

    try:
        return yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError):
        return None


def flatten(obj: Any, prefix: str = "") -> dict[str, Any]:
    """A nested config as ``{"model.covariance_type": "full", ...}`` (lists stay values)."""
    if not isinstance(obj, dict):
        return {prefix.rstrip("."): obj} if prefix else {}
    out: dict[str, Any] = {}
    for key, value in obj.items():
        if isinstance(value, dict) and value:
            out.update(flatten(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


def is_run_dir(path: Path) -> bool:
    """A run directory of ``repro run``: it holds results.json or a job record."""
    return (path / RESULTS_FILE).is_file() or (path / JOB_FILE).is_file()


def _date(path: Path, job: dict) -> str:
    if job.get("started"):
        return str(job["started"]).replace("T", " ")[:16]
    for name in (RESULTS_FILE, JOB_FILE, ".hydra/config.yaml", SWEEP_FILE, MULTIRUN_FILE):
        if (path / name).exists():
            return time.strftime("%Y-%m-%d %H:%M", time.localtime((path / name).stat().st_mtime))
    return ""


def read_run(path: str | os.PathLike) -> dict[str, Any]:
    """One run directory: config (flat), metrics, verdicts, status, name, tags, date, overrides."""
    path = Path(path)
    job = _json(path / JOB_FILE)
    job = job if isinstance(job, dict) else {}
    results = _json(path / RESULTS_FILE)
    results = results if isinstance(results, dict) else {}
    config = results.get("config")
    if not isinstance(config, dict):
        config = _yaml(path / ".hydra" / "config.yaml")
        config = config if isinstance(config, dict) else {}
    overrides = job.get("overrides")
    if overrides is None:
        overrides = _yaml(path / ".hydra" / "overrides.yaml") or []
    metrics = results.get("metrics") if isinstance(results.get("metrics"), dict) else job.get("metrics") or {}
    claims = results.get("claims") if isinstance(results.get("claims"), list) else []
    status = job.get("status") or ("ok" if results else "unknown")
    tags = config.get("tags") or []
    return {
        "kind": "run", "path": str(path), "name": config.get("name") or path.name, "named": bool(config.get("name")),
        "tags": [str(t) for t in (tags if isinstance(tags, list) else [tags])],
        "date": _date(path, job), "experiment": config.get("experiment"), "status": status,
        "complete": bool(results), "overrides": [str(o) for o in overrides],
        "config": flatten(config),
        "metrics": {k: v for k, v in metrics.items() if isinstance(v, (int, float)) and not isinstance(v, bool)},
        "verdicts": {c["id"]: c.get("verdict") for c in claims if isinstance(c, dict) and "id" in c},
        "measured": [c["id"] for c in claims if isinstance(c, dict) and c.get("class") == "measured"],
    }


def sweep_jobs(path: Path) -> list[Path]:
    """The job directories of a sweep, in job-number order."""
    return sorted((p for p in path.iterdir() if p.is_dir() and p.name.isdigit() and is_run_dir(p)),
                  key=lambda p: int(p.name))


def varying_overrides(jobs: list[dict]) -> list[tuple[str, ...]]:
    """Each job's overrides minus those every job of its sweep shares (what tells jobs apart)."""
    sets = [set(j["overrides"]) for j in jobs]
    common = set.intersection(*sets) if sets else set()
    return [tuple(sorted(s - common)) for s in sets]


def read_sweep(path: str | os.PathLike) -> dict[str, Any]:
    """One sweep directory: its record, config (flat), name, tags and its jobs (:func:`read_run`)."""
    path = Path(path)
    record = _json(path / SWEEP_FILE)
    record = record if isinstance(record, dict) else {}
    multirun = _yaml(path / MULTIRUN_FILE)
    config = {k: v for k, v in multirun.items() if k != "hydra"} if isinstance(multirun, dict) else {}
    jobs = [read_run(p) for p in sweep_jobs(path)]
    tags = config.get("tags") or []
    return {
        "kind": "sweep", "path": str(path), "name": config.get("name") or path.name,
        "named": bool(config.get("name")), "tags": [str(t) for t in (tags if isinstance(tags, list) else [tags])],
        "date": _date(path, {}) if not record.get("started") else
        time.strftime("%Y-%m-%d %H:%M", time.localtime(float(record["started"]))),
        "experiment": record.get("experiment", config.get("experiment")),
        "overrides": [str(o) for o in record.get("overrides") or []],
        "config": flatten(config), "jobs": jobs, "n_planned": len(record.get("planned") or []) or len(jobs),
    }


def discover(roots: list[Path]) -> Iterator[dict[str, Any]]:
    """Every run and sweep under ``roots`` (a sweep's jobs belong to their sweep's row; a run's
    own subdirectories, such as an earlier run moved aside, are not searched)."""
    for root in roots:
        if not root.is_dir():
            continue
        stack = [(root, 0)]
        while stack:
            d, depth = stack.pop()
            try:
                if is_sweep_dir(d):
                    yield read_sweep(d)
                    continue
                if is_run_dir(d):
                    yield read_run(d)
                    continue
                if depth < _MAX_DEPTH:
                    stack += [(c, depth + 1) for c in sorted(d.iterdir(), reverse=True)
                              if c.is_dir() and not c.is_symlink() and not c.name.startswith(".")]
            except OSError:
                continue  # unreadable directory: nothing of ours to list there
