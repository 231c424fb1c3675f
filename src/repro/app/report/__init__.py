"""The reviewer report: ``repro report RUN_OR_SWEEP_DIR [--out DIR] [--snapshot]``.

The only package that imports jinja2 and matplotlib, lazily, from :func:`build_report`.
It reads what runs wrote (results.json, features.csv, model.json, silhouette_samples.csv,
Hydra's overrides; for sweeps also summary.csv / aggregate.csv) and never recomputes a result.
"""
from __future__ import annotations

__all__ = ["build_report"]


def build_report(*args, **kwargs):
    """See :func:`repro.app.report.build.build_report`."""
    from repro.app.report.build import build_report as _build

    return _build(*args, **kwargs)
