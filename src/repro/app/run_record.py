"""What an MLflow run of repro records besides its metrics: params (the resolved config,
flattened, without the groups a job does not use), tags (git state, overrides, versions), the
dataset input (named by its sha256) and a readable run label. Plain data only: MLflow's
entities are imported where one is built."""
from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, Iterable, Mapping

from repro.run import provenance
from repro.app.extensions import EXTENSIONS
from repro.store.cache import digest
from repro.run.extensions import unused_sections

__all__ = ["MAX_VALUE", "flatten", "job_params", "dataset_input", "git_state", "run_tags", "run_label"]

MAX_VALUE = 6000
"""MLflow's longest param or tag value."""

_git: dict[str, Any] = {}


def flatten(obj: Any, prefix: str = "") -> dict[str, str]:
    """Dotted-key strings of a nested config (lists of scalars as JSON)."""
    out: dict[str, str] = {}
    if isinstance(obj, Mapping):
        for k, v in obj.items():
            key = f"{prefix}.{k}" if prefix else str(k)
            if key in _DIGESTED:
                # 13 claims x 10 fields would be 130 params of prose; one digest identifies them
                # (their text is in the config.yaml artefact).
                out[f"{key}_sha256"] = digest(v)[:16]
                out[f"{key}_n"] = str(len(v))
                continue
            out.update(flatten(v, key))
    elif isinstance(obj, (list, tuple)) and any(isinstance(v, (Mapping, list, tuple)) for v in obj):
        for i, v in enumerate(obj):
            out.update(flatten(v, f"{prefix}.{i}"))
    else:
        value = json.dumps(obj) if isinstance(obj, (list, tuple)) else ("null" if obj is None else str(obj))
        out[prefix] = value[:MAX_VALUE]
    return out


_DIGESTED = ("paper.claims", "paper.interpretations")


def job_params(config: Mapping[str, Any]) -> dict[str, str]:
    """The params of a job's MLflow run: its resolved config flattened (:func:`flatten`),
    without the sections the job does not use (:func:`repro.run.extensions.unused_sections`)."""
    unused = unused_sections(config, EXTENSIONS)
    return flatten({k: v for k, v in config.items() if k not in unused})


def dataset_input(sha256: str, *, name: str, source: str, context: str = "training"):
    """An MLflow dataset input naming a run's data by its sha256 (:attr:`results.json`
    ``dataset_sha256``). MLflow caps a dataset digest at 36 characters: the digest is the
    first 36 hex digits, the full sha256 is the profile and an input tag."""
    from mlflow.entities import Dataset, DatasetInput, InputTag

    dataset = Dataset(name=name, digest=sha256[:36], source_type="local" if "://" not in source else "url",
                      source=json.dumps({"uri": source}), profile=json.dumps({"sha256": sha256}))
    return DatasetInput(dataset, tags=[InputTag("mlflow.data.context", context), InputTag("repro.dataset_sha256", sha256)])


def git_state(root: str | os.PathLike | None = None) -> dict[str, str]:
    """Commit and dirty flag (:func:`repro.run.provenance.git_state`) as tag strings (memoised per
    process)."""
    if "state" not in _git:
        git = provenance.git_state(Path(root) if root is not None else None)
        _git["state"] = {
            "commit": git["commit"] or "unknown",
            "dirty": "unknown" if git["dirty"] is None else ("true" if git["dirty"] else "false"),
        }
    return dict(_git["state"])


def run_tags(*, overrides: list[str], run_dir: Path | None = None, git: Mapping[str, str] | None = None,
             versions: Mapping[str, str] | None = None, **extra: Any) -> dict[str, Any]:
    """The tags every MLflow run of repro carries -- git commit and dirty flag, the override
    string, package versions, the run directory -- plus ``extra`` (``repro.<key>``; ``None``
    values are left out). Built here only, for job, sweep and ``repro robot`` runs alike.
    ``git`` / ``versions``: those the run recorded (results.json), else this process's."""
    git = git or git_state()
    tags: dict[str, Any] = {
        "mlflow.source.git.commit": git["commit"], "repro.git_dirty": git["dirty"],
        "repro.overrides": " ".join(overrides) or "(none)",
        **{f"version.{k}": v for k, v in (versions or provenance.package_versions()).items()},
    }
    if run_dir is not None:
        tags["repro.run_dir"] = str(Path(run_dir).resolve())
    tags.update({f"repro.{k}": v for k, v in extra.items() if v is not None})
    return tags


def run_label(overrides: Iterable[str], experiment: str | None = None, fallback: str = "run") -> str:
    """Readable run name from the overrides that define the run (Hydra/tracking/cache ones left out)."""
    skip = ("hydra.", "hydra/", "tracking", "cache.", "sweep.", "experiment=")
    parts = [o for o in overrides if not o.lstrip("+~").startswith(skip)]
    label = " ".join(([experiment] if experiment else []) + parts) or fallback
    return label[:180]
