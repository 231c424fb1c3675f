"""The run manifest: every file a run directory holds, in one catalog (Kedro-catalog spirit).

Each :class:`RunFile` names a file, says how it is rendered from a finished run
(:class:`RunProducts`), whether every complete run has it, and is the single list that

* the pipeline writes (:func:`write_run`, ``results.json`` last and atomically, so its presence
  means the run completed; files of an earlier run in the same directory are removed first),
* a resumed sweep job copies from the earlier run (:func:`copy_run`) and registers
  (:func:`file_hashes`), so a resumed job directory holds exactly the files of a fresh one,
* the report and MLflow read (the ``*_FILE`` names below).
"""
from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import pandas as pd

from repro.store.atomic import atomic_path, write_json_atomic, write_text_atomic
from repro.store.cache import file_sha256
from repro.claims import claims_markdown
from repro.errors import io_operation
from repro.run.file_names import JOB_FILE, NOISE_CURVE_FILE, RESULTS_FILE, SWEEP_FILE
from repro.store.table_files import csv_text

__all__ = [
    "RunProducts", "RunFile", "RUN_FILES", "RESULTS_FILE", "FEATURES_FILE", "MODEL_FILE",
    "SILHOUETTE_SAMPLES_FILE", "REPLICATES_FILE", "SENSITIVITY_FILE", "REALISM_FILE", "DERIVED_FILES", "REQUIRED_FILES",
    "write_run", "copy_run", "file_hashes", "present_files",
    "JOB_FILE", "ERROR_FILE", "RECORD_FILES", "earlier_run", "move_aside", "run_dir_problem",
    "ROBOT_FILE", "NOISE_CURVE_FILE",
    "SWEEP_FILE",
]

FEATURES_FILE = "features.csv"
MODEL_FILE = "model.json"
EM_TRACE_FILE = "em_trace.csv"
CLAIMS_FILE = "claims.md"
CONFIG_FILE = "config.yaml"
LOPO_FILE = "lopo.csv"
SILHOUETTE_SAMPLES_FILE = "silhouette_samples.csv"
REPLICATES_FILE = "replicates.csv"
SENSITIVITY_FILE = "sensitivity.json"
"""Written into a finished run directory by ``python -m repro.app.sensitivity`` (not by the run)."""
REALISM_FILE = "realism.json"
"""Realism evidence of a data=realistic run (written by the run: one of :data:`RUN_FILES`)."""
DERIVED_FILES = (SENSITIVITY_FILE,)
"""Files other commands derive from a finished run, in its directory: a new run there removes
them (they would describe the earlier run) and moving an earlier run aside takes them along."""
ERROR_FILE = "error.txt"
"""The traceback of a failed run."""
RECORD_FILES = (JOB_FILE, ERROR_FILE)
"""The run's own record beside its outputs; with :data:`RUN_FILES` all a run writes itself
(Hydra's ``.hydra/`` and ``run.log`` are Hydra's)."""
EARLIER_PREFIX = "earlier-run-"
ROBOT_FILE = "robot.json"
"""What ``repro robot`` writes into its run directory (last: its presence means the run completed)."""


@dataclass
class RunProducts:
    """What a finished run hands to the file writers.

    ``results`` is the results dict (written as results.json); ``features_text`` the text of
    features.csv (made by the caller, which may serve it from the stage cache); ``model`` the
    JSON of the fitted classifier and normaliser; ``silhouette_samples`` the per-sample
    silhouettes of the reviewer notes (``None`` with notes off).
    """

    results: dict[str, Any]
    features_text: str
    model: dict[str, Any]
    silhouette_samples: pd.DataFrame | None = None
    realism: dict[str, Any] | None = None
    """Realism statistics of synthetic and real hands (``data.realism_evidence`` only)."""


def _csv(frame: pd.DataFrame, **kwargs: Any) -> str:
    return csv_text(frame, **kwargs)


def _em_trace(p: RunProducts) -> str:
    trace = p.results["em_trace"]
    return _csv(pd.DataFrame({"iteration": range(1, len(trace) + 1), "mean_log_likelihood": trace}))


def _config_yaml(p: RunProducts) -> str:
    import yaml  # PyYAML: not a heavy optional dependency, but only the writer needs it

    dumper = getattr(yaml, "CSafeDumper", yaml.SafeDumper)  # libyaml: same text, 10x faster
    return yaml.dump(p.results["config"], Dumper=dumper, sort_keys=False)


def _lopo(p: RunProducts) -> str | None:
    return _csv(pd.DataFrame(p.results["lopo"])) if p.results.get("lopo") else None


def _replicates(p: RunProducts) -> str | None:
    reps = p.results.get("replicates")
    if not reps:
        return None
    rows = [{"seed": r["seed"], **{k: v for k, v in r["metrics"].items() if not isinstance(v, (list, dict))}}
            for r in reps]
    return _csv(pd.DataFrame(rows))


def _samples(p: RunProducts) -> str | None:
    s = p.silhouette_samples
    return None if s is None else _csv(s, float_format="%.6g")


@dataclass(frozen=True)
class RunFile:
    """One file of a run directory.

    ``render`` gives its text, or ``None`` when this run has no such file (``required=False``
    only); ``json`` files are rendered as objects and written by :func:`write_json_atomic`.
    """

    name: str
    doc: str
    render: Callable[[RunProducts], Any]
    required: bool = True
    json: bool = False


RUN_FILES: tuple[RunFile, ...] = (
    RunFile(FEATURES_FILE, "one row per (video, landmark): normalised features, argmax component, "
            "voted gesture", lambda p: p.features_text),
    RunFile(MODEL_FILE, "the fitted classifier, normaliser and feature settings (JSON, no pickle)",
            lambda p: p.model, json=True),
    RunFile(EM_TRACE_FILE, "mean log-likelihood per EM iteration", _em_trace),
    RunFile(CLAIMS_FILE, "the claims table and the interpretations they rest on", lambda p: claims_markdown(
            p.results["claims"], interpretations=p.results["config"]["paper"].get("interpretations") or ())),
    RunFile(CONFIG_FILE, "the resolved config, as users type it", _config_yaml),
    RunFile(LOPO_FILE, "per-person folds (eval=lopo only)", _lopo, required=False),
    RunFile(REPLICATES_FILE, "one row per replicate seed: its metrics (eval.n_seeds > 1 only)",
            _replicates, required=False),
    RunFile(SILHOUETTE_SAMPLES_FILE, "per-sample silhouettes of the reviewer notes (notes.enabled only)",
            _samples, required=False),
    RunFile(REALISM_FILE, "realism statistics: uncalibrated / calibrated generator / real hands "
            "(data.realism_evidence only)", lambda p: p.realism, required=False, json=True),
    # last: its presence marks a complete run (and a complete copy of one)
    RunFile(RESULTS_FILE, "metrics, claims, mapping, predictions, config, versions, provenance",
            lambda p: p.results, json=True),
)
"""Every file of a run directory, in the order they are written and copied."""

REQUIRED_FILES = tuple(f.name for f in RUN_FILES if f.required)
"""Files every complete run directory holds."""


def write_run(products: RunProducts, out_dir: Path) -> list[str]:
    """Write every file of the manifest into ``out_dir``; return the names written.

    results.json is removed before anything is written and written last, so an interrupted
    write never looks complete; a file this run does not have (lopo.csv, silhouette samples)
    is removed, so a rerun into the same directory leaves nothing of the last one behind.
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / RESULTS_FILE).unlink(missing_ok=True)
    for name in DERIVED_FILES:
        (out_dir / name).unlink(missing_ok=True)
    written = []
    for f in RUN_FILES:
        content = f.render(products)
        path = out_dir / f.name
        if content is None:
            path.unlink(missing_ok=True)
            continue
        with io_operation(f"write {f.name}", path):  # disk full, read-only: name the file
            if f.json:
                write_json_atomic(content, path)
            else:
                write_text_atomic(content, path)
        written.append(f.name)
    return written


def present_files(run_dir: Path) -> list[str]:
    """Names of the manifest's files that ``run_dir`` holds, in manifest order."""
    return [f.name for f in RUN_FILES if (Path(run_dir) / f.name).is_file()]


def file_hashes(run_dir: Path) -> dict[str, str]:
    """sha256 of every manifest file ``run_dir`` holds (what resume checks before reusing)."""
    return {name: file_sha256(Path(run_dir) / name) for name in present_files(run_dir)}


def copy_run(src: Path, dst: Path, names: list[str] | tuple[str, ...]) -> None:
    """Copy the manifest files ``names`` of a finished run from ``src`` to ``dst``, in manifest
    order (results.json last); files of the manifest not in ``names`` are removed from ``dst``."""
    dst.mkdir(parents=True, exist_ok=True)
    (dst / RESULTS_FILE).unlink(missing_ok=True)
    for f in RUN_FILES:
        target = dst / f.name
        if f.name not in names:
            target.unlink(missing_ok=True)
            continue
        with atomic_path(target) as tmp:
            shutil.copyfile(src / f.name, tmp)


def _json_or_none(path: Path) -> Any:
    import json

    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def earlier_run(run_dir: Path) -> dict[str, Any] | None:
    """What an earlier run left in ``run_dir`` -- ``{"files", "run_key", "status"}`` -- or None
    when it holds none of the files a run writes (:data:`RUN_FILES`, :data:`RECORD_FILES`)."""
    run_dir = Path(run_dir)
    names = [n for n in (*present_files(run_dir), *RECORD_FILES, *DERIVED_FILES) if (run_dir / n).is_file()]
    if not names:
        return None
    job = _json_or_none(run_dir / JOB_FILE) or {}
    results = _json_or_none(run_dir / RESULTS_FILE) or {}
    return {"files": names, "run_key": job.get("run_key") or results.get("run_key"), "status": job.get("status")}


def move_aside(run_dir: Path, *, stamp: str) -> Path | None:
    """Move the files an earlier run wrote (:func:`earlier_run`'s, nothing else) into
    ``run_dir/earlier-run-<stamp>/``; return that directory, or None if there were none.
    results.json goes first, so no moment shows a results.json beside a newer run's files."""
    found = earlier_run(run_dir)
    if found is None:
        return None
    dest = Path(run_dir) / f"{EARLIER_PREFIX}{stamp}"
    n = 1
    while dest.exists():
        dest, n = Path(run_dir) / f"{EARLIER_PREFIX}{stamp}-{n}", n + 1
    dest.mkdir()
    names = sorted(found["files"], key=lambda name: name != RESULTS_FILE)
    for name in names:
        (Path(run_dir) / name).rename(dest / name)
    return dest


def run_dir_problem(run_dir: Path) -> str | None:
    """Why ``run_dir``'s results cannot be read as one complete run, or None if they can: its
    job record says the run did not succeed, or results.json and job.json name different run keys."""
    run_dir = Path(run_dir)
    job = _json_or_none(run_dir / JOB_FILE)
    if not isinstance(job, dict):
        return None  # no record to disagree with (a run copied without it, an older repro)
    status = job.get("status")
    if status not in ("ok", "skipped"):
        return (f"{run_dir / JOB_FILE} says the run {status or 'has no status'}"
                f"{': ' + str(job['error']) if job.get('error') else ''}; its results.json is not that run's "
                "complete result -- rerun it into a new directory")
    results = _json_or_none(run_dir / RESULTS_FILE)
    key = results.get("run_key") if isinstance(results, dict) else None
    if key and job.get("run_key") and key != job["run_key"]:
        return (f"{run_dir}: results.json (run key {key[:12]}) and job.json (run key {job['run_key'][:12]}) "
                "belong to different runs -- rerun it into a new directory")
    return None
