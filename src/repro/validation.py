"""Every config value checked before any work, by one walk over the schema.

The schema (:mod:`repro.config`) fixes keys, types and the choices of its ``Enum`` fields when
Hydra composes a config; what a type cannot say is declared beside the field
(:func:`repro.config.bounds.bounded`: bounds of a number, options of a plain string). The model
group's rules are the estimator's own ``_parameter_constraints``. :func:`validate_config` walks
a composed config and refuses, in one :class:`~repro.errors.ConfigError` line naming the key:

* a key the schema does not have (``+model.foo=1``; Hydra's ``+`` adds keys past the schema);
* a non-finite number in any numeric field, bounds declared or not (``nan``, ``inf``);
* a number outside its field's bounds, a string outside its field's options;
* what spans several fields (the synthetic generator's and the video group's own ``validate``);
* a run whose estimated memory or work exceeds its budget (:mod:`repro.budget`).

The shell calls it right after composition, before a directory or file is written
(:mod:`repro.app.config_check`).
"""
from __future__ import annotations

import dataclasses
import difflib
import math
from functools import lru_cache
from typing import Any, Iterable, Iterator, Mapping, Union, get_args, get_origin, get_type_hints

from repro.budget import check_budget
from repro.config.bounds import SEED_MAX, Bounds, field_bounds, field_options
from repro.errors import ConfigError

__all__ = ["SEED_MAX", "numeric_fields", "unknown_keys", "check_values", "check_cross_field", "validate_config"]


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


# --------------------------------------------------------------------------- the model's rules


def _model_schema() -> type:
    from repro.config import ModelConfig

    return ModelConfig


def _interval_bounds(constraints: list) -> Bounds | None:
    """A scikit-learn parameter constraint list as :class:`Bounds` (the model group's fields are
    the estimator's parameters: its constraints are their rules, written once)."""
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
    if owner is _model_schema():
        from repro.model.classifier import GestureGMMClassifier

        return _interval_bounds(GestureGMMClassifier._parameter_constraints.get(f.name, []))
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


# --------------------------------------------------------------------------- keys


def unknown_keys(composed: Any, obj: Any, prefix: str = "", extra: Iterable[str] = ()) -> Iterator[tuple[str, list[str]]]:
    """Keys of a composed config (a mapping: DictConfig or dict) that the schema instance
    ``obj`` has no field for: (dotted key, the node's valid keys). ``extra``: top-level keys
    that are flags of the invocation, not of the schema."""
    names = [f.name for f in dataclasses.fields(obj)]
    for key in composed.keys():
        if key not in names and not (not prefix and key in extra):
            yield f"{prefix}{key}", names
    for name in names:
        value, node = getattr(obj, name), composed.get(name) if name in composed else None
        if node is None:
            continue
        if dataclasses.is_dataclass(value) and hasattr(node, "keys"):
            yield from unknown_keys(node, value, f"{prefix}{name}.")
        elif isinstance(value, (list, tuple)) and not isinstance(node, (str, bytes)) and hasattr(node, "__len__"):
            for i, (item, sub) in enumerate(zip(value, node)):
                if dataclasses.is_dataclass(item) and hasattr(sub, "keys"):
                    yield from unknown_keys(sub, item, f"{prefix}{name}[{i}].")


def _check_keys(composed: Any, obj: Any, extra: Iterable[str]) -> None:
    for key, valid in unknown_keys(composed, obj, extra=tuple(extra)):
        parent, _, leaf = key.rpartition(".")
        near = difflib.get_close_matches(leaf, valid, n=1)
        hint = f"; did you mean {parent + '.' if parent else ''}{near[0]}?" if near else ""
        raise ConfigError(f"{key} is not a config key ({parent or 'the top level'} has {', '.join(valid)}){hint}")


# --------------------------------------------------------------------------- several fields


def check_cross_field(obj: Any) -> None:
    """The rules that span fields, written by the dataclasses that own them."""
    data = getattr(obj, "data", None)
    if data is not None and getattr(data.source, "value", data.source) == "synthetic":
        data.synth.validate(data.gestures, "data.synth")
    video = getattr(obj, "video", None)
    if video is not None:
        video.validate("video")
    ev = getattr(obj, "eval", None)
    if ev is not None and not obj.seed + ev.n_seeds - 1 <= SEED_MAX:
        raise ConfigError(f"seed={obj.seed}, eval.n_seeds={ev.n_seeds}: the replicate seeds "
                          f"{obj.seed}..{obj.seed + ev.n_seeds - 1} must lie in [0, {SEED_MAX}]")


def validate_config(settings: Any, *, composed: Any = None, extra_keys: Iterable[str] = ()) -> None:
    """Check a command's config before any work; raise the first broken rule.

    Parameters
    ----------
    settings : config dataclass
        The command's schema instance (``OmegaConf.to_object`` of the composed config).
    composed : mapping, optional
        The composed config itself (DictConfig or dict), for keys the schema lacks: turning
        it into ``settings`` drops them silently.
    extra_keys : iterable of str
        Top-level keys of ``composed`` that are invocation flags (``+overwrite``).

    Raises
    ------
    ConfigError
        One line: the key, its value, what is allowed.
    """
    if not dataclasses.is_dataclass(settings) or isinstance(settings, type):
        raise TypeError(f"validate_config needs a config dataclass instance, got {type(settings).__name__}")
    if composed is not None:
        _check_keys(composed, settings, extra_keys)
    check_values(settings)
    check_cross_field(settings)
    check_budget(settings)
