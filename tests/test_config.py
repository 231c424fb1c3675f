"""Config: seeds resolved once, option lists written once, recorded configs compose back."""
from __future__ import annotations

import re

import pytest

from repro.config import BaselineConfig, InitParams, ModelConfig, RunConfig, as_plain
from repro.experiment import build_classifier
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
