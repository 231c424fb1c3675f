"""Config: seeds resolved once, option lists written once, recorded configs compose back."""
from __future__ import annotations

import re

import pytest

from repro.config import BaselineConfig, InitParams, ModelConfig, RunConfig, as_plain
from repro.run.experiment import build_classifier
from repro.features import FEATURE_KINDS
from repro.model.em import COVARIANCE_TYPES

from conftest import SMALL, compose

_PLAIN = re.compile(r"^[A-Za-z_][A-Za-z0-9_.+\-/]*$")


def _value(v) -> str:
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, list):
        return "[" + ",".join(_value(x) for x in v) + "]"
    text = str(v)
    if _PLAIN.match(text) and text not in ("null", "true", "false", "nan", "inf"):
        return text  # as a user types it: k-means++, log_zscore, camera
    return "'" + text.replace("\\", "\\\\").replace("'", "\\'") + "'"


def as_overrides(plain: dict, prefix: str = "") -> list[str]:
    """A recorded (plain) config as the Hydra overrides that set every leaf."""
    out = []
    for key, value in plain.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out += as_overrides(value, f"{name}.")
        else:
            out.append(f"{name}={_value(value)}")
    return out


def test_run_seed_is_the_seed_of_every_stage_unless_set():
    cfg = RunConfig(seed=3)
    assert (cfg.model.random_state, cfg.baseline.seed) == (3, 3)
    own = RunConfig(seed=3, model=ModelConfig(random_state=9), baseline=BaselineConfig(seed=5))
    assert (own.model.random_state, own.baseline.seed) == (9, 5)
    composed = compose("run", ["seed=4"])
    assert (composed.model.random_state, composed.baseline.seed) == (4, 4)
    assert build_classifier(cfg, 4).random_state == 3


@pytest.mark.parametrize("extra", [[], ["model.init_params=k-means++", "features=temporal", "eval=lopo", "seed=2"]])
def test_a_recorded_config_pasted_back_as_overrides_composes_to_the_same_config(extra):
    recorded = as_plain(compose("run", SMALL + extra))
    # paper.claims (a list of claim records) comes from conf/paper/claims.yaml, not from overrides
    # (and experiment=null would name the config group, not the field: no preset is the default)
    overrides = [o for o in as_overrides(recorded) if not o.startswith("paper.") and o != "experiment=null"]
    assert "model.init_params=k-means++" in overrides or not extra
    assert as_plain(compose("run", overrides)) == recorded


def test_config_options_are_the_stages_own_lists():
    assert [m.value for m in InitParams] == [m.name for m in InitParams]
    assert "k-means++" in {m.value for m in InitParams}
    from repro.config import CovarianceType, FeatureKind

    assert tuple(m.value for m in CovarianceType) == COVARIANCE_TYPES
    assert tuple(m.value for m in FeatureKind) == FEATURE_KINDS


def test_model_fields_are_the_estimators_parameter_names():
    from repro.model.classifier import GestureGMMClassifier

    params = set(GestureGMMClassifier().get_params())
    assert set(as_plain(ModelConfig())) <= params


# --------------------------------------------------------------------------- every field, probed


def _schemas():
    from repro.config import (
        CalibrateConfig, ExtractConfig, GenerateConfig, RenderCommandConfig, RobotCommandConfig,
    )

    return (RunConfig, GenerateConfig, RenderCommandConfig, ExtractConfig, CalibrateConfig, RobotCommandConfig)


def _numeric():
    from repro.config.validation import numeric_fields

    seen = {}
    for schema in _schemas():
        for key, kind, nullable, bounds in numeric_fields(schema):
            seen.setdefault(key, (schema, kind, nullable, bounds))
    return seen


NUMERIC = _numeric()
FLOATS = sorted(k for k, (_, kind, _, _) in NUMERIC.items() if kind == "float")
BOUNDED = sorted(k for k, (_, _, _, b) in NUMERIC.items() if b is not None)


def _with(obj, key: str, value):
    """``obj`` (a schema instance) with the dotted ``key`` set to ``value``, nothing else changed."""
    from dataclasses import replace

    head, _, rest = key.partition(".")
    if not rest:
        return replace(obj, **{head: value})
    return replace(obj, **{head: _with(getattr(obj, head), rest, value)})


def _refusal(schema, key: str, value) -> str | None:
    from repro.errors import ConfigError
    from repro.config.validation import validate_config

    try:
        validate_config(_with(schema(), key, value))
    except ConfigError as exc:
        assert "\n" not in str(exc), str(exc)
        return str(exc)
    return None


def test_the_probe_covers_every_group_of_the_schema():
    groups = {k.split(".")[0] for k in NUMERIC}
    assert {"seed", "data", "model", "metrics", "baseline", "eval", "video", "robot", "paper", "budget",
            "calibrate", "realism"} <= groups
    assert "data.synth.persons.tremor_m.low" in FLOATS and "model.n_init" in BOUNDED


@pytest.mark.parametrize("key", FLOATS)
@pytest.mark.parametrize("value", [float("nan"), float("inf"), float("-inf")], ids=["nan", "inf", "-inf"])
def test_every_float_field_refuses_a_non_finite_value(key, value):
    schema = NUMERIC[key][0]
    message = _refusal(schema, key, value)
    assert message is not None, f"{key}={value} was accepted"
    assert message.startswith(key), message


def _outside(bounds, kind: str):
    step = 1 if kind == "int" else 1e-3
    if bounds.ge is not None:
        return bounds.ge - step
    if bounds.gt is not None:
        return bounds.gt
    if bounds.le is not None:
        return bounds.le + step
    return bounds.lt


@pytest.mark.parametrize("key", BOUNDED)
def test_a_value_just_outside_declared_bounds_is_refused_naming_the_field(key):
    schema, kind, _, bounds = NUMERIC[key]
    value = _outside(bounds, kind)
    message = _refusal(schema, key, value)
    assert message is not None and message.startswith(f"{key}="), (key, value, message)


@pytest.mark.parametrize("key", sorted(NUMERIC))
@pytest.mark.parametrize("value", [0, -1, 10**12], ids=["zero", "negative", "huge"])
def test_zero_negative_and_huge_values_are_refused_in_one_line_or_accepted(key, value):
    """Whatever the value, the check ends in one line or accepts: never another exception."""
    schema, kind, _, _ = NUMERIC[key]
    _refusal(schema, key, value if kind == "int" else float(value))


def test_the_defaults_of_every_schema_pass():
    from repro.config.validation import validate_config

    for schema in _schemas():
        validate_config(schema())


def test_a_default_outside_its_own_bounds_fails_at_definition():
    from repro.bounds import bounded

    with pytest.raises(ValueError, match="outside its own bounds"):
        bounded(0, ge=1)


_RUN_GROUPS = ("seed", "data", "features", "model", "metrics", "baseline", "eval", "paper")
_SYNTHETIC_RUN = [k for k in sorted(NUMERIC) if NUMERIC[k][0] is RunConfig and k.split(".")[0] in _RUN_GROUPS]


@pytest.mark.slow
@pytest.mark.parametrize("key", _SYNTHETIC_RUN)
def test_a_value_the_check_accepts_is_one_the_synthetic_run_completes_with(key, tmp_path):
    """Probe every numeric field a synthetic run reads with 0, -1 and 1e12: a value the check
    accepts must not be refused (or crash) later, after the run directory was claimed."""
    from repro.errors import ConfigError
    from repro.run.pipeline import run_pipeline
    from repro.config.validation import validate_config

    kind = NUMERIC[key][1]
    small = SMALL + ["notes.enabled=false", "eval.workers=1"]
    for value in (0, -1, 10**12):
        cfg = compose("run", small + [f"{key}={value if kind == 'int' else float(value)}"])
        try:
            validate_config(cfg)
        except ConfigError:
            continue
        run_pipeline(cfg, tmp_path / f"{value}")
