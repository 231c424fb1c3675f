"""Bounds and options of a config field, declared beside the field as dataclass metadata.

A schema field states what a type cannot (``fps: float = bounded(30.0, gt=0)``);
:func:`check_values` walks every field of a config, refuses a non-finite value in any numeric
one, and checks the bounds and options declared here (:func:`repro.config.validation.validate_config`
adds unknown keys, cross-field rules and the budget). One place for a field's rule: the schema
that also holds its default. A schema whose fields are an estimator's parameters says so with a
``_parameter_constraints`` class attribute (scikit-learn's, or a callable returning them), and
those are its fields' bounds.

This module imports nothing heavy: option lists that live with scikit-learn or a table writer
are given as a callable that the validator calls only when it checks the field.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Any, Callable, Iterable, Iterator, Mapping, Optional, Union, get_args, get_origin, get_type_hints

from repro.errors import ConfigError

__all__ = ["SEED_MAX", "BOUNDS_KEY", "OPTIONS_KEY", "PROBABILITY_TEXT", "Bounds", "bounded", "probability", "seed_field",
           "field_bounds", "field_options", "numeric_fields", "check_values"]

SEED_MAX = 2**32 - 1
"""Largest seed numpy's ``RandomState`` and scikit-learn accept."""

BOUNDS_KEY = "repro.bounds"
"""Field-metadata key of a :class:`Bounds`."""
OPTIONS_KEY = "repro.options"
"""Field-metadata key of a callable returning the allowed strings of a plain-string field."""


@dataclass(frozen=True)
class Bounds:
    """``ge <= value <= le`` (``gt`` / ``lt``: strict); ``None`` leaves that side open.

    ``text`` replaces the generated description in the error line (e.g. a seed's ``2**32-1``).
    """

    ge: Optional[float] = None
    gt: Optional[float] = None
    le: Optional[float] = None
    lt: Optional[float] = None
    text: Optional[str] = None

    def allows(self, value: float) -> bool:
        return not (
            (self.ge is not None and value < self.ge) or (self.gt is not None and value <= self.gt)
            or (self.le is not None and value > self.le) or (self.lt is not None and value >= self.lt)
        )

    def describe(self) -> str:
        if self.text is not None:
            return self.text
        low = f">= {self.ge}" if self.ge is not None else f"> {self.gt}" if self.gt is not None else ""
        high = f"<= {self.le}" if self.le is not None else f"< {self.lt}" if self.lt is not None else ""
        if self.ge is not None and self.le is not None:
            return f"from {self.ge} to {self.le}"
        return " and ".join(part for part in (low, high) if part)


def bounded(default: Any = dataclasses.MISSING, *, default_factory: Any = dataclasses.MISSING,
            ge: float | None = None, gt: float | None = None, le: float | None = None, lt: float | None = None,
            text: str | None = None, options: Callable[[], Iterable[str]] | None = None) -> Any:
    """A dataclass field with its bounds (numbers) or its option list (strings) as metadata."""
    metadata: dict[str, Any] = {}
    if any(v is not None for v in (ge, gt, le, lt)):
        metadata[BOUNDS_KEY] = Bounds(ge=ge, gt=gt, le=le, lt=lt, text=text)
    if options is not None:
        metadata[OPTIONS_KEY] = options
    if default is not dataclasses.MISSING:
        _check_default(default, metadata)
    return dataclasses.field(default=default, default_factory=default_factory, metadata=metadata)


PROBABILITY_TEXT = "a probability in [0, 1]"
"""How a probability field's bounds read in an error line."""


def probability(default: Any) -> Any:
    """A probability: a number from 0 to 1."""
    return bounded(default, ge=0, le=1, text=PROBABILITY_TEXT)


def seed_field(default: Any = 0) -> Any:
    """A seed numpy and scikit-learn accept (``None``, where the type allows it: the run's seed)."""
    return bounded(default, ge=0, le=SEED_MAX, text=f"an integer from 0 to 2**32-1 ({SEED_MAX})")


def _check_default(default: Any, metadata: dict[str, Any]) -> None:
    # A default outside its own bounds would refuse every run that does not override it.
    bounds = metadata.get(BOUNDS_KEY)
    if bounds is not None and isinstance(default, (int, float)) and not isinstance(default, bool):
        if not (math.isfinite(default) and bounds.allows(default)):
            raise ValueError(f"default {default!r} is outside its own bounds ({bounds.describe()})")


def field_bounds(f: dataclasses.Field) -> Bounds | None:
    return f.metadata.get(BOUNDS_KEY)


def field_options(f: dataclasses.Field) -> Callable[[], Iterable[str]] | None:
    return f.metadata.get(OPTIONS_KEY)


# --------------------------------------------------------------------------- the schema's fields


@lru_cache(maxsize=None)
def _hints(cls: type) -> dict[str, Any]:
    return get_type_hints(cls)


def _number_kind(hint: Any) -> tuple[str | None, bool]:
    """(``"int"``, ``"float"`` or ``None``, whether ``None`` is allowed) of a field's type."""
    nullable = False
    if get_origin(hint) is Union:
        args = [a for a in get_args(hint) if a is not type(None)]
        nullable = len(args) < len(get_args(hint))
        hint = args[0] if len(args) == 1 else hint
    if hint is bool:
        return None, nullable
    if hint is int:
        return "int", nullable
    if hint is float:
        return "float", nullable
    return None, nullable


def numeric_fields(schema: type, prefix: str = "") -> Iterator[tuple[str, str, bool, Bounds | None]]:
    """Every numeric leaf of a schema class: (dotted key, ``int``/``float``, nullable, bounds).

    Nested dataclasses are followed; lists of dataclasses (``paper.claims``) are not, as their
    length is not part of the schema."""
    for f in dataclasses.fields(schema):
        hint = _hints(schema)[f.name]
        kind, nullable = _number_kind(hint)
        key = f"{prefix}{f.name}"
        if kind is not None:
            yield key, kind, nullable, _bounds_of(schema, f)
        elif dataclasses.is_dataclass(hint):
            yield from numeric_fields(hint, f"{key}.")


def _interval_bounds(constraints: list) -> Bounds | None:
    """A scikit-learn parameter constraint list as :class:`Bounds`."""
    for c in constraints:
        if c == "random_state":
            return Bounds(ge=0, le=SEED_MAX, text=f"an integer from 0 to 2**32-1 ({SEED_MAX})")
        left, right, closed = getattr(c, "left", None), getattr(c, "right", None), getattr(c, "closed", None)
        if closed is not None:
            return Bounds(ge=left if closed in ("left", "both") else None,
                          gt=left if closed in ("right", "neither") and left is not None else None,
                          le=right if closed in ("right", "both") else None,
                          lt=right if closed in ("left", "neither") and right is not None else None)
    return None


def _bounds_of(owner: type, f: dataclasses.Field) -> Bounds | None:
    # A schema whose fields are an estimator's parameters names the estimator's constraints.
    constraints = getattr(owner, "_parameter_constraints", None)
    if callable(constraints):  # read when a value is checked, so the schema loads no estimator
        constraints = constraints()
    if constraints is not None and f.name in constraints:
        return _interval_bounds(constraints[f.name])
    return field_bounds(f)


# --------------------------------------------------------------------------- values


def _refuse(key: str, value: Any, expected: str) -> ConfigError:
    return ConfigError(f"{key}={value!r} is not allowed: expected {expected}")


def _check_number(key: str, value: Any, kind: str, nullable: bool, bounds: Bounds | None) -> None:
    if value is None:
        return
    what = "an integer" if kind == "int" else "a finite number"
    expected = (bounds.text or f"{what} {bounds.describe()}") if bounds is not None else what
    if nullable:
        expected += ", or null"
    if isinstance(value, float) and not math.isfinite(value):
        raise _refuse(key, value, expected)
    if bounds is not None and not bounds.allows(value):
        raise _refuse(key, value, expected)


def _check_items(key: str, items: Iterable[tuple[str, Any]]) -> None:
    for sub, item in items:
        if dataclasses.is_dataclass(item):
            check_values(item, f"{key}{sub}.")
        elif isinstance(item, float) and not math.isfinite(item):
            raise _refuse(f"{key}{sub}", item, "a finite number")


def check_values(obj: Any, prefix: str = "") -> None:
    """Walk a config dataclass: every number finite and within its field's bounds, every
    plain string among its field's options (the first broken one raises)."""
    cls = type(obj)
    hints = _hints(cls)
    for f in dataclasses.fields(obj):
        key, value = f"{prefix}{f.name}", getattr(obj, f.name)
        kind, nullable = _number_kind(hints[f.name])
        if kind is not None:
            _check_number(key, value, kind, nullable, _bounds_of(cls, f))
        elif isinstance(value, str) and field_options(f) is not None:
            choices = sorted(field_options(f)())
            if value not in choices:
                raise _refuse(key, value, "one of " + ", ".join(choices))
        elif dataclasses.is_dataclass(value):
            check_values(value, f"{key}.")
        elif isinstance(value, (list, tuple)):
            _check_items(key, ((f"[{i}]", v) for i, v in enumerate(value)))
        elif isinstance(value, Mapping):
            _check_items(key, ((f".{k}", v) for k, v in value.items()))
