"""What every rule returns and reads: the :class:`Outcome` record, replicate values, formatting."""
from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

import numpy as np

from repro.evaluation import stats

__all__ = ["Outcome", "fmt"]


# --------------------------------------------------------------------------- formatting


def fmt(v: Any) -> str:
    if v is None:
        return "-"
    if isinstance(v, (bool, np.bool_)):
        return str(bool(v))
    if isinstance(v, (float, np.floating)):
        return f"{float(v):.4g}"
    return str(v)


def _ci_text(low: float | None, high: float | None) -> str:
    return "no interval" if low is None or high is None else f"[{low:.4g}, {high:.4g}]"


def _num(v: Any) -> float | None:
    """A replicate value as float, ``None`` when absent or not finite."""
    if v is None:
        return None
    try:
        x = float(v)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None


class Outcome(dict):
    """What a rule found: ``verdict`` (measured reading), ``check`` (holds / fails / ...),
    ``values`` (judged quantity per replicate), ``mean``, ``ci``, ``n``, ``reason``, ``details``;
    rules that rest on tests add ``tests`` (name -> p-value) and ``decide`` (p-values -> verdict)."""


def _values(replicates: Sequence[Mapping[str, Any]], key: str) -> list[float | None]:
    return [_num(r.get(key)) for r in replicates]


def _present(values: Sequence[float | None]) -> list[float]:
    return [v for v in values if v is not None]


def _mean_ci(values: Sequence[float | None], metric: str) -> stats.MeanInterval:
    return stats.mean_interval(values, bounds=stats.metric_bounds(metric))
