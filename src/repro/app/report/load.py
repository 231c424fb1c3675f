"""Reading what runs wrote: a run directory or a multirun sweep directory.

The report only reads. Every file it opens goes through :class:`Reader`, which remembers the
path, so ``repro report --snapshot`` can copy exactly the files a report was built from.

A **run directory** holds ``results.json`` (written last by ``repro run``: its presence means
the run completed), and beside it ``features.csv``, ``model.json``, ``silhouette_samples.csv``
and Hydra's ``.hydra/overrides.yaml``. A **sweep directory** (``repro run -m ...``) holds one
job directory per job (``0/``, ``1/``, ... -- each a run directory, or without results.json if
the job failed), Hydra's ``multirun.yaml`` and, once the tracking stage writes them,
``summary.csv`` (one row per job) and ``aggregate.csv`` (per group of overrides except seeds).
"""
from __future__ import annotations

import gzip
import io
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from repro.errors import ReproError
from repro.app.report.kind import is_sweep_dir, not_a_run_or_sweep, refusal
from repro.app.report.results_check import check_results
from repro.run.manifest import (
    FEATURES_FILE, JOB_FILE, MODEL_FILE, NOISE_CURVE_FILE, REALISM_FILE, RESULTS_FILE, ROBOT_FILE, SENSITIVITY_FILE,
    SILHOUETTE_SAMPLES_FILE, SWEEP_FILE, run_dir_problem,
)
from repro.config.stages import DEFAULT_REPLICATE_KEYS
from repro.evaluation.replicate_keys import split_replicates
from repro.store.table_files import unescape_frame

__all__ = ["ReportInputError", "Reader", "RunData", "SweepData", "RobotSweepData", "load"]

class ReportInputError(ReproError):
    """The directory given to ``repro report`` is not a run or a sweep, or a file in it is unreadable."""


class Reader:
    """Reads files of one report's inputs and remembers which (for snapshots)."""

    def __init__(self, root: Path):
        self.root = root
        self.read: list[Path] = []

    def _note(self, path: Path) -> None:
        if path not in self.read:
            self.read.append(path)

    def find(self, directory: Path, name: str) -> Path | None:
        """``name`` or its gzip-compressed twin ``name.gz`` (snapshots compress large CSVs)."""
        for candidate in (directory / name, directory / f"{name}.gz"):
            if candidate.is_file():
                return candidate
        return None

    def text(self, path: Path) -> str:
        self._note(path)
        try:
            if path.suffix == ".gz":
                return gzip.decompress(path.read_bytes()).decode("utf-8")
            return path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError, EOFError, gzip.BadGzipFile) as exc:
            raise ReportInputError(f"{path}: cannot read ({exc})") from None

    def json(self, path: Path) -> Any:
        text = self.text(path)
        try:
            return json.loads(text)
        except json.JSONDecodeError as exc:
            raise ReportInputError(f"{path}: not valid JSON ({exc})") from None

    def yaml(self, path: Path) -> Any:
        import yaml

        try:
            return yaml.safe_load(self.text(path))
        except yaml.YAMLError as exc:
            raise ReportInputError(f"{path}: not valid YAML ({exc})") from None

    def csv(self, path: Path) -> pd.DataFrame:
        text = self.text(path)
        try:
            frame = pd.read_csv(io.StringIO(text), keep_default_na=True)
        except (pd.errors.ParserError, pd.errors.EmptyDataError) as exc:
            raise ReportInputError(f"{path}: not a readable CSV ({exc})") from None
        return unescape_frame(frame)  # the project's CSV: text escaped against spreadsheet formulas


class _Grouped:
    """A run or job named by its overrides: ``group_overrides`` is the one rule for its group."""

    overrides: list[str]
    replicate_keys: tuple[str, ...]

    @property
    def group_overrides(self) -> list[str]:
        """The overrides except replicates (:func:`repro.evaluation.replicate_keys.split_replicates`), sorted."""
        return list(split_replicates(self.overrides, self.replicate_keys)[0])


@dataclass
class RunData(_Grouped):
    """One completed run, as read from its directory."""

    path: Path
    name: str
    results: dict[str, Any]
    overrides: list[str]
    overrides_source: str
    features: pd.DataFrame | None
    model: dict[str, Any] | None
    silhouette_samples: pd.DataFrame | None
    mlflow: dict[str, str] | None = None
    """The run's MLflow run (``run_id``, ``run_name``, ``tracking_uri``, ``experiment_id``) from
    its ``job.json``; None when it was not tracked."""
    sensitivity: dict[str, Any] | None = None
    realism: dict[str, Any] | None = None
    """``realism.json`` (runs with ``data.realism_evidence``), read through the Reader so a
    snapshot keeps it."""
    """``sensitivity.json`` (``python -m repro.app.sensitivity``), when the run has one."""

    @property
    def config(self) -> dict[str, Any]:
        return self.results.get("config") or {}

    @property
    def replicate_keys(self) -> tuple[str, ...]:
        """The run's ``sweep.replicate_keys`` (runs recorded before it existed: the default)."""
        keys = (self.config.get("sweep") or {}).get("replicate_keys")
        return tuple(keys) if keys else DEFAULT_REPLICATE_KEYS


@dataclass
class Job(_Grouped):
    """One job of a sweep: completed (``run`` set) or not (``reason`` says why)."""

    name: str
    path: Path
    overrides: list[str]
    run: RunData | None
    status: str
    reason: str | None = None
    replicate_keys: tuple[str, ...] = DEFAULT_REPLICATE_KEYS
    """Override keys that repeat the experiment (the sweep's ``sweep.replicate_keys``)."""


@dataclass
class SweepData:
    """A multirun sweep: its jobs, and the sweep-level files when present."""

    path: Path
    name: str
    jobs: list[Job]
    sweep_overrides: list[str]
    summary: pd.DataFrame | None
    aggregate: pd.DataFrame | None
    mlflow: dict[str, str] | None = None
    """The sweep's parent MLflow run (same keys as :attr:`RunData.mlflow`) from ``sweep.json``."""
    experiment: str | None = None
    """The sweep's ``experiment`` preset (``sweep.json``), else None."""

    @property
    def completed(self) -> list[Job]:
        return [j for j in self.jobs if j.run is not None]


@dataclass
class RobotSweepData:
    """A ``repro robot -m experiment=ablation_robot_noise`` sweep: its ``noise_curve.json`` and job dirs."""

    path: Path
    name: str
    curve: dict[str, Any]
    jobs: list[Path]
    sweep_overrides: list[str] = field(default_factory=list)


def load_robot_sweep(path: Path, reader: Reader) -> RobotSweepData:
    """Read a robot noise sweep; :class:`ReportInputError` when noise_curve.json is not one."""
    curve_path = path / NOISE_CURVE_FILE
    curve = reader.json(curve_path)
    if not isinstance(curve, dict) or not {"levels_m", "tasks", "collapse_rate"} <= set(curve):
        raise ReportInputError(f"{curve_path}: expected the noise curve of a `repro robot -m` sweep "
                               "(keys 'levels_m', 'tasks', 'collapse_rate')")
    jobs = sorted((p.parent for p in path.glob(f"*/{ROBOT_FILE}")), key=lambda p: _job_key(p, path))
    for job in jobs:
        reader.json(job / ROBOT_FILE)  # read (and snapshotted) like a run's results.json
    multirun = path / "multirun.yaml"
    task = []
    if multirun.is_file():
        task = (((reader.yaml(multirun) or {}).get("hydra") or {}).get("overrides") or {}).get("task") or []
    return RobotSweepData(path, snapshot_name(path) or path.name, curve, jobs, [str(o) for o in task])


def _mlflow_run(record: Any, *, id_key: str) -> dict[str, str] | None:
    """The MLflow run a ``job.json`` / ``sweep.json`` record names (id under ``id_key``), or None."""
    if not isinstance(record, dict) or not record.get(id_key):
        return None
    return {"run_id": str(record[id_key]), "run_name": str(record.get("mlflow_run_name") or record.get("parent_run_name") or ""),
            "tracking_uri": str(record.get("mlflow_tracking_uri") or record.get("tracking_uri") or ""),
            "experiment_id": str(record.get("mlflow_experiment_id") or record.get("experiment_id") or "")}


def _overrides(reader: Reader, directory: Path, results: dict) -> tuple[list[str], str]:
    path = directory / ".hydra" / "overrides.yaml"
    if path.is_file():
        data = reader.yaml(path) or []
        if not isinstance(data, list):
            raise ReportInputError(f"{path}: expected a list of overrides, got {type(data).__name__}")
        return [str(o) for o in data], ".hydra/overrides.yaml"
    argv = (results.get("provenance") or {}).get("argv")
    if argv is not None:  # Hydra's own flags (hydra.*, -m) are not part of the experiment
        return [a for a in argv if "=" in a and not a.startswith("hydra.")], "results.json provenance"
    return [], "none recorded"


def snapshot_name(path: Path) -> str | None:
    """The original run directory's name, if ``path`` is a ``--snapshot`` copy (named ``run``)."""
    marker = path / ".repro-snapshot"
    try:
        return json.loads(marker.read_text()).get("name") if marker.is_file() else None
    except (OSError, ValueError, AttributeError):
        return None


def load_run(path: Path, reader: Reader | None = None) -> RunData:
    """Read a completed run directory; :class:`ReportInputError` names what is missing."""
    reader = reader or Reader(path)
    results_path = path / RESULTS_FILE
    if not results_path.is_file():
        raise ReportInputError(
            f"{path}: no results.json -- expected a run directory written by `repro run` (results.json "
            "is written last, so a failed or unfinished run has none) or a sweep directory of such runs"
        )
    problem = run_dir_problem(path)  # a failed rerun beside an old results.json, or mixed runs
    if problem:
        raise ReportInputError(problem)
    results = reader.json(results_path)
    if not isinstance(results, dict) or "metrics" not in results or "claims" not in results:
        raise ReportInputError(f"{results_path}: expected the results of `repro run` (keys 'metrics' and 'claims')")
    problem = check_results(results, str(results_path))  # before anything is drawn from it
    if problem:
        raise ReportInputError(problem)
    overrides, source = _overrides(reader, path, results)
    features_path = reader.find(path, FEATURES_FILE)
    model_path = path / MODEL_FILE
    samples_path = reader.find(path, SILHOUETTE_SAMPLES_FILE)
    return RunData(
        path=path,
        name=snapshot_name(path) or path.name,
        results=results,
        overrides=overrides,
        overrides_source=source,
        features=reader.csv(features_path) if features_path else None,
        model=reader.json(model_path) if model_path.is_file() else None,
        silhouette_samples=reader.csv(samples_path) if samples_path else None,
        mlflow=_mlflow_run(reader.json(path / JOB_FILE), id_key="mlflow_run_id") if (path / JOB_FILE).is_file() else None,
        sensitivity=_sensitivity(reader, path, results),
        realism=reader.json(path / REALISM_FILE) if (path / REALISM_FILE).is_file() else None,
    )


def _sensitivity(reader: Reader, path: Path, results: dict[str, Any]) -> dict[str, Any] | None:
    if not (path / SENSITIVITY_FILE).is_file():
        return None
    data = reader.json(path / SENSITIVITY_FILE)
    if data.get("run_key") != results.get("run_key"):
        raise ReportInputError(f"{path / SENSITIVITY_FILE} was measured for run key {data.get('run_key')}, not this "
                               f"run's {results.get('run_key')}; rerun python -m repro.app.sensitivity {path}")
    return data


def _job_key(path: Path, root: Path) -> tuple:
    # Hydra numbers jobs 0, 1, ..., 10: sort numerically, not as text.
    parts = path.relative_to(root).parts
    return tuple((0, int(p), "") if p.isdigit() else (1, 0, p) for p in parts)


def _job_dirs(root: Path, depth: int = 3) -> list[Path]:
    """Directories below ``root`` that are Hydra jobs (they hold .hydra/ or results.json)."""
    found = []
    frontier = [root]
    for _ in range(depth):
        nxt = []
        for d in frontier:
            for child in sorted(p for p in d.iterdir() if p.is_dir() and not p.name.startswith(".")):
                if (child / ".hydra").is_dir() or (child / RESULTS_FILE).is_file():
                    found.append(child)
                else:
                    nxt.append(child)
        frontier = nxt
    return sorted(found, key=lambda p: _job_key(p, root))


def _summary_status(summary: pd.DataFrame | None, job: Path, root: Path) -> tuple[str | None, str | None]:
    """Status and error of a job from summary.csv, matched by job directory or number."""
    if summary is None or "status" not in summary.columns:
        return None, None
    rel = str(job.relative_to(root))
    for col in ("job_dir", "dir", "job", "job_num", "job_id", "path"):
        if col not in summary.columns:
            continue
        values = summary[col].astype(str)
        hits = summary[(values == rel) | (values == job.name) | values.str.endswith("/" + rel)]
        if len(hits):
            row = hits.iloc[0]
            error = next((str(row[c]) for c in ("error", "reason", "message") if c in row and pd.notna(row[c])), None)
            return str(row["status"]), error
    return None, None


def load_sweep(path: Path, reader: Reader | None = None) -> SweepData:
    """Read a multirun sweep directory (see the module docstring)."""
    reader = reader or Reader(path)
    not_a_sweep = ReportInputError(not_a_run_or_sweep(path))
    if not is_sweep_dir(path):
        raise not_a_sweep
    jobs_dirs = _job_dirs(path)
    if not jobs_dirs:
        raise not_a_sweep
    sweep_file = path / SWEEP_FILE
    sweep_record = reader.json(sweep_file) if sweep_file.is_file() else {}
    summary_path = reader.find(path, "summary.csv")
    aggregate_path = reader.find(path, "aggregate.csv")
    summary = reader.csv(summary_path) if summary_path else None
    aggregate = reader.csv(aggregate_path) if aggregate_path else None
    sweep_overrides: list[str] = []
    multirun = path / "multirun.yaml"
    if multirun.is_file():
        data = reader.yaml(multirun) or {}
        task = ((data.get("hydra") or {}).get("overrides") or {}).get("task") or []
        sweep_overrides = [str(o) for o in task]
    jobs = []
    for d in jobs_dirs:
        status, error = _summary_status(summary, d, path)
        name = str(d.relative_to(path))
        if (d / RESULTS_FILE).is_file():
            run = load_run(d, reader)
            run.name = name
            jobs.append(Job(name, d, run.overrides, run, status or "completed", error))
        else:
            overrides_path = d / ".hydra" / "overrides.yaml"
            overrides = [str(o) for o in (reader.yaml(overrides_path) or [])] if overrides_path.is_file() else []
            reason = error or "no results.json (the job failed or did not finish; see its log)"
            jobs.append(Job(name, d, overrides, None, status or "failed", reason))
    # One replicate rule for the whole sweep: the one its runs recorded (they share the sweep config).
    keys = next((j.run.replicate_keys for j in jobs if j.run is not None), DEFAULT_REPLICATE_KEYS)
    for job in jobs:
        job.replicate_keys = keys
    return SweepData(path, snapshot_name(path) or path.name, jobs, sweep_overrides, summary, aggregate,
                     mlflow=_mlflow_run(sweep_record, id_key="parent_run_id"),
                     experiment=sweep_record.get("experiment") if isinstance(sweep_record, dict) else None)


def load(path: str | Path) -> tuple[RunData | SweepData | RobotSweepData, Reader]:
    """A run or a sweep, whichever ``path`` is, and the reader that read it."""
    path = Path(path)
    problem = refusal(path)
    if problem:
        raise ReportInputError(problem)
    reader = Reader(path)
    if (path / RESULTS_FILE).is_file():
        return load_run(path, reader), reader
    if (path / NOISE_CURVE_FILE).is_file():
        return load_robot_sweep(path, reader), reader
    return load_sweep(path, reader), reader
