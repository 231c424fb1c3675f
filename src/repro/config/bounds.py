"""Bounds and options of a config field, declared beside the field as dataclass metadata.

A schema field states what a type cannot (``fps: float = bounded(30.0, gt=0)``);
:func:`repro.validation.validate_config` walks every numeric field of a composed config, refuses a
non-finite value in any of them, and checks the bounds and options declared here. One place for a
field's rule: the schema that also holds its default.

This module imports nothing heavy: option lists that live with scikit-learn or a table writer
are given as a callable that the validator calls only when it checks the field.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Callable, Iterable, Optional

__all__ = ["SEED_MAX", "BOUNDS_KEY", "OPTIONS_KEY", "Bounds", "bounded", "seed_field", "field_bounds", "field_options"]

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
