"""Every config value checked before any work, against one table of rules.

The schema (:mod:`repro.config`) fixes keys, types and the choices of its ``Enum`` fields when
Hydra composes a config; ranges and the options of plain-string fields (a metric name, an SVM
kernel) are what a type cannot say. :data:`RULES` says them, keyed by dotted config path, and
:func:`validate_config` applies every rule whose key the composed config has -- right after
composition, before a file is read or a directory written (``repro.app.cli`` calls it). The first
broken rule is a :class:`~repro.errors.ConfigError` of one line: key, value, what is allowed.

Option lists come from the code that consumes the value (scikit-learn's own parameter
constraints, the table writer's formats), never retyped here.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Iterable, Mapping

from repro.errors import ConfigError

__all__ = ["Rule", "at_least", "greater_than", "between", "one_of", "seed_value", "RULES", "validate_config",
           "SEED_MAX"]

SEED_MAX = 2**32 - 1
"""Largest seed numpy's ``RandomState`` and scikit-learn accept."""


@dataclass(frozen=True)
class Rule:
    """One check of a config value.

    ``ok(value)`` says whether the value passes; ``allowed`` is the text of what would, as the
    error line shows it. ``nullable``: ``None`` (the config's "use the default") passes.
    """

    ok: Callable[[Any], bool]
    allowed: str
    nullable: bool = False

    def __call__(self, key: str, value: Any) -> None:
        if value is None and self.nullable:
            return
        try:
            passed = self.ok(value)
        except (TypeError, ValueError):
            passed = False
        if not passed:
            raise ConfigError(f"{key}={value!r} is not allowed: expected {self.allowed}")

    def or_none(self) -> "Rule":
        return Rule(self.ok, f"{self.allowed}, or null", nullable=True)


def _number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _integer(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def at_least(low: float, *, integer: bool | None = None) -> Rule:
    """``value >= low`` (an integer when ``low`` is one, unless ``integer`` says otherwise)."""
    integer = isinstance(low, int) if integer is None else integer
    kind = "an integer" if integer else "a number"
    return Rule(lambda v: (_integer(v) if integer else _number(v)) and v >= low, f"{kind} >= {low}")


def greater_than(low: float) -> Rule:
    """A finite number ``> low``."""
    return Rule(lambda v: _number(v) and v > low, f"a number > {low}")


def between(low: float, high: float, *, integer: bool = False, open_ends: bool = False) -> Rule:
    """``low <= value <= high`` (``low < value < high`` with ``open_ends``)."""
    kind = "an integer" if integer else "a number"
    if open_ends:
        return Rule(lambda v: (_integer(v) if integer else _number(v)) and low < v < high,
                    f"{kind} strictly between {low} and {high}")
    return Rule(lambda v: (_integer(v) if integer else _number(v)) and low <= v <= high,
                f"{kind} from {low} to {high}")


def one_of(options: Iterable[str]) -> Rule:
    """One of ``options`` (shown in the error line)."""
    choices = sorted(options)
    return Rule(lambda v: v in choices, "one of " + ", ".join(choices))


def seed_value() -> Rule:
    """A seed numpy and scikit-learn accept: an integer from 0 to 2**32 - 1."""
    return Rule(lambda v: _integer(v) and 0 <= v <= SEED_MAX, f"an integer from 0 to 2**32-1 ({SEED_MAX})")


def _silhouette_metrics() -> list[str]:
    # What sklearn.metrics.silhouette_score -> pairwise_distances accepts without extra arguments
    # (mahalanobis, seuclidean, wminkowski need a matrix or weights the config cannot give;
    # haversine only takes 2-d points).
    from sklearn.metrics.pairwise import _VALID_METRICS

    return sorted(set(_VALID_METRICS) - {"precomputed", "mahalanobis", "seuclidean", "wminkowski", "haversine"})


def _svm_kernels() -> list[str]:
    # SVC's own constraint; "precomputed" needs a Gram matrix, not the feature vectors we pass.
    from sklearn.svm import SVC
    from sklearn.utils._param_validation import StrOptions

    (options,) = [c.options for c in SVC._parameter_constraints["kernel"] if isinstance(c, StrOptions)]
    return sorted(set(options) - {"precomputed"})


def _table_formats() -> list[str]:
    from repro.data.table import TABLE_FORMATS

    return list(TABLE_FORMATS)


def _reference_models() -> list[str]:
    from repro.baselines import REFERENCE_MODELS

    return list(REFERENCE_MODELS)


def _rules() -> dict[str, Rule]:
    return {
        "seed": seed_value(),
        "model.random_state": seed_value().or_none(),
        "baseline.seed": seed_value().or_none(),
        "model.n_components": at_least(1).or_none(),
        "model.max_iter": at_least(1),
        "model.n_init": at_least(1),
        "model.reg_covar": at_least(0.0),
        "model.tol": at_least(0.0),
        "data.min_valid_frames": at_least(1),
        "data.max_frames": at_least(1),
        "data.max_frame_ratio": at_least(1.0),
        "data.fps": greater_than(0),
        "data.test_person_fraction": between(0, 1, open_ends=True),
        "data.workers": at_least(1),
        "features.min_valid_frames": at_least(1),
        "features.temporal_segments": at_least(1),
        "metrics.silhouette_metric": one_of(_silhouette_metrics()),
        "metrics.timing_repeats": at_least(1),
        "metrics.table2_videos": at_least(0),
        "baseline.svm_kernel": one_of(_svm_kernels()),
        "baseline.svm_c": greater_than(0),
        "baseline.reference": one_of(_reference_models()),
        "output.table_format": one_of(_table_formats()),
        "paper.min_replicates": at_least(1),
        "robot.episodes": at_least(1),
        "robot.control_freq": at_least(1),
    }


RULES: Mapping[str, Rule] = _rules()
"""Dotted config path -> its rule; a config lacking the key (another command's) skips it."""

_ABSENT = object()


def _select(cfg: Any, key: str) -> Any:
    """The value at dotted ``key`` of a DictConfig, a dict, or a dataclass; ``_ABSENT`` if none."""
    node = cfg
    for part in key.split("."):
        if isinstance(node, Mapping) or hasattr(node, "keys"):
            if part not in node:
                return _ABSENT
            node = node[part]
        elif hasattr(node, part):
            node = getattr(node, part)
        else:
            return _ABSENT
    return node


def validate_config(cfg: Any, rules: Mapping[str, Rule] = RULES) -> None:
    """Check every rule whose key ``cfg`` holds; raise the first broken one.

    Parameters
    ----------
    cfg : DictConfig, dict or config dataclass
        A composed config (interpolations are resolved as they are read).
    rules : mapping of str to Rule, default RULES

    Raises
    ------
    ConfigError
        ``<key>=<value> is not allowed: expected <what is>``.
    """
    for key, rule in rules.items():
        value = _select(cfg, key)
        if value is _ABSENT:
            continue
        rule(key, getattr(value, "value", value))  # an Enum member checks as the value typed
