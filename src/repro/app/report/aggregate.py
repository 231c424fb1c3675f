"""Sweep jobs grouped by their overrides except replicates, with mean and 95 % interval over them.

The numbers come from the jobs' own results.json (the runs measured them); this module only
summarises them across seeds. When the sweep directory has an ``aggregate.csv`` (the tracking
stage writes one) whose rows match the groups and which has ``<metric>_mean``,
``<metric>_ci_low`` and ``<metric>_ci_high`` columns, those values are used instead and the
report says so; otherwise the interval is the Student-t 95 % interval of the mean over the
group's completed seeds (none for a single seed).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import pandas as pd

from repro.app.report.load import Job, SweepData
from repro.evaluation.replicate_keys import normalise_overrides, parse_override
from repro.evaluation.stats import mean_interval, metric_bounds

__all__ = ["Group", "Stat", "group_jobs", "varying_axes", "axis_value"]


@dataclass
class Stat:
    """Mean of one metric over a group's seeds and its 95 % interval."""

    mean: float | None
    low: float | None
    high: float | None
    std: float | None
    n: int
    source: str  # "aggregate.csv" or "per-job results.json"


@dataclass
class Group:
    """Jobs sharing every override except replicates (``sweep.replicate_keys``: seeds by default)."""

    overrides: tuple[str, ...]
    jobs: list[Job]
    aggregate_row: dict[str, Any] | None = None
    common: tuple[str, ...] = ()
    """Overrides every job of the sweep shares (left out of the label)."""
    _cache: dict[str, Stat] = field(default_factory=dict)

    @property
    def label(self) -> str:
        own = [o for o in self.overrides if o not in self.common]
        return " ".join(own) if own else ("(all jobs)" if self.common else "(defaults)")

    @property
    def completed(self) -> list[Job]:
        return [j for j in self.jobs if j.run is not None]

    def values(self, metric: str) -> list[float]:
        out = []
        for job in self.completed:
            v = job.run.results["metrics"].get(metric)
            if v is not None:
                out.append(float(v))
        return out

    def stat(self, metric: str) -> Stat:
        if metric not in self._cache:
            self._cache[metric] = self._stat(metric)
        return self._cache[metric]

    def _stat(self, metric: str) -> Stat:
        values = self.values(metric)
        row = self.aggregate_row
        if row is not None and all(f"{metric}_{s}" in row for s in ("mean", "ci_low", "ci_high")):
            def num(key):
                v = row.get(key)
                return None if v is None or (isinstance(v, float) and math.isnan(v)) else float(v)

            n = row.get(f"{metric}_n", row.get("n", len(values)))
            return Stat(num(f"{metric}_mean"), num(f"{metric}_ci_low"), num(f"{metric}_ci_high"),
                        num(f"{metric}_std"), int(n), "aggregate.csv")
        m = mean_interval(values, bounds=metric_bounds(metric))
        return Stat(m.mean, m.low, m.high, m.sd, m.n, "per-job results.json")


def _aggregate_rows(aggregate: pd.DataFrame | None) -> dict[tuple[str, ...], dict[str, Any]]:
    """aggregate.csv rows keyed by their normalised override list (column ``overrides`` or ``group``)."""
    if aggregate is None:
        return {}
    col = next((c for c in ("overrides", "group", "group_overrides") if c in aggregate.columns), None)
    if col is None:
        return {}
    rows = {}
    for record in aggregate.to_dict(orient="records"):
        text = record[col]
        key = () if text is None or (isinstance(text, float) and math.isnan(text)) else normalise_overrides(text)
        rows[key] = record
    return rows


def group_jobs(sweep: SweepData) -> tuple[list[Group], str]:
    """Groups in order of their first job, and where their statistics come from."""
    groups: dict[tuple[str, ...], Group] = {}
    for job in sweep.jobs:
        key = tuple(sorted(job.group_overrides))
        groups.setdefault(key, Group(key, []))
        groups[key].jobs.append(job)
    common = set.intersection(*(set(k) for k in groups)) if groups else set()
    for group in groups.values():
        group.common = tuple(sorted(common))
    rows = _aggregate_rows(sweep.aggregate)
    # aggregate.csv may list a group's full overrides or only those that differ between groups.
    def row_of(key):
        return rows.get(key, rows.get(tuple(o for o in key if o not in common)))

    matched = bool(rows) and all(row_of(k) is not None for k in groups)
    if matched:
        for key, group in groups.items():
            group.aggregate_row = row_of(key)
    if sweep.aggregate is None:
        source = "computed from the per-job results.json (no aggregate.csv in the sweep directory)"
    elif matched:
        source = "aggregate.csv of the sweep directory"
    else:
        source = ("computed from the per-job results.json (aggregate.csv is present but its rows could "
                  "not be matched to the groups)")
    return list(groups.values()), source


def varying_axes(groups: list[Group]) -> list[str]:
    """Override keys (other than seeds) whose value differs between groups: the ablation axes."""
    values: dict[str, set[str]] = {}
    for group in groups:
        keys = {}
        for o in group.overrides:
            k, v = parse_override(o)
            keys[k] = v
        for k in set(values) | set(keys):
            values.setdefault(k, set()).add(keys.get(k, "(default)"))
    return [k for k in sorted(values) if len(values[k]) > 1]


def axis_value(group: Group, axis: str) -> str:
    for o in group.overrides:
        k, v = parse_override(o)
        if k == axis:
            return v
    return "(default)"
