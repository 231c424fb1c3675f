"""A sweep's tables: ``summary.csv`` (one row per job), ``aggregate.csv`` / ``aggregate_long.csv``
(one row per group of overrides except replicates, with n, mean, std and 95 % t-interval of
every metric) and the parent run's per-group metrics and params.

Read from the jobs' ``job.json`` records; :class:`repro.app.sweep.SweepCallback` writes them
when a sweep ends, ``repro report`` reads them.
"""
from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any, Iterable

import pandas as pd
import yaml

from repro.store.atomic import atomic_path
from repro.app.job_record import read_json
from repro.run.file_names import JOB_FILE, SUMMARY_FILE
from repro.config.stages import DEFAULT_REPLICATE_KEYS
from repro.evaluation.replicate_keys import is_replicate_key, parse_override
from repro.evaluation.stats import mean_interval, metric_bounds
from repro.store.table_files import csv_text

__all__ = [
    "SUMMARY_FILE", "AGGREGATE_FILE", "AGGREGATE_LONG_FILE", "collect_jobs", "write_summary", "aggregate_rows",
    "group_metrics", "override_keys", "sweep_params", "outcome_of",
]


AGGREGATE_FILE = "aggregate.csv"


AGGREGATE_LONG_FILE = "aggregate_long.csv"


def collect_jobs(sweep_dir: Path, sweep_id: str | None = None, since: float | None = None) -> list[dict]:
    """One record per job directory of this sweep: its ``job.json``, or an ``incomplete`` row
    for a directory Hydra created whose job never reported (killed worker)."""
    rows = []
    for d in sorted((p for p in Path(sweep_dir).iterdir() if p.is_dir()), key=lambda p: (len(p.name), p.name)):
        job = read_json(d / JOB_FILE)
        if job is not None and (sweep_id is None or job.get("sweep_id") == sweep_id):
            if job.get("status") == "running":
                job = dict(job, status="incomplete", error=f"process {job.get('pid')} ended without reporting")
            rows.append(job)
            continue
        overrides_file = d / ".hydra" / "overrides.yaml"
        if overrides_file.is_file() and (since is None or overrides_file.stat().st_mtime >= since - 1):
            overrides = yaml.safe_load(overrides_file.read_text()) or []
            rows.append({"status": "incomplete", "overrides": overrides, "output_dir": str(d),
                         "job_num": int(d.name) if d.name.isdigit() else None,
                         "error": "the job did not report (its process was killed?)"})
    return rows


JOB_STATUSES = ("ok", "skipped", "failed", "killed", "incomplete", "not started")
"""Every status a job row of a sweep can have; the outcome counts each as ``n_<status>``
(spaces as ``_``)."""


_NOT_COLUMNS = ("tracking",)
"""Override groups that say where a sweep is recorded, not what it computes: no column of
summary.csv / aggregate.csv, no part of a group."""


def override_keys(rows: Iterable[dict]) -> list[str]:
    """The override keys of the jobs' rows, first seen first, without :data:`_NOT_COLUMNS`."""
    keys = dict.fromkeys(parse_override(o)[0] for r in rows for o in r.get("overrides", []))
    return [k for k in keys if k.lstrip("+~").split(".")[0].split("/")[0] not in _NOT_COLUMNS]


def outcome_of(rows: list[dict], interrupted: BaseException | None = None) -> dict[str, Any]:
    """The counts of a sweep's job rows (``n_jobs``, ``n_ok``, ..., ``n_bad`` = did not succeed)
    and the status its parent run ends with: KILLED if interrupted, FAILED if a job did not
    succeed, else FINISHED (with the reason as ``error``)."""
    counts = {s: sum(r.get("status") == s for r in rows) for s in JOB_STATUSES}
    counts["not_started"] = counts.pop("not started")
    n_bad = counts["failed"] + counts["killed"] + counts["incomplete"] + counts["not_started"]
    outcome = {"n_jobs": len(rows), **{f"n_{k}": v for k, v in counts.items()}, "n_bad": n_bad,
               "status": "FINISHED", "error": None}
    if interrupted is not None:
        outcome.update(status="KILLED", error=f"sweep interrupted: {type(interrupted).__name__} {interrupted}")
    elif n_bad:
        outcome.update(status="FAILED", error=f"{n_bad} of {len(rows)} jobs did not succeed (see summary.csv)")
    return outcome


def write_summary(rows: list[dict], path: Path) -> list[str]:
    """``summary.csv``: job, overrides (one column each), status, error, every metric."""
    keys = override_keys(rows)
    metric_names = list(dict.fromkeys(m for r in rows for m in (r.get("metrics") or {})))
    records = []
    for r in rows:
        ov = dict(parse_override(o) for o in r.get("overrides", []))
        rec = {"job": r.get("job_num"), "overrides": " ".join(r.get("overrides", [])), **{k: ov.get(k) for k in keys},
               "status": r.get("status"), "error": r.get("error", ""), "duration_s": r.get("duration_s"),
               "tracking_overhead_s": r.get("tracking_overhead_s"), "run_key": r.get("run_key"),
               "mlflow_run_id": r.get("mlflow_run_id"), "output_dir": r.get("output_dir"),
               "reused_from": r.get("reused_from", "")}
        metrics = r.get("metrics") or {}
        rec.update({m: metrics.get(m) for m in metric_names})
        records.append(rec)
    frame = pd.DataFrame(records)
    with atomic_path(path) as tmp:
        tmp.write_text(csv_text(frame))
    return keys


def aggregate_rows(rows: list[dict], group_keys: list[str] | None = None, *,
                   replicate_keys: Iterable[str] = DEFAULT_REPLICATE_KEYS):
    """Per group of overrides except replicates: n, mean, std and 95 % Student-t interval of
    the mean of every metric over the group's successful jobs (:func:`repro.evaluation.stats.mean_interval`,
    clipped to the range of bounded metrics).

    Parameters
    ----------
    rows : list of dict
        One record per job (``overrides``, ``status``, ``metrics``), as :func:`collect_jobs`.
    group_keys : list of str, optional
        Override keys in column order (default: every key of ``rows``, first seen first).
    replicate_keys : iterable of str
        Override keys (fnmatch patterns) that repeat an experiment (``sweep.replicate_keys``);
        the rest name a group.

    Returns
    -------
    wide : DataFrame
        ``aggregate.csv``: one row per group -- ``overrides`` (the group's overrides as text), one
        column per override key, ``n_jobs``, ``n_failed``, then ``<metric>_n``, ``_mean``, ``_std``,
        ``_ci_low``, ``_ci_high`` for every metric (the layout ``repro report`` reads).
    long : DataFrame
        ``aggregate_long.csv``: the same numbers, one row per (group, metric).
    """
    replicate_keys = tuple(replicate_keys)
    if group_keys is None:
        group_keys = override_keys(rows)
    group_keys = [k for k in group_keys if not is_replicate_key(k, replicate_keys)]
    groups: dict[tuple, dict[str, Any]] = {}
    for r in rows:
        overrides = r.get("overrides", [])
        ov = dict(parse_override(o) for o in overrides)
        g = tuple(ov.get(k) for k in group_keys)
        entry = groups.setdefault(g, {"metrics": {}, "n_failed": 0, "n_jobs": 0, "overrides": [
            o for o in overrides if not is_replicate_key(parse_override(o)[0], replicate_keys)
            and override_keys([{"overrides": [o]}])]})
        entry["n_jobs"] += 1
        if r.get("status") not in ("ok", "skipped"):
            entry["n_failed"] += 1
            continue
        for m, v in (r.get("metrics") or {}).items():
            if v is not None:
                entry["metrics"].setdefault(m, []).append(float(v))
    metric_names = list(dict.fromkeys(m for e in groups.values() for m in e["metrics"]))
    nan = lambda v: math.nan if v is None else v  # noqa: E731 -- CSV cells: empty either way
    wide, long = [], []
    for g, entry in groups.items():
        head = {"overrides": " ".join(entry["overrides"]), **dict(zip(group_keys, g)),
                "n_jobs": entry["n_jobs"], "n_failed": entry["n_failed"]}
        row = dict(head)
        for m in metric_names:
            s = mean_interval(entry["metrics"].get(m, []), bounds=metric_bounds(m))
            stat = {"n": s.n, "mean": nan(s.mean), "std": nan(s.sd), "ci_low": nan(s.low), "ci_high": nan(s.high)}
            row.update({f"{m}_{k}": v for k, v in stat.items()})
            if s.n:
                long.append({**head, "metric": m, **stat})
        wide.append(row)
    head_cols = ["overrides", *group_keys, "n_jobs", "n_failed"]
    wide_cols = head_cols + [f"{m}_{k}" for m in metric_names for k in ("n", "mean", "std", "ci_low", "ci_high")]
    long_cols = head_cols + ["metric", "n", "mean", "std", "ci_low", "ci_high"]
    return pd.DataFrame(wide, columns=wide_cols), pd.DataFrame(long, columns=long_cols)


_STATS = ("mean", "ci_low", "ci_high", "n")
_INTERVAL_BOUNDS = ("_ci_low", "_ci_high")


def group_metrics(wide: pd.DataFrame, metrics: Iterable[str] | None = None) -> dict[str, float]:
    """The parent run's per-group metrics from :func:`aggregate_rows`' wide table:
    ``<group>/<metric>/mean``, ``/ci_low``, ``/ci_high``, ``/n``, and ``<group>/n_jobs``,
    ``/n_failed``. A group is named by the overrides that set it apart (those every group shares
    left out), ``key:value`` each (``model.covariance_type:full features:std``; MLflow keys allow
    no ``=``), ``all`` for a group without overrides. A job metric that is itself an interval bound
    (``accuracy_people_ci_high``) is left out: its mean over seeds is in aggregate.csv."""
    out: dict[str, float] = {}
    names = [c[: -len("_mean")] for c in wide.columns if c.endswith("_mean")]
    names = [m for m in names if not m.endswith(_INTERVAL_BOUNDS) and (metrics is None or m in set(metrics))]
    records = wide.to_dict(orient="records")
    texts = [str(r.get("overrides") or "") if isinstance(r.get("overrides"), str) else "" for r in records]
    common = set.intersection(*(set(t.split()) for t in texts)) if len(texts) > 1 else set()
    used: set[str] = set()
    for text, row in zip(texts, records):
        group = _group_name(" ".join(o for o in text.split() if o not in common))
        while group in used:  # two groups alike once made MLflow-safe
            group += "_"
        used.add(group)
        out[f"{group}/n_jobs"] = float(row["n_jobs"])
        out[f"{group}/n_failed"] = float(row["n_failed"])
        for m in names:
            for stat in _STATS:
                v = row.get(f"{m}_{stat}")
                if v is not None and not (isinstance(v, float) and math.isnan(v)):
                    out[f"{group}/{m}/{stat}"] = float(v)
    return out


def _group_name(overrides: str) -> str:
    """MLflow-safe name of a group (keys allow letters, digits, ``_-. /:``)."""
    text = overrides.replace("=", ":").replace("/", ":")
    return re.sub(r"[^A-Za-z0-9_\-. :]+", "_", text)[:150].strip() or "all"


def sweep_params(overrides: Iterable[str]) -> dict[str, str]:
    """The sweep's overrides as MLflow params of its parent run (``model.covariance_type`` ->
    ``full,diag``)."""
    return {k: v for k, v in (parse_override(o) for o in overrides)}


