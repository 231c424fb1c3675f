"""What the report reads from a ``results.json``, checked before anything is drawn.

A results.json edited by hand, truncated into valid JSON or written by another tool can hold a
metric ``"high"`` where a number belongs; the figures and tables would fail on it half-way with a
traceback (or print it as if it were measured). :func:`check_results` walks the fields the report
reads (:data:`RESULTS_SHAPE`) and raises :class:`~repro.app.report.load.ReportInputError`-style
errors naming the file, the field (``metrics.silhouette_train``) and what was expected.
Fields the report does not read are not checked; fields it reads but a run may lack are optional.
"""
from __future__ import annotations

import math
from typing import Any, Callable

__all__ = ["RESULTS_SHAPE", "check_results"]

Check = Callable[[Any, str], None]
"""``check(value, field)`` raises :class:`_Mismatch` naming the field when ``value`` does not fit."""


class _Mismatch(Exception):
    def __init__(self, field: str, expected: str, value: Any):
        shown = repr(value) if len(repr(value)) <= 40 else repr(value)[:37] + "..."
        super().__init__(f"field '{field}': expected {expected}, got {shown} ({type(value).__name__})")


def _number(value: Any, field: str) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise _Mismatch(field, "a finite number", value)


def _text(value: Any, field: str) -> None:
    if not isinstance(value, str):
        raise _Mismatch(field, "a string", value)


def _optional(check: Check) -> Check:
    def optional(value: Any, field: str) -> None:
        if value is not None:
            check(value, field)
    return optional


def _either(*checks: Check, expected: str) -> Check:
    def either(value: Any, field: str) -> None:
        for check in checks:
            try:
                check(value, field)
                return
            except _Mismatch:
                pass
        raise _Mismatch(field, expected, value)
    return either


def _list_of(check: Check) -> Check:
    def list_of(value: Any, field: str) -> None:
        if not isinstance(value, list):
            raise _Mismatch(field, "a list", value)
        for i, item in enumerate(value):
            check(item, f"{field}[{i}]")
    return list_of


def _dict_of(check: Check) -> Check:
    def dict_of(value: Any, field: str) -> None:
        if not isinstance(value, dict):
            raise _Mismatch(field, "an object", value)
        for key, item in value.items():
            check(item, f"{field}.{key}")
    return dict_of


def _fields(shape: dict[str, Check], required: tuple[str, ...] = ()) -> Check:
    def fields(value: Any, field: str) -> None:
        if not isinstance(value, dict):
            raise _Mismatch(field, "an object", value)
        for name in required:
            if name not in value:
                raise _Mismatch(f"{field}.{name}" if field else name, "a value (the field is missing)", None)
        for name, check in shape.items():
            if name in value:
                check(value[name], f"{field}.{name}" if field else name)
    return fields


_METRIC = _optional(_number)  # a metric that is undefined for this run is null (see `undefined`)
_INTERVAL = _optional(_list_of(_optional(_number)))
_CLAIM = _fields({
    "id": _text, "verdict": _text, "status": _text, "rule": _text, "class": _text,
    "metric": _either(_text, _number, expected="a metric name"),
    "paper_value": _optional(_number), "tolerance": _optional(_number), "mean": _optional(_number),
    "reproduced": _optional(_number), "n": _optional(_number),
    "values": _list_of(_optional(_number)), "ci": _INTERVAL, "paper_interval": _INTERVAL,
    "reproduced_interval": _INTERVAL, "interpretations": _list_of(_text),
}, required=("id", "verdict"))

RESULTS_SHAPE: Check = _fields({
    "metrics": _dict_of(_METRIC),
    "undefined": _dict_of(_text),
    "claims": _list_of(_CLAIM),
    "classes": _list_of(_text),
    "mapping": _dict_of(_text),
    "em_trace": _list_of(_number),
    "confusion": _dict_of(_list_of(_list_of(_number))),
    "table2": _list_of(_fields({"video_id": _text, "gesture": _text, "predicted": _optional(_text),
                                "votes": _dict_of(_number)})),
    "replicates": _list_of(_fields({"seed": _number, "metrics": _dict_of(_METRIC), "undefined": _dict_of(_text)})),
    "reviewer_notes": _optional(_fields({})), "robot": _optional(_fields({})), "provenance": _optional(_fields({})),
    "config": _fields({}), "run_key": _optional(_text),
}, required=("metrics", "claims", "classes"))
"""The fields of results.json the report reads and what each must hold."""


def check_results(results: Any, source: str) -> str | None:
    """Why ``results`` (the JSON of ``source``) cannot be reported, or None if it can: one line
    naming the file, the field and what was expected."""
    try:
        RESULTS_SHAPE(results, "")
    except _Mismatch as exc:
        return f"{source}: {exc}; expected the results of `repro run`"
    return None
